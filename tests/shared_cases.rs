//! Integration tests on real shared cases (`../shared/data/cases`, beside the checkout): the full pipeline from
//! PNG bytes to an angle, in every mode, the stand-alone binarisation, and the CLI's `eval` on a small case list.
//! On a clone with nothing beside it every test here returns at once, and the suite says so in one line.

mod common;

use common::cases::{parse_cases, Case};
use common::seeded;
use ga_orient::geometry::angle_error;
use ga_orient::image::ColorPlanes;
use ga_orient::segment::segment;
use ga_orient::segment::threshold::{binarize, channel_levels, object_side};
use ga_orient::{decode, estimate, Mode, Options, RgbaImage, Silhouette, Thresholds};
use std::path::{Path, PathBuf};

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cases")
}

/// Whether the shared cases are beside the checkout; when they are not, says once (past the test harness's
/// capture) that this suite is skipped.
fn present() -> bool {
    static SAID: std::sync::Once = std::sync::Once::new();
    let here = cases_dir().join("cases.csv").is_file();
    if !here {
        SAID.call_once(|| {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "tests/shared_cases.rs skipped: ../shared/data/cases is not beside the checkout"
            );
        });
    }
    here
}

fn all_cases() -> Vec<Case> {
    let path = cases_dir().join("cases.csv");
    let text = std::fs::read_to_string(&path).expect("../shared/data/cases/cases.csv is readable");
    parse_cases(&text, &cases_dir()).expect("cases.csv parses")
}

fn case(id: &str) -> Case {
    all_cases()
        .into_iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no case {id}"))
}

fn load(p: &Path) -> RgbaImage {
    decode(&std::fs::read(p).expect("case image is readable")).expect("case image decodes")
}

fn error_of(c: &Case, options: &Options) -> f64 {
    let e = estimate(&load(&c.reference), &load(&c.test), options).expect("estimate succeeds");
    assert!((0.0..360.0).contains(&e.angle_deg));
    angle_error(
        e.angle_deg,
        c.true_angle_deg,
        360.0 / c.symmetry_order.max(1) as f64,
    )
}

#[test]
fn robust_mode_is_sub_degree_on_hard_variants() {
    if !present() {
        return;
    }
    // Plain, blue-lit scissors on wood (where grey-level peers fail), a cross-light test, noise, scale, 400 px.
    for id in [
        "tool_spanner_adjustable_100_011",
        "tool_scissors_100_037",
        "tool_pliers_100_063",
        "tool_pliers_100_070",
        "tool_hammer_100_080",
        "tool_screwdriver_large400_002",
    ] {
        let c = case(id);
        let err = error_of(&c, &seeded());
        assert!(err < 0.5, "{id} ({}): error {err}°", c.variant);
    }
}

#[test]
fn robust_mode_survives_occlusion() {
    if !present() {
        return;
    }
    let c = case("tool_hammer_100_090");
    assert_eq!(c.variant, "occlude");
    assert!(error_of(&c, &seeded()) < 5.0);
}

#[test]
fn every_mode_runs_and_the_baselines_are_close_on_a_plain_case() {
    if !present() {
        return;
    }
    let c = case("tool_pliers_100_011");
    for mode in Mode::ALL {
        let err = error_of(&c, &Options { mode, ..seeded() });
        let bound = match mode {
            Mode::Robust | Mode::Exhaustive => 0.5,
            Mode::Moments => 10.0,
            Mode::Paper => 180.0, // the paper's GA may settle on a flip; it must still finish and report
        };
        assert!(err <= bound, "{mode}: error {err}°");
    }
}

#[test]
fn symmetry_is_detected_from_the_reference() {
    if !present() {
        return;
    }
    let star = case("sil_star_a_100_001");
    let e = estimate(&load(&star.reference), &load(&star.test), &seeded()).unwrap();
    assert_eq!(e.symmetry_order, 10);
    assert_eq!(e.equivalent_angles_deg.len(), 10);
    assert!(e.ambiguous);
    let key = case("sil_key_a_100_001");
    let e = estimate(&load(&key.reference), &load(&key.test), &seeded()).unwrap();
    assert_eq!(e.symmetry_order, 1);
    assert!(e.confidence > 0.5, "confidence {}", e.confidence);
}

#[test]
fn cli_eval_reports_per_variant_statistics() {
    if !present() {
        return;
    }
    let cases: Vec<String> = std::fs::read_to_string(cases_dir().join("cases.csv"))
        .unwrap()
        .lines()
        .enumerate()
        .filter(|(i, l)| {
            *i == 0 || l.starts_with("sil_key_a_100_00") || l.starts_with("tool_cleaver_100_09")
        })
        .map(|(_, l)| l.to_string())
        .collect();
    let dir = std::env::temp_dir().join(format!("ga-orient-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("cases.csv");
    // Paths in the list are relative to it: point them at the shared folders.
    let base = cases_dir();
    let text = cases
        .iter()
        .map(|l| {
            l.replace("refs/", &format!("{}/refs/", base.display()))
                .replace("tests/", &format!("{}/tests/", base.display()))
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&csv, text).unwrap();
    let preds = dir.join("pred.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ga-orient"))
        .args([
            "eval",
            csv.to_str().unwrap(),
            "--json",
            "--quiet",
            "--predictions",
            preds.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = v["n"].as_u64().unwrap();
    assert_eq!(n as usize, cases.len() - 1);
    for key in [
        "mae_deg",
        "median_deg",
        "p95_deg",
        "max_deg",
        "within_1deg",
        "within_2deg",
        "within_5deg",
        "mean_ms",
        "median_ms",
        "mean_evaluations",
    ] {
        assert!(v[key].is_number(), "{key} missing");
        assert!(
            v["by_variant"]["plain"][key].is_number(),
            "by_variant.plain.{key} missing"
        );
    }
    assert!(v["by_variant"]["occlude"]["n"].as_u64().unwrap() > 0);
    assert!(v["within_5deg"].as_f64().unwrap() > 0.8);
    // Robust mode: a GA population of 24 over at least 10 generations, plus the leaders' refinement.
    assert!(v["mean_evaluations"].as_f64().unwrap() >= 240.0);
    let written = std::fs::read_to_string(&preds).unwrap();
    assert!(written.starts_with("case_id,angle_deg\n"));
    assert_eq!(written.lines().count() as u64, n + 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn binarize_reads_the_same_levels_and_binary_image_from_the_bytes_as_the_pipeline() {
    if !present() {
        return;
    }
    // The first three cases of every variant (tints, lights, noise, 400 px, …), reference and test image.
    let mut per_variant = std::collections::HashMap::<String, usize>::new();
    let mut checked = 0;
    for c in all_cases() {
        let n = per_variant.entry(c.variant.clone()).or_default();
        if *n == 3 {
            continue;
        }
        *n += 1;
        for path in [&c.reference, &c.test] {
            let img = load(path);
            let planes = ColorPlanes::from_rgba(&img);
            let levels = channel_levels(&planes, Thresholds::Otsu).expect("an object is there");
            let b = binarize(&img, Thresholds::Otsu).expect("an object is there");
            assert_eq!(b.levels, levels, "{}", path.display());
            let raw: Vec<u8> = object_side(&planes, &levels)
                .into_iter()
                .map(u8::from)
                .collect();
            assert_eq!(b.mask, raw, "{}", path.display());
            // `segment` takes the levels and raw image from the bytes: the same silhouette as from the planes.
            let from_bytes = segment(&img, 0, Thresholds::Otsu).expect("segments");
            let from_planes = Silhouette::from_planes(&planes, Thresholds::Otsu).expect("segments");
            assert_eq!(from_bytes.mask(), from_planes.mask(), "{}", path.display());
            let share = raw.iter().filter(|&&m| m == 1).count() as f64 / raw.len() as f64;
            assert!(
                (0.01..0.9).contains(&share),
                "{}: object share {share}",
                path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 60, "only {checked} images");
}
