//! `ga-orient estimate --batch LIST.csv`: every pair of a list estimated (on `--jobs` threads) and printed in the
//! list's order, one line a pair, whatever the number of threads. A pair the library cannot estimate (no object
//! in it, …) is a line with its error; a file that cannot be read stops the batch, as in `eval`.

use crate::args::EstimateArgs;
use crate::cases::{parse_pairs, Pair};
use crate::eval::{estimate_all, one_seed, Outcome};
use crate::{estimate_json, Fail};
use serde_json::{json, Value};
use std::path::Path;

/// Prints `case_id,angle_deg,confidence,ambiguous,seed,error` lines (or, with `--json`, one estimate object a
/// line, with its `case_id`).
pub fn cmd_batch(args: &EstimateArgs, list: &Path) -> Result<(), Fail> {
    let options = one_seed(args.estimation.options(args.fold).map_err(Fail)?)?;
    let text = std::fs::read_to_string(list)
        .map_err(|e| Fail(format!("cannot read {}: {e}", list.display())))?;
    let pairs: Vec<Pair> = parse_pairs(&text, list.parent().unwrap_or(Path::new(".")))
        .map_err(|e| Fail(format!("{}: {e}", list.display())))?;
    let files: Vec<(&Path, &Path)> = pairs.iter().map(|p| (&*p.reference, &*p.test)).collect();
    let (outcomes, _) = estimate_all(&files, &options, args.jobs, !args.quiet)?;
    let mut lines = Vec::with_capacity(pairs.len() + 1);
    if !args.json {
        lines.push("case_id,angle_deg,confidence,ambiguous,seed,error".to_string());
    }
    for (pair, outcome) in pairs.iter().zip(outcomes) {
        let Outcome { result, ms } = outcome?;
        lines.push(match (&result, args.json) {
            (Ok(e), true) => {
                let mut v = estimate_json(e, ms);
                if let Value::Object(o) = &mut v {
                    o.insert("case_id".into(), json!(pair.id));
                }
                v.to_string()
            }
            (Err(e), true) => {
                json!({"case_id": pair.id, "error": e.to_string(), "code": e.code()}).to_string()
            }
            (Ok(e), false) => format!(
                "{},{},{:.4},{},{},",
                csv_field(&pair.id),
                crate::degrees(e.angle_deg, 6),
                e.confidence,
                e.ambiguous,
                e.seed
            ),
            (Err(e), false) => format!(
                "{},,,,{},{}",
                csv_field(&pair.id),
                options.seed.unwrap_or(0),
                e.code()
            ),
        });
    }
    println!("{}", lines.join("\n"));
    Ok(())
}

/// A CSV field, quoted when it holds a comma, a quote or a line end.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
