//! Same seed, same result on every target: the native estimates of the bundled sample pairs, bit for bit, are
//! recorded in `tests/fixtures/same_seed.tsv`, and the wasm tests (`tests/wasm_common/api.rs`, Node and Chromium)
//! assert the same bits from the JS API. A change that alters the estimates on purpose re-records the file:
//! `GA_ORIENT_BLESS=1 cargo test --release --test same_seed`.
#![cfg(not(target_arch = "wasm32"))]

use ga_orient::{decode, estimate, Mode, Options};

/// (reference, test) sample pairs; every mode runs on every pair with seed 0 and the default options. The last
/// pair has a 400-px reference and a 100-px test: the test is brought to the reference's frame, and the final
/// refinement runs at 400 px. The real pair (camera frames, CC BY 4.0, samples/README.md) takes the
/// flattened-channel path of `locate` and the edge-direction polish; in the screwdriver pair (the same source) the
/// two located objects disagree, and the robust estimate finds the test's object again as the reference's copy.
const PAIRS: [(&str, &str); 9] = [
    ("ocv_pca_part_b.png", "ocv_pca_part_b_rot330.png"),
    ("ocv_stuff_pencil.png", "ocv_stuff_pencil_rot50.png"),
    ("sil_apple.png", "sil_apple_rot320.png"),
    ("sil_bat.png", "sil_bat_rot150.png"),
    ("sil_car.png", "sil_car_rot190.png"),
    ("sil_key_a.png", "sil_key_a_rot320.png"),
    ("sil_key_a_400.png", "sil_key_a_rot320.png"),
    ("real_20231102150041.jpg", "real_20231102150047.jpg"),
    (
        "screwdriver_20231102150824.jpg",
        "screwdriver_20231102150827.jpg",
    ),
];

fn fixture_path() -> String {
    format!(
        "{}/tests/fixtures/same_seed.tsv",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The fixture's text for the current build: a header, then mode, reference, test, angle and fitness (f64 bits
/// in hex, then the value for readers).
fn record() -> String {
    let load = |name: &str| {
        let path = format!("{}/samples/{name}", env!("CARGO_MANIFEST_DIR"));
        decode(&std::fs::read(path).expect("sample exists")).expect("sample decodes")
    };
    let mut out =
        String::from("# mode\treference\ttest\tangle_bits\tfitness_bits\tangle_deg\tfitness\n");
    for mode in [Mode::Robust, Mode::Paper, Mode::Exhaustive, Mode::Moments] {
        for (r, t) in PAIRS {
            let options = Options {
                mode,
                seed: Some(0),
                ..Options::default()
            };
            let e = estimate(&load(r), &load(t), &options).expect("sample pairs estimate");
            out += &format!(
                "{mode}\t{r}\t{t}\t{:016x}\t{:016x}\t{:.9}\t{:.9}\n",
                e.angle_deg.to_bits(),
                e.fitness.to_bits(),
                e.angle_deg,
                e.fitness
            );
        }
    }
    out
}

#[test]
fn native_estimates_match_the_recorded_bits() {
    let now = record();
    if std::env::var_os("GA_ORIENT_BLESS").is_some() {
        std::fs::write(fixture_path(), &now).expect("fixture is writable");
        return;
    }
    let recorded =
        std::fs::read_to_string(fixture_path()).expect("tests/fixtures/same_seed.tsv exists");
    for (want, got) in recorded.lines().zip(now.lines()) {
        assert_eq!(
            got, want,
            "estimate changed; re-record with GA_ORIENT_BLESS=1 if on purpose"
        );
    }
    assert_eq!(recorded.lines().count(), now.lines().count());
}

/// Without a seed one is drawn and reported; giving it back replays the run bit for bit, and drawn seeds differ.
#[test]
fn a_drawn_seed_is_reported_and_replays_the_run() {
    let load = |name: &str| {
        let path = format!("{}/samples/{name}", env!("CARGO_MANIFEST_DIR"));
        decode(&std::fs::read(path).expect("sample exists")).expect("sample decodes")
    };
    let (r, t) = (load("sil_car.png"), load("sil_car_rot190.png"));
    let paper = Options {
        mode: Mode::Paper,
        ..Options::default()
    };
    let drawn: Vec<_> = (0..4).map(|_| estimate(&r, &t, &paper).unwrap()).collect();
    for e in &drawn {
        assert!(e.seed <= u64::from(u32::MAX), "{}", e.seed);
        let replay = Options {
            seed: Some(e.seed),
            ..paper.clone()
        };
        assert_eq!(&estimate(&r, &t, &replay).unwrap(), e);
    }
    // Four draws from 2^32 seeds: equal ones would mean the seed is not drawn at all.
    assert!(drawn.iter().any(|e| e.seed != drawn[0].seed));
}

/// A prepared reference gives the one-shot call's bits, for every mode, on every sample pair (studio frames, a
/// 400-px reference against a 100-px test, camera frames), however many tests it has seen before.
#[test]
fn a_prepared_reference_gives_the_one_shot_bits() {
    let load = |name: &str| {
        let path = format!("{}/samples/{name}", env!("CARGO_MANIFEST_DIR"));
        decode(&std::fs::read(path).expect("sample exists")).expect("sample decodes")
    };
    for mode in [Mode::Robust, Mode::Paper, Mode::Exhaustive, Mode::Moments] {
        let options = Options {
            mode,
            seed: Some(5),
            ..Options::default()
        };
        for (r, t) in PAIRS {
            let (r, t) = (load(r), load(t));
            let reference = ga_orient::Reference::new(&r, &options).unwrap();
            let one_shot = estimate(&r, &t, &options).unwrap();
            // Twice, and after an unrelated test whose segmentation fails: nothing cached goes stale.
            assert_eq!(reference.estimate(&t).unwrap(), one_shot, "{mode}");
            let blank = ga_orient::RgbaImage::from_rgba(64, 64, vec![200; 64 * 64 * 4]).unwrap();
            let e = reference.estimate(&blank).unwrap_err();
            assert!(e.to_string().contains("in the test image"), "{e}");
            assert_eq!(reference.estimate(&t).unwrap(), one_shot, "{mode}, again");
        }
        // One reference, tests framed two ways: the same size as it (the whole frames are compared) and smaller
        // (each is cut about its object).
        let r = load("sil_key_a_400.png");
        let reference = ga_orient::Reference::new(&r, &options).unwrap();
        for t in [
            ga_orient::image::rotate_image(&r, 77.0, None),
            load("sil_key_a_rot320.png"),
            ga_orient::image::rotate_image(&r, 200.0, None),
        ] {
            assert_eq!(
                reference.estimate(&t).unwrap(),
                estimate(&r, &t, &options).unwrap(),
                "{mode}"
            );
        }
    }
}
