//! Property tests (proptest, fixed seed, modest case counts): thresholds separate two-level images, rotation by
//! multiples of 90° is exact, angles stay in [0, 360), the GAs keep their population size, the best fitness never
//! decreases, and a seed fixes the run.
#![cfg(not(target_arch = "wasm32"))]

use ga_orient::image::rotate_image;
use ga_orient::image::ColorPlanes;
use ga_orient::segment::segment;
use ga_orient::segment::threshold::{binarize, channel_levels};
use ga_orient::{decode, estimate, Estimator, Mode, Options, RgbaImage, Silhouette, Thresholds};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::sync::OnceLock;

/// A runner with a fixed seed, so failures reproduce and the suite takes the same time on every run.
fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

fn sample(name: &str) -> RgbaImage {
    let path = format!("{}/samples/{name}", env!("CARGO_MANIFEST_DIR"));
    decode(&std::fs::read(&path).expect("sample exists")).expect("sample decodes")
}

/// The bundled references, decoded once.
fn references() -> &'static [RgbaImage] {
    static R: OnceLock<Vec<RgbaImage>> = OnceLock::new();
    R.get_or_init(|| {
        [
            "sil_key_a.png",
            "ocv_pca_part_b.png",
            "sil_bat.png",
            "sil_car.png",
        ]
        .iter()
        .map(|n| sample(n))
        .collect()
    })
}

/// A two-level image: background colour `bg` with an axis-aligned object rectangle of colour `fg`.
#[derive(Clone, Debug)]
struct TwoLevel {
    w: u32,
    h: u32,
    rect: (u32, u32, u32, u32),
    bg: [u8; 3],
    fg: [u8; 3],
}

impl TwoLevel {
    fn inside(&self, x: u32, y: u32) -> bool {
        let (x0, y0, x1, y1) = self.rect;
        (x0..x1).contains(&x) && (y0..y1).contains(&y)
    }
    fn image(&self) -> RgbaImage {
        let data = (0..self.h)
            .flat_map(|y| (0..self.w).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let c = if self.inside(x, y) { self.fg } else { self.bg };
                [c[0], c[1], c[2], 255]
            })
            .collect();
        RgbaImage::from_rgba(self.w, self.h, data).expect("valid size")
    }
}

fn two_level() -> impl Strategy<Value = TwoLevel> {
    (16u32..48, 16u32..48)
        .prop_flat_map(|(w, h)| {
            // The object keeps off the border and covers at least 4 x 4 pixels.
            let rect = (1..w / 2, 1..h / 2)
                .prop_flat_map(move |(x0, y0)| (Just(x0), Just(y0), x0 + 4..w - 1, y0 + 4..h - 1));
            // Every channel differs by at least 40 levels, in either direction.
            let channel = (0u8..=215, 40u8..=255, any::<bool>()).prop_map(|(a, d, up)| {
                let b = a.saturating_add(d.min(255 - a)).max(a + 40);
                if up {
                    (a, b)
                } else {
                    (b, a)
                }
            });
            (
                Just(w),
                Just(h),
                rect,
                channel.clone(),
                channel.clone(),
                channel,
            )
        })
        .prop_map(|(w, h, rect, r, g, b)| TwoLevel {
            w,
            h,
            rect,
            bg: [r.0, g.0, b.0],
            fg: [r.1, g.1, b.1],
        })
}

#[test]
fn otsu_separates_the_two_levels_of_every_channel() {
    runner(200)
        .run(&two_level(), |t| {
            let planes = ColorPlanes::from_rgba(&t.image());
            let levels = channel_levels(&planes, Thresholds::Otsu).expect("an object is there");
            for (c, l) in levels.iter().enumerate() {
                let level = l.level;
                let (lo, hi) = (t.bg[c].min(t.fg[c]), t.bg[c].max(t.fg[c]));
                // Pixels above `level` are one class: the level lies in [lo, hi).
                prop_assert!(
                    lo <= level && level < hi,
                    "channel {c}: level {level} not in [{lo}, {hi})"
                );
            }
            for (c, l) in levels.iter().enumerate() {
                prop_assert_eq!(l.object_above, t.fg[c] > t.bg[c], "channel {} polarity", c);
            }
            // The paper's binary image is the rectangle, with the same levels, read from the RGBA bytes.
            let b = binarize(&t.image(), Thresholds::Otsu).expect("an object is there");
            prop_assert_eq!(b.levels, levels);
            for (i, &m) in b.mask.iter().enumerate() {
                let (x, y) = ((i % t.w as usize) as u32, (i / t.w as usize) as u32);
                prop_assert_eq!(m == 1, t.inside(x, y), "binary pixel ({}, {})", x, y);
            }
            // The silhouette is exactly the rectangle.
            let s = Silhouette::from_planes(&planes, Thresholds::Otsu).expect("segments");
            for y in 0..t.h {
                for x in 0..t.w {
                    prop_assert_eq!(
                        s.get(x as i64, y as i64),
                        t.inside(x, y),
                        "pixel ({}, {})",
                        x,
                        y
                    );
                }
            }
            Ok(())
        })
        .expect("property holds");
}

fn square_image() -> impl Strategy<Value = RgbaImage> {
    (8u32..40).prop_flat_map(|n| {
        proptest::collection::vec(any::<[u8; 3]>(), (n * n) as usize).prop_map(move |px| {
            let data = px.iter().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
            RgbaImage::from_rgba(n, n, data).expect("valid size")
        })
    })
}

fn pixel(img: &RgbaImage, x: u32, y: u32) -> &[u8] {
    let i = 4 * (y * img.width() + x) as usize;
    &img.data()[i..i + 4]
}

#[test]
fn rotating_by_a_multiple_of_90_degrees_is_exact() {
    runner(60)
        .run(&(square_image(), -3i32..=5), |(img, k)| {
            let n = img.width();
            let r = rotate_image(&img, 90.0 * k as f64, Some([1, 2, 3]));
            // CCW on screen by 90° sends (x, y) to (y, n - 1 - x); apply it k times (mod 4).
            let turns = k.rem_euclid(4);
            for y in 0..n {
                for x in 0..n {
                    let (mut tx, mut ty) = (x, y);
                    for _ in 0..turns {
                        (tx, ty) = (ty, n - 1 - tx);
                    }
                    prop_assert_eq!(
                        pixel(&r, tx, ty),
                        pixel(&img, x, y),
                        "k = {}, ({}, {})",
                        k,
                        x,
                        y
                    );
                }
            }
            Ok(())
        })
        .expect("property holds");
}

#[test]
fn rotating_a_silhouette_by_90_degrees_rotates_its_mask() {
    runner(40)
        .run(&(two_level(), 1i32..4), |(t, k)| {
            let n = t.w.max(t.h);
            let t = TwoLevel { w: n, h: n, ..t };
            let img = t.image();
            let s = segment(&img, 0, Thresholds::Otsu).expect("segments");
            let r = segment(
                &rotate_image(&img, 90.0 * k as f64, None),
                0,
                Thresholds::Otsu,
            )
            .expect("segments");
            prop_assert_eq!(s.area(), r.area());
            let n = n as i64;
            for y in 0..n {
                for x in 0..n {
                    let (mut tx, mut ty) = (x, y);
                    for _ in 0..k {
                        (tx, ty) = (ty, n - 1 - tx);
                    }
                    prop_assert_eq!(r.get(tx, ty), s.get(x, y));
                }
            }
            Ok(())
        })
        .expect("property holds");
}

fn mode() -> impl Strategy<Value = Mode> {
    prop::sample::select(Mode::ALL.to_vec())
}

/// A reference, a test made from it by the paper's protocol at `angle`, and options with a small budget.
fn scenario() -> impl Strategy<Value = (usize, f64, Options)> {
    (
        0..references().len(),
        0.0f64..360.0,
        mode(),
        any::<u64>(),
        1usize..12,
        1usize..8,
        any::<bool>(),
    )
        .prop_map(
            |(r, angle, mode, seed, generations, half_population, fold)| {
                // Paper mode replaces its two least fit each generation, so it needs three to keep the fittest.
                let population = if mode == Mode::Robust {
                    2 * half_population
                } else {
                    half_population + 2
                };
                let options = Options {
                    mode,
                    seed: Some(seed),
                    working_size: 48,
                    refine_size: 64,
                    population_size: Some(population),
                    generations: Some(generations),
                    fold_symmetry: fold,
                    ..Options::default()
                };
                (r, angle, options)
            },
        )
}

#[test]
fn estimates_stay_in_range_and_a_seed_fixes_the_run() {
    runner(24)
        .run(&scenario(), |(r, angle, options)| {
            let reference = &references()[r];
            let test = rotate_image(reference, angle, None);
            let e = estimate(reference, &test, &options).expect("samples segment");
            prop_assert!((0.0..360.0).contains(&e.angle_deg), "angle {}", e.angle_deg);
            prop_assert!((0.0..=1.0).contains(&e.fitness), "fitness {}", e.fitness);
            prop_assert!(
                (0.0..=1.0).contains(&e.confidence),
                "confidence {}",
                e.confidence
            );
            for a in &e.equivalent_angles_deg {
                prop_assert!((0.0..360.0).contains(a), "equivalent angle {}", a);
            }
            let again = estimate(reference, &test, &options).expect("samples segment");
            prop_assert_eq!(&e, &again, "same seed, same estimate");
            Ok(())
        })
        .expect("property holds");
}

#[test]
fn the_ga_keeps_its_population_and_never_loses_its_best() {
    let ga_modes = prop::sample::select(vec![Mode::Paper, Mode::Robust]);
    runner(24)
        .run(&(scenario(), ga_modes), |((r, angle, options), mode)| {
            let population = options.population_size.unwrap_or(2);
            // Robust mode pairs parents (even sizes); paper mode replaces two (at least three).
            let population = if mode == Mode::Robust {
                population + population % 2
            } else {
                population.max(3)
            };
            let options = Options {
                mode,
                population_size: Some(population),
                ..options
            };
            let reference = &references()[r];
            let test = rotate_image(reference, angle, None);
            let mut estimator =
                Estimator::new(reference, &test, &options).expect("samples segment");
            let (mut best, mut generations) = (f64::NEG_INFINITY, 0);
            for report in estimator.by_ref() {
                generations += 1;
                prop_assert_eq!(
                    report.angles_deg.len(),
                    population,
                    "{:?} generation {}",
                    mode,
                    report.generation
                );
                prop_assert_eq!(report.fitnesses.len(), population);
                prop_assert!(report.angles_deg.iter().all(|a| (0.0..360.0).contains(a)));
                let top = report
                    .fitnesses
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(
                    report.best.fitness >= top - 1e-12,
                    "the reported best is the population's best"
                );
                prop_assert!(
                    report.best.fitness >= best - 1e-12,
                    "{:?} generation {}: best fitness fell from {} to {}",
                    mode,
                    report.generation,
                    best,
                    report.best.fitness
                );
                best = report.best.fitness;
            }
            prop_assert!(generations >= 1 && generations <= options.generations.unwrap_or(0));
            Ok(())
        })
        .expect("property holds");
}
