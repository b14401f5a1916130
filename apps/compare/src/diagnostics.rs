//! `diagnostics.csv` of a run: header `t,<name1>,<name2>,...`, one row per sample.

use crate::CompareError;
use std::path::Path;

/// The time series of one run's `diagnostics.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Column names after `t`, in file order.
    pub names: Vec<String>,
    /// Sample times.
    pub time: Vec<f64>,
    /// One column per name, each as long as `time`.
    pub columns: Vec<Vec<f64>>,
}

impl Diagnostics {
    /// Parse the text of a `diagnostics.csv`. Blank lines are skipped; every value must be a
    /// finite number (a NaN would have no place in the JSON report or on a plot axis, so it
    /// is refused here with its line and column rather than dropped silently).
    ///
    /// ```
    /// let d = compare::Diagnostics::parse("t,mix\n0,0.0\n0.5,1.5e-2\n").unwrap();
    /// assert_eq!(d.names, ["mix"]);
    /// assert_eq!(d.column("mix"), Some(&[0.0, 0.015][..]));
    /// ```
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| "empty file; expected a header `t,<name>,...`".to_string())?;
        let cells: Vec<&str> = header.split(',').map(str::trim).collect();
        if cells.first() != Some(&"t") {
            return Err(format!(
                "header `{header}` must start with `t` (expected `t,<name>,...`)"
            ));
        }
        let names: Vec<String> = cells[1..].iter().map(|s| (*s).to_string()).collect();
        for (k, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(format!("header column {} has an empty name", k + 2));
            }
            if names[..k].contains(n) || n == "t" {
                return Err(format!("header names column `{n}` twice"));
            }
        }
        let mut time = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (line_no, line) in lines {
            let row: Vec<&str> = line.split(',').map(str::trim).collect();
            if row.len() != names.len() + 1 {
                return Err(format!(
                    "line {line_no}: {} values, expected {} (as in the header)",
                    row.len(),
                    names.len() + 1
                ));
            }
            for (c, cell) in row.iter().enumerate() {
                let name = if c == 0 { "t" } else { names[c - 1].as_str() };
                let v: f64 = cell
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        format!("line {line_no}, column `{name}`: `{cell}` is not a finite number")
                    })?;
                if c == 0 {
                    time.push(v);
                } else {
                    columns[c - 1].push(v);
                }
            }
        }
        Ok(Self {
            names,
            time,
            columns,
        })
    }

    /// Read `path`; `Ok(None)` if the file does not exist (the run wrote no diagnostics).
    pub fn read(path: &Path) -> Result<Option<Self>, CompareError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(CompareError::File {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                });
            }
        };
        Self::parse(&text)
            .map(Some)
            .map_err(|message| CompareError::File {
                path: path.to_path_buf(),
                message,
            })
    }

    /// The column `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[k])
    }

    /// `(t, value)` points of column `name`.
    pub fn points(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let c = self.column(name)?;
        Some(self.time.iter().copied().zip(c.iter().copied()).collect())
    }
}

/// Indices of at most `n` samples of `time` spread evenly in time: for each of the `n`
/// target times t₀ + k (t_last − t₀)/(n − 1), the sample nearest to it (the first on a
/// tie), without repeats, in increasing order. All indices when there are at most `n`
/// samples. Samples are taken as written, never interpolated, so each reported value is
/// one the run actually measured.
///
/// ```
/// let t: Vec<f64> = (0..101).map(|k| k as f64 * 0.01).collect();
/// assert_eq!(compare::sample_indices(&t, 3), [0, 50, 100]);
/// assert_eq!(compare::sample_indices(&t[..2], 8), [0, 1]);
/// ```
pub fn sample_indices(time: &[f64], n: usize) -> Vec<usize> {
    if time.len() <= n {
        return (0..time.len()).collect();
    }
    if n == 0 {
        return Vec::new();
    }
    let (t0, t1) = (time[0], time[time.len() - 1]);
    let mut out: Vec<usize> = Vec::with_capacity(n);
    for k in 0..n {
        let target = if n == 1 {
            t1
        } else {
            t0 + (t1 - t0) * k as f64 / (n - 1) as f64
        };
        let mut best = 0;
        for (i, &t) in time.iter().enumerate() {
            if (t - target).abs() < (time[best] - target).abs() {
                best = i;
            }
        }
        if !out.contains(&best) {
            out.push(best);
        }
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_header_rows_exponents_and_blank_lines() {
        let d = Diagnostics::parse("t, mixing ,growth\r\n0,1e-3,-2.5E+1\n\n0.25,2,3\n").unwrap();
        assert_eq!(d.names, ["mixing", "growth"]);
        assert_eq!(d.time, [0.0, 0.25]);
        assert_eq!(d.column("growth"), Some(&[-25.0, 3.0][..]));
        assert_eq!(d.points("mixing").unwrap(), [(0.0, 1e-3), (0.25, 2.0)]);
        assert!(d.column("t").is_none() && d.column("nope").is_none());
        // Header only: no samples, but the names are known.
        let e = Diagnostics::parse("t,a\n").unwrap();
        assert_eq!((e.names.len(), e.time.len()), (1, 0));
    }

    #[test]
    fn malformed_files_are_named_precisely() {
        let msg = |s: &str| Diagnostics::parse(s).unwrap_err();
        assert!(msg("").contains("empty file"));
        assert!(msg("time,a\n0,1\n").contains("must start with `t`"));
        assert!(msg("t,a,a\n").contains("`a` twice"));
        assert!(msg("t,,b\n").contains("empty name"));
        assert!(msg("t,a\n0,1\n1,2,3\n").contains("line 3: 3 values, expected 2"));
        let e = msg("t,a\n0,1\n1,NaN\n");
        assert!(e.contains("line 3, column `a`: `NaN`"), "{e}");
        assert!(msg("t,a\nx,1\n").contains("column `t`: `x`"));
        assert!(msg("t,a\n0,inf\n").contains("not a finite number"));
    }

    #[test]
    fn missing_file_is_none_and_bad_file_names_its_path() {
        let dir = std::env::temp_dir().join(format!("compare-diag-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(Diagnostics::read(&dir.join("none.csv")).unwrap(), None);
        let p = dir.join("diagnostics.csv");
        std::fs::write(&p, "t,a\n0,zz\n").unwrap();
        let e = Diagnostics::read(&p).unwrap_err().to_string();
        assert!(e.contains("diagnostics.csv") && e.contains("`zz`"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn sample_indices_spread_evenly_in_time_not_index() {
        // Dense samples early, sparse late: evenly in *time* picks late samples too.
        let t = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.5, 1.0];
        assert_eq!(sample_indices(&t, 3), [0, 6, 7]);
        let t: Vec<f64> = (0..1000).map(|k| k as f64).collect();
        let s = sample_indices(&t, 8);
        assert_eq!(s.len(), 8);
        assert_eq!((s[0], s[7]), (0, 999));
        assert_eq!(s[1], 143); // 999/7 = 142.71
        assert!(sample_indices(&t, 0).is_empty());
        assert_eq!(sample_indices(&t, 1), [999]);
        assert!(sample_indices(&[], 8).is_empty());
    }
}
