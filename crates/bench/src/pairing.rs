//! Which stop a tracker reading belongs to (the rule docs/galil.md states, "A reading
//! belongs to one stop").
//!
//! Tracker software measures every stop it sees still (pre-positions too), at once or after
//! its own stability time, one point after the other, and writes each row when it likes.
//! prrcal does not know that timing, so it never pairs by time alone. Each row of P, C1, C2
//! or C3 is attributed to one of the stops it can be a reading of, by where the model puts
//! that point at each stop's read joints (the session's stage in the measured world frame,
//! on the as-built platform):
//!
//! - the candidates are the previous move's target (a late or repeated reading of it), this
//!   move's pre-position and this move's target;
//! - a row is a stop's when it lies within the tolerance of where that stop puts its point
//!   and of no other candidate's; the pre-positions are designed so that every point lies
//!   at least [`PRE_POSITION_SEPARATION_MM`] from the target's (more than twice the
//!   tolerance), so that a reading of the pre-position is never taken for the target's;
//! - a row that fits the previous target and this one (targets closer than twice the
//!   tolerance) is this target's only once a row of this move's own stops came before it in
//!   the file (the tracker writes in the order it measures, so nothing measured at the
//!   previous target follows a row measured at a later stop); else it is refused as
//!   ambiguous;
//! - a row that arrived while the stage still moved toward the target (before the last
//!   status poll that saw an axis in motion) is refused;
//! - an exact repeat of a row read before (the same label and coordinates) is the same
//!   reading written twice, and is skipped;
//! - the capture is the first row of each label attributed to the target; a label that
//!   does not come within the timeout is a named fault of that move.
//!
//! After the first capture the prediction of each point is corrected by the previous
//! capture's residual there (the uncalibrated stage's error varies slowly over the grid), so
//! that the tolerance bounds the tracker's noise and the error's change, not the error.

use super::tracker_file::TrackerFile;
use crate::files::FileError;
use crate::measure::TrackerPoint;
use crate::measure::approach::PRE_POSITION_SEPARATION_MM;
use crate::measure::labels::PLATFORM_LABELS;
use crate::measure::platform_fit::PlatformTemplate;
use crate::measure::tracker_csv::TrackerReading;
use crate::measure::world_frame::WorldFrame;
use crate::model::{Joints, Params, Pose, forward_robust};
use std::time::{Duration, Instant};
use thiserror::Error;

mod evidence;
pub use evidence::{Dropped, Paired, PairingEvidence, StopRole, describe_dropped};

/// The tolerances of the pairing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairingRule {
    /// How long to wait for the target's reading after the move settled.
    pub timeout: Duration,
    pub poll: Duration,
    /// Largest distance (mm, in the world plane) of a reading from where the model puts its
    /// point at a stop: the uncalibrated stage's error (corrected by the last capture's
    /// residual after the first) and the tracker's noise.
    pub tolerance_mm: f64,
}

impl Default for PairingRule {
    fn default() -> Self {
        // A prediction is corrected by the last capture's residual (the first capture's by the
        // error at the assistant pose), so that what remains is two tracker readings' noise
        // (10 um per coordinate each: 4.3 sigma of their difference is 60 um) and the error's
        // change since (fig3's stage, 0.15 mm and 950 arcsec off at its first target: 60 um
        // from the assistant pose); the pre-positions lie 0.22 mm away or more.
        PairingRule { timeout: Duration::from_secs(30), poll: Duration::from_millis(20), tolerance_mm: 0.1 }
    }
}

impl PairingRule {
    /// The tolerance must stay below half the pre-position's separation, or a reading of
    /// the pre-position could fit the target too.
    pub fn check(&self) -> Result<(), String> {
        let most = 0.5 * PRE_POSITION_SEPARATION_MM;
        if !(self.tolerance_mm.is_finite() && self.tolerance_mm > 0.0 && self.tolerance_mm < most) {
            return Err(format!(
                "the pairing tolerance is {} mm; expected more than 0 and less than {most} mm (half the {} mm that \
                 separate a pre-position's points from its target's)",
                self.tolerance_mm, PRE_POSITION_SEPARATION_MM
            ));
        }
        Ok(())
    }
}

/// Why a move has no reading.
#[derive(Debug, Error)]
pub enum PairingError {
    #[error(
        "no world frame: the readings cannot be checked against where each stop puts the platform; measure the W \
         points first (`prrcal import --assist FILE --session S.ron`, or the workbench's step 2)"
    )]
    NoWorldFrame,
    #[error("no reading of {missing} of this stop in {file} within {waited_s:.0} s after the move settled{dropped}")]
    Missing { file: String, missing: String, waited_s: f64, dropped: String },
    #[error("the model cannot place the platform at the joints read ({0})")]
    Model(String),
    #[error(transparent)]
    File(#[from] FileError),
}

impl PairingError {
    /// The move was made but its reading did not come: approaching the target again may
    /// bring it.
    pub fn is_missing(&self) -> bool {
        matches!(self, PairingError::Missing { .. })
    }
}

/// Where the model puts the platform's points: the session's stage in the measured world
/// frame, with the as-built platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointModel {
    pub params: Params,
    pub world: WorldFrame,
    pub template: PlatformTemplate,
    /// The model's error where the assistant points were measured (their mean reading minus
    /// the prediction at the assistant joints, mm per point): the first capture's correction,
    /// before any capture of the run has its own.
    pub home: Option<[[f64; 2]; 4]>,
}

/// World (x, y) of P, C1, C2, C3 (`None` for a point the template lacks).
pub type PlatformXy = [Option<[f64; 2]>; 4];

impl PointModel {
    /// The model of a session's assistant measurement: the world frame of its W points, the
    /// as-built platform of its P, C1..C3, and the error at the assistant joints `q_assist`
    /// (where those were read). `None` without the W points.
    pub fn from_assist(params: Params, points: &[TrackerPoint], q_assist: Option<Joints>) -> Option<PointModel> {
        let mean = |l: &str| {
            let v: Vec<&TrackerPoint> = points.iter().filter(|p| p.label == l).collect();
            (!v.is_empty()).then(|| {
                let n = v.len() as f64;
                [0, 1, 2].map(|k| v.iter().map(|p| [p.x_mm, p.y_mm, p.z_mm][k]).sum::<f64>() / n)
            })
        };
        let world = WorldFrame::from_points(mean("W_cso")?, mean("W_csx")?, mean("W_csy")?).ok()?;
        let xy = PLATFORM_LABELS.map(|l| {
            mean(l).map(|p| {
                let w = world.to_world(p);
                [w[0], w[1]]
            })
        });
        let template = PlatformTemplate::from_world(xy).unwrap_or_else(|_| PlatformTemplate::from_params(&params));
        Some(PointModel { params, world, template, home: None }.with_home(points, q_assist))
    }

    /// This model with its error at the assistant pose, from the mean readings of P, C1..C3
    /// among `points` and the joints `q_assist` they were read at (`None`: not recorded, the
    /// stage parked at home by the nominal IK, as the workbench and the emulator park it).
    pub fn with_home(mut self, points: &[TrackerPoint], q_assist: Option<Joints>) -> PointModel {
        let q_assist = q_assist.or_else(|| crate::model::inverse(&self.params, &crate::model::home()).ok());
        let xy = PLATFORM_LABELS.map(|l| {
            let v: Vec<[f64; 2]> = points.iter().filter(|p| p.label == l).map(|p| self.world_xy(p)).collect();
            let n = v.len() as f64;
            (!v.is_empty()).then(|| [v.iter().map(|p| p[0]).sum::<f64>() / n, v.iter().map(|p| p[1]).sum::<f64>() / n])
        });
        self.home = None;
        if let Some(q) = q_assist
            && let Ok(at) = self.predict(&q, &crate::model::home())
            && xy.iter().zip(&at).all(|(a, b)| a.is_some() && b.is_some())
        {
            self.home = Some(std::array::from_fn(|k| {
                let (a, b) = (xy[k].unwrap_or_default(), at[k].unwrap_or_default());
                [a[0] - b[0], a[1] - b[1]]
            }));
        }
        self
    }

    /// The points at joints `q` (the pose by forward kinematics near `near`).
    pub fn predict(&self, q: &Joints, near: &Pose) -> Result<PlatformXy, PairingError> {
        let pose = forward_robust(&self.params, q, near).map_err(|e| PairingError::Model(e.to_string()))?;
        Ok(self.at_pose(&pose))
    }

    /// The template's points placed at `pose`.
    pub fn at_pose(&self, pose: &Pose) -> PlatformXy {
        let (s, c) = pose.theta.sin_cos();
        self.template.points.map(|t| t.map(|t| [pose.x + c * t[0] - s * t[1], pose.y + s * t[0] + c * t[1]]))
    }

    /// A reading's world (x, y).
    pub fn world_xy(&self, p: &TrackerPoint) -> [f64; 2] {
        let w = self.world.to_world([p.x_mm, p.y_mm, p.z_mm]);
        [w[0], w[1]]
    }
}

/// A stop the stage made for a move: its read joints and where the plan expected it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopMade {
    pub q: Joints,
    pub near: Pose,
}

/// A correction of the predictions: the residual of the last capture, at its joints.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Correction {
    q: Joints,
    residual: [[f64; 2]; 4],
}

/// Joint distance within which the last capture's residual stands for the error here (mm).
const CORRECTION_REACH_MM: f64 = 5.0;

/// The tracker file followed move after move.
#[derive(Debug)]
pub struct Pairer {
    pub file: TrackerFile,
    pub rule: PairingRule,
    pub model: Option<PointModel>,
    /// Rows up to this line were looked at already.
    from_line: usize,
    previous: Option<StopMade>,
    correction: Option<Correction>,
    /// Every platform row seen: label and exact coordinates (a repeat is skipped).
    seen: Vec<(String, [u64; 3])>,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl Pairer {
    pub fn new(file: TrackerFile) -> Pairer {
        Pairer {
            file,
            rule: PairingRule::default(),
            model: None,
            from_line: 0,
            previous: None,
            correction: None,
            seen: Vec::new(),
        }
    }

    /// A step begins: rows already in the file are not this step's.
    pub fn begin(&mut self) -> Result<usize, PairingError> {
        self.from_line = self.file.mark()?;
        self.previous = None;
        Ok(self.from_line)
    }

    /// The lines the file has now.
    pub fn mark(&mut self) -> Result<usize, PairingError> {
        Ok(self.file.mark()?)
    }

    /// The correction that stands at joints `q` (mm in the world plane, per point): the last
    /// capture's residual within its reach, else the model's error at the assistant pose.
    fn correction_at(&self, q: &Joints) -> Option<[[f64; 2]; 4]> {
        self.correction
            .filter(|c| (0..3).all(|k| (c.q.0[k] - q.0[k]).abs() <= CORRECTION_REACH_MM))
            .map(|c| c.residual)
            .or(self.model.and_then(|m| m.home))
    }

    fn predict(&self, model: &PointModel, stop: &StopMade) -> Result<PlatformXy, PairingError> {
        Ok(corrected(model.predict(&stop.q, &stop.near)?, self.correction_at(&stop.q)))
    }

    /// Wait for the reading of `target` (approached through `pre`). `moving_line`: the
    /// file's lines at the last status poll that saw the stage move (rows up to it arrived
    /// while it moved; `None` when not known, as in program mode). `cancelled` is asked
    /// between looks.
    pub fn pair(
        &mut self,
        pre: &StopMade,
        target: &StopMade,
        moving_line: Option<usize>,
        cancelled: &dyn Fn() -> bool,
    ) -> Result<Paired, PairingError> {
        let model = self.model.ok_or(PairingError::NoWorldFrame)?;
        let tol = self.rule.tolerance_mm;
        let previous = self.previous;
        let correction = self.correction_at(&target.q);
        let cands = self.candidates(&model, pre, target)?;
        let start = Instant::now();
        let name = self.file.path().display().to_string();
        let mut g = Gathered {
            cands,
            tol,
            moving_line,
            set: Default::default(),
            dropped: Vec::new(),
            fence: false,
            looked: self.from_line,
        };
        loop {
            self.gather(&model, &mut g)?;
            if g.complete() {
                let got = self.accept(&model, target, g.set, g.looked)?;
                let evidence = PairingEvidence {
                    pre_mm: pre.q.0,
                    previous_mm: previous.map(|p| p.q.0),
                    correction_um: correction.map(|c| c.map(|v| [v[0] * 1e3, v[1] * 1e3])),
                    lines: std::array::from_fn(|k| got[k].1),
                    off_um: std::array::from_fn(|k| got[k].2 * 1e3),
                    other_um: std::array::from_fn(|k| got[k].3 * 1e3),
                    tolerance_um: tol * 1e3,
                    dropped: g.dropped,
                };
                return Ok(Paired { points: got.into_iter().map(|g| g.0).collect(), evidence });
            }
            if start.elapsed() > self.rule.timeout || cancelled() {
                // What came is looked at; the next attempt starts after it.
                self.from_line = g.looked;
                let missing: Vec<&str> = (0..4).filter(|&k| g.set[k].is_none()).map(|k| PLATFORM_LABELS[k]).collect();
                return Err(PairingError::Missing {
                    file: name,
                    missing: missing.join(", "),
                    waited_s: start.elapsed().as_secs_f64(),
                    dropped: describe_dropped(&g.dropped),
                });
            }
            std::thread::sleep(self.rule.poll);
        }
    }

    /// Where each candidate stop puts the platform's points: the previous move's target (if
    /// any), the pre-position, the target.
    fn candidates(&self, model: &PointModel, pre: &StopMade, target: &StopMade) -> Result<Candidates, PairingError> {
        let mut cands: Candidates = Vec::with_capacity(3);
        if let Some(prev) = self.previous {
            cands.push((StopRole::PreviousTarget, self.predict(model, &prev)?));
        }
        cands.push((StopRole::PrePosition, self.predict(model, pre)?));
        cands.push((StopRole::Target, self.predict(model, target)?));
        Ok(cands)
    }

    /// One look at the file: every new platform row attributed (or dropped, with why), until
    /// each point has its target row.
    fn gather(&mut self, model: &PointModel, g: &mut Gathered) -> Result<(), PairingError> {
        for r in self.file.rows_after(g.looked)? {
            g.looked = g.looked.max(r.line);
            let Some(k) = PLATFORM_LABELS.iter().position(|l| *l == r.point.label) else { continue };
            let key = (r.point.label.clone(), [r.point.x_mm, r.point.y_mm, r.point.z_mm].map(f64::to_bits));
            if self.seen.contains(&key) {
                g.dropped.push((r.line, r.point.label.clone(), Dropped::Repeat));
                continue;
            }
            self.seen.push(key);
            let xy = model.world_xy(&r.point);
            g.attribute(k, &r, xy);
            if g.complete() {
                break;
            }
        }
        Ok(())
    }

    /// The capture is made: the next step starts after its last row, and its residual at
    /// the target corrects the next predictions. Returns each point's row, line and
    /// distances.
    fn accept(
        &mut self,
        model: &PointModel,
        target: &StopMade,
        set: [Option<Taken>; 4],
        looked: usize,
    ) -> Result<Vec<Taken>, PairingError> {
        let got: Vec<Taken> = set.into_iter().flatten().collect();
        self.from_line = got.iter().map(|g| g.1).max().unwrap_or(looked);
        let mut residual = [[0.0; 2]; 4];
        for (k, g) in got.iter().enumerate() {
            if let Some(p) = model.predict(&target.q, &target.near)?[k] {
                let xy = model.world_xy(&g.0);
                residual[k] = [xy[0] - p[0], xy[1] - p[1]];
            }
        }
        self.correction = Some(Correction { q: target.q, residual });
        self.previous = Some(*target);
        Ok(got)
    }
}

/// A platform point's row taken for the target: the row, its line, its distance from the
/// target's prediction and from the nearest other stop's (mm).
type Taken = (TrackerPoint, usize, f64, f64);

/// Where each candidate stop puts the platform's points.
type Candidates = Vec<(StopRole, PlatformXy)>;

/// One pairing: the rule it reads the file by, and what it has read so far.
struct Gathered {
    cands: Candidates,
    tol: f64,
    /// The file's lines when the stage was last seen moving.
    moving_line: Option<usize>,
    /// Per platform point (P, C1, C2, C3), its target row.
    set: [Option<Taken>; 4],
    dropped: Vec<(usize, String, Dropped)>,
    /// A row of this move's own stops came: a later row near both the previous target and
    /// this one is this one's.
    fence: bool,
    /// The file's rows up to this line were looked at.
    looked: usize,
}

impl Gathered {
    fn complete(&self) -> bool {
        self.set.iter().all(Option::is_some)
    }

    /// Attribute the row `r` of point `k`, at `xy` in the world plane, to one candidate
    /// stop: taken when it is the target's and arrived after the stage stopped, else
    /// dropped with the reason.
    fn attribute(&mut self, k: usize, r: &TrackerReading, xy: [f64; 2]) {
        let d: Vec<(StopRole, f64)> =
            self.cands.iter().filter_map(|(role, p)| p[k].map(|p| (*role, dist(xy, p)))).collect();
        let within: Vec<StopRole> = d.iter().filter(|(_, v)| *v <= self.tol).map(|(r, _)| *r).collect();
        let role = match within.as_slice() {
            [] => {
                let near = d.iter().map(|(_, v)| *v).fold(f64::INFINITY, f64::min);
                self.dropped.push((r.line, r.point.label.clone(), Dropped::Far(near)));
                return;
            }
            [one] => *one,
            [StopRole::PreviousTarget, StopRole::Target] if self.fence => StopRole::Target,
            _ => {
                self.dropped.push((r.line, r.point.label.clone(), Dropped::Ambiguous));
                return;
            }
        };
        if role != StopRole::PreviousTarget {
            self.fence = true;
        }
        if role != StopRole::Target {
            self.dropped.push((r.line, r.point.label.clone(), Dropped::OtherStop(role)));
            return;
        }
        if self.moving_line.is_some_and(|m| r.line <= m) {
            self.dropped.push((r.line, r.point.label.clone(), Dropped::WhileMoving));
            return;
        }
        if self.set[k].is_some() {
            self.dropped.push((r.line, r.point.label.clone(), Dropped::Surplus));
            return;
        }
        let off = d.iter().find(|(r, _)| *r == StopRole::Target).map_or(0.0, |x| x.1);
        let other = d.iter().filter(|(r, _)| *r != StopRole::Target).map(|x| x.1).fold(1e6, f64::min);
        self.set[k] = Some((r.point.clone(), r.line, off, other));
    }
}

/// `p` with `correction` (mm) added to every point.
fn corrected(mut p: PlatformXy, correction: Option<[[f64; 2]; 4]>) -> PlatformXy {
    if let Some(c) = correction {
        for (k, v) in p.iter_mut().enumerate() {
            if let Some(v) = v {
                v[0] += c[k][0];
                v[1] += c[k][1];
            }
        }
    }
    p
}

/// One paired capture as a session stores it.
#[derive(Debug, Clone, Copy)]
pub struct StoredPairing<'a> {
    pub target: Pose,
    pub q: Joints,
    pub points: &'a [TrackerPoint],
    pub evidence: &'a PairingEvidence,
}

/// What the pairing of stored captures shows, recomputed from their joints and points alone.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PairingCheck {
    pub captures: usize,
    /// The largest distance of a point from where its own stop puts it (um).
    pub worst_off_um: f64,
    /// The least distance of a point from where any other candidate stop puts it (um).
    pub least_other_um: f64,
    /// Captures whose points do not show them their stop's, in words.
    pub problems: Vec<String>,
}

/// Recompute, with `model` and each capture's stored joints (the target's, the
/// pre-position's, the previous target's) and correction, where every candidate stop puts
/// each point, and check that each point lies within the stored tolerance of its own stop and
/// farther than it from every other: the capture's reading is its stop's, provably from the
/// session file. `what` names the captures in the problems (`grid move 3`).
pub fn verify(model: &PointModel, captures: &[(String, StoredPairing)]) -> PairingCheck {
    let mut out = PairingCheck { least_other_um: f64::INFINITY, ..PairingCheck::default() };
    for (what, c) in captures {
        let e = c.evidence;
        let tol = e.tolerance_um * 1e-3;
        let corr = e.correction_um.map(|v| v.map(|p| [p[0] * 1e-3, p[1] * 1e-3]));
        let at = |q: [f64; 3]| model.predict(&Joints(q), &c.target).map(|p| corrected(p, corr));
        let (Ok(own), Ok(pre)) = (at(c.q.0), at(e.pre_mm)) else {
            out.problems.push(format!("{what}: the model cannot place the platform at its joints"));
            continue;
        };
        let previous = e.previous_mm.and_then(|q| at(q).ok());
        out.captures += 1;
        for (k, label) in PLATFORM_LABELS.iter().enumerate() {
            let Some(p) = c.points.iter().find(|p| p.label == *label) else {
                out.problems.push(format!("{what}: no reading of {label}"));
                continue;
            };
            let xy = model.world_xy(p);
            let Some(own_k) = own[k] else { continue };
            let off = dist(xy, own_k);
            // A previous target closer than twice the tolerance was told apart by the file's
            // order, not by where it puts the point (the module's rule): not a rival here.
            let prev_k = previous.and_then(|p| p[k]).filter(|o| dist(*o, own_k) >= 2.0 * tol);
            let other = [pre[k], prev_k].into_iter().flatten().map(|o| dist(xy, o)).fold(f64::INFINITY, f64::min);
            out.worst_off_um = out.worst_off_um.max(off * 1e3);
            out.least_other_um = out.least_other_um.min(other * 1e3);
            if off > tol {
                out.problems.push(format!(
                    "{what}: {label} lies {:.1} um from where its stop puts it, beyond the tolerance {:.0} um",
                    off * 1e3,
                    e.tolerance_um
                ));
            }
            if other <= tol {
                out.problems.push(format!(
                    "{what}: {label} lies within {:.1} um of another stop's point (tolerance {:.0} um): not provably \
                     this stop's",
                    other * 1e3,
                    e.tolerance_um
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
