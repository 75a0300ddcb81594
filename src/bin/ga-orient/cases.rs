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

/// Parses a cases CSV (columns found by name in the header, fields trimmed, quoted fields as Python's csv module
/// writes them); file paths are joined to `base`. The error names the line and what is wrong with it.
pub fn parse_cases(text: &str, base: &Path) -> Result<Vec<Case>, String> {
    if text.trim().is_empty() {
        return Err("the file is empty".into());
    }
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true) // a short row is reported below, naming its line
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or(format!("no `{name}` column"))
    };
    let (ci, cr, ct, ca, cv, cs) = (
        col("case_id")?,
        col("reference_file")?,
        col("test_file")?,
        col("true_angle_ccw_deg")?,
        col("variant")?,
        col("symmetry_order")?,
    );
    let mut cases = Vec::new();
    for record in reader.records() {
        let f = record.map_err(|e| e.to_string())?;
        if f.iter().all(str::is_empty) {
            continue; // a line of blanks
        }
        let line_no = f.position().map_or(0, csv::Position::line);
        let get = |i: usize| {
            f.get(i)
                .map(str::to_string)
                .ok_or(format!("line {line_no} is short"))
        };
        let bad = |what: &str| format!("line {line_no}: bad {what}");
        cases.push(Case {
            id: get(ci)?,
            reference: base.join(get(cr)?),
            test: base.join(get(ct)?),
            true_angle_deg: get(ca)?.parse().map_err(|_| bad("true_angle_ccw_deg"))?,
            variant: get(cv)?,
            symmetry_order: get(cs)?.parse().map_err(|_| bad("symmetry_order"))?,
        });
    }
    Ok(cases)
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
    }
}
