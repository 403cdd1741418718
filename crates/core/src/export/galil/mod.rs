//! Galil DMC programs for a DMC-40x0-class controller, written from Galil's DMC-41x3 command
//! reference (rev 1840) and the DMC-40x0 user manual. Chains 1, 2, 3 drive axes A, B, C by
//! default.
//!
//! [`program`] is the grid program (a few dozen lines for any plan, its targets in arrays);
//! [`arrays`] the arrays in the form `QD` downloads them; [`handlers`] the error handlers and
//! the one way a program stops; [`log`] reads the encoder log back; [`ik`] writes the
//! calibrated inverse kinematics as DMC subroutines; [`check`] holds the rules every emitted
//! program obeys.

pub mod arrays;
pub mod check;
pub mod handlers;
pub mod ik;
pub mod log;
pub mod options;
pub mod program;

pub use arrays::{ArrayDownload, array_downloads, arrays_qd};
pub use options::*;
pub use program::galil_program;

use crate::measure::grid_plan::PlannedMove;

/// Both files of a grid program.
#[derive(Debug, Clone, PartialEq)]
pub struct GalilFiles {
    pub program: String,
    /// The three `QD` downloads ([`arrays_qd`]).
    pub arrays_qd: String,
}

/// The program and its array data.
pub fn galil_files(moves: &[PlannedMove], opt: &GalilOptions) -> Result<GalilFiles, GalilError> {
    Ok(GalilFiles { program: galil_program(moves, opt)?, arrays_qd: arrays_qd(moves, opt)? })
}

/// Where the array downloads of a program at `program` go: `NAME.arrays.qd` beside it.
pub fn arrays_path(program: &std::path::Path) -> std::path::PathBuf {
    program.with_extension("arrays.qd")
}

/// Write the program and its array file (beside it, [`arrays_path`]) atomically; returns
/// what was written, for a person.
pub fn write_galil(
    program: &std::path::Path,
    moves: &[PlannedMove],
    opt: &GalilOptions,
) -> Result<Vec<(String, std::path::PathBuf)>, crate::files::FileError> {
    let arrays = arrays_path(program);
    let name = arrays.file_name().map_or_else(|| arrays.display().to_string(), |n| n.to_string_lossy().into());
    let opt = GalilOptions { arrays_file: name, ..opt.clone() };
    let f = galil_files(moves, &opt).map_err(|e| crate::files::FileError::bad(program, None, None, e.to_string()))?;
    crate::files::write_atomic(&arrays, f.arrays_qd.as_bytes())?;
    crate::files::write_atomic(program, f.program.as_bytes())?;
    Ok(vec![
        ("Galil motion program".into(), program.to_path_buf()),
        ("Galil target arrays (QD downloads)".into(), arrays),
    ])
}
