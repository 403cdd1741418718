//! The operator's verdict: is the calibrated stage good, and if not, what to do. One pure
//! judgement and one wording, used by the workbench (steps 6-8) and the report alike.
//!
//! The figure judged is named for what it is: the identification's *predicted after* (its
//! covariance over a region, before any validation), the *measured after* (validation moves
//! commanded with the calibrated parameters, measured - target), or, when the validation
//! moves were commanded with other parameters, their *model residual* (measured -
//! FK(calibrated, q)), which is never called "after". Beside it: the tracker's noise floor
//! on one measured pose and the plan's predicted floor (what a measured pose of the
//! calibrated stage should show with this plan: the identification's uncertainty and the
//! tracker's noise together).
//!
//! When the session holds an ISO 9283 test commanded with the calibrated parameters, the
//! verdict judges on it (the core's `iso9283`): the mean of C readings per pose sees below the
//! tracker's floor of one reading, and the spread of the readings is the stage's own
//! repeatability (plus the tracker's), which no re-measurement and no calibration removes.
//!
//! The files: the verdict's terms and floors (`terms`), the suspect poses, points and angles
//! (`suspects`), the judgement (`judge`) and its ISO 9283 branch (`iso`), the words (`wording`).

mod iso;
mod judge;
mod suspects;
mod terms;
mod wording;

pub use iso::ISO_AP_FACTOR;
pub use judge::judge;
pub use suspects::{assist_labels_of, disagreeing_angles, labels_in, orientation_layers};
pub use terms::{
    Accuracy, Action, Evidence, FLOOR_FACTOR, Floor, Limit, NoVerdict, NumberedPose, OUTLIER_DP, OUTLIER_DTHETA,
    VOCABULARY, Verdict, VerdictInput, noise_floor, pose_name,
};
pub use wording::{action_words, outcome_wording, param_names, wording};

#[cfg(test)]
mod tests;
