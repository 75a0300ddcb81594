//! Native criterion benchmarks (issue 6, and the speed target of issue 3): thresholding at 100², 400² and 1000²
//! RGB, silhouette clean-up, one fitness evaluation, and a full estimate per mode at 100 px and 400 px, all on the
//! shared cases in `../shared/data/cases` (decoded outside the timed region). After the criterion groups, the
//! binary times robust and exhaustive estimates on a fixed list of 50 different 100-px cases (best of 3 per case)
//! and prints the median and mean per estimate — the "median over many cases" figure.
//!
//!   cargo bench --bench orientation -- --warm-up-time 1 --measurement-time 3 --sample-size 20
//!
//! `GA_ORIENT_BENCH_CASES=0` skips the 50-case part; any other number sets how many cases it uses.

// The CLI's case list parser, shared with it.
#[cfg(not(target_arch = "wasm32"))]
#[allow(dead_code)]
#[path = "../src/bin/ga-orient/cases.rs"]
mod cases;

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use crate::cases::{parse_cases, Case};
    use criterion::{BenchmarkId, Criterion, Throughput};
    use ga_orient::image::ColorPlanes;
    use ga_orient::search::Problem;
    use ga_orient::segment::segment;
    use ga_orient::segment::silhouette::Silhouette;
    use ga_orient::segment::threshold::{binarize, channel_levels};
    use ga_orient::{decode, estimate, Mode, Options, RgbaImage, Thresholds};
    use std::hint::black_box;
    use std::path::{Path, PathBuf};
    use std::time::{Duration, Instant};

    const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data");

    fn cases_dir() -> PathBuf {
        PathBuf::from(DATA).join("cases")
    }

    fn load(path: &Path) -> RgbaImage {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    fn cases() -> Vec<Case> {
        let path = cases_dir().join("cases.csv");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        parse_cases(&text, &cases_dir()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// The 100-px and 400-px showcase pairs: the first scored `plain` and `large` case of the hammer.
    fn pair(cases: &[Case], variant: &str) -> (String, RgbaImage, RgbaImage) {
        let c = cases
            .iter()
            .find(|c| {
                c.variant == variant && c.symmetry_order != 0 && c.id.starts_with("tool_hammer")
            })
            .or_else(|| {
                cases
                    .iter()
                    .find(|c| c.variant == variant && c.symmetry_order != 0)
            })
            .unwrap_or_else(|| panic!("no `{variant}` case in cases.csv"));
        (c.id.clone(), load(&c.reference), load(&c.test))
    }

    /// Nearest-neighbour upscale of an RGBA image (the 1000² thresholding input made from the 400-px case).
    fn upscale(img: &RgbaImage, side: u32) -> RgbaImage {
        let (w, h) = (img.width(), img.height());
        let (nw, nh) = if w >= h {
            (side, (h * side).div_ceil(w))
        } else {
            ((w * side).div_ceil(h), side)
        };
        let src = img.data();
        let mut out = Vec::with_capacity((nw * nh * 4) as usize);
        for y in 0..nh {
            let sy = (y * h / nh) as usize;
            for x in 0..nw {
                let sx = (x * w / nw) as usize;
                let i = (sy * w as usize + sx) * 4;
                out.extend_from_slice(&src[i..i + 4]);
            }
        }
        RgbaImage::from_rgba(nw, nh, out).unwrap_or_else(|e| panic!("upscale: {e}"))
    }

    fn options(mode: Mode, working_size: usize) -> Options {
        Options {
            mode,
            working_size,
            seed: Some(0),
            ..Options::default()
        }
    }

    fn thresholding(c: &mut Criterion, cases: &[Case]) {
        let (_, small, _) = pair(cases, "plain");
        let (_, large, _) = pair(cases, "large");
        let huge = upscale(&large, 1000);
        let mut g = c.benchmark_group("threshold");
        for img in [&small, &large, &huge] {
            let label = format!("{}x{}", img.width(), img.height());
            let planes = ColorPlanes::from_rgba(img);
            g.throughput(Throughput::Elements(u64::from(img.width() * img.height())));
            // RGBA → planes → three Otsu levels → clean-up, at full size (what `threshold()` does with workingSize 0).
            g.bench_with_input(BenchmarkId::new("segment", &label), img, |b, img| {
                b.iter(|| segment(black_box(img), 0, Thresholds::Otsu).map(|s| s.area()))
            });
            // The paper's thresholding step alone, from the RGBA bytes (what `binarize()` does): levels + binary image.
            g.bench_with_input(BenchmarkId::new("binarize", &label), img, |b, img| {
                b.iter(|| binarize(black_box(img), Thresholds::Otsu).map(|b| b.mask.len()))
            });
            // The three per-channel Otsu levels only (histograms + Otsu).
            g.bench_with_input(
                BenchmarkId::new("channel_levels", &label),
                &planes,
                |b, p| {
                    b.iter(|| channel_levels(black_box(p), Thresholds::Otsu).map(|l| l[0].level))
                },
            );
            // Levels + clean-up (largest components, hole filling, soft edge band): clean-up = this − channel_levels.
            g.bench_with_input(
                BenchmarkId::new("levels_and_cleanup", &label),
                &planes,
                |b, p| {
                    b.iter(|| {
                        Silhouette::from_planes(black_box(p), Thresholds::Otsu).map(|s| s.area())
                    })
                },
            );
        }
        g.finish();
    }

    fn fitness(c: &mut Criterion, cases: &[Case]) {
        let mut g = c.benchmark_group("fitness");
        for (variant, size) in [("plain", 100), ("large", 400)] {
            let (_, r, t) = pair(cases, variant);
            let rs = segment(&r, size, Thresholds::Otsu).unwrap_or_else(|e| panic!("{e}"));
            let ts = segment(&t, size, Thresholds::Otsu).unwrap_or_else(|e| panic!("{e}"));
            g.bench_function(BenchmarkId::new("problem_new", size), |b| {
                b.iter(|| Problem::new(black_box(&rs), black_box(&ts), None).frame)
            });
            let problem = Problem::new(&rs, &ts, None);
            let genes = [0.3, 0.01, problem.init[2] + 0.5, problem.init[3] - 0.25];
            g.bench_function(BenchmarkId::new("score_coarse", size), |b| {
                b.iter(|| problem.coarse.score(black_box(&genes)))
            });
            g.bench_function(BenchmarkId::new("score_work", size), |b| {
                b.iter(|| problem.work.score(black_box(&genes)))
            });
        }
        g.finish();
    }

    fn estimates(c: &mut Criterion, cases: &[Case]) {
        for (variant, size) in [("plain", 100), ("large", 400)] {
            let (id, r, t) = pair(cases, variant);
            let mut g = c.benchmark_group(format!("estimate_{size}px"));
            for mode in Mode::ALL {
                let o = options(mode, size);
                g.bench_function(BenchmarkId::new(mode.as_str(), &id), |b| {
                    b.iter(|| {
                        estimate(black_box(&r), black_box(&t), &o)
                            .map(|e| e.angle_deg)
                            .unwrap_or(f64::NAN)
                    })
                });
            }
            g.finish();
        }
    }

    /// A bundled sample image (licensed: samples/README.md).
    fn sample(name: &str) -> RgbaImage {
        load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("samples")
                .join(name),
        )
    }

    /// A pair of real 853 × 480 camera frames (bundled, CC BY 4.0): locate, crop, search, edge polish.
    fn real_frames(c: &mut Criterion) {
        let (r, t) = (
            sample("real_20231102150041.jpg"),
            sample("real_20231102150047.jpg"),
        );
        let o = Options {
            seed: Some(0),
            ..Options::default()
        };
        let mut g = c.benchmark_group("estimate_real_853x480");
        g.bench_function("robust", |b| {
            b.iter(|| {
                estimate(black_box(&r), black_box(&t), &o)
                    .map(|e| e.angle_deg)
                    .unwrap_or(f64::NAN)
            })
        });
        g.finish();
    }

    fn median(v: &mut [f64]) -> f64 {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        }
    }

    /// Median and mean ms per estimate over `n` different 100-px cases (every k-th scored one, so every object and
    /// variant shows up), modes interleaved case by case, best of 3 per case and mode.
    fn many_cases(cases: &[Case], n: usize) {
        let scored: Vec<&Case> = cases
            .iter()
            .filter(|c| c.symmetry_order != 0 && c.variant != "large")
            .collect();
        if n == 0 || scored.is_empty() {
            return;
        }
        let step = (scored.len() / n).max(1);
        let chosen: Vec<(&Case, RgbaImage, RgbaImage)> = scored
            .iter()
            .step_by(step)
            .take(n)
            .map(|c| (*c, load(&c.reference), load(&c.test)))
            .collect();
        let modes = [Mode::Robust, Mode::Exhaustive, Mode::Paper, Mode::Moments];
        let mut times: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
        for (_, r, t) in &chosen {
            for (m, mode) in modes.iter().enumerate() {
                let o = options(*mode, 100);
                let mut best = Duration::MAX;
                for _ in 0..3 {
                    let s = Instant::now();
                    black_box(estimate(r, t, &o).map(|e| e.angle_deg).ok());
                    best = best.min(s.elapsed());
                }
                times[m].push(best.as_secs_f64() * 1e3);
            }
        }
        println!(
            "\nper-case ms per estimate over {} different 100-px cases (every {step}th scored case, best of 3, modes interleaved):",
            chosen.len()
        );
        println!("| mode | median ms | mean ms | max ms |");
        println!("|---|---:|---:|---:|");
        for (mode, t) in modes.iter().zip(&mut times) {
            let mean = t.iter().sum::<f64>() / t.len() as f64;
            let max = t.iter().copied().fold(0.0, f64::max);
            println!(
                "| {} | {:.3} | {:.3} | {:.3} |",
                mode.as_str(),
                median(t),
                mean,
                max
            );
        }
        let first = chosen.first().map(|c| c.0.id.as_str()).unwrap_or("");
        println!("(first case {first})");
    }

    /// The pairs of `prepared_reference/*/set_100px`: every 8th scored `plain` 100-px case, so that every object
    /// of the list weighs in (a single pair's GA may run longer or shorter than most).
    fn prepared_set(cases: &[Case]) -> Vec<(RgbaImage, RgbaImage)> {
        cases
            .iter()
            .filter(|c| c.variant == "plain" && c.symmetry_order != 0)
            .filter(|c| c.reference.to_string_lossy().contains("_100_"))
            .step_by(8)
            .map(|c| (load(&c.reference), load(&c.test)))
            .collect()
    }

    /// One reference prepared once against the one-shot call (issue 15's target: ≥ 1.5× at 100 px), on bundled
    /// pairs (a 100-px studio pair and the real camera frames) and on a set of 100-px pairs of the shared list (one
    /// iteration estimates every pair of the set once).
    fn prepared(c: &mut Criterion, cases: &[Case]) {
        let o = Options {
            seed: Some(0),
            ..Options::default()
        };
        let mut g = c.benchmark_group("prepared_reference");
        for (id, r, t) in [
            ("key_100px", "sil_key_a.png", "sil_key_a_rot320.png"),
            (
                "real_853x480",
                "real_20231102150041.jpg",
                "real_20231102150047.jpg",
            ),
        ] {
            let (r, t) = (sample(r), sample(t));
            g.bench_function(BenchmarkId::new("one_shot", id), |b| {
                b.iter(|| estimate(black_box(&r), black_box(&t), &o).map(|e| e.angle_deg))
            });
            let reference = ga_orient::Reference::new(&r, &o).expect("the sample segments");
            g.bench_function(BenchmarkId::new("prepared", id), |b| {
                b.iter(|| reference.estimate(black_box(&t)).map(|e| e.angle_deg))
            });
        }
        let set = prepared_set(cases);
        g.bench_function(BenchmarkId::new("one_shot", "set_100px"), |b| {
            b.iter(|| {
                set.iter()
                    .map(|(r, t)| estimate(black_box(r), black_box(t), &o).map(|e| e.angle_deg))
                    .collect::<Vec<_>>()
            })
        });
        let references: Vec<_> = set
            .iter()
            .map(|(r, _)| ga_orient::Reference::new(r, &o).expect("the shared references segment"))
            .collect();
        g.bench_function(BenchmarkId::new("prepared", "set_100px"), |b| {
            b.iter(|| {
                references
                    .iter()
                    .zip(&set)
                    .map(|(reference, (_, t))| {
                        reference.estimate(black_box(t)).map(|e| e.angle_deg)
                    })
                    .collect::<Vec<_>>()
            })
        });
        println!("(prepared_reference/*/set_100px: {} pairs)", set.len());
        g.finish();
    }

    pub fn main() {
        let cases = cases();
        let mut c = Criterion::default()
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(3))
            .sample_size(20)
            .configure_from_args();
        thresholding(&mut c, &cases);
        fitness(&mut c, &cases);
        estimates(&mut c, &cases);
        real_frames(&mut c);
        prepared(&mut c, &cases);
        c.final_summary();
        let n = std::env::var("GA_ORIENT_BENCH_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(50);
        // `cargo test --benches` runs the binary with `--bench` absent: keep that quick.
        if std::env::args().any(|a| a == "--bench") {
            many_cases(&cases, n);
        }
    }
}

/// As the CLI's (Cargo.toml): timings of the code, not of glibc's heap trimming.
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    #[cfg(not(target_arch = "wasm32"))]
    native::main();
}
