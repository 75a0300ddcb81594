//! The case-list format of the shared evaluation set (`cases.csv`): one reference/test pair per row with the true
//! CCW angle, a variant name and the rotational symmetry order of the object. Read by the CLI's `eval`, the
//! benchmarks and the tests; file access stays with the caller, so this module is pure.

use std::path::{Path, PathBuf};

/// One reference/test pair.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// `case_id`.
    pub id: String,
    /// `reference_file`, joined to the base directory.
    pub reference: PathBuf,
    /// `test_file`, joined to the base directory.
    pub test: PathBuf,
    /// `true_angle_ccw_deg`.
    pub true_angle_deg: f64,
    /// `variant` (`plain`, `tint_blue`, `occlude`, …).
    pub variant: String,
    /// `symmetry_order`: errors are taken modulo 360/k; 0 means the angle is undefined and the case is not scored.
    pub symmetry_order: u32,
}

/// One pair of a batch list (`estimate --batch`).
#[derive(Clone, Debug, PartialEq)]
pub struct Pair {
    /// `case_id`, or the pair's number in the list (from 1) when the list has no such column.
    pub id: String,
    /// `reference_file`, joined to the base directory.
    pub reference: PathBuf,
    /// `test_file`, joined to the base directory.
    pub test: PathBuf,
}

/// A CSV's header and its non-blank records (columns found by name, fields trimmed, quoted fields as Python's csv
/// module writes them).
fn records(text: &str) -> Result<(csv::StringRecord, Vec<csv::StringRecord>), String> {
    if text.trim().is_empty() {
        return Err("the file is empty".into());
    }
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true) // a short row is reported by the caller, naming its line
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let mut rows = Vec::new();
    for record in reader.records() {
        let f = record.map_err(|e| e.to_string())?;
        if !f.iter().all(str::is_empty) {
            rows.push(f);
        }
    }
    Ok((header, rows))
}

/// Field `i` of a record, or an error naming its line.
fn field(f: &csv::StringRecord, i: usize) -> Result<String, String> {
    f.get(i).map(str::to_string).ok_or(format!(
        "line {} is short",
        f.position().map_or(0, csv::Position::line)
    ))
}

fn column(header: &csv::StringRecord, name: &str) -> Result<usize, String> {
    header
        .iter()
        .position(|h| h == name)
        .ok_or(format!("no `{name}` column"))
}

/// Parses a cases CSV; file paths are joined to `base`. The error names the line and what is wrong with it.
pub fn parse_cases(text: &str, base: &Path) -> Result<Vec<Case>, String> {
    let (header, rows) = records(text)?;
    let col = |name: &str| column(&header, name);
    let (ci, cr, ct, ca, cv, cs) = (
        col("case_id")?,
        col("reference_file")?,
        col("test_file")?,
        col("true_angle_ccw_deg")?,
        col("variant")?,
        col("symmetry_order")?,
    );
    rows.iter()
        .map(|f| {
            let line_no = f.position().map_or(0, csv::Position::line);
            let bad = |what: &str| format!("line {line_no}: bad {what}");
            Ok(Case {
                id: field(f, ci)?,
                reference: base.join(field(f, cr)?),
                test: base.join(field(f, ct)?),
                true_angle_deg: field(f, ca)?
                    .parse()
                    .ok()
                    .filter(|a: &f64| a.is_finite())
                    .ok_or_else(|| bad("true_angle_ccw_deg (a finite number of degrees)"))?,
                variant: field(f, cv)?,
                symmetry_order: field(f, cs)?.parse().map_err(|_| bad("symmetry_order"))?,
            })
        })
        .collect()
}

/// Parses a batch list: `reference_file` and `test_file` columns, `case_id` if present (a cases CSV is a batch
/// list too); file paths are joined to `base`.
pub fn parse_pairs(text: &str, base: &Path) -> Result<Vec<Pair>, String> {
    let (header, rows) = records(text)?;
    let (cr, ct) = (
        column(&header, "reference_file")?,
        column(&header, "test_file")?,
    );
    let ci = column(&header, "case_id").ok();
    rows.iter()
        .enumerate()
        .map(|(k, f)| {
            Ok(Pair {
                id: match ci {
                    Some(i) => field(f, i)?,
                    None => (k + 1).to_string(),
                },
                reference: base.join(field(f, cr)?),
                test: base.join(field(f, ct)?),
            })
        })
        .collect()
}

/// A copy of the reference object in a scene: its true turn, centroid and length, in scene pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub angle_deg: f64,
    pub x: f64,
    pub y: f64,
    pub length: f64,
}

/// One scene of a scene list (`scenes.csv`): a reference, a frame with several objects, and where the copies of
/// the reference object are (`targets`) or objects of its class that may be found or not (`dont_care`, angle 0).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneCase {
    pub id: String,
    pub reference: PathBuf,
    pub scene: PathBuf,
    pub targets: Vec<Target>,
    pub dont_care: Vec<Target>,
    /// The reference object's class (the optional `class` column), for the results per class.
    pub class: Option<String>,
}

/// Parses a scene list: `case_id`, `reference_file`, `scene_file`, `targets` and `dont_care` (JSON lists of
/// `{angle_ccw_deg, x, y, length}`; `dont_care` without the angle) and, optionally, `class`; file paths are joined
/// to `base`.
pub fn parse_scenes(text: &str, base: &Path) -> Result<Vec<SceneCase>, String> {
    let (header, rows) = records(text)?;
    let col = |name: &str| column(&header, name);
    let (ci, cr, cs, ct, cd) = (
        col("case_id")?,
        col("reference_file")?,
        col("scene_file")?,
        col("targets")?,
        col("dont_care")?,
    );
    let class = col("class").ok();
    let instances = |json: &str, line: u64, with_angle: bool| -> Result<Vec<Target>, String> {
        let bad = |what: &str| format!("line {line}: {what}");
        let v: serde_json::Value =
            serde_json::from_str(json).map_err(|e| bad(&format!("not a JSON list: {e}")))?;
        let list = v.as_array().ok_or_else(|| bad("not a JSON list"))?;
        list.iter()
            .map(|t| {
                let num = |k: &str| {
                    t.get(k)
                        .and_then(serde_json::Value::as_f64)
                        .ok_or_else(|| bad(&format!("an instance without a number `{k}`")))
                };
                Ok(Target {
                    angle_deg: if with_angle {
                        num("angle_ccw_deg")?
                    } else {
                        0.0
                    },
                    x: num("x")?,
                    y: num("y")?,
                    length: num("length")?,
                })
            })
            .collect()
    };
    rows.iter()
        .map(|f| {
            let line = f.position().map_or(0, csv::Position::line);
            Ok(SceneCase {
                id: field(f, ci)?,
                reference: base.join(field(f, cr)?),
                scene: base.join(field(f, cs)?),
                targets: instances(&field(f, ct)?, line, true)?,
                dont_care: instances(&field(f, cd)?, line, false)?,
                class: class.map(|c| field(f, c)).transpose()?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[allow(unused_imports)]
    use super::*;

    #[test]
    fn quoted_fields_and_columns_by_name() {
        let text =
            "variant,case_id,reference_file,test_file,true_angle_ccw_deg,notes,symmetry_order\n\
                    plain,a_1,refs/a.png,tests/a_1.png,12.5,\"size=100; fill=(1, 2, 3)\",2\n\n";
        let cases = parse_cases(text, Path::new("/data")).unwrap();
        assert_eq!(cases.len(), 1);
        assert_eq!(cases[0].id, "a_1");
        assert_eq!(cases[0].reference, PathBuf::from("/data/refs/a.png"));
        assert_eq!(
            (cases[0].true_angle_deg, cases[0].symmetry_order),
            (12.5, 2)
        );
        // A quoted field holding commas and doubled quotes, CRLF line ends, a line of blanks.
        let quoted =
            "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order\r\n\
                      \"b,\"\"c\"\"\",r.png,t.png,1,plain,1\r\n   \r\n";
        let cases = parse_cases(quoted, Path::new(".")).unwrap();
        assert_eq!(cases.len(), 1);
        assert_eq!(cases[0].id, "b,\"c\"");
        assert_eq!(cases[0].test, PathBuf::from("./t.png"));
        assert_eq!(
            parse_cases(" \n", Path::new(".")).unwrap_err(),
            "the file is empty"
        );
        let short =
            "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order\nx,r\n";
        assert_eq!(
            parse_cases(short, Path::new(".")).unwrap_err(),
            "line 2 is short"
        );
        assert!(parse_cases("case_id\n", Path::new("."))
            .unwrap_err()
            .contains("reference_file"));
        let bad = "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order\nx,r,t,NaNx,plain,1";
        assert!(parse_cases(bad, Path::new("."))
            .unwrap_err()
            .contains("line 2"));
        // Rust parses these as numbers; a score against them would be NaN.
        for angle in ["NaN", "inf", "-infinity"] {
            let text = format!(
                "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order\nx,r,t,{angle},plain,1"
            );
            assert_eq!(
                parse_cases(&text, Path::new(".")).unwrap_err(),
                "line 2: bad true_angle_ccw_deg (a finite number of degrees)",
                "{angle}"
            );
        }
    }

    #[test]
    fn a_scene_list_holds_json_lists_of_instances() {
        let text = "case_id,reference_file,scene_file,targets,dont_care,n_objects,class
s1,refs/a.jpg,scenes/b.jpg,\"[{\"\"angle_ccw_deg\"\": 315.5, \"\"x\"\": 50.0, \"\"y\"\": 6, \"\"length\"\": 198.4}]\",[],3,Ratchet
";
        let scenes = parse_scenes(text, Path::new("/d")).unwrap();
        assert_eq!(scenes.len(), 1);
        assert_eq!(scenes[0].scene, PathBuf::from("/d/scenes/b.jpg"));
        assert_eq!(
            scenes[0].targets,
            vec![Target {
                angle_deg: 315.5,
                x: 50.0,
                y: 6.0,
                length: 198.4
            }]
        );
        assert!(scenes[0].dont_care.is_empty());
        assert_eq!(scenes[0].class.as_deref(), Some("Ratchet"));
        let bad =
            "case_id,reference_file,scene_file,targets,dont_care\ns,r,s,\"[{\"\"x\"\": 1}]\",[]\n";
        assert!(parse_scenes(bad, Path::new("."))
            .unwrap_err()
            .contains("line 2: an instance without a number `angle_ccw_deg`"));
    }

    #[test]
    fn a_batch_list_needs_only_the_two_files() {
        let pairs = parse_pairs(
            "test_file,reference_file
t.png,r.png

u.png,r.png
",
            Path::new("/d"),
        )
        .unwrap();
        assert_eq!(pairs.len(), 2);
        assert_eq!((pairs[0].id.as_str(), pairs[1].id.as_str()), ("1", "2"));
        assert_eq!(pairs[1].reference, PathBuf::from("/d/r.png"));
        assert_eq!(pairs[1].test, PathBuf::from("/d/u.png"));
        let cases = "case_id,reference_file,test_file,true_angle_ccw_deg,variant,symmetry_order
k,r,t,1,plain,1
";
        assert_eq!(parse_pairs(cases, Path::new(".")).unwrap()[0].id, "k");
        assert!(parse_pairs(
            "reference_file
r
",
            Path::new(".")
        )
        .unwrap_err()
        .contains("test_file"));
    }
}
