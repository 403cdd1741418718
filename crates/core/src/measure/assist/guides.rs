//! The guides' names in point labels.

/// Guide prefixes of chains 1, 2, 3 (the paper's joints X, Y, Z).
pub const GUIDES: [&str; 3] = ["X", "Y", "Z"];
