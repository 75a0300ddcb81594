//! `ga-orient`: estimate, threshold, rotate and batch-evaluate from the command line.
//! Bad input exits with status 2 and a one-line `error: …` on stderr.
// No panic paths on user input: every failure is an exit status 2 with one `error: …` line.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

mod cases;

use cases::{parse_cases, Case};
use ga_orient::geometry::angle_error;
use ga_orient::image::rotate_image;
use ga_orient::image::{decode_with_limit, encode_png, DEFAULT_MAX_PIXELS};
use ga_orient::segment::find_object;
use ga_orient::{Error, Location, RgbaImage, Roi, Thresholds};
use ga_orient::{Estimate, Estimator, Mode, Options};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage:
  ga-orient estimate REFERENCE TEST [--mode robust|paper|exhaustive|moments] [--seed N] [--size PX]
                     [--population N] [--generations N] [--thresholds otsu|R,G,B] [--fold] [--json] [--trace]
                     [--roi X,Y,W,H] [--reference-roi X,Y,W,H] [--test-roi X,Y,W,H]
  ga-orient threshold IMAGE --out EDGES.png [--mask MASK.png] [--size PX] [--thresholds otsu|R,G,B] [--roi X,Y,W,H]
  ga-orient rotate IMAGE ANGLE --out TEST.png [--fill R,G,B]
  ga-orient eval CASES.csv [--mode …] [--seed N] [--size PX] [--json] [--predictions OUT.csv] [--quiet]";

/// A failure of the command line: the message and the exit status.
struct Fail(String);

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        Fail(e.to_string())
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
    }
}

/// Parsed flags: positionals plus `--name value` / `--switch`.
struct Args {
    positional: Vec<String>,
    flags: BTreeMap<String, Option<String>>,
}

const SWITCHES: [&str; 5] = ["json", "fold", "trace", "quiet", "help"];

impl Args {
    fn parse(raw: &[String], allowed: &[&str]) -> Result<Args, Fail> {
        let mut positional = Vec::new();
        let mut flags = BTreeMap::new();
        let mut it = raw.iter();
        while let Some(a) = it.next() {
            if let Some(name) = a.strip_prefix("--") {
                if !allowed.contains(&name) {
                    return Err(Fail(format!(
                        "unknown option --{name} (see `ga-orient help`)"
                    )));
                }
                if SWITCHES.contains(&name) {
                    flags.insert(name.to_string(), None);
                } else {
                    let v = it
                        .next()
                        .ok_or_else(|| Fail(format!("option --{name} needs a value")))?;
                    flags.insert(name.to_string(), Some(v.clone()));
                }
            } else {
                positional.push(a.clone());
            }
        }
        Ok(Args { positional, flags })
    }
    fn has(&self, name: &str) -> bool {
        self.flags.contains_key(name)
    }
    fn get(&self, name: &str) -> Option<&str> {
        self.flags.get(name).and_then(|v| v.as_deref())
    }
    fn num<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>, Fail> {
        self.get(name)
            .map(|v| {
                v.parse::<T>()
                    .map_err(|_| Fail(format!("option --{name}: `{v}` is not a valid number")))
            })
            .transpose()
    }
    fn positional(&self, n: usize, what: &str) -> Result<&str, Fail> {
        self.positional
            .get(n)
            .map(String::as_str)
            .ok_or_else(|| Fail(format!("missing {what} (see `ga-orient help`)")))
    }
}

fn run(raw: &[String]) -> Result<(), Fail> {
    let Some((cmd, rest)) = raw.split_first() else {
        return Err(Fail("no command given (see `ga-orient help`)".into()));
    };
    match cmd.as_str() {
        "estimate" => cmd_estimate(rest),
        "threshold" => cmd_threshold(rest),
        "rotate" => cmd_rotate(rest),
        "eval" => cmd_eval(rest),
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(Fail(format!(
            "unknown command `{other}` (see `ga-orient help`)"
        ))),
    }
}

fn read_image(path: &Path) -> Result<RgbaImage, Fail> {
    let bytes =
        std::fs::read(path).map_err(|e| Fail(format!("cannot read {}: {e}", path.display())))?;
    decode_with_limit(&bytes, DEFAULT_MAX_PIXELS)
        .map_err(|e| Fail(format!("{}: {e}", path.display())))
}

fn write_png(path: &Path, img: &RgbaImage) -> Result<(), Fail> {
    let bytes = encode_png(img)?;
    std::fs::write(path, bytes).map_err(|e| Fail(format!("cannot write {}: {e}", path.display())))
}

fn parse_triplet(name: &str, v: &str) -> Result<[u8; 3], Fail> {
    let parts: Vec<&str> = v.split(',').collect();
    let bad = || {
        Fail(format!(
            "option --{name}: `{v}` is not three integers 0..=255 like 120,130,140"
        ))
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut out = [0u8; 3];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| bad())?;
    }
    Ok(out)
}

fn options_from(args: &Args) -> Result<Options, Fail> {
    let mut o = Options::default();
    if let Some(m) = args.get("mode") {
        o.mode = m.parse::<Mode>()?;
    }
    o.seed = args.num::<u64>("seed")?;
    if let Some(s) = args.num::<usize>("size")? {
        o.working_size = s;
    }
    o.population_size = args.num("population")?;
    o.generations = args.num("generations")?;
    if let Some(t) = args.get("thresholds") {
        o.thresholds = if t == "otsu" {
            Thresholds::Otsu
        } else {
            Thresholds::Fixed(parse_triplet("thresholds", t)?)
        };
    }
    o.fold_symmetry = args.has("fold");
    if let Some(r) = args.get("roi") {
        let roi = parse_roi("roi", r)?;
        (o.reference_roi, o.test_roi) = (Some(roi), Some(roi));
    }
    if let Some(r) = args.get("reference-roi") {
        o.reference_roi = Some(parse_roi("reference-roi", r)?);
    }
    if let Some(r) = args.get("test-roi") {
        o.test_roi = Some(parse_roi("test-roi", r)?);
    }
    o.validate()?;
    Ok(o)
}

/// `X,Y,W,H` in pixels.
fn parse_roi(flag: &str, s: &str) -> Result<Roi, Fail> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Option<Vec<u32>> = parts.iter().map(|p| p.parse().ok()).collect();
    match values.as_deref() {
        Some(&[x, y, width, height]) => Ok(Roi {
            x,
            y,
            width,
            height,
        }),
        _ => Err(Fail(format!(
            "--{flag} must be X,Y,W,H (four whole numbers of pixels), got `{s}`"
        ))),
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

/// The flags that set estimation [`Options`] (read by `options_from`), shared by `estimate` and `eval`.
const ESTIMATION_FLAGS: &[&str] = &[
    "mode",
    "seed",
    "size",
    "population",
    "generations",
    "thresholds",
    "roi",
    "reference-roi",
    "test-roi",
];

fn cmd_estimate(rest: &[String]) -> Result<(), Fail> {
    let args = Args::parse(
        rest,
        &[ESTIMATION_FLAGS, &["fold", "json", "trace"]].concat(),
    )?;
    let options = options_from(&args)?;
    let (ref_path, test_path) = (
        args.positional(0, "REFERENCE image")?,
        args.positional(1, "TEST image")?,
    );
    let reference = read_image(Path::new(ref_path))?;
    let test = read_image(Path::new(test_path))?;
    let start = Instant::now();
    let mut estimator =
        Estimator::new(&reference, &test, &options).map_err(|e| blame(e, ref_path, test_path))?;
    if args.has("trace") {
        // The same stream of reports the page animates.
        for r in estimator.by_ref() {
            eprintln!(
                "generation {:>3}  best {:>8.3}°  fitness {:.4}  mean {:.4}  evaluations {}",
                r.generation, r.best.angle_deg, r.best.fitness, r.mean_fitness, r.evaluations
            );
        }
    }
    let e = estimator.finish();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    if args.has("json") {
        println!("{}", estimate_json(&e, ms));
    } else {
        println!("{:.3}", e.angle_deg);
    }
    Ok(())
}

/// Names the image an estimate failed on: a "no object" error says which image it is about.
fn blame(e: Error, ref_path: &str, test_path: &str) -> Fail {
    match &e {
        Error::NoObject(m) => {
            let culprit = if m.starts_with("in the reference image") {
                ref_path
            } else {
                test_path
            };
            Fail(format!("{culprit}: {e}"))
        }
        _ => Fail::from(e),
    }
}

fn cmd_threshold(rest: &[String]) -> Result<(), Fail> {
    let args = Args::parse(rest, &["out", "mask", "size", "thresholds", "roi"])?;
    let options = options_from(&args)?;
    let img = read_image(Path::new(args.positional(0, "IMAGE")?))?;
    let out = args
        .get("out")
        .ok_or_else(|| Fail("missing --out EDGES.png".into()))?;
    let roi = args.get("roi").map(|r| parse_roi("--roi", r)).transpose()?;
    let found = find_object(&img, roi, options.working_size, options.thresholds)
        .map_err(|e| Fail(format!("{}: {e}", args.positional[0])))?;
    let s = &found.silhouette;
    write_png(Path::new(out), &s.edge_map().to_rgba())?;
    if let Some(m) = args.get("mask") {
        write_png(Path::new(m), &s.to_rgba())?;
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

fn cmd_rotate(rest: &[String]) -> Result<(), Fail> {
    let args = Args::parse(rest, &["out", "fill"])?;
    let img = read_image(Path::new(args.positional(0, "IMAGE")?))?;
    let a = args.positional(1, "ANGLE")?;
    let angle: f64 = a
        .parse()
        .map_err(|_| Fail(format!("ANGLE `{a}` is not a number")))?;
    if !angle.is_finite() {
        return Err(Fail(format!("ANGLE `{a}` is not finite")));
    }
    let fill = args
        .get("fill")
        .map(|f| parse_triplet("fill", f))
        .transpose()?;
    let out = args
        .get("out")
        .ok_or_else(|| Fail("missing --out TEST.png".into()))?;
    write_png(Path::new(out), &rotate_image(&img, angle, fill))
}

fn read_cases(path: &Path) -> Result<Vec<Case>, Fail> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Fail(format!("cannot read {}: {e}", path.display())))?;
    parse_cases(&text, path.parent().unwrap_or(Path::new(".")))
        .map_err(|e| Fail(format!("{}: {e}", path.display())))
}

/// Error statistics of a set of cases (and the mean number of fitness evaluations per estimate).
fn stats(errors: &[f64], ms: &[f64], evaluations: &[usize]) -> Value {
    let mut e = errors.to_vec();
    e.sort_by(f64::total_cmp);
    let n = e.len();
    if n == 0 {
        return json!({"n": 0});
    }
    let pct = |p: f64| {
        // Linear interpolation between order statistics (numpy's default).
        let r = p * (n - 1) as f64;
        let (lo, hi) = (r.floor() as usize, r.ceil() as usize);
        e[lo] + (e[hi] - e[lo]) * (r - lo as f64)
    };
    let within = |t: f64| e.iter().filter(|&&x| x <= t + 1e-6).count() as f64 / n as f64;
    let median_ms = {
        let mut m = ms.to_vec();
        m.sort_by(f64::total_cmp);
        m.get(m.len() / 2).copied().unwrap_or(0.0)
    };
    json!({
        "n": n,
        "mae_deg": e.iter().sum::<f64>() / n as f64,
        "median_deg": pct(0.5),
        "p95_deg": pct(0.95),
        "max_deg": e[n - 1],
        "within_1deg": within(1.0),
        "within_2deg": within(2.0),
        "within_5deg": within(5.0),
        "mean_ms": ms.iter().sum::<f64>() / ms.len().max(1) as f64,
        "median_ms": median_ms,
        "mean_evaluations": evaluations.iter().sum::<usize>() as f64 / evaluations.len().max(1) as f64,
    })
}

fn cmd_eval(rest: &[String]) -> Result<(), Fail> {
    let args = Args::parse(
        rest,
        &[ESTIMATION_FLAGS, &["json", "predictions", "quiet"]].concat(),
    )?;
    let mut options = options_from(&args)?;
    // One seed for every case, drawn once when none is given, and reported: an evaluation can be replayed.
    if options.seed.is_none() {
        options.seed = Some(ga_orient::draw_seed()?);
    }
    let path = PathBuf::from(args.positional(0, "CASES.csv")?);
    let cases = read_cases(&path)?;
    // Per variant: errors, milliseconds and fitness evaluations of each case.
    type Samples = (Vec<f64>, Vec<f64>, Vec<usize>);
    let mut by_variant: BTreeMap<String, Samples> = BTreeMap::new();
    let (mut all_e, mut all_ms, mut all_ev) = (Vec::new(), Vec::new(), Vec::new());
    let mut predictions = String::from("case_id,angle_deg\n");
    let mut cache: BTreeMap<PathBuf, RgbaImage> = BTreeMap::new();
    let mut failures = Vec::new();
    let scored = cases.iter().filter(|c| c.symmetry_order != 0).count();
    let show_progress = !args.has("quiet");
    for (i, case) in cases.iter().enumerate() {
        if case.symmetry_order == 0 {
            continue; // circular object: the angle is undefined, so the case is not scored
        }
        if !cache.contains_key(&case.reference) {
            let img = read_image(&case.reference)?;
            cache.insert(case.reference.clone(), img);
        }
        let test = read_image(&case.test)?;
        let reference = &cache[&case.reference];
        let start = Instant::now();
        let result = Estimator::new(reference, &test, &options).map(Estimator::finish);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let period = 360.0 / case.symmetry_order as f64;
        let evaluations = result.as_ref().map_or(0, |e| e.evaluations);
        let err = match &result {
            Ok(e) => {
                predictions.push_str(&format!("{},{:.6}\n", case.id, e.angle_deg));
                angle_error(e.angle_deg, case.true_angle_deg, period)
            }
            Err(e) => {
                failures.push(format!("{}: {e}", case.id));
                period / 2.0 // scored as the worst possible error, as score.py does for a missing prediction
            }
        };
        let v = by_variant.entry(case.variant.clone()).or_default();
        v.0.push(err);
        v.1.push(ms);
        v.2.push(evaluations);
        all_e.push(err);
        all_ms.push(ms);
        all_ev.push(evaluations);
        if show_progress && (i % 16 == 0 || all_e.len() == scored) {
            let done = all_e.len();
            let bar = "#".repeat(done * 30 / scored.max(1));
            eprint!("\r[{bar:<30}] {done}/{scored}");
            let _ = std::io::stderr().flush();
        }
    }
    if show_progress {
        eprintln!();
    }
    for f in &failures {
        eprintln!("warning: {f}");
    }
    if let Some(p) = args.get("predictions") {
        std::fs::write(p, &predictions).map_err(|e| Fail(format!("cannot write {p}: {e}")))?;
    }
    let mut variants = Map::new();
    for (name, (e, ms, ev)) in &by_variant {
        variants.insert(name.clone(), stats(e, ms, ev));
    }
    let mut overall = stats(&all_e, &all_ms, &all_ev);
    if let Value::Object(o) = &mut overall {
        o.insert("mode".into(), json!(options.mode.as_str()));
        o.insert("seed".into(), json!(options.seed));
        o.insert("failed".into(), json!(failures.len()));
        o.insert("by_variant".into(), Value::Object(variants.clone()));
    }
    if args.has("json") {
        println!("{overall}");
    } else {
        println!(
            "{:<14} {:>5} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6} {:>6} {:>8}",
            "variant", "n", "mean°", "median°", "p95°", "max°", "≤1°", "≤2°", "≤5°", "mean ms"
        );
        let row = |name: &str, s: &Value| {
            let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "{:<14} {:>5} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>5.1}% {:>5.1}% {:>5.1}% {:>8.3}",
                name,
                s["n"],
                f("mae_deg"),
                f("median_deg"),
                f("p95_deg"),
                f("max_deg"),
                100.0 * f("within_1deg"),
                100.0 * f("within_2deg"),
                100.0 * f("within_5deg"),
                f("mean_ms")
            )
        };
        for (name, s) in &variants {
            row(name, s);
        }
        row("ALL", &overall);
    }
    Ok(())
}
