//! The target arrays of a grid program in the form the controller takes them: one `QD`
//! download per array (DMC-41x3 command reference, `QD`: `QD name[],first,last`, then the
//! elements "separated by a comma, a carriage return, or a carriage return and line feed",
//! no spaces, "terminated by a \ character"). `NAME.arrays.qd` holds the three downloads one
//! after the other, each command and its data on lines ending in CR LF; `prrcal run
//! --program` sends the same downloads through its link.

use super::options::{GalilError, GalilOptions, TARGET_ARRAYS, target_counts};
use crate::measure::grid_plan::PlannedMove;

/// One array download: `QD name[],0,last` and its elements.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayDownload {
    pub name: &'static str,
    pub values: Vec<i64>,
}

impl ArrayDownload {
    /// The `QD` command line (without its CR).
    pub fn command(&self) -> String {
        format!("QD {}[],0,{}", self.name, self.values.len().saturating_sub(1))
    }

    /// The elements as the download sends them: comma-separated, ended by `\`.
    pub fn data(&self) -> String {
        let v: Vec<String> = self.values.iter().map(|v| v.to_string()).collect();
        v.join(",") + "\\"
    }
}

/// The three downloads of a plan: element k of `QA`, `QB`, `QC` is target k + 1's counts of
/// chains 1, 2, 3; the last element of each holds the number of targets, which `#GRID`
/// checks before it moves (a download that failed or stopped short is caught there).
pub fn array_downloads(moves: &[PlannedMove], opt: &GalilOptions) -> Result<[ArrayDownload; 3], GalilError> {
    let c = target_counts(moves, opt)?;
    let n = c.len() as i64;
    Ok(std::array::from_fn(|k| {
        let mut values: Vec<i64> = c.iter().map(|r| r[k]).collect();
        values.push(n);
        ArrayDownload { name: TARGET_ARRAYS[k], values }
    }))
}

/// `NAME.arrays.qd`: each download's command line, then its elements one per line (CR LF
/// separates them, as `QD` allows), the last followed by `\`.
pub fn arrays_qd(moves: &[PlannedMove], opt: &GalilOptions) -> Result<String, GalilError> {
    let mut s = String::new();
    for d in array_downloads(moves, opt)? {
        s += &d.command();
        s += "\r\n";
        let v: Vec<String> = d.values.iter().map(|v| v.to_string()).collect();
        s += &v.join("\r\n");
        s += "\\\r\n";
    }
    Ok(s)
}
