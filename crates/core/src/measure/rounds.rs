//! Repeated rounds of derived angles (paper Table 7): one row per round, one `*_deg`
//! column per quantity; averages with their spread.

use crate::files::{CsvTable, FileError};
use std::path::Path;

/// Angles (deg) per round.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleRounds {
    /// Column names (`alpha_1_deg`, ...).
    pub names: Vec<String>,
    /// `rounds[r][k]`: round r, quantity k (deg).
    pub rounds: Vec<Vec<f64>>,
}

/// Average and spread of one quantity over the rounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundStat {
    pub mean_deg: f64,
    /// Sample standard deviation over the rounds (deg); 0 for one round.
    pub sd_deg: f64,
    /// Standard error of the mean (deg).
    pub sem_deg: f64,
}

impl AngleRounds {
    /// Mean and spread of each column. Angles are unwrapped to the first round's branch
    /// before averaging, so 359.9 and 0.1 average to 0.0 (written 360.0 on that branch).
    pub fn stats(&self) -> Vec<RoundStat> {
        (0..self.names.len())
            .map(|k| {
                let first = self.rounds[0][k];
                let vals: Vec<f64> =
                    self.rounds.iter().map(|r| first + (r[k] - first + 180.0).rem_euclid(360.0) - 180.0).collect();
                let n = vals.len() as f64;
                let mean_deg = vals.iter().sum::<f64>() / n;
                let sd_deg = if vals.len() > 1 {
                    (vals.iter().map(|v| (v - mean_deg).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
                } else {
                    0.0
                };
                RoundStat { mean_deg, sd_deg, sem_deg: sd_deg / n.sqrt() }
            })
            .collect()
    }
}

/// Parse a rounds table: every column ending in `_deg` is a quantity; an optional
/// `round` column is ignored. All bad cells are reported at once.
pub fn parse_angle_rounds(path: &Path, text: &str) -> Result<AngleRounds, FileError> {
    let t = CsvTable::parse(path, text, &[])?;
    let header = header_names(text);
    let names: Vec<String> = header.into_iter().filter(|h| h.ends_with("_deg")).collect();
    if names.is_empty() {
        return Err(FileError::bad(path, Some(1), None, "no `*_deg` column; expected e.g. alpha_1_deg"));
    }
    let mut rounds = Vec::new();
    let mut errors = Vec::new();
    for row in t.rows() {
        let mut r = Vec::new();
        for n in &names {
            match row.number(n) {
                Ok(v) => r.push(v),
                Err(e) => errors.push(e),
            }
        }
        if r.len() == names.len() {
            rounds.push(r);
        }
    }
    match errors.len() {
        0 if rounds.is_empty() => Err(FileError::bad(
            path,
            Some(text.lines().count() + 1),
            None,
            format!("no rounds given; expected a row of {} after the header", names.join(",")),
        )),
        0 => Ok(AngleRounds { names, rounds }),
        1 => Err(errors.remove(0)),
        _ => Err(FileError::Many(errors)),
    }
}

/// The header's column names (first line that is not a comment).
fn header_names(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
        .unwrap_or_default()
}

/// Read a rounds table from a file.
pub fn read_angle_rounds(path: &Path) -> Result<AngleRounds, FileError> {
    parse_angle_rounds(path, &crate::files::read_text(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table7() -> AngleRounds {
        let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/paper/table7_rounds.csv"));
        read_angle_rounds(p).unwrap()
    }

    #[test]
    fn table7_averages_with_the_alpha_1_typo_corrected() {
        let t = table7();
        assert_eq!(t.rounds.len(), 4);
        let s = t.stats();
        let means: Vec<String> = s.iter().map(|r| format!("{:.2}", r.mean_deg)).collect();
        // 359.97, not the printed 359.95 (docs/model.md#paper-corrections).
        assert_eq!(means[..4], ["359.97", "119.95", "239.96", "30.12"]);
        assert_ne!(means[0], "359.95");
    }

    #[test]
    fn table7_beta_2_and_3_average_to_three_decimals() {
        // The printed 30.08 and 29.79 are two-decimal formatting of 30.085 and 29.795.
        let s = table7().stats();
        assert_eq!(format!("{:.3}", s[4].mean_deg), "30.085");
        assert_eq!(format!("{:.3}", s[5].mean_deg), "29.795");
        assert!((s[4].mean_deg - 30.085).abs() < 1e-9 && (s[5].mean_deg - 29.795).abs() < 1e-9);
        // Rounded to two decimals they are 30.09 and 29.80 (the binary means lie just above
        // the half); the paper's 30.08 and 29.79 are the averages truncated to two decimals,
        // as is its 29.99 for Table 6's internal angle of 29.995 (see assist tests).
        assert_eq!(format!("{:.2}", s[4].mean_deg), "30.09");
        assert_eq!(format!("{:.2}", s[5].mean_deg), "29.80");
        let trunc = |v: f64| format!("{:.2}", (v * 100.0 + 1e-9).floor() / 100.0);
        assert_eq!((trunc(s[4].mean_deg), trunc(s[5].mean_deg)), ("30.08".to_string(), "29.79".to_string()));
    }

    #[test]
    fn wrap_around_and_bad_cells() {
        let t = parse_angle_rounds(Path::new("r.csv"), "a_deg\n359.9\n0.1\n").unwrap();
        assert!((t.stats()[0].mean_deg - 360.0).abs() < 1e-9);
        let e = parse_angle_rounds(Path::new("r.csv"), "a_deg,b_deg\nx,1\n2,y\n").unwrap_err().to_string();
        assert!(e.contains("line 2, field `a_deg`") && e.contains("line 3, field `b_deg`"), "{e}");
    }
}
