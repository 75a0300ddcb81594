//! Arbitrary bytes → decode → threshold → estimate against a fixed sample reference. Any panic, abort, overflow
//! or out-of-memory is a bug: every failure must be an `Err`.
#![no_main]

use ga_orient::imageio::decode_with_limit;
use ga_orient::orientation::segment;
use ga_orient::{decode, estimate, Mode, Options, RgbaImage, Thresholds};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn reference() -> &'static RgbaImage {
    static REFERENCE: OnceLock<RgbaImage> = OnceLock::new();
    REFERENCE.get_or_init(
        || match decode(include_bytes!("../../samples/sil_key_a.png")) {
            Ok(img) => img,
            Err(e) => panic!("the bundled sample must decode: {e}"),
        },
    )
}

fuzz_target!(|data: &[u8]| {
    // A smaller pixel limit than the default keeps each run fast; the limit logic itself is the same.
    let Ok(test) = decode_with_limit(data, 1 << 20) else {
        return;
    };
    assert!(test.data().len() == 4 * test.width() as usize * test.height() as usize);
    let _ = segment(&test, 100, Thresholds::Otsu);
    // The last byte picks the mode, so the corpus exercises all four on the same images.
    let mode = Mode::ALL[data.last().map_or(0, |b| *b as usize % 4)];
    let options = Options {
        mode,
        seed: data.len() as u64,
        working_size: 48,
        refine_size: 64,
        population_size: Some(if mode == Mode::Robust { 8 } else { 6 }),
        generations: Some(4),
        ..Options::default()
    };
    if let Ok(e) = estimate(reference(), &test, &options) {
        assert!((0.0..360.0).contains(&e.angle_deg), "angle {}", e.angle_deg);
        assert!(e.fitness.is_finite(), "fitness {}", e.fitness);
    }
});
