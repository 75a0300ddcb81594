//! `ga-orient`: estimate, threshold, rotate, find every copy in a scene, and batch-evaluate from the command line.
//! Bad input exits with status 2 and a one-line `error: …` on stderr.
// No panic paths on user input: every failure is an exit status 2 with one `error: …` line.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

mod args;
mod batch;
mod cases;
mod eval;
mod scenes;

use args::{one_line, Cli, Command, EstimateArgs, RotateArgs, ThresholdArgs};
use clap::Parser;
use ga_orient::image::rotate_image;
use ga_orient::image::{decode_with_limit, encode_png, DEFAULT_MAX_PIXELS};
use ga_orient::segment::find_object;
use ga_orient::{Error, Estimate, Estimator, Location, RgbaImage};
use serde_json::{json, Value};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// mimalloc keeps the heap an estimate frees for the next one, where glibc's malloc gives it back and faults it in
/// again: a quarter of a one-shot estimate's time (Cargo.toml, BENCHMARKS.md).
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A failure of the command line: the message of its one `error: …` line (exit status 2).
struct Fail(String);

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        Fail(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // `--help`, `help`, `--version`: on stdout, status 0.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => return fail(Fail(one_line(&e))),
    };
    let result = match cli.command {
        Command::Estimate(a) => cmd_estimate(&a),
        Command::Threshold(a) => cmd_threshold(&a),
        Command::Rotate(a) => cmd_rotate(&a),
        Command::Eval(a) => eval::cmd_eval(&a),
        Command::Find(a) => scenes::cmd_find(&a),
        Command::EvalScenes(a) => scenes::cmd_eval_scenes(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => fail(f),
    }
}

fn fail(Fail(m): Fail) -> ExitCode {
    eprintln!("error: {m}");
    ExitCode::from(2)
}

fn read_image(path: &Path) -> Result<RgbaImage, Fail> {
    let bytes =
        std::fs::read(path).map_err(|e| Fail(format!("cannot read {}: {e}", path.display())))?;
    decode_with_limit(&bytes, DEFAULT_MAX_PIXELS)
        .map_err(|e| Fail(format!("{}: {e}", path.display())))
}

/// Writes `img` as PNG to `path`, refused when its extension names another format (`edges.jpg` would hold PNG).
fn write_png(path: &Path, img: &RgbaImage) -> Result<(), Fail> {
    if let Some(ext) = path.extension() {
        if !ext.eq_ignore_ascii_case("png") {
            return Err(Fail(format!(
                "cannot write {}: the output is a PNG image; name it .png",
                path.display()
            )));
        }
    }
    let bytes = encode_png(img)?;
    std::fs::write(path, bytes).map_err(|e| Fail(format!("cannot write {}: {e}", path.display())))
}

/// An angle in [0, 360) with `places` decimals: one that rounds up to 360 is printed as 0, as it is.
fn degrees(a: f64, places: usize) -> String {
    let text = format!("{a:.places$}");
    if text.starts_with("360") {
        format!("{:.places$}", 0.0)
    } else {
        text
    }
}

fn location_json(l: &Location) -> Value {
    json!({
        "centroid": [l.centroid.0, l.centroid.1],
        "bbox": {"x": l.bbox.0, "y": l.bbox.1, "width": l.bbox.2, "height": l.bbox.3},
    })
}

fn estimate_json(e: &Estimate, elapsed_ms: f64) -> Value {
    json!({
        "angle_deg": e.angle_deg,
        "fitness": e.fitness,
        "confidence": e.confidence,
        "symmetry_order": e.symmetry_order,
        "equivalent_angles_deg": e.equivalent_angles_deg,
        "ambiguous": e.ambiguous,
        "scale": e.scale,
        "shift": [e.shift.0, e.shift.1],
        "generations": e.generations,
        "evaluations": e.evaluations,
        "mode": e.mode.as_str(),
        "location": location_json(&e.location),
        "reference_location": location_json(&e.reference_location),
        "seed": e.seed,
        "elapsed_ms": elapsed_ms,
    })
}

fn cmd_estimate(args: &EstimateArgs) -> Result<(), Fail> {
    let (ref_path, test_path) = match (&args.batch, &args.reference, &args.test) {
        (Some(list), ..) => return batch::cmd_batch(args, list),
        (None, ..) if args.quiet => return Err(Fail("--quiet goes with --batch LIST.csv".into())),
        (None, Some(r), Some(t)) => (r.as_path(), t.as_path()),
        // clap requires both images unless --batch is given.
        _ => {
            return Err(Fail(
                "estimate needs REFERENCE and TEST, or --batch LIST.csv".into(),
            ))
        }
    };
    let options = args.estimation.options(args.fold).map_err(Fail)?;
    let reference = read_image(ref_path)?;
    let test = read_image(test_path)?;
    let run = || -> Result<(Estimate, f64), Fail> {
        let start = Instant::now();
        let mut estimator = Estimator::new(&reference, &test, &options)
            .map_err(|e| blame(e, ref_path, test_path))?;
        if args.trace {
            // The same stream of reports the page animates.
            for r in estimator.by_ref() {
                eprintln!(
                    "generation {:>3}  best {:>8.3}°  fitness {:.4}  mean {:.4}  evaluations {}",
                    r.generation, r.best.angle_deg, r.best.fitness, r.mean_fitness, r.evaluations
                );
            }
        }
        let e = estimator.finish();
        Ok((e, start.elapsed().as_secs_f64() * 1e3))
    };
    // The pair's two sides may share the --jobs threads (the library's `parallel` feature), started before the
    // clock does.
    let (e, ms) = eval::thread_pool(args.jobs)?.0.install(run)?;
    if args.json {
        println!("{}", estimate_json(&e, ms));
    } else {
        println!("{}", degrees(e.angle_deg, 3));
    }
    Ok(())
}

/// Names the image an estimate failed on: a "no object" error says which image it is about.
fn blame(e: Error, ref_path: &Path, test_path: &Path) -> Fail {
    match &e {
        Error::NoObject(m) => {
            let culprit = if m.starts_with("in the reference image") {
                ref_path
            } else {
                test_path
            };
            Fail(format!("{}: {e}", culprit.display()))
        }
        _ => Fail::from(e),
    }
}

fn cmd_threshold(args: &ThresholdArgs) -> Result<(), Fail> {
    let options = args.segmentation.options().map_err(Fail)?;
    let img = read_image(&args.image)?;
    let found = find_object(&img, args.roi, options.working_size, options.thresholds)
        .map_err(|e| Fail(format!("{}: {e}", args.image.display())))?;
    let s = &found.silhouette;
    write_png(&args.out, &s.edge_map().to_rgba())?;
    if let Some(m) = &args.mask {
        write_png(m, &s.to_rgba())?;
    }
    if let Some(levels) = s.levels() {
        let l: Vec<String> = levels
            .iter()
            .zip(["R", "G", "B"])
            .map(|(l, n)| {
                format!(
                    "{n}={}{}{}",
                    l.level,
                    if l.object_above {
                        " (object above)"
                    } else {
                        " (object below)"
                    },
                    if l.used { "" } else { " unused" }
                )
            })
            .collect();
        let b = found.location.bbox;
        println!(
            "levels: {}{}; object area {} px of {} x {}; found at x {:.0}, y {:.0}, {:.0} x {:.0} px",
            l.join(", "),
            if found.deviations.is_some() {
                " (on the deviations from the flattened background)"
            } else {
                ""
            },
            s.area(),
            s.width(),
            s.height(),
            b.0,
            b.1,
            b.2,
            b.3
        );
    }
    Ok(())
}

fn cmd_rotate(args: &RotateArgs) -> Result<(), Fail> {
    let img = read_image(&args.image)?;
    write_png(&args.out, &rotate_image(&img, args.angle, args.fill))
}
