//! Pixel identity of decoding (`image` 0.25): every file in `tests/fixtures/decode/` (made by
//! `scripts/make-decode-fixtures.py`) must decode to the size and RGBA bytes recorded in its `expected.csv` — or
//! fail, where it is recorded to fail. (The hand-written decoders that replaced `image` for a while produced the
//! same bytes; the browser module has no decoder at all now, so `image` is back.)

use ga_orient::image::{decode_with_limit, DEFAULT_MAX_PIXELS};
use std::path::PathBuf;

fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[test]
fn every_fixture_decodes_to_the_recorded_pixels() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/decode");
    let expected = std::fs::read_to_string(dir.join("expected.csv")).expect("expected.csv");
    let mut failures = Vec::new();
    let mut rows = 0;
    for line in expected.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let [file, decoded, hash] = fields[..] else {
            panic!("bad expected.csv line: {line}");
        };
        rows += 1;
        let bytes = std::fs::read(dir.join(file)).expect("fixture");
        let got = match decode_with_limit(&bytes, DEFAULT_MAX_PIXELS) {
            Ok(img) => format!(
                "{}x{},{:016x}",
                img.width(),
                img.height(),
                fnv1a64(img.data())
            ),
            Err(_) => "error,".to_string(),
        };
        if got != format!("{decoded},{hash}") {
            failures.push(format!("{file}: expected {decoded},{hash}, got {got}"));
        }
    }
    let files = std::fs::read_dir(&dir).expect("dir").count() - 1;
    assert_eq!(rows, files, "every fixture has one row in expected.csv");
    assert!(rows >= 100, "only {rows} fixtures");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
