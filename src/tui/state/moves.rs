//! Steps 5 and 7's state: targets to move to, measure and record (grid moves, validation).

use super::capture::Stamp;
use super::form::{Field, Form};
use super::views::{HeatMap, IsoPicture, ValidateView};
use prrcal::iso9283::Cloud;
use prrcal::measure::approach::Approach;
use prrcal::measure::iso9283::IsoPlan;
use prrcal::measure::{GridObservation, TrackerPoint};
use prrcal::model::{Joints, Pose};

/// One target of a move step.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveTarget {
    pub target: Pose,
    /// The joints commanded.
    pub q: Joints,
    pub obs: Option<GridObservation>,
    pub skipped: bool,
    /// The error in display units (computed when the pose is recorded).
    pub err: Option<DeviationUm>,
    /// The raw platform points measured there (tracker frame), or empty for a typed pose.
    pub points: Vec<TrackerPoint>,
    /// Why the last attempt failed, if it did.
    pub failed: Option<String>,
    pub stamp: Stamp,
    /// The side every joint approaches from (grid and validation: from below).
    pub approach: Approach,
    /// An ISO 9283 stop: its test pose and cycle (0-based).
    pub iso: Option<(usize, usize)>,
    /// What proves the points are this stop's, when they were paired from a tracker file.
    pub pairing: Option<Box<prrcal::bench::PairingEvidence>>,
    /// What a tracker measuring on request (emScon) said of each point.
    pub stats: Vec<prrcal::bench::emscon::PointStats>,
    /// The identifier of the parameter set the joints were commanded with (validation).
    pub commanded_with: Option<String>,
}

impl MoveTarget {
    /// A target not measured yet, commanded with joints `q`.
    pub fn new(target: Pose, q: Joints) -> MoveTarget {
        MoveTarget {
            target,
            q,
            obs: None,
            err: None,
            skipped: false,
            points: Vec::new(),
            failed: None,
            stamp: Stamp::default(),
            approach: Approach::FromBelow,
            iso: None,
            pairing: None,
            stats: Vec::new(),
            commanded_with: None,
        }
    }

    /// Forget the measurement (undo, redo): the target is outstanding again.
    pub fn clear_measurement(&mut self) {
        self.stamp = Stamp::default();
        self.obs = None;
        self.err = None;
        self.points.clear();
        self.pairing = None;
    }
}

/// A pose deviation (measured minus target) in the units people read: um and arcsec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationUm {
    pub dx_um: f64,
    pub dy_um: f64,
    pub dtheta_arcsec: f64,
    pub dp_um: f64,
}

impl DeviationUm {
    pub fn of(o: &GridObservation) -> DeviationUm {
        let e = o.error();
        DeviationUm {
            dx_um: e[0] * 1e3,
            dy_um: e[1] * 1e3,
            dtheta_arcsec: e[2].to_degrees() * 3600.0,
            dp_um: e[0].hypot(e[1]) * 1e3,
        }
    }
}

/// Steps 5 and 7: move to each target, measure, record.
#[derive(Debug, Clone, Default)]
pub struct MoveStep {
    pub targets: Vec<MoveTarget>,
    pub order: Vec<usize>,
    /// The current target (the next one to measure, or the selected one).
    pub cursor: usize,
    /// Manual entry of the measured pose.
    pub manual: Option<Form>,
    /// |dp| over the grid, refreshed after each capture.
    pub map: Option<HeatMap>,
    /// The parameter set the joints were commanded with (label for the screen).
    pub commanded_with: String,
    /// The parameters themselves (validation: the identification's chosen set).
    pub commanded_params: Option<prrcal::model::Params>,
}

impl MoveStep {
    /// The commanded (pose, joints) in visiting order, none measured yet; with manual entry
    /// when the operator types each pose.
    pub fn commanded(commands: &[(Pose, Joints)], commanded_with: &str, manual_entry: bool) -> MoveStep {
        MoveStep {
            targets: commands.iter().map(|&(target, q)| MoveTarget::new(target, q)).collect(),
            commanded_with: commanded_with.to_string(),
            manual: manual_entry.then(manual_pose_form),
            ..MoveStep::default()
        }
    }

    pub fn measured(&self) -> usize {
        self.order.len()
    }

    pub fn skipped(&self) -> usize {
        self.targets.iter().filter(|t| t.skipped).count()
    }

    /// Targets still to measure (not measured, not skipped), in plan order.
    pub fn outstanding(&self) -> Vec<usize> {
        (0..self.targets.len()).filter(|&i| self.targets[i].obs.is_none() && !self.targets[i].skipped).collect()
    }

    pub fn complete(&self) -> bool {
        !self.targets.is_empty() && self.outstanding().is_empty() && self.measured() > 0
    }

    /// Share of the targets measured or skipped, 0..1.
    pub fn progress(&self) -> f64 {
        if self.targets.is_empty() {
            0.0
        } else {
            ((self.measured() + self.skipped()) as f64 / self.targets.len() as f64).clamp(0.0, 1.0)
        }
    }

    pub fn observations(&self) -> Vec<GridObservation> {
        self.order.iter().filter_map(|&i| self.targets[i].obs).collect()
    }

    pub fn is_editing(&self) -> bool {
        self.manual.as_ref().is_some_and(Form::is_editing)
    }
}

/// Manual entry of a measured pose: x, y (mm) and theta (deg).
fn manual_pose_form() -> Form {
    Form::new(vec![
        Field::number("x", 0.0, "mm", -100.0, 100.0),
        Field::number("y", 0.0, "mm", -100.0, 100.0),
        Field::number("theta", 60.0, "deg", -360.0, 360.0),
    ])
}

/// Step 7's results (the captures are in `App::validate` and `App::iso`).
#[derive(Debug, Clone, Default)]
pub struct ValidateResults {
    pub view: Option<ValidateView>,
    /// The ISO 9283 test's plan (its poses and cycles; kept once a stop is measured).
    pub iso_plan: IsoPlan,
    /// Each ISO pose's readings around its command (the report's picture) and as drawn on screen.
    pub iso_clouds: Vec<Cloud>,
    pub iso_picture: Option<IsoPicture>,
}
