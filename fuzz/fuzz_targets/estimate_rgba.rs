//! The estimator on arbitrary small RGBA images, sizes and options: raw pixels or two-colour bitmaps (which often
//! hold an object, so the search itself runs). Every failure must be an `Err`, never a panic.
#![no_main]

use arbitrary::Arbitrary;
use ga_orient::{estimate, Estimator, Mode, Options, RgbaImage, Thresholds};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Picture {
    width: u8,
    height: u8,
    /// Raw RGBA (cycled to fill the frame) or, when set, a bitmap choosing between two colours per pixel.
    two_colour: Option<([u8; 4], [u8; 4])>,
    bytes: Vec<u8>,
}

impl Picture {
    fn build(&self) -> Option<RgbaImage> {
        let (w, h) = (u32::from(self.width % 64), u32::from(self.height % 64));
        let n = (w * h) as usize;
        let data: Vec<u8> = match self.two_colour {
            Some((a, b)) => (0..n)
                .flat_map(|i| {
                    let bit = self
                        .bytes
                        .get(i / 8)
                        .is_some_and(|byte| byte >> (i % 8) & 1 == 1);
                    if bit {
                        a
                    } else {
                        b
                    }
                })
                .collect(),
            None if self.bytes.is_empty() => vec![0; 4 * n],
            None => self.bytes.iter().copied().cycle().take(4 * n).collect(),
        };
        RgbaImage::from_rgba(w, h, data).ok()
    }
}

#[derive(Arbitrary, Debug)]
struct Input {
    reference: Picture,
    test: Picture,
    mode: u8,
    seed: u64,
    working_size: u8,
    population: u8,
    generations: u8,
    fixed: Option<[u8; 3]>,
    fold: bool,
    steps: u8,
}

fuzz_target!(|input: Input| {
    let (Some(reference), Some(test)) = (input.reference.build(), input.test.build()) else {
        return;
    };
    let options = Options {
        mode: Mode::ALL[input.mode as usize % 4],
        seed: input.seed,
        working_size: match input.working_size % 4 {
            0 => 0,
            1 => 16,
            2 => 32,
            _ => usize::from(input.working_size),
        },
        refine_size: 64,
        population_size: Some(usize::from(input.population % 17)),
        generations: Some(usize::from(input.generations % 6)),
        thresholds: input.fixed.map_or(Thresholds::Otsu, Thresholds::Fixed),
        fold_symmetry: input.fold,
        ..Options::default()
    };
    // Step part of the way, as the page does, then finish.
    if let Ok(mut evolution) = Estimator::new(&reference, &test, &options) {
        for _ in 0..input.steps % 4 {
            if let Some(r) = estimator.step() {
                assert_eq!(r.angles_deg.len(), r.fitnesses.len());
            }
        }
        let e = estimator.finish();
        assert!((0.0..360.0).contains(&e.angle_deg), "angle {}", e.angle_deg);
        assert!(e.fitness.is_finite() && e.confidence.is_finite());
    } else {
        assert!(estimate(&reference, &test, &options).is_err());
    }
});
