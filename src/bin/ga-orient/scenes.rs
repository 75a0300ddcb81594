//! `ga-orient find` (every copy of a reference object in a scene) and `ga-orient eval-scenes` (a scene list scored
//! as `../shared/data/scenes/score_scenes.py` scores it).

use crate::args::{EvalScenesArgs, FindArgs};
use crate::batch::csv_field;
use crate::cases::{parse_scenes, SceneCase, Target};
use crate::eval::{one_seed, thread_pool};
use crate::{location_json, read_image, Fail};
use ga_orient::geometry::angle_error;
use ga_orient::{Detection, Findings, Reference};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

fn detection_json(d: &Detection) -> Value {
    let e = &d.estimate;
    let b = &d.oriented_box;
    json!({
        "angle_deg": e.angle_deg,
        "score": d.score,
        "confidence": e.confidence,
        "ambiguous": e.ambiguous,
        "scale": e.scale,
        "location": location_json(&e.location),
        "oriented_box": {
            "center": [b.center.0, b.center.1],
            "size": [b.size.0, b.size.1],
            "angle_deg": b.angle_deg,
            "corners": b.corners().map(|(x, y)| [x, y]),
        },
    })
}

pub fn cmd_find(args: &FindArgs) -> Result<(), Fail> {
    let (options, find) = args.finding.options().map_err(Fail)?;
    let reference = read_image(&args.reference)?;
    let scene = read_image(&args.scene)?;
    let start = Instant::now();
    let prepared = Reference::new(&reference, &options)
        .map_err(|e| Fail(format!("{}: {e}", args.reference.display())))?;
    let found = prepared.find(&scene, &find).map_err(|e| {
        Fail(format!(
            "{} in {}: {e}",
            args.reference.display(),
            args.scene.display()
        ))
    })?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    if args.json {
        let detections: Vec<Value> = found.detections.iter().map(detection_json).collect();
        println!(
            "{}",
            json!({"detections": detections, "seed": found.seed, "elapsed_ms": ms})
        );
    } else {
        for d in &found.detections {
            let c = d.estimate.location.centroid;
            println!(
                "{} at x {:.1}, y {:.1} (score {:.3})",
                crate::degrees(d.estimate.angle_deg, 3),
                c.0,
                c.1,
                d.score
            );
        }
    }
    Ok(())
}

/// What scoring one scene gives: the errors of its targets found (any error), the false detections.
#[derive(Default)]
struct Scored {
    errors: Vec<f64>,
    false_detections: usize,
}

/// Matches the detections scoring at least `bar` to instances as score_scenes.py does: highest score first, each to
/// the nearest free target or don't-care instance whose centroid is within a quarter of its length; the rest are
/// false. (The copies a find keeps at a bar are those it keeps at a lower one that score the bar: a detection is
/// dropped only for a better one nearby, which scores the bar too.)
fn score_scene(case: &SceneCase, detections: &[Detection], bar: f64) -> Scored {
    let instances: Vec<(bool, &Target)> = case
        .targets
        .iter()
        .map(|t| (true, t))
        .chain(case.dont_care.iter().map(|t| (false, t)))
        .collect();
    let mut taken = vec![false; instances.len()];
    let mut order: Vec<&Detection> = detections.iter().filter(|d| d.score >= bar).collect();
    order.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out = Scored::default();
    for d in order {
        let (x, y) = d.estimate.location.centroid;
        let nearest = instances
            .iter()
            .enumerate()
            .filter(|&(i, _)| !taken[i])
            .map(|(i, &(is_target, t))| (i, is_target, t, (x - t.x).hypot(y - t.y)))
            .filter(|&(.., t, d)| d <= t.length / 4.0)
            .min_by(|a, b| a.3.total_cmp(&b.3));
        match nearest {
            None => out.false_detections += 1,
            Some((i, is_target, t, _)) => {
                taken[i] = true;
                if is_target {
                    out.errors
                        .push(angle_error(d.estimate.angle_deg, t.angle_deg, 360.0));
                }
            }
        }
    }
    out
}

pub fn cmd_eval_scenes(args: &EvalScenesArgs) -> Result<(), Fail> {
    let (options, mut find) = args.finding.options().map_err(Fail)?;
    let options = one_seed(options)?;
    // The finds run at the curve's lowest score, and each figure counts the detections scoring its own.
    let bar = find.min_score;
    let curve = args.curve.as_ref().map_or(&[][..], |c| c.0.as_slice());
    find.min_score = curve.iter().copied().fold(bar, f64::min);
    let text = std::fs::read_to_string(&args.scenes)
        .map_err(|e| Fail(format!("cannot read {}: {e}", args.scenes.display())))?;
    let cases = parse_scenes(&text, args.scenes.parent().unwrap_or(Path::new(".")))
        .map_err(|e| Fail(format!("{}: {e}", args.scenes.display())))?;
    let (pool, jobs) = thread_pool(args.jobs)?;
    type Outcome = Result<(Findings, f64), String>;
    let outcomes: Vec<Outcome> = pool.install(|| {
        // Each reference is prepared once, for all its scenes.
        let mut paths: Vec<&Path> = cases.iter().map(|c| c.reference.as_path()).collect();
        paths.sort();
        paths.dedup();
        let references: BTreeMap<&Path, Result<Reference, String>> = paths
            .into_par_iter()
            .map(|p| {
                let prepared = read_image(p).map_err(|Fail(m)| m).and_then(|img| {
                    Reference::new(&img, &options).map_err(|e| format!("{}: {e}", p.display()))
                });
                (p, prepared)
            })
            .collect();
        cases
            .par_iter()
            .map(|c| {
                let reference = references[c.reference.as_path()]
                    .as_ref()
                    .map_err(Clone::clone)?;
                let scene = read_image(&c.scene).map_err(|Fail(m)| m)?;
                let start = Instant::now();
                let found = reference.find(&scene, &find).map_err(|e| {
                    format!("{} in {}: {e}", c.reference.display(), c.scene.display())
                })?;
                Ok((found, start.elapsed().as_secs_f64() * 1e3))
            })
            .collect()
    });
    let mut predictions = String::from("case_id,angle_deg,x,y,score\n");
    let mut all = Tally::default();
    let mut at_bars: Vec<Tally> = curve.iter().map(|_| Tally::default()).collect();
    // Which tool types a method misses, or mistakes other tools for, is what a scene list is read for.
    let mut by_class: BTreeMap<&str, Tally> = BTreeMap::new();
    let mut ms = Vec::new();
    for (c, outcome) in cases.iter().zip(&outcomes) {
        let scored = match outcome {
            Ok((found, t)) => {
                for d in found.detections.iter().filter(|d| d.score >= bar) {
                    let p = d.estimate.location.centroid;
                    predictions.push_str(&format!(
                        "{},{:.6},{:.3},{:.3},{:.6}\n",
                        csv_field(&c.id),
                        d.estimate.angle_deg,
                        p.0,
                        p.1,
                        d.score
                    ));
                }
                ms.push(*t);
                for (tally, &b) in at_bars.iter_mut().zip(curve) {
                    tally.add(c, Some(&score_scene(c, &found.detections, b)));
                }
                Some(score_scene(c, &found.detections, bar))
            }
            Err(m) => {
                if !args.quiet {
                    eprintln!("{}: {m}", c.id);
                }
                at_bars.iter_mut().for_each(|t| t.add(c, None));
                None
            }
        };
        all.add(c, scored.as_ref());
        if let Some(class) = &c.class {
            by_class.entry(class).or_default().add(c, scored.as_ref());
        }
    }
    // A list none of whose scenes could be searched has no figures to print (a wrong folder, say).
    if ms.is_empty() {
        let first = outcomes.iter().find_map(|o| o.as_ref().err());
        return Err(Fail(match first {
            Some(m) => format!(
                "{}: no scene could be searched; the first: {m}",
                args.scenes.display()
            ),
            None => format!("{}: no scene in the list", args.scenes.display()),
        }));
    }
    if let Some(p) = &args.predictions {
        std::fs::write(p, predictions)
            .map_err(|e| Fail(format!("cannot write {}: {e}", p.display())))?;
    }
    let mean_ms = ms.iter().sum::<f64>() / ms.len().max(1) as f64;
    if args.json {
        let mut summary = all.json();
        summary["mean_ms"] = json!(mean_ms);
        summary["jobs"] = json!(jobs);
        summary["seed"] = json!(options.seed);
        if !by_class.is_empty() {
            let classes = by_class.iter().map(|(k, t)| (k.to_string(), t.json()));
            summary["by_class"] = Value::Object(classes.collect());
        }
        if args.curve.is_some() {
            let rows = curve.iter().zip(&at_bars).map(|(b, t)| {
                json!({"min_score": b, "recall_5deg": t.share(5.0), "recall_2deg": t.share(2.0),
                       "false_per_frame": t.false_per_frame()})
            });
            summary["curve"] = Value::Array(rows.collect());
        }
        println!("{summary}");
    } else {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(
            out,
            "{}; {mean_ms:.0} ms a scene (seed {})",
            all.line(),
            options.seed.unwrap_or_default(),
        );
        for (class, t) in &by_class {
            let _ = writeln!(out, "  {class}: {}", t.line());
        }
        for (b, t) in curve.iter().zip(&at_bars) {
            // Two decimals, or as many as the bar has (0.505 is not 0.51).
            let two = format!("{b:.2}");
            let b = if two.parse::<f64>() == Ok(*b) {
                two
            } else {
                b.to_string()
            };
            let _ = writeln!(
                out,
                "  min score {b}: recall {:.1} % within 5° ({:.1} % within 2°), {:.3} false detections per frame",
                100.0 * t.share(5.0),
                100.0 * t.share(2.0),
                t.false_per_frame(),
            );
        }
    }
    Ok(())
}

/// The scores of a set of scenes: every target's angle error where it was found, the false detections, the scenes
/// that failed (their targets count as missed).
#[derive(Default)]
struct Tally {
    scenes: usize,
    targets: usize,
    errors: Vec<f64>,
    false_detections: usize,
    failed: usize,
}

impl Tally {
    fn add(&mut self, case: &SceneCase, scored: Option<&Scored>) {
        self.scenes += 1;
        self.targets += case.targets.len();
        match scored {
            Some(s) => {
                self.errors.extend(&s.errors);
                self.false_detections += s.false_detections;
            }
            None => self.failed += 1,
        }
    }

    /// The share of the targets found within `limit` degrees.
    fn share(&self, limit: f64) -> f64 {
        self.errors.iter().filter(|&&e| e <= limit).count() as f64 / self.targets.max(1) as f64
    }

    fn false_per_frame(&self) -> f64 {
        self.false_detections as f64 / self.scenes.max(1) as f64
    }

    fn median(&self) -> Option<f64> {
        let mut sorted = self.errors.clone();
        sorted.sort_by(f64::total_cmp);
        (!sorted.is_empty()).then(|| sorted[sorted.len() / 2])
    }

    fn json(&self) -> Value {
        json!({
            "scenes": self.scenes,
            "targets": self.targets,
            "recall_5deg": self.share(5.0),
            "recall_2deg": self.share(2.0),
            "false_per_frame": self.false_per_frame(),
            "median_error_deg": self.median(),
            "failed": self.failed,
        })
    }

    fn line(&self) -> String {
        format!(
            "{} scenes, {} targets: recall {:.1} % within 5° ({:.1} % within 2°), {:.2} false detections per \
             frame, median error {}; {} failed",
            self.scenes,
            self.targets,
            100.0 * self.share(5.0),
            100.0 * self.share(2.0),
            self.false_per_frame(),
            self.median().map_or("-".into(), |m| format!("{m:.2}°")),
            self.failed,
        )
    }
}
