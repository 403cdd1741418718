//! Replay: every derived result recomputed from the raw captures, and the check of a
//! session's stored results against the recomputed ones at stated tolerances.
//!
//! The raw captures are the source of truth. Measured poses given as platform points are
//! fitted to the as-built platform template (P, C1..C3 of the assistant points) in the world
//! frame of the W points (docs/model.md#measured-poses), exactly as the simulated bench does.

use super::schema::{IsoCapture, Measured, PoseCapture, Results, Session};
use crate::files::FileError;
use crate::identify::pose_problem;
use crate::iso9283::IsoReading;
use crate::measure::labels::{mean_point, platform_xy};
use crate::measure::platform_fit::{FitError, PlatformTemplate};
use crate::measure::world_frame::{FrameError, WorldFrame};
use crate::measure::{GridObservation, TrackerPoint};
use crate::model::kinematics::Prepared;
use crate::model::{Joints, Params, Pose};
use std::path::Path;
use thiserror::Error;

/// Why a session cannot be replayed. Each names the capture or field at fault.
#[derive(Debug, Error)]
pub enum ReplayError {
    #[error("stage: {0}")]
    Stage(#[from] FileError),
    #[error("world frame from the W points: {0}")]
    Frame(#[from] FrameError),
    #[error("platform template from the assistant points P, C1, C2 (C3): {0}")]
    Template(FitError),
    #[error("{what}")]
    Derive { what: String },
}

/// The raw captures turned into what the derivations take.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    pub nominal: Params,
    /// Every assistant reading, in capture order (tracker frame).
    pub assist_points: Vec<TrackerPoint>,
    /// Joint readings at the assistant pose, by round.
    pub assist_joints: Vec<Joints>,
    /// World frame of the W points (identity when none were captured: the points are then
    /// taken as already in the world frame).
    pub world: WorldFrame,
    pub world_from_w_points: bool,
    /// The as-built platform (when P, C1, C2 were captured).
    pub template: Option<PlatformTemplate>,
    pub grid: Vec<GridObservation>,
    pub validation: Vec<GridObservation>,
    /// The ISO 9283 test's stops (pose 0-based).
    pub iso: Vec<IsoReading>,
    /// The ISO test's plan as captured: poses and cycles (`None` without ISO captures).
    pub iso_plan: Option<(usize, usize)>,
    /// Captures whose pose cannot be had (too few platform points, no template), each
    /// naming the capture and why. They stay in the session; the derivations go without them.
    pub skipped: Vec<SkippedCapture>,
}

/// A capture the derivations go without: which list, where in it, its sequence number, why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedCapture {
    /// "grid", "validation" or "iso9283".
    pub list: &'static str,
    pub index: usize,
    pub seq: u64,
    pub why: String,
}

impl std::fmt::Display for SkippedCapture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "captures.{}[{}] (seq {}): {}", self.list, self.index, self.seq, self.why)
    }
}

/// Build the observations from a session's live captures.
pub fn observations(s: &Session) -> Result<Observations, ReplayError> {
    let nominal = s.stage.params(Path::new("stage"))?;
    let c = &s.captures;
    let assist_points: Vec<TrackerPoint> = c.assist_points.iter().map(|a| a.point.clone()).collect();
    let mut joints: Vec<(u32, Joints)> = c.assist_joints.iter().map(|a| (a.round, Joints(a.q_mm))).collect();
    joints.sort_by_key(|(r, _)| *r);
    let w = crate::measure::labels::WORLD_LABELS.map(|l| mean_point(&assist_points, l));
    let (world, world_from_w_points) = match w {
        [Some(o), Some(x), Some(y)] => (WorldFrame::from_points(o, x, y)?, true),
        _ => (WorldFrame::identity(), false),
    };
    let xy = platform_xy(&assist_points, &world);
    let template = if xy[0].is_some() && xy[1].is_some() && xy[2].is_some() {
        Some(PlatformTemplate::from_world(xy).map_err(ReplayError::Template)?)
    } else {
        None
    };
    let mut skipped = Vec::new();
    let frames = Frames { world, template, nominal, stage: Prepared::new(&nominal) };
    let grid = frames.poses("grid", &c.grid, &mut skipped);
    let validation = frames.poses("validation", &c.validation, &mut skipped);
    let iso = frames.iso_readings(&c.iso9283, &mut skipped);
    let iso_plan = (!c.iso9283.is_empty()).then(|| {
        let mut p: Vec<u32> = c.iso9283.iter().map(|m| m.pose).collect();
        p.sort_unstable();
        p.dedup();
        (p.len(), c.iso9283.iter().map(|m| m.cycle as usize).max().unwrap_or(0))
    });
    let Frames { world, template, .. } = frames;
    Ok(Observations {
        nominal,
        assist_points,
        assist_joints: joints.into_iter().map(|(_, q)| q).collect(),
        world,
        world_from_w_points,
        template,
        grid,
        validation,
        iso,
        iso_plan,
        skipped,
    })
}

/// What a capture's measured pose is found in: the world frame of the W points, the
/// platform's template of the assistant points, the nominal stage the targets are checked on.
struct Frames {
    world: WorldFrame,
    template: Option<PlatformTemplate>,
    nominal: Params,
    stage: Prepared,
}

impl Frames {
    /// A capture's measured pose, or why it has none.
    fn fit(&self, m: &Measured, target: &Pose) -> Result<Pose, String> {
        match m {
            Measured::Pose(p) => Ok((*p).into()),
            Measured::Points(pts) => match &self.template {
                None => Err("measured as platform points, which need the assistant points P, C1 and C2 \
                             (not captured)"
                    .to_string()),
                Some(tpl) => tpl.fit_near(platform_xy(pts, &self.world), target.theta).map_err(|e| e.to_string()),
            },
            Measured::Pending => Err("no tracker reading yet (the move's joints were read at the bench, no reading \
                                      paired with it)"
                .to_string()),
        }
    }

    /// The grid or validation moves as observations; the ones that cannot be used named in
    /// `skipped`.
    fn poses(
        &self,
        list: &'static str,
        caps: &[PoseCapture],
        skipped: &mut Vec<SkippedCapture>,
    ) -> Vec<GridObservation> {
        let mut out = Vec::with_capacity(caps.len());
        for (i, m) in caps.iter().enumerate() {
            let target: Pose = m.target.into();
            // A move the nominal stage cannot make as recorded (a target out of its reach, as a
            // theta of 600 deg is; joints its forward kinematics cannot follow) is left out and
            // named, as a move without a pose is: never a refusal of the whole session.
            let usable = self.fit(&m.measured, &target).and_then(|measured| {
                let o = GridObservation { target, q: Joints(m.q_mm), measured };
                match pose_problem(&self.stage, &o).or_else(|| {
                    crate::model::inverse(&self.nominal, &target)
                        .err()
                        .map(|e| format!("the target is out of the nominal stage's reach: {e}"))
                }) {
                    Some(why) => Err(why),
                    None => Ok(o),
                }
            });
            match usable {
                Ok(o) => out.push(o),
                Err(why) => skipped.push(SkippedCapture { list, index: i, seq: m.seq, why: why.to_string() }),
            }
        }
        out
    }

    /// The ISO 9283 stops as readings; the ones that cannot be used named in `skipped`.
    fn iso_readings(&self, caps: &[IsoCapture], skipped: &mut Vec<SkippedCapture>) -> Vec<IsoReading> {
        let mut iso = Vec::with_capacity(caps.len());
        for (i, m) in caps.iter().enumerate() {
            let target: Pose = m.target.into();
            if m.pose == 0 || m.cycle == 0 {
                let why = "pose and cycle are 1-based; found 0".to_string();
                skipped.push(SkippedCapture { list: "iso9283", index: i, seq: m.seq, why });
                continue;
            }
            match self.fit(&m.measured, &target) {
                Ok(measured) => iso.push(IsoReading {
                    pose: m.pose as usize - 1,
                    approach: m.approach,
                    obs: GridObservation { target, q: Joints(m.q_mm), measured },
                    tracker_readings: readings_per_point(&m.measured),
                }),
                Err(why) => {
                    skipped.push(SkippedCapture { list: "iso9283", index: i, seq: m.seq, why: why.to_string() })
                }
            }
        }
        iso
    }
}

/// How many tracker readings of each platform point a measured pose is fitted from (the
/// fewest over the points read; 1 for a pose the tracker software fitted).
pub fn readings_per_point(m: &Measured) -> usize {
    match m {
        Measured::Pose(_) => 1,
        Measured::Points(pts) => crate::measure::labels::PLATFORM_LABELS
            .iter()
            .map(|l| pts.iter().filter(|p| p.label == *l).count())
            .filter(|&n| n > 0)
            .min()
            .unwrap_or(1),
        Measured::Pending => 0,
    }
}

/// One difference between stored and recomputed results.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// Field path, e.g. `identification.params.chains[0].alpha_deg`.
    pub field: String,
    pub stored: String,
    pub recomputed: String,
    /// The tolerance that was exceeded (numbers only).
    pub tolerance: Option<f64>,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: stored {}, recomputed {}", self.field, self.stored, self.recomputed)?;
        if let Some(t) = self.tolerance {
            write!(f, " (tolerance {t:e})")?;
        }
        Ok(())
    }
}

/// Relative tolerance on every number (on top of the absolute one of its unit).
pub const REL_TOL: f64 = 1e-9;

/// Absolute tolerance of a number by the unit its field name ends with: 1e-9 mm and deg
/// (parameters), 1e-6 um and arcsec (statistics); 0 for unitless numbers (counts,
/// singular values, condition), which then compare at [`REL_TOL`].
pub fn abs_tolerance(field: &str) -> f64 {
    let last = field.rsplit('.').next().unwrap_or(field);
    let last = last.split('[').next().unwrap_or(last);
    if last.ends_with("_mm") || last.ends_with("_deg") {
        1e-9
    } else if last.ends_with("_um") || last.ends_with("_arcsec") {
        1e-6
    } else {
        0.0
    }
}

fn results_value(r: &Results) -> ron::Value {
    // Our own types always serialise, and RON reads back what it wrote.
    let text = ron::ser::to_string(r).expect("results serialise");
    ron::from_str(&text).expect("results read back")
}

/// Every difference between stored and recomputed results beyond the tolerances.
pub fn compare(stored: &Results, recomputed: &Results) -> Vec<Difference> {
    let mut out = Vec::new();
    walk("", &results_value(stored), &results_value(recomputed), &mut out);
    out
}

/// Every difference between two values of one serialisable type (a check's stored and
/// recomputed answers), at the same tolerances.
pub fn compare_serialized<T: serde::Serialize>(stored: &T, recomputed: &T) -> Vec<Difference> {
    let value = |t: &T| -> ron::Value {
        let text = ron::ser::to_string(t).expect("our own types serialise");
        ron::from_str(&text).expect("RON reads back what it wrote")
    };
    let mut out = Vec::new();
    walk("", &value(stored), &value(recomputed), &mut out);
    out
}

fn show(v: &ron::Value) -> String {
    ron::ser::to_string(v).unwrap_or_else(|_| format!("{v:?}"))
}

fn walk(path: &str, a: &ron::Value, b: &ron::Value, out: &mut Vec<Difference>) {
    use ron::Value as V;
    let join = |k: &str| if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
    match (a, b) {
        (V::Map(ma), V::Map(mb)) => {
            let keys = |m: &ron::Map| -> Vec<String> {
                m.keys().map(|k| if let V::String(s) = k { s.clone() } else { show(k) }).collect()
            };
            let (ka, kb) = (keys(ma), keys(mb));
            for (k, va) in ka.iter().zip(ma.values()) {
                match kb.iter().position(|x| x == k) {
                    Some(j) => walk(&join(k), va, mb.values().nth(j).unwrap_or(&V::Unit), out),
                    None => out.push(Difference {
                        field: join(k),
                        stored: show(va),
                        recomputed: "(absent)".into(),
                        tolerance: None,
                    }),
                }
            }
            for (k, vb) in kb.iter().zip(mb.values()) {
                if !ka.contains(k) {
                    out.push(Difference {
                        field: join(k),
                        stored: "(absent)".into(),
                        recomputed: show(vb),
                        tolerance: None,
                    });
                }
            }
        }
        (V::Seq(sa), V::Seq(sb)) if sa.len() == sb.len() => {
            for (i, (x, y)) in sa.iter().zip(sb).enumerate() {
                walk(&format!("{path}[{i}]"), x, y, out);
            }
        }
        (V::Option(Some(x)), V::Option(Some(y))) => walk(path, x, y, out),
        (V::Number(x @ (ron::Number::F32(_) | ron::Number::F64(_))), V::Number(y))
        | (V::Number(x), V::Number(y @ (ron::Number::F32(_) | ron::Number::F64(_)))) => {
            let (x, y) = (x.into_f64(), y.into_f64());
            let tol = abs_tolerance(path) + REL_TOL * x.abs().max(y.abs());
            let same = x == y || (x.is_nan() && y.is_nan()) || (x - y).abs() <= tol;
            if !same {
                out.push(Difference {
                    field: path.into(),
                    stored: format!("{x:?}"),
                    recomputed: format!("{y:?}"),
                    tolerance: Some(tol),
                });
            }
        }
        _ if a == b => {}
        _ => out.push(Difference { field: path.into(), stored: show(a), recomputed: show(b), tolerance: None }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::{ErrorSummary, ValidationSummary};

    #[test]
    fn compare_lists_each_difference_beyond_tolerance() {
        let stats = |rms: f64| ErrorSummary {
            moves: 10,
            mean_dx_um: 0.0,
            mean_dy_um: 0.0,
            rms_dx_um: rms,
            rms_dy_um: 1.0,
            rms_dp_um: 2.0,
            max_dp_um: 3.0,
            rms_dtheta_arcsec: 4.0,
            max_dtheta_arcsec: 5.0,
        };
        let a = Results {
            validation: Some(ValidationSummary {
                moves: 10,
                commanded_with: "calibrated".into(),
                before: stats(30.0),
                measured_after: Some(stats(2.0)),
                model_residual: stats(1.5),
                predicted_dp_rms_um: Some(1.4),
                predicted_dtheta_rms_arcsec: Some(9.0),
                skipped: vec![],
            }),
            ..Results::default()
        };
        assert!(compare(&a, &a.clone()).is_empty());
        let mut b = a.clone();
        b.validation.as_mut().unwrap().model_residual.rms_dx_um = 1.5 + 1e-8; // within 1e-6 um
        assert!(compare(&a, &b).is_empty());
        b.validation.as_mut().unwrap().model_residual.rms_dx_um = 1.6;
        b.validation.as_mut().unwrap().moves = 11;
        let d = compare(&a, &b);
        assert_eq!(d.len(), 2, "{d:?}");
        let fields: Vec<&str> = d.iter().map(|x| x.field.as_str()).collect();
        assert!(
            fields.contains(&"validation.moves") && fields.contains(&"validation.model_residual.rms_dx_um"),
            "{fields:?}"
        );
        let rms = d.iter().find(|x| x.field.ends_with("rms_dx_um")).unwrap();
        assert!(rms.to_string().contains("stored 1.5, recomputed 1.6"), "{rms}");
        let d = compare(&a, &Results::default());
        assert_eq!(d.len(), 1);
        assert!(d[0].recomputed == "None", "{d:?}");
    }

    #[test]
    fn tolerances_follow_units() {
        assert_eq!(abs_tolerance("identification.params.chains[0].alpha_deg"), 1e-9);
        assert_eq!(abs_tolerance("validation.model_residual.rms_dp_um"), 1e-6);
        assert_eq!(abs_tolerance("identifiability.singular_values[3]"), 0.0);
    }
}
