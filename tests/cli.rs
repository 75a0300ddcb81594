//! The `ga-orient` command line as a user meets it: `--help` on every subcommand, one `error: …` line for a bad
//! flag, the README's "Command line" section against `--help`, and `eval --jobs N` giving the same predictions on
//! any number of threads (on a case list made of the bundled samples).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ga-orient"))
        .args(args)
        .output()
        .expect("the CLI runs")
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Each subcommand with its arguments and flags (besides `--help` and `--version`).
const SUBCOMMANDS: &[(&str, &[&str], &[&str])] = &[
    (
        "estimate",
        &["[REFERENCE]", "[TEST]"],
        &[
            "--batch",
            "--jobs",
            "--quiet",
            "--mode",
            "--seed",
            "--size",
            "--thresholds",
            "--population",
            "--generations",
            "--roi",
            "--reference-roi",
            "--test-roi",
            "--fold",
            "--json",
            "--trace",
        ],
    ),
    (
        "threshold",
        &["<IMAGE>"],
        &["--out", "--mask", "--size", "--thresholds", "--roi"],
    ),
    ("rotate", &["<IMAGE>", "<ANGLE>"], &["--out", "--fill"]),
    (
        "eval",
        &["<CASES.csv>"],
        &[
            "--mode",
            "--seed",
            "--size",
            "--thresholds",
            "--population",
            "--generations",
            "--roi",
            "--reference-roi",
            "--test-roi",
            "--json",
            "--predictions",
            "--quiet",
            "--jobs",
        ],
    ),
    (
        "find",
        &["<REFERENCE>", "<SCENE>"],
        &[
            "--mode",
            "--seed",
            "--size",
            "--thresholds",
            "--max-objects",
            "--min-score",
            "--scale-tolerance",
            "--roi",
            "--reference-roi",
            "--json",
        ],
    ),
    (
        "eval-scenes",
        &["<SCENES.csv>"],
        &[
            "--mode",
            "--seed",
            "--size",
            "--thresholds",
            "--max-objects",
            "--min-score",
            "--scale-tolerance",
            "--roi",
            "--reference-roi",
            "--json",
            "--predictions",
            "--quiet",
            "--jobs",
            "--curve",
        ],
    ),
];

/// The long flags a text mentions (`--name`, the name being lower-case letters and hyphens).
fn flags_in(text: &str) -> BTreeSet<String> {
    text.match_indices("--")
        .filter_map(|(i, _)| {
            let name: String = text[i + 2..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || *c == '-')
                .collect();
            let before = text[..i].chars().next_back();
            // Not the middle of a longer dash run, not an empty name.
            (!name.is_empty() && before != Some('-')).then(|| format!("--{name}"))
        })
        .collect()
}

#[test]
fn help_on_every_subcommand_exits_0_and_lists_its_flags() {
    let mut failures = Vec::new();
    for (sub, positionals, flags) in SUBCOMMANDS {
        for args in [vec![*sub, "--help"], vec![*sub, "-h"], vec!["help", *sub]] {
            let out = cli(&args);
            let text = stdout(&out);
            if out.status.code() != Some(0) || !out.stderr.is_empty() {
                failures.push(format!(
                    "{args:?}: exit {:?}, stderr {:?}",
                    out.status.code(),
                    stderr(&out)
                ));
            }
            if !text.contains(&format!("Usage: ga-orient {sub} ")) {
                failures.push(format!("{args:?}: no usage line: {text:?}"));
            }
            for item in positionals.iter().chain(flags.iter()) {
                if !text.contains(item) {
                    failures.push(format!("{args:?}: `{item}` missing from the help"));
                }
            }
            // Nothing more than listed (or the list above is out of date).
            let extra: Vec<String> = flags_in(&text)
                .into_iter()
                .filter(|f| !flags.contains(&f.as_str()) && f != "--help" && f != "--version")
                .collect();
            if !extra.is_empty() {
                failures.push(format!("{args:?}: unlisted flags {extra:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn top_level_help_lists_the_subcommands_and_version_works() {
    for args in [&["--help"][..], &["-h"], &["help"]] {
        let out = cli(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", stderr(&out));
        let text = stdout(&out);
        assert!(
            text.contains("Usage: ga-orient <COMMAND>"),
            "{args:?}: {text}"
        );
        for (sub, ..) in SUBCOMMANDS {
            assert!(
                text.lines().any(|l| l.trim_start().starts_with(sub)),
                "{args:?}: `{sub}` not listed: {text}"
            );
        }
    }
    let version = env!("CARGO_PKG_VERSION");
    for (args, name) in [
        (&["--version"][..], "ga-orient"),
        (&["-V"], "ga-orient"),
        (&["estimate", "--version"], "ga-orient-estimate"),
    ] {
        let out = cli(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert_eq!(stdout(&out).trim(), format!("{name} {version}"), "{args:?}");
    }
}

/// Exit 2, nothing on stdout, and all of stderr one line `error: …` containing `needle`.
fn assert_one_error_line(out: &Output, needle: &str, what: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    assert!(out.stdout.is_empty(), "{what}: stdout {:?}", stdout(out));
    assert_eq!(err.lines().count(), 1, "{what}: {err:?}");
    assert!(err.starts_with("error: "), "{what}: {err:?}");
    assert!(err.contains(needle), "{what}: {err:?} lacks {needle:?}");
}

#[test]
fn an_unknown_flag_is_one_error_line_naming_it() {
    for (sub, ..) in SUBCOMMANDS {
        let out = cli(&[sub, "--frobnicate"]);
        assert_one_error_line(&out, "unexpected argument '--frobnicate'", sub);
    }
    // A near miss is named, and the flag meant suggested, on the same line.
    let key = root().join("samples/sil_key_a.png");
    let key = key.to_string_lossy();
    let out = cli(&["estimate", &key, &key, "--jsn"]);
    assert_one_error_line(&out, "'--jsn'", "--jsn");
    assert!(stderr(&out).contains("'--json'"), "{}", stderr(&out));
    assert_one_error_line(&cli(&["--frobnicate"]), "'--frobnicate'", "top level");
}

#[test]
fn readme_command_line_section_agrees_with_help() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let start = readme
        .find("\n## Command line\n")
        .expect("a `## Command line` section");
    let section = &readme[start + 1..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let block = section
        .split("```")
        .nth(1)
        .expect("a code block of usage lines");
    // Usage lines `ga-orient SUB …`, continued on indented lines.
    let mut usage: Vec<(String, String)> = Vec::new();
    for line in block.lines() {
        if let Some(rest) = line.strip_prefix("ga-orient ") {
            let sub = rest.split_whitespace().next().unwrap_or("").to_string();
            usage.push((sub, rest.to_string()));
        } else if line.starts_with(' ') {
            if let Some((_, text)) = usage.last_mut() {
                text.push_str(line);
            }
        }
    }
    let subs: Vec<&str> = usage.iter().map(|(s, _)| s.as_str()).collect();
    let want: Vec<&str> = SUBCOMMANDS.iter().map(|(s, ..)| *s).collect();
    assert_eq!(subs, want, "README usage lines");
    for (sub, text) in &usage {
        let help = stdout(&cli(&[sub, "--help"]));
        let mut from_help = flags_in(&help);
        from_help.remove("--help");
        from_help.remove("--version");
        assert_eq!(flags_in(text), from_help, "README's `ga-orient {sub}` line");
        for word in help
            .lines()
            .skip_while(|l| !l.starts_with("Arguments:"))
            .skip(1)
            .take_while(|l| !l.is_empty())
            .filter_map(|l| l.split_whitespace().next())
        {
            let name = word.trim_matches(|c| matches!(c, '<' | '>' | '[' | ']'));
            assert!(
                text.contains(name),
                "README's `ga-orient {sub}` lacks {name}"
            );
        }
    }
}

/// A temporary folder of this test process.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ga-orient-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The path of a bundled sample image.
fn sample_path(name: &str) -> String {
    root()
        .join("samples")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// A 64 × 64 even gray image in `dir`: no object in it.
fn blank_png(dir: &Path) -> PathBuf {
    let blank = dir.join("blank.png");
    let white = ga_orient::RgbaImage::from_rgba(64, 64, vec![230; 64 * 64 * 4]).unwrap();
    std::fs::write(&blank, ga_orient::image::encode_png(&white).unwrap()).unwrap();
    blank
}

/// A case list over the bundled samples (licensed images): the six rotated pairs of the paper's Fig. 3, the
/// reverse of two of them (so that files are shared between cases in both roles), a repeat, and a circular case
/// that is not scored. Paths are absolute, so the list may live anywhere.
fn sample_cases(dir: &Path, extra: &[&str]) -> PathBuf {
    let s = sample_path;
    let pairs = [
        ("key", "sil_key_a.png", "sil_key_a_rot320.png", 320.0, 1),
        ("apple", "sil_apple.png", "sil_apple_rot320.png", 320.0, 1),
        ("bat", "sil_bat.png", "sil_bat_rot150.png", 150.0, 1),
        ("car", "sil_car.png", "sil_car_rot190.png", 190.0, 1),
        (
            "part",
            "ocv_pca_part_b.png",
            "ocv_pca_part_b_rot330.png",
            330.0,
            2,
        ),
        (
            "pencil",
            "ocv_stuff_pencil.png",
            "ocv_stuff_pencil_rot50.png",
            50.0,
            2,
        ),
        ("key_back", "sil_key_a_rot320.png", "sil_key_a.png", 40.0, 1),
        ("bat_back", "sil_bat_rot150.png", "sil_bat.png", 210.0, 1),
        (
            "key_again",
            "sil_key_a.png",
            "sil_key_a_rot320.png",
            320.0,
            1,
        ),
        ("round", "sil_apple.png", "sil_apple.png", 0.0, 0),
    ];
    let mut text = String::from(
        "case_id,reference_file,test_file,true_angle_ccw_deg,variant,notes,symmetry_order\n",
    );
    for (id, r, t, angle, k) in pairs {
        let variant = if id.ends_with("_back") {
            "back"
        } else {
            "plain"
        };
        text.push_str(&format!(
            "{id},{},{},{angle},{variant},\"samples, Fig. 3\",{k}\n",
            s(r),
            s(t)
        ));
    }
    for line in extra {
        text.push_str(line);
        text.push('\n');
    }
    let csv = dir.join("cases.csv");
    std::fs::write(&csv, text).expect("write the case list");
    csv
}

/// Runs `eval` on `csv` with `args`; returns the JSON summary and the predictions file's bytes.
fn eval(csv: &Path, dir: &Path, args: &[&str]) -> (serde_json::Value, Vec<u8>, String) {
    let preds = dir.join(format!("pred-{}.csv", args.join("_").replace('-', "")));
    let (csv, preds_s) = (csv.to_string_lossy(), preds.to_string_lossy());
    let mut all = vec!["eval", &csv, "--json", "--predictions", &preds_s];
    all.extend_from_slice(args);
    let out = cli(&all);
    assert_eq!(out.status.code(), Some(0), "{all:?}: {}", stderr(&out));
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("eval --json prints JSON");
    let bytes = std::fs::read(&preds).expect("the predictions file");
    (summary, bytes, stderr(&out))
}

#[test]
fn eval_predictions_are_the_same_on_one_and_two_threads() {
    let dir = temp_dir("jobs");
    let csv = sample_cases(&dir, &[]);
    let (one, p1, _) = eval(&csv, &dir, &["--seed", "5", "--jobs", "1", "--quiet"]);
    let (two, p2, _) = eval(&csv, &dir, &["--seed", "5", "--jobs", "2", "--quiet"]);
    assert_eq!(
        String::from_utf8_lossy(&p1),
        String::from_utf8_lossy(&p2),
        "predictions differ between --jobs 1 and --jobs 2"
    );
    // In the list's order, the unscored circular case left out.
    let ids: Vec<String> = String::from_utf8_lossy(&p1)
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or("").to_string())
        .collect();
    assert_eq!(
        ids,
        [
            "key",
            "apple",
            "bat",
            "car",
            "part",
            "pencil",
            "key_back",
            "bat_back",
            "key_again"
        ]
    );
    // The same errors too (only the timings may differ), and the summary says how it ran.
    for key in [
        "n",
        "mae_deg",
        "max_deg",
        "within_1deg",
        "mean_evaluations",
        "failed",
        "seed",
    ] {
        assert_eq!(one[key], two[key], "{key}");
    }
    assert_eq!(one["n"], 9);
    assert_eq!(one["failed"], 0);
    assert_eq!(
        (one["jobs"].as_u64(), two["jobs"].as_u64()),
        (Some(1), Some(2))
    );
    assert_eq!(one["by_variant"]["back"]["n"], 2);
    assert!(one["max_deg"].as_f64().expect("max_deg") < 2.0, "{one}");
    // The default (all cores) gives them as well, and the progress bar still counts to the end.
    let (_, p_all, progress) = eval(&csv, &dir, &["--seed", "5"]);
    assert_eq!(p_all, p1, "predictions differ with the default --jobs");
    assert!(progress.contains("] 9/9"), "progress: {progress:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_without_a_seed_reports_the_one_it_drew_and_it_replays() {
    let dir = temp_dir("seed");
    let csv = sample_cases(&dir, &[]);
    let (drawn, p_drawn, _) = eval(&csv, &dir, &["--quiet", "--mode", "paper"]);
    let seed = drawn["seed"]
        .as_u64()
        .expect("the summary reports the seed");
    let seed = seed.to_string();
    let (_, p_replay, _) = eval(
        &csv,
        &dir,
        &["--quiet", "--mode", "paper", "--seed", &seed, "--jobs", "1"],
    );
    assert_eq!(p_drawn, p_replay, "seed {seed} does not replay the run");
    // The same for one estimate.
    let (r, t) = (
        root().join("samples/sil_bat.png"),
        root().join("samples/sil_bat_rot150.png"),
    );
    let (r, t) = (r.to_string_lossy(), t.to_string_lossy());
    let first = cli(&["estimate", &r, &t, "--mode", "paper", "--json"]);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let first: serde_json::Value = serde_json::from_slice(&first.stdout).expect("JSON");
    let seed = first["seed"]
        .as_u64()
        .expect("the estimate reports its seed")
        .to_string();
    let again = cli(&["estimate", &r, &t, "--mode", "paper", "--seed", &seed]);
    let angle: f64 = stdout(&again).trim().parse().expect("an angle");
    let want = first["angle_deg"].as_f64().expect("angle_deg");
    assert!(
        (angle - want).abs() < 1e-3,
        "seed {seed}: {angle} vs {want}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_stops_at_the_first_unreadable_image_in_list_order_on_any_number_of_threads() {
    let dir = temp_dir("unreadable");
    let missing = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let key = root().join("samples/sil_key_a.png");
    let key = key.to_string_lossy();
    let lines = [
        format!("gone_a,{key},{},10,plain,,1", missing("gone_a.png")),
        format!("gone_b,{},{key},10,plain,,1", missing("gone_b.png")),
    ];
    let lines: Vec<&str> = lines.iter().map(String::as_str).collect();
    let csv = sample_cases(&dir, &lines);
    let csv = csv.to_string_lossy();
    for jobs in ["1", "2"] {
        let out = cli(&["eval", &csv, "--quiet", "--seed", "1", "--jobs", jobs]);
        assert_one_error_line(&out, "gone_a.png", &format!("--jobs {jobs}"));
        assert!(stderr(&out).contains("cannot read"), "{}", stderr(&out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `estimate --batch`: every pair of a list, one line each in the list's order, the same on one thread or two and
/// the same angle as `estimate REFERENCE TEST` with that seed; a pair without an object is a line with its code.
#[test]
fn one_pair_gives_the_same_estimate_on_one_thread_and_on_two() {
    let (r, t) = (
        sample_path("real_20231102150041.jpg"),
        sample_path("real_20231102150047.jpg"),
    );
    let run = |jobs: &[&str]| {
        let out = cli(&[&["estimate", &r, &t, "--seed", "2", "--json"], jobs].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        let mut e: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
        e.as_object_mut().expect("an object").remove("elapsed_ms");
        e
    };
    let one = run(&["--jobs", "1"]);
    assert_eq!(run(&["--jobs", "2"]), one);
    assert_eq!(run(&[]), one, "the default, a thread per core");
    let quiet = cli(&["estimate", &r, &t, "--quiet"]);
    assert_one_error_line(
        &quiet,
        "--quiet goes with --batch",
        "--quiet without --batch",
    );
}

#[test]
fn a_batch_gives_each_pair_its_one_shot_estimate_on_any_number_of_threads() {
    let dir = temp_dir("batch");
    let blank = blank_png(&dir);
    let cases = sample_cases(
        &dir,
        &[&format!("empty,{0},{0},0,plain,none,1", blank.display())],
    );
    let run = |jobs: &str| {
        let out = cli(&[
            "estimate",
            "--batch",
            &cases.to_string_lossy(),
            "--seed",
            "4",
            "--jobs",
            jobs,
            "--quiet",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        stdout(&out)
    };
    let one = run("1");
    assert_eq!(one, run("2"), "--jobs 1 and --jobs 2");
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(
        lines[0],
        "case_id,angle_deg,confidence,ambiguous,seed,error"
    );
    assert_eq!(lines.len(), 1 + 11, "{one}");
    let key: Vec<&str> = lines[1].split(',').collect();
    assert_eq!((key[0], key[4], key[5]), ("key", "4", ""));
    let single = cli(&[
        "estimate",
        &root().join("samples/sil_key_a.png").to_string_lossy(),
        &root()
            .join("samples/sil_key_a_rot320.png")
            .to_string_lossy(),
        "--seed",
        "4",
    ]);
    let angle: f64 = stdout(&single).trim().parse().unwrap();
    assert!(
        (key[1].parse::<f64>().unwrap() - angle).abs() < 1e-3,
        "{} vs {angle}",
        key[1]
    );
    assert!(
        lines[11].starts_with("empty,,,,4,NO_OBJECT"),
        "{}",
        lines[11]
    );
    // JSON lines: an object a pair, with its case_id (or its error and code).
    let out = cli(&[
        "estimate",
        "--batch",
        &cases.to_string_lossy(),
        "--seed",
        "4",
        "--json",
        "--quiet",
    ]);
    let objects: Vec<serde_json::Value> = stdout(&out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(objects.len(), 11);
    assert_eq!(objects[0]["case_id"], "key");
    assert_eq!(objects[0]["seed"], 4);
    assert_eq!(objects[10]["code"], "NO_OBJECT");
    // --quiet belongs to --batch (--jobs does not: one pair's sides share it); images and --batch exclude each
    // other.
    let key_png = root()
        .join("samples/sil_key_a.png")
        .to_string_lossy()
        .into_owned();
    assert_one_error_line(
        &cli(&["estimate", &key_png, &key_png, "--jobs", "0"]),
        "--jobs",
        "--jobs 0 on one pair",
    );
    assert_one_error_line(
        &cli(&["estimate", &key_png, "--batch", &cases.to_string_lossy()]),
        "--batch",
        "images and --batch",
    );
}

/// A reference that several pairs of a batch share is prepared once; every pair still gets the one-shot call's
/// estimate, bit for bit, and a shared reference without an object fails each of its pairs as the one-shot call
/// does.
#[test]
fn a_batch_with_shared_references_gives_each_pair_the_one_shot_estimate_bit_for_bit() {
    let dir = temp_dir("batch_shared");
    let blank = blank_png(&dir);
    let s = sample_path;
    let blank = blank.to_string_lossy().into_owned();
    let pairs = [
        ("key", s("sil_key_a.png"), s("sil_key_a_rot320.png")),
        ("key_self", s("sil_key_a.png"), s("sil_key_a.png")),
        ("key_bat", s("sil_key_a.png"), s("sil_bat.png")),
        (
            "real",
            s("real_20231102150041.jpg"),
            s("real_20231102150047.jpg"),
        ),
        (
            "real_self",
            s("real_20231102150041.jpg"),
            s("real_20231102150041.jpg"),
        ),
        ("blank_key", blank.clone(), s("sil_key_a.png")),
        ("blank_self", blank.clone(), blank.clone()),
    ];
    let mut text = String::from("case_id,reference_file,test_file\n");
    for (id, r, t) in &pairs {
        text.push_str(&format!("{id},{r},{t}\n"));
    }
    let list = dir.join("pairs.csv");
    std::fs::write(&list, text).unwrap();
    let without_time = |mut v: serde_json::Value| {
        let o = v.as_object_mut().unwrap();
        o.remove("elapsed_ms");
        o.remove("case_id");
        v
    };
    for jobs in ["1", "2"] {
        let out = cli(&[
            "estimate",
            "--batch",
            &list.to_string_lossy(),
            "--seed",
            "4",
            "--json",
            "--quiet",
            "--jobs",
            jobs,
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let lines: Vec<serde_json::Value> = stdout(&out)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), pairs.len(), "{}", stdout(&out));
        for ((id, r, t), line) in pairs.iter().zip(lines) {
            assert_eq!(line["case_id"], *id);
            let single = cli(&["estimate", r, t, "--seed", "4", "--json"]);
            if id.starts_with("blank") {
                assert_eq!(line["code"], "NO_OBJECT", "{id}: {line}");
                let message = line["error"].as_str().unwrap();
                assert!(
                    stderr(&single).contains(message),
                    "{id}: {message} vs {}",
                    stderr(&single)
                );
            } else {
                assert!(single.status.success(), "{id}: {}", stderr(&single));
                let one_shot: serde_json::Value = serde_json::from_str(&stdout(&single)).unwrap();
                assert_eq!(
                    without_time(line),
                    without_time(one_shot),
                    "{id}, --jobs {jobs}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn find_prints_each_copy_and_eval_scenes_scores_a_list_on_any_number_of_threads() {
    let (reference, scene) = (
        root().join("samples/scene_ref_20231102150215.jpg"),
        root().join("samples/scene_20231102150255.jpg"),
    );
    let (r, s) = (reference.to_string_lossy(), scene.to_string_lossy());
    let out = cli(&["find", &r, &s, "--seed", "0", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["seed"], 0);
    let detections = v["detections"].as_array().unwrap();
    assert_eq!(detections.len(), 1, "{v}");
    let angle = detections[0]["angle_deg"].as_f64().unwrap();
    assert!((angle - 315.96).abs() <= 2.0, "{angle}");
    assert_eq!(
        detections[0]["oriented_box"]["corners"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    // The text form: one line a copy, its angle first.
    let text = stdout(&cli(&["find", &r, &s, "--seed", "0"]));
    assert_eq!(text.lines().count(), 1);
    assert!(text.starts_with(&format!("{angle:.3} at x ")), "{text}");
    assert_one_error_line(
        &cli(&["find", &r, &s, "--min-score", "2"]),
        "--min-score",
        "min score",
    );
    assert_one_error_line(
        &cli(&["find", &r, &s, "--max-objects", "0"]),
        "--max-objects",
        "max objects",
    );

    let dir = temp_dir("scenes");
    let list = dir.join("scenes.csv");
    std::fs::write(
        &list,
        format!(
            "case_id,reference_file,scene_file,targets,dont_care,class\n\
             one,{r},{s},\"[{{\"\"angle_ccw_deg\"\": 315.96, \"\"x\"\": 502.9, \"\"y\"\": 266.1, \"\"length\"\": 197.8}}]\",[],Ratchet\n\
             two,{r},{s},[],[],Spanner\n"
        ),
    )
    .unwrap();
    let list = list.to_string_lossy();
    // `eval-scenes` of the list at seed 0 with `flags`.
    let eval_scenes = |flags: &[&str]| {
        let mut args = vec!["eval-scenes", &list, "--seed", "0"];
        args.extend_from_slice(flags);
        cli(&args)
    };
    let mut predictions = Vec::new();
    for jobs in ["1", "2"] {
        let p = dir.join(format!("p{jobs}.csv"));
        let p = p.to_string_lossy();
        let out = eval_scenes(&["--json", "--jobs", jobs, "--predictions", &p]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        // The copy is found in the first scene; in the second, with no targets, it is a false detection.
        assert_eq!(
            (v["scenes"].as_u64(), v["targets"].as_u64()),
            (Some(2), Some(1)),
            "{v}"
        );
        assert_eq!(v["recall_5deg"].as_f64(), Some(1.0), "{v}");
        assert_eq!(v["false_per_frame"].as_f64(), Some(0.5), "{v}");
        // And per class: the `class` column splits the two scenes.
        let (ratchet, spanner) = (&v["by_class"]["Ratchet"], &v["by_class"]["Spanner"]);
        assert_eq!(
            (
                ratchet["recall_5deg"].as_f64(),
                ratchet["false_per_frame"].as_f64()
            ),
            (Some(1.0), Some(0.0)),
            "{v}"
        );
        assert_eq!(
            (
                spanner["targets"].as_u64(),
                spanner["false_per_frame"].as_f64()
            ),
            (Some(0), Some(1.0)),
            "{v}"
        );
        predictions.push(std::fs::read_to_string(&*p).unwrap());
    }
    // The text form: the whole list's line, then one a class.
    let text = stdout(&eval_scenes(&[]));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[0].starts_with("2 scenes, 1 targets: recall 100.0 % within 5°"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("  Ratchet: 1 scenes, 1 targets: recall 100.0 %"),
        "{text}"
    );
    assert!(
        lines[2].contains("Spanner: 1 scenes, 0 targets") && lines[2].contains("1.00 false"),
        "{text}"
    );
    assert_eq!(predictions[0], predictions[1]);
    assert!(
        predictions[0].starts_with("case_id,angle_deg,x,y,score\none,"),
        "{}",
        predictions[0]
    );

    // The curve: from the same finds, the figures at each lowest score. At the default bar they are the summary's,
    // at 0 nothing is dropped, and no copy scores above 1. The summary and the predictions stay those of the bar
    // however low the curve reaches.
    let p = dir.join("curve.csv");
    let out = eval_scenes(&[
        "--json",
        "--curve",
        "1,0.5,0",
        "--predictions",
        &p.to_string_lossy(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let curve = v["curve"].as_array().unwrap();
    let bars: Vec<f64> = curve
        .iter()
        .map(|r| r["min_score"].as_f64().unwrap())
        .collect();
    assert_eq!(bars, [0.0, 0.5, 1.0], "ascending: {v}");
    let figures =
        |r: &serde_json::Value| (r["recall_5deg"].as_f64(), r["false_per_frame"].as_f64());
    assert_eq!(figures(&curve[1]), figures(&v), "{v}");
    assert_eq!(figures(&curve[1]), (Some(1.0), Some(0.5)), "{v}");
    let (recall0, false0) = figures(&curve[0]);
    assert_eq!(recall0, Some(1.0), "{v}");
    assert!(false0.unwrap() >= 0.5, "a lower bar drops nothing: {v}");
    assert_eq!(figures(&curve[2]), (Some(0.0), Some(0.0)), "{v}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), predictions[0]);
    // The text form: a line a score after the summary's; out of range or not a number, one error line.
    let text = stdout(&eval_scenes(&["--curve", "0.5,0.505"]));
    let lines: Vec<&str> = text.lines().rev().take(2).collect();
    assert!(
        lines[1].starts_with("  min score 0.50: recall 100.0 % within 5°")
            && lines[1].ends_with("0.500 false detections per frame"),
        "{text}"
    );
    // A bar with more than two decimals is printed as given.
    assert!(lines[0].starts_with("  min score 0.505: recall"), "{text}");
    for bad in ["1.5", "0.4,x", ""] {
        assert_one_error_line(
            &eval_scenes(&["--curve", bad]),
            "--curve",
            "scores in [0, 1]",
        );
    }
}
