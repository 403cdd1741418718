//! What an identifiability report holds, and the tolerances that decide it.

/// Relative singular value below which a direction counts as unobservable (numerical
/// rank). Exact structural nulls (d0 vs A along the guide) sit at 1e-15 to 1e-13; the
/// weakest genuine direction on a 10 mm grid (alpha) near 1e-3.
pub const RANK_TOL: f64 = 1e-9;
/// Relative singular value below which an observable direction is reported as weak.
pub const WEAK_TOL: f64 = 2e-2;

/// Guide names of the paper (joints X, Y, Z).
pub const GUIDE: [&str; 3] = ["X", "Y", "Z"];

/// Unobservable or only weakly observable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionKind {
    Unobservable,
    Weak,
}

/// One direction in parameter space the data hardly see.
#[derive(Debug, Clone, PartialEq)]
pub struct Direction {
    pub kind: DirectionKind,
    /// Singular value relative to the largest.
    pub relative_sv: f64,
    /// Dominant parameters and their weight in the (column-normalised) direction, largest first.
    pub dominant: Vec<(usize, f64)>,
    /// The direction in words.
    pub text: String,
}

/// An identified value outside what the stage can physically be.
#[derive(Debug, Clone, PartialEq)]
pub struct Implausible {
    pub index: usize,
    pub value: f64,
    pub nominal: f64,
    /// Limit on |value - nominal| that was exceeded (rad or mm).
    pub limit: f64,
    /// Parameters it trades against in the data (the likely source of the error it absorbed).
    pub absorbed_from: Vec<usize>,
    pub text: String,
}

/// The identifiability report.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// What the matrix holds (grid rows, priors).
    pub what: String,
    pub n_params: usize,
    pub rank: usize,
    pub rank_tol: f64,
    /// Largest over smallest retained singular value.
    pub condition: f64,
    /// Relative singular values, descending.
    pub singular_values: Vec<f64>,
    pub directions: Vec<Direction>,
    pub implausible: Vec<Implausible>,
    /// Values far off nominal that the assistant points measured too (no check: the stage
    /// is there in this world frame), each in words.
    pub confirmed: Vec<String>,
    /// Marginal standard deviation of each parameter where a covariance is defined.
    pub sigma: Option<Vec<f64>>,
}

/// An identified value far off nominal is confirmed when the assistant measured it too:
/// within this many combined standard uncertainties of the two. The nominal limit assumes
/// the design frame; the assistant points measure where the stage really is in the world
/// frame of the W points (docs/model.md#gauges), independently of the grid.
pub const CONFIRM_K: f64 = 3.0;
