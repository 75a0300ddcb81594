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

/// Splits one CSV line, honouring double quotes (Python's csv module quotes fields that contain commas).
pub fn split_csv_line(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Parses a cases CSV (columns found by name in the header); file paths are joined to `base`. The error names
/// the line and what is wrong with it.
pub fn parse_cases(text: &str, base: &Path) -> Result<Vec<Case>, String> {
    let mut lines = text.lines();
    let header = split_csv_line(lines.next().ok_or("the file is empty")?);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.trim() == name)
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
    for (n, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f = split_csv_line(line);
        let line_no = n + 2;
        let get = |i: usize| {
            f.get(i)
                .map(|s| s.trim().to_string())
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
        assert_eq!(
            split_csv_line("a,\"b,\"\"c\"\"\",d"),
            vec!["a", "b,\"c\"", "d"]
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
