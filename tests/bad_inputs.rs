//! The bad-input corpus (`tests/fixtures/bad/`, made by `scripts/make-bad-fixtures.py`) through the library and
//! the CLI: every manifest row must give its expected error variant and message, or a valid estimate within its
//! tolerance; the CLI must exit 2 with one `error: …` line for every error and 0 otherwise.

use ga_orient::geometry::angle_error;
use ga_orient::image::{decode_with_limit, DEFAULT_MAX_PIXELS};
use ga_orient::{decode, estimate, Error, Mode, Options, RgbaImage};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bad_dir() -> PathBuf {
    root().join("tests/fixtures/bad")
}

/// One manifest row (see the header of `scripts/make-bad-fixtures.py`).
#[derive(Clone, Debug)]
struct Row {
    line: usize,
    file: String,
    role: String,
    partner: String,
    mode: Mode,
    expected: String,
    message: String,
    angle_deg: f64,
    tolerance_deg: f64,
    period_deg: f64,
    decoded: Option<(u32, u32)>,
    notes: String,
}

impl Row {
    fn fixture(&self) -> PathBuf {
        bad_dir().join(&self.file)
    }
    fn partner(&self) -> PathBuf {
        root().join(&self.partner)
    }
    /// (reference, test) paths.
    fn pair(&self) -> (PathBuf, PathBuf) {
        match self.role.as_str() {
            "test" => (self.partner(), self.fixture()),
            "reference" => (self.fixture(), self.partner()),
            other => panic!("line {}: unknown role `{other}`", self.line),
        }
    }
    fn label(&self) -> String {
        format!(
            "manifest line {} ({} as {}, {}: {})",
            self.line, self.file, self.role, self.mode, self.notes
        )
    }
}

fn manifest() -> Vec<Row> {
    let mut reader =
        csv::Reader::from_path(bad_dir().join("manifest.csv")).expect("manifest.csv is readable");
    let header = reader.headers().expect("manifest has a header").clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let c: Vec<usize> = [
        "file",
        "role",
        "partner",
        "mode",
        "expected",
        "message",
        "angle_deg",
        "tolerance_deg",
        "period_deg",
        "decoded",
        "notes",
    ]
    .iter()
    .map(|n| col(n))
    .collect();
    let num = |s: &str| {
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse::<f64>().expect("a number")
        }
    };
    reader
        .records()
        .enumerate()
        .map(|(i, record)| {
            // Every row has the header's number of fields (the reader refuses any other).
            let r = record.unwrap_or_else(|e| panic!("manifest line {}: {e}", i + 2));
            let f = |k: usize| r[c[k]].to_string();
            let decoded = (!r[c[9]].is_empty()).then(|| {
                let (w, h) = r[c[9]].split_once('x').expect("decoded is WxH");
                (w.parse().expect("width"), h.parse().expect("height"))
            });
            Row {
                line: r.position().map_or(i + 2, |p| p.line() as usize),
                file: f(0),
                role: f(1),
                partner: f(2),
                mode: r[c[3]].parse().expect("a mode"),
                expected: f(4),
                message: f(5),
                angle_deg: num(&r[c[6]]),
                tolerance_deg: num(&r[c[7]]),
                period_deg: num(&r[c[8]]),
                decoded,
                notes: f(10),
            }
        })
        .collect()
}

fn kind(e: &Error) -> &'static str {
    match e {
        Error::Decode(_) => "Decode",
        Error::NoDecoder => "NoDecoder",
        Error::TooLarge { .. } => "TooLarge",
        Error::TooSmall { .. } => "TooSmall",
        Error::BadPixels(_) => "BadPixels",
        Error::NoObject(_) => "NoObject",
        Error::InvalidOption { .. } => "InvalidOption",
    }
}

fn options(row: &Row) -> Options {
    Options {
        mode: row.mode,
        seed: Some(1),
        ..Options::default()
    }
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Checks one row through the library; returns a description of what went wrong, if anything.
fn check_library(row: &Row) -> Option<String> {
    let label = row.label();
    // The fixture on its own: decodes to the stated size, or does not decode at all.
    match (decode(&read(&row.fixture())), row.decoded) {
        (Ok(img), Some((w, h))) if (img.width(), img.height()) == (w, h) => {}
        (Ok(img), want) => {
            return Some(format!(
                "{label}: decoded to {} x {}, expected {want:?}",
                img.width(),
                img.height()
            ))
        }
        (Err(e), Some(_)) => return Some(format!("{label}: expected to decode, got `{e}`")),
        (Err(_), None) => {}
    }
    let (rp, tp) = row.pair();
    let result = decode(&read(&rp))
        .and_then(|r| decode(&read(&tp)).and_then(|t| estimate(&r, &t, &options(row))));
    match (&result, row.expected.as_str()) {
        (Ok(e), "ok") => {
            let err = angle_error(e.angle_deg, row.angle_deg, row.period_deg);
            if !(0.0..360.0).contains(&e.angle_deg) || err > row.tolerance_deg {
                return Some(format!(
                    "{label}: angle {:.3}° is {err:.3}° from {}° (tolerance {}°, period {}°)",
                    e.angle_deg, row.angle_deg, row.tolerance_deg, row.period_deg
                ));
            }
            if !(0.0..=1.0).contains(&e.fitness) || !e.fitness.is_finite() {
                return Some(format!("{label}: fitness {} outside [0, 1]", e.fitness));
            }
        }
        (Ok(e), want) => {
            return Some(format!(
                "{label}: expected {want}, got an estimate of {:.3}°",
                e.angle_deg
            ))
        }
        (Err(e), want) if kind(e) == want => {
            if !e.to_string().contains(&row.message) {
                return Some(format!("{label}: message `{e}` lacks `{}`", row.message));
            }
        }
        (Err(e), want) => return Some(format!("{label}: expected {want}, got {} `{e}`", kind(e))),
    }
    None
}

/// Runs `check` over all rows on two threads (the corpus holds a 24-megapixel image) and reports every failure.
fn run_all(check: fn(&Row) -> Option<String>) {
    let rows = manifest();
    let failures: Vec<String> = std::thread::scope(|s| {
        let a: Vec<&Row> = rows.iter().step_by(2).collect();
        let b: Vec<&Row> = rows.iter().skip(1).step_by(2).collect();
        let ha = s.spawn(move || a.into_iter().filter_map(check).collect::<Vec<_>>());
        let hb = s.spawn(move || b.into_iter().filter_map(check).collect::<Vec<_>>());
        let mut f = ha.join().expect("thread");
        f.extend(hb.join().expect("thread"));
        f
    });
    assert!(
        failures.is_empty(),
        "{} of {} rows failed:\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}

#[test]
fn corpus_is_big_and_every_file_has_a_row() {
    let rows = manifest();
    let mut files: Vec<String> = std::fs::read_dir(bad_dir())
        .expect("fixture dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n != "manifest.csv")
        .collect();
    files.sort();
    assert!(files.len() >= 50, "only {} fixtures", files.len());
    for f in &files {
        let used = rows
            .iter()
            .any(|r| &r.file == f || r.partner.ends_with(&format!("/{f}")));
        assert!(used, "{f} has no manifest row");
    }
    for r in &rows {
        assert!(r.fixture().exists(), "{}: missing fixture", r.label());
        assert!(
            r.partner().exists(),
            "{}: missing partner {}",
            r.label(),
            r.partner
        );
        let known = [
            "ok",
            "Decode",
            "TooLarge",
            "TooSmall",
            "NoObject",
            "BadPixels",
        ];
        assert!(
            known.contains(&r.expected.as_str()),
            "{}: unknown expectation",
            r.label()
        );
        if r.expected == "ok" {
            assert!(
                r.angle_deg.is_finite() && r.tolerance_deg > 0.0,
                "{}: ok needs an angle",
                r.label()
            );
        } else {
            assert!(
                !r.message.is_empty(),
                "{}: an error needs a message",
                r.label()
            );
        }
    }
    // Each kind of outcome is exercised.
    for k in ["ok", "Decode", "TooLarge", "TooSmall", "NoObject"] {
        assert!(
            rows.iter().filter(|r| r.expected == k).count() >= 2,
            "fewer than two `{k}` rows"
        );
    }
}

#[test]
fn library_gives_the_expected_outcome_for_every_row() {
    run_all(check_library);
}

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ga-orient"))
        .args(args)
        .output()
        .expect("the CLI runs")
}

/// Exit status 2, nothing on stdout, a first stderr line `error: …` containing `needle`, no panic.
fn assert_cli_error(out: &Output, needle: &str, what: &str) -> Result<(), String> {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let first = stderr.lines().next().unwrap_or("");
    let problems = [
        (out.status.code() != Some(2))
            .then(|| format!("exit status {:?}, not 2", out.status.code())),
        (!out.stdout.is_empty()).then(|| {
            format!(
                "stdout not empty: {:?}",
                String::from_utf8_lossy(&out.stdout)
            )
        }),
        (!first.starts_with("error: "))
            .then(|| format!("stderr does not start with `error: `: {stderr:?}")),
        (!first.contains(needle)).then(|| format!("first stderr line lacks `{needle}`: {first:?}")),
        stderr.contains("panicked").then(|| "a panic".to_string()),
    ];
    let problems: Vec<String> = problems.into_iter().flatten().collect();
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{what}: {}", problems.join("; ")))
    }
}

/// [`assert_cli_error`], and that line is all of stderr: argument errors too (no usage text after it).
fn assert_one_line_error(out: &Output, needle: &str, what: &str) -> Result<(), String> {
    assert_cli_error(out, needle, what)?;
    let lines = String::from_utf8_lossy(&out.stderr).lines().count();
    if lines != 1 {
        return Err(format!(
            "{what}: {lines} stderr lines: {:?}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(())
}

fn check_cli(row: &Row) -> Option<String> {
    let (rp, tp) = row.pair();
    let (rp, tp) = (
        rp.to_string_lossy().into_owned(),
        tp.to_string_lossy().into_owned(),
    );
    let out = cli(&[
        "estimate",
        &rp,
        &tp,
        "--mode",
        row.mode.as_str(),
        "--seed",
        "1",
    ]);
    let label = row.label();
    if row.expected == "ok" {
        let stdout = String::from_utf8_lossy(&out.stdout);
        if out.status.code() != Some(0) {
            return Some(format!(
                "{label}: exit {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
        match stdout.trim().parse::<f64>() {
            Ok(a) if angle_error(a, row.angle_deg, row.period_deg) <= row.tolerance_deg + 1e-3 => {
                None
            }
            _ => Some(format!(
                "{label}: printed {stdout:?}, expected {}° ± {}°",
                row.angle_deg, row.tolerance_deg
            )),
        }
    } else {
        assert_one_line_error(&out, &row.message, &label).err()
    }
}

#[test]
fn cli_exits_2_with_one_error_line_or_0_with_the_angle() {
    run_all(check_cli);
}

fn path(p: &str) -> String {
    root().join(p).to_string_lossy().into_owned()
}

#[test]
fn cli_issue_2_bad_inputs_exit_2_with_a_clear_message() {
    let good = path("samples/sil_key_a.png");
    let cases = [
        (
            "missing file",
            path("tests/fixtures/bad/does_not_exist.png"),
            "cannot read",
        ),
        (
            "empty file",
            path("tests/fixtures/bad/empty.png"),
            "the file is empty",
        ),
        (
            "truncated PNG",
            path("tests/fixtures/bad/png_trunc_60.png"),
            "cannot decode image",
        ),
        (
            "text file renamed .png",
            path("tests/fixtures/bad/text_renamed.png"),
            "not a PNG, JPEG, BMP or TIFF",
        ),
        (
            "1 x 1 image",
            path("tests/fixtures/bad/tiny_1x1.png"),
            "image is too small: 1 x 1",
        ),
        (
            "all-white image",
            path("tests/fixtures/bad/all_white.png"),
            "no object found",
        ),
    ];
    let mut failures = Vec::new();
    for (what, bad, needle) in &cases {
        // As the test image, as the reference, and for the threshold command.
        let runs = [
            cli(&["estimate", &good, bad]),
            cli(&["estimate", bad, &good, "--mode", "paper"]),
            cli(&[
                "threshold",
                bad,
                "--out",
                &std::env::temp_dir()
                    .join("ga-orient-never.png")
                    .to_string_lossy(),
            ]),
        ];
        for (i, out) in runs.iter().enumerate() {
            if let Err(e) = assert_one_line_error(out, needle, &format!("{what} (run {i})")) {
                failures.push(e);
            }
            // The message names the offending file.
            let stderr = String::from_utf8_lossy(&out.stderr);
            if !stderr.contains(bad.as_str()) {
                failures.push(format!(
                    "{what} (run {i}): the message does not name {bad}: {stderr:?}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn cli_bad_options_exit_2_naming_the_option() {
    let (r, t) = (
        path("samples/sil_key_a.png"),
        path("samples/sil_key_a_rot320.png"),
    );
    let cases: &[(&[&str], &str)] = &[
        (
            &["--mode", "nope"],
            "invalid value 'nope' for '--mode <MODE>' [possible values: robust, paper, exhaustive, moments]",
        ),
        (
            &["--seed", "-1"],
            "invalid value '-1' for '--seed <N>': expected a whole number",
        ),
        (&["--seed", "twelve"], "invalid value 'twelve' for '--seed <N>'"),
        (
            &["--seed", "18446744073709551616"],
            "for '--seed <N>': expected a whole number 0..=4294967295",
        ),
        // The seeds the JS API takes: a CLI run can be replayed in a browser.
        (
            &["--seed", "4294967296"],
            "for '--seed <N>': expected a whole number 0..=4294967295",
        ),
        (&["--jobs", "0"], "for '--jobs <N>': expected a whole number 1..=256"),
        (&["--jobs", "100000"], "for '--jobs <N>': expected a whole number 1..=256"),
        (
            &["--generations", "0"],
            "--generations: invalid option `generations`",
        ),
        (&["--generations", "1e9"], "for '--generations <N>'"),
        (
            &["--population", "1"],
            "--population: invalid option `populationSize`",
        ),
        (&["--population", "7"], "must be even in robust mode"),
        (&["--size", "3"], "--size: invalid option `workingSize`"),
        (&["--size", "-3"], "for '--size <PX>'"),
        (&["--thresholds", "1,2"], "invalid value '1,2' for '--thresholds"),
        (&["--thresholds", "1,2,300"], "for '--thresholds <otsu|R,G,B>'"),
        (&["--roi", "1,2,3"], "invalid value '1,2,3' for '--roi <X,Y,W,H>'"),
        (&["--test-roi", "a,b,c,d"], "for '--test-roi <X,Y,W,H>'"),
        (&["--frobnicate"], "unexpected argument '--frobnicate'"),
        (&["--seed"], "a value is required for '--seed <N>'"),
        (&["--seed", "1", "--seed", "2"], "'--seed <N>' cannot be used multiple times"),
    ];
    let mut failures = Vec::new();
    for (extra, needle) in cases {
        let mut args = vec!["estimate", r.as_str(), t.as_str()];
        args.extend_from_slice(extra);
        if let Err(e) = assert_one_line_error(&cli(&args), needle, &format!("{extra:?}")) {
            failures.push(e);
        }
    }
    let others: &[(&[&str], &str)] = &[
        (&[], "'ga-orient' requires a subcommand"),
        (&["orient"], "unrecognized subcommand 'orient'"),
        (
            &["estimate", r.as_str()],
            "the following required arguments were not provided: <TEST>",
        ),
        (
            &["rotate", r.as_str(), "abc", "--out", "/dev/null"],
            "invalid value 'abc' for '<ANGLE>': not a number",
        ),
        (
            &["rotate", r.as_str(), "NaN", "--out", "/dev/null"],
            "for '<ANGLE>': not finite",
        ),
        (
            &["rotate", r.as_str(), "inf", "--out", "/dev/null"],
            "for '<ANGLE>': not finite",
        ),
        (
            &[
                "rotate",
                r.as_str(),
                "10",
                "--out",
                "/dev/null",
                "--fill",
                "1,2",
            ],
            "invalid value '1,2' for '--fill <R,G,B>'",
        ),
        (
            &["threshold", r.as_str()],
            "required arguments were not provided: --out <EDGES.png>",
        ),
        (
            &["threshold", r.as_str(), "--out"],
            "a value is required for '--out",
        ),
        (&["eval", &path("tests/fixtures/bad/empty.png")], "is empty"),
        (
            &["eval", &path("tests/fixtures/bad/empty.png"), "--jobs", "0"],
            "invalid value '0' for '--jobs <N>'",
        ),
    ];
    for (args, needle) in others {
        if let Err(e) = assert_one_line_error(&cli(args), needle, &format!("{args:?}")) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The good pair itself succeeds, so the failures above are the options' fault.
    let ok = cli(&["estimate", &r, &t, "--seed", "1"]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn absurd_headers_are_refused_from_the_header_alone() {
    // A 60 000 x 60 000 RGB image would need 14.4 GB; the error is TooLarge (only raised from the header),
    // and it reports the declared size.
    for f in [
        "png_60000x60000.png",
        "bmp_60000x60000.bmp",
        "bmp_60000x-60000.bmp",
        "jpeg_60000x60000.jpg",
    ] {
        match decode(&read(&bad_dir().join(f))) {
            Err(Error::TooLarge {
                width: 60000,
                height: 60000,
                limit,
                image: None,
            }) => assert_eq!(limit, DEFAULT_MAX_PIXELS),
            other => panic!("{f}: {other:?}"),
        }
    }
    // A small limit refuses a perfectly good image the same way.
    let bytes = read(&root().join("samples/sil_key_a.png"));
    assert!(matches!(
        decode_with_limit(&bytes, 9_999),
        Err(Error::TooLarge {
            width: 100,
            height: 100,
            ..
        })
    ));
    assert!(decode_with_limit(&bytes, 10_000).is_ok());
}

#[test]
fn raw_rgba_sizes_are_checked_without_overflow() {
    assert!(matches!(
        RgbaImage::from_rgba(u32::MAX, u32::MAX, vec![]),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        RgbaImage::from_rgba(0, 0, vec![]),
        Err(Error::TooSmall { .. })
    ));
    assert!(matches!(
        RgbaImage::from_rgba(0, 100, vec![]),
        Err(Error::TooSmall { .. })
    ));
    assert!(matches!(
        RgbaImage::from_rgba(16, 16, vec![0; 16 * 16 * 4 - 1]),
        Err(Error::BadPixels(_))
    ));
    assert!(matches!(
        RgbaImage::from_rgba(16, 16, vec![0; 16 * 16 * 4 + 4]),
        Err(Error::BadPixels(_))
    ));
    // 2^31 x 2 pixels x 4 bytes = 2^34 wraps a 32-bit usize to 0: must still be refused (by the pixel limit).
    assert!(matches!(
        RgbaImage::from_rgba(1 << 31, 2, vec![]),
        Err(Error::TooLarge { .. })
    ));
    let e = RgbaImage::from_rgba(16, 16, vec![0; 10]).unwrap_err();
    assert!(
        e.to_string()
            .contains("10 bytes, but 16 x 16 x 4 = 1024 were expected"),
        "{e}"
    );
}

#[test]
fn bad_options_are_refused_by_the_library_naming_the_field() {
    let img = decode(&read(&root().join("samples/sil_key_a.png"))).expect("sample decodes");
    let cases = [
        (
            Options {
                population_size: Some(1),
                ..Options::default()
            },
            "populationSize",
        ),
        (
            Options {
                population_size: Some(0),
                mode: Mode::Paper,
                ..Options::default()
            },
            "populationSize",
        ),
        (
            Options {
                population_size: Some(2),
                mode: Mode::Paper,
                ..Options::default()
            },
            "populationSize",
        ),
        (
            Options {
                population_size: Some(7),
                mode: Mode::Robust,
                ..Options::default()
            },
            "populationSize",
        ),
        (
            Options {
                generations: Some(0),
                ..Options::default()
            },
            "generations",
        ),
        (
            Options {
                working_size: 5,
                ..Options::default()
            },
            "workingSize",
        ),
        (
            Options {
                refine_size: 0,
                ..Options::default()
            },
            "refineSize",
        ),
        (
            Options {
                max_pixels: 0,
                ..Options::default()
            },
            "maxPixels",
        ),
    ];
    for (o, field) in cases {
        match estimate(&img, &img, &o) {
            Err(Error::InvalidOption { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// Lists with nothing to score, and an output named for another format, fail with one clear line instead of a table
/// of NaN, an exit 0, or a `.jpg` holding PNG bytes; an angle is printed in [0, 360).
#[test]
fn cli_lists_with_nothing_to_score_and_outputs_of_another_format_fail_clearly() {
    let dir = std::env::temp_dir().join(format!("ga-orient-nothing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let key = path("samples/sil_key_a.png");
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let header = "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order";
    let coins = write("coins.csv", format!("{header}\nc,{key},{key},0,plain,0\n"));
    let empty = write("empty.csv", format!("{header}\n"));
    let scenes = write(
        "scenes.csv",
        "case_id,reference_file,scene_file,targets,dont_care\ns,missing-ref.png,missing-scene.png,[],[]\n"
            .to_string(),
    );
    let jpg = dir.join("edges.jpg").to_string_lossy().into_owned();
    let cases: &[(&[&str], &str)] = &[
        (&["eval", &coins], "no case to score"),
        (&["eval", &empty], "no case to score"),
        (
            &["eval-scenes", &scenes, "--seed", "0", "--quiet"],
            "no scene could be searched; the first: cannot read",
        ),
        (
            &["threshold", &key, "--out", &jpg],
            "the output is a PNG image; name it .png",
        ),
        (
            &["rotate", &key, "30", "--out", &jpg],
            "the output is a PNG image; name it .png",
        ),
    ];
    let mut failures = Vec::new();
    for (args, needle) in cases {
        if let Err(e) = assert_one_line_error(&cli(args), needle, &format!("{args:?}")) {
            failures.push(e);
        }
    }
    assert!(
        !Path::new(&jpg).exists(),
        "nothing is written under a wrong name"
    );
    // The key against itself: 359.9999983° on seed 1, which rounds to 360.000 at three places.
    let same = cli(&["estimate", &key, &key, "--seed", "1"]);
    assert_eq!(String::from_utf8_lossy(&same.stdout).trim(), "0.000");
    std::fs::remove_dir_all(&dir).ok();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
