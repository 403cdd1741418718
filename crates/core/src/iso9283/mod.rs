//! ISO 9283 pose accuracy and repeatability of the calibrated stage, with orientation, from
//! repeated cycles to a few test poses (`measure::iso9283`), and how much of each figure is
//! the tracker's own noise.
//!
//! Definitions (ISO 9283:1998, sections 7.2.1 and 7.2.2, as public robot-performance papers
//! give them, e.g. Slamani, Nubiola and Bonev, Industrial Robot 39(1) 57-68, 2012; Suszynski
//! et al., Sensors 25(1) 108, 2025; Brethe, "Intrinsic repeatability", on the ISO index and
//! its bias), for the n readings (x_j, y_j, theta_j) of a pose commanded to (x_c, y_c, theta_c):
//! - barycentre: x_bar = (1/n) sum x_j (y, theta alike);
//! - position accuracy AP = sqrt((x_bar - x_c)^2 + (y_bar - y_c)^2) (planar: no z);
//!   orientation accuracy AP_theta = theta_bar - theta_c (signed, like the standard's AP_a);
//! - position repeatability RP = l_bar + 3 S_l, with l_j = sqrt((x_j - x_bar)^2 + (y_j - y_bar)^2),
//!   l_bar their mean and S_l = sqrt(sum (l_j - l_bar)^2 / (n - 1));
//!   orientation repeatability RP_theta = 3 S_theta, S_theta the standard deviation of theta_j.
//!
//! The standard's repeatability is unidirectional. Here the cycles alternate the side of
//! approach, so l_j and S_theta are taken about the barycentre of the reading's own side
//! (pooled over both sides), and the reversal value is the difference of the two sides'
//! barycentres (the mean of one direction minus the other, as ISO 230-2 defines a reversal
//! value for machine axes). AP is of all readings (both sides).
//!
//! The tracker's share: one reading of a pose carries sigma_xy per axis and sigma_theta (the
//! rigid fit of P, C1..C3, `PoseSigma::tracker_um`). The barycentre of n readings carries
//! sigma_xy / sqrt(n) per axis: AP's tracker share is stated as its radial RMS,
//! sqrt(2) sigma_xy / sqrt(n) (sigma_theta / sqrt(n) in orientation), and a measured AP
//! agrees with the true one within 3 x that share (a 2-D mean of Gaussian noise lies beyond 3
//! x its radial RMS with probability exp(-9); a 1-D one beyond 3 sigma with 0.27 %). The tracker alone shows RP = (sqrt(pi/2) + 3 sqrt(2 - pi/2)) sigma_xy = 3.22 sigma_xy
//! (the distance from the barycentre is Rayleigh) and RP_theta = 3 sigma_theta.
//!
//! The stage's own repeatability is the readings' scatter with the tracker's known variance
//! taken out. The within-side sum of squares of k degrees of freedom is chi-square: theta's
//! exactly (k dof), the position's trace with Satterthwaite's effective dof (k to 2k, by the
//! sample's shape). The stage's scatter is *resolved* when even its lower limit is above
//! the tracker's (at 95 % for the test's P poses together: 1 - 0.05 / P each); otherwise a 95 % upper bound is stated, the sample's upper chi-square limit
//! minus the tracker's share, never below what the test could resolve at all (the bound a
//! sample scattering exactly as the tracker would give: a bound cannot shrink to nothing
//! because a sample happened to scatter less than its tracker). A position bound holds whatever
//! the scatter's shape (the RP of a given trace is largest for a scatter along one line). The
//! "all" row is the worst pose's: no tighter than any pose allows.
//!
//! Reversal in position and orientation, with its standard error (the larger of the tracker's
//! share and the sample's); drift: the common slope of each side's readings over the cycles,
//! as the change over the whole test, with its standard error. Either is *resolved* beyond
//! 3 x its standard error; the "all" row's is the most significant pose's, in orientation the
//! mean over the poses too (one rotation at every pose). The stage's own scatter is taken about each side's trend (one dof
//! less): a drift is not repeatability. RP as read keeps the standard's definition.

mod scatter;
mod statistics;
mod summary;
#[cfg(test)]
mod tests;
mod types;

pub use statistics::{BOUND_CONFIDENCE, chi2_quantile, normal_quantile, rp_of_covariance, rp_of_isotropic};
pub use summary::{Cloud, clouds, summarize};
pub use types::{AGREEMENT, Iso9283Summary, IsoReading, IsoRow};
