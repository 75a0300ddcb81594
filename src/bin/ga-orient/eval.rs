//! `ga-orient eval`: every case of a case list estimated (on `--jobs` threads), scored against its true angle and
//! summarised per variant. Outcomes are gathered in the list's order, so the predictions file, the errors and the
//! first error reported do not depend on the number of threads; only the timings do.

use crate::args::EvalArgs;
use crate::cases::{parse_cases, Case};
use crate::{read_image, Fail};
use ga_orient::geometry::angle_error;
use ga_orient::{Error, Estimate, Estimator, Options, Reference, RgbaImage};
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::num::NonZeroUsize;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

/// `ga-orient eval CASES.csv`: prints the statistics (a table, or `--json`), writes `--predictions`.
pub fn cmd_eval(args: &EvalArgs) -> Result<(), Fail> {
    let options = one_seed(args.estimation.options(false).map_err(Fail)?)?;
    let cases = read_cases(&args.cases)?;
    // A circular object's angle is undefined: such cases are not scored.
    let scored: Vec<&Case> = cases.iter().filter(|c| c.symmetry_order != 0).collect();
    if scored.is_empty() {
        return Err(Fail(format!(
            "{}: no case to score (the list is empty, or every case has symmetry_order 0)",
            args.cases.display()
        )));
    }
    let pairs: Vec<(&Path, &Path)> = scored.iter().map(|c| (&*c.reference, &*c.test)).collect();
    let (outcomes, jobs) = estimate_all(&pairs, &options, args.jobs, !args.quiet)?;
    // Per variant: errors, milliseconds and fitness evaluations of each case.
    type Samples = (Vec<f64>, Vec<f64>, Vec<usize>);
    let mut by_variant: BTreeMap<String, Samples> = BTreeMap::new();
    let (mut all_e, mut all_ms, mut all_ev) = (Vec::new(), Vec::new(), Vec::new());
    let mut predictions = String::from("case_id,angle_deg\n");
    let mut failures = Vec::new();
    for (case, outcome) in scored.iter().zip(outcomes) {
        // An unreadable image stops the evaluation (the first in the list's order, as with one thread).
        let Outcome { result, ms } = outcome?;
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
    }
    for f in &failures {
        eprintln!("warning: {f}");
    }
    if let Some(p) = &args.predictions {
        std::fs::write(p, &predictions)
            .map_err(|e| Fail(format!("cannot write {}: {e}", p.display())))?;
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
        o.insert("jobs".into(), json!(jobs));
        o.insert("by_variant".into(), Value::Object(variants.clone()));
    }
    if args.json {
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

/// The options with one seed for a whole list, drawn once when none is given: every estimate of the list runs with
/// it, and it is reported, so the list can be replayed.
pub(crate) fn one_seed(mut options: Options) -> Result<Options, Fail> {
    if options.seed.is_none() {
        options.seed = Some(ga_orient::draw_seed()?);
    }
    Ok(options)
}

/// Every (reference, test) pair estimated on `jobs` threads (a progress bar on stderr if `show_progress`): the
/// outcomes in the pairs' order, whatever the number of threads, and that number. A reference that several pairs
/// share is prepared once ([`Reference`]: the same bits as the one-shot call), and its preparation counts in the
/// time of the first pair in the list that uses it.
pub(crate) fn estimate_all(
    pairs: &[(&Path, &Path)],
    options: &Options,
    jobs: Option<NonZeroUsize>,
    show_progress: bool,
) -> Result<(Vec<Result<Outcome, Fail>>, usize), Fail> {
    let (pool, jobs) = thread_pool(jobs)?;
    let progress = Progress::new(pairs.len(), show_progress);
    let outcomes = pool.install(|| {
        let shared = decode_shared(pairs.iter().flat_map(|&(r, t)| [r, t]));
        let prepared = prepare_shared(pairs, &shared, options);
        pairs
            .par_iter()
            .enumerate()
            .map(|(i, &(reference, test))| {
                let outcome = match prepared.get(reference) {
                    Some(p) => run_prepared(p, i, test, &shared),
                    None => run_case(reference, test, &shared, options),
                };
                progress.tick();
                outcome
            })
            .collect()
    });
    progress.finish();
    Ok((outcomes, jobs))
}

/// A pool of our own of `--jobs` threads (default: one per core), whatever else in the process uses rayon.
pub(crate) fn thread_pool(jobs: Option<NonZeroUsize>) -> Result<(rayon::ThreadPool, usize), Fail> {
    let all_cores = || std::thread::available_parallelism().map_or(1, NonZeroUsize::get);
    let jobs = jobs.map_or_else(all_cores, NonZeroUsize::get);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Fail(format!("--jobs {jobs}: cannot start the threads: {e}")))?;
    Ok((pool, jobs))
}

/// One case's estimate (or the library's reason for none) and the milliseconds the estimate took.
pub(crate) struct Outcome {
    pub(crate) result: Result<Estimate, Error>,
    pub(crate) ms: f64,
}

/// Decoded images by path (or the message of why the file could not be read).
type Decoded<'a> = BTreeMap<&'a Path, Result<RgbaImage, String>>;

/// The images that more than one estimate uses (the references, mostly; `paths` lists every use), each decoded
/// once, in parallel. The others are decoded by their estimate, so that the test images are not all held in
/// memory at once.
fn decode_shared<'a>(paths: impl Iterator<Item = &'a Path>) -> Decoded<'a> {
    let mut uses: BTreeMap<&Path, usize> = BTreeMap::new();
    for p in paths {
        *uses.entry(p).or_default() += 1;
    }
    let shared: Vec<&Path> = uses
        .into_iter()
        .filter_map(|(p, n)| (n > 1).then_some(p))
        .collect();
    shared
        .into_par_iter()
        .map(|p| (p, read_image(p).map_err(|Fail(m)| m)))
        .collect()
}

/// The image at `path`: the shared copy, or decoded now into `own`.
fn image<'a>(
    path: &Path,
    shared: &'a Decoded,
    own: &'a mut Option<RgbaImage>,
) -> Result<&'a RgbaImage, Fail> {
    match shared.get(path) {
        Some(Ok(img)) => Ok(img),
        Some(Err(m)) => Err(Fail(m.clone())),
        None => Ok(own.insert(read_image(path)?)),
    }
}

/// A reference prepared once for the pairs that share it, the time that took, and the first pair that uses it.
struct Prepared {
    reference: Reference,
    ms: f64,
    first: usize,
}

/// A [`Prepared`] reference for each reference image that more than one pair uses, that decoded and that could be
/// prepared, made in parallel. The pairs of a reference that could not be are left to the one-shot call, so that
/// each fails with the same error as on its own.
fn prepare_shared<'a>(
    pairs: &[(&'a Path, &Path)],
    shared: &Decoded,
    options: &Options,
) -> BTreeMap<&'a Path, Prepared> {
    let mut first: BTreeMap<&Path, (usize, usize)> = BTreeMap::new();
    for (i, &(r, _)) in pairs.iter().enumerate() {
        first.entry(r).or_insert((i, 0)).1 += 1;
    }
    first
        .into_iter()
        .filter(|&(_, (_, uses))| uses > 1)
        .filter_map(|(p, (i, _))| Some((p, shared.get(p)?.as_ref().ok()?, i)))
        .collect::<Vec<_>>()
        .into_par_iter()
        .filter_map(|(p, image, first)| {
            let start = Instant::now();
            let reference = Reference::new(image, options).ok()?;
            let ms = start.elapsed().as_secs_f64() * 1e3;
            Some((
                p,
                Prepared {
                    reference,
                    ms,
                    first,
                },
            ))
        })
        .collect()
}

/// Estimates the `index`-th pair against its prepared reference; timed as [`run_case`], plus the preparation for
/// the reference's first pair.
fn run_prepared(
    prepared: &Prepared,
    index: usize,
    test: &Path,
    shared: &Decoded,
) -> Result<Outcome, Fail> {
    let mut own_test = None;
    let test = image(test, shared, &mut own_test)?;
    let start = Instant::now();
    let result = prepared.reference.estimator(test).map(Estimator::finish);
    let mut ms = start.elapsed().as_secs_f64() * 1e3;
    if index == prepared.first {
        ms += prepared.ms;
    }
    Ok(Outcome { result, ms })
}

/// Estimates one pair; only the estimate itself is timed.
fn run_case(
    reference: &Path,
    test: &Path,
    shared: &Decoded,
    options: &Options,
) -> Result<Outcome, Fail> {
    let (mut own_reference, mut own_test) = (None, None);
    let reference = image(reference, shared, &mut own_reference)?;
    let test = image(test, shared, &mut own_test)?;
    let start = Instant::now();
    let result = Estimator::new(reference, test, options).map(Estimator::finish);
    let ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(Outcome { result, ms })
}

/// The `[####    ] n/N` bar on stderr, advanced by whichever thread finishes a case.
struct Progress {
    total: usize,
    show: bool,
    done: Mutex<usize>,
}

impl Progress {
    fn new(total: usize, show: bool) -> Self {
        Progress {
            total,
            show,
            done: Mutex::new(0),
        }
    }

    fn tick(&self) {
        if !self.show {
            return;
        }
        // Drawn under the lock, so the count on screen never goes back.
        let Ok(mut done) = self.done.lock() else {
            return;
        };
        *done += 1;
        if *done % 16 == 1 || *done == self.total {
            let bar = "#".repeat(*done * 30 / self.total.max(1));
            eprint!("\r[{bar:<30}] {}/{}", *done, self.total);
            let _ = std::io::stderr().flush();
        }
    }

    fn finish(&self) {
        if self.show {
            eprintln!();
        }
    }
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
