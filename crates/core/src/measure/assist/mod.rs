//! Assistant measurements (paper Tables 3-5, docs/model.md#assistant-measurements): from tracker
//! points to alpha, A_i, l2, l3, beta and d0 per chain, with uncertainty and consistency checks.

mod checks;
mod error;
mod geometry;
mod guides;
mod missing;
mod options;
mod propagate;
mod readings;
mod rounds;
mod summary;

pub use checks::GROSS_SIGMAS;
pub use error::AssistError;
pub use guides::GUIDES;
pub use options::AssistOptions;
pub use summary::{AssistReport, Derived, DerivedChain, LabelSummary, MissingLabel, PER_DERIVED};

use super::tracker_csv::{TrackerReading, TrackerReadings};
use super::{AssistParams, TrackerPoint};
use crate::model::{Joints, N_CHAINS, ParamKind, ParamVector, param_index};
use checks::{PlaneStats, checks};
use geometry::{Layout, derive, frame, world_xy};
use propagate::{correlation_of, propagate, world_frame_note};
use readings::Readings;

/// The input: readings (with file lines when known) and joint readings at the assistant
/// pose (one row per round; averaged).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AssistInput {
    pub readings: Vec<TrackerReading>,
    pub joints: Vec<Joints>,
}

impl AssistInput {
    pub fn from_file(f: &TrackerReadings, joints: Vec<Joints>) -> AssistInput {
        AssistInput { readings: f.readings.clone(), joints }
    }

    /// Points without line numbers (a simulated bench).
    pub fn from_points(points: &[TrackerPoint], joints: Vec<Joints>) -> AssistInput {
        AssistInput {
            readings: points.iter().map(|p| TrackerReading { point: p.clone(), line: 0, group: None }).collect(),
            joints,
        }
    }
}

/// The note's words when no joints were read at the assistant pose (the command line then
/// names its flag; the workbench says what does it there).
pub const NO_JOINTS: &str = "no joint readings at the assistant pose: d0 not derived";

/// Derive the assistant parameters from tracker readings.
pub fn assist(input: &AssistInput, opt: &AssistOptions) -> Result<AssistReport, AssistError> {
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    let readings = Readings::new(&input.readings, opt);
    let layout = Layout::new(readings.sorted_labels());
    let joints = mean_joints(&input.joints);
    if joints.is_none() {
        notes.push(format!("{NO_JOINTS} (give --joints)"));
    }
    let (world, world_from_w_points) = frame(&layout, &readings.means)?;
    let xy = world_xy(&world, &readings.means);
    let (derived, guides) = derive(&layout, &xy, joints, &opt.nominal);
    let missing = missing::missing_labels(&layout, &derived);
    if !world_from_w_points {
        notes.push("no W points (W_cso, W_csx, W_csy): the points are taken as already in the world frame".to_string());
    }

    let (labels, noise) = readings.summaries(&world, opt, &mut warnings);
    if !noise.from_rounds {
        notes.push(format!(
            "too few repeated readings to estimate the point noise: {} um per coordinate assumed",
            opt.tracker_sd_um
        ));
    }
    let propagated = propagate(&readings, &layout, &derived, joints, &opt.nominal, noise.sd_um);
    if world_from_w_points {
        notes.extend(world_frame_note(&propagated, opt.w_axis_mm));
    }
    let (per_round, sigma_rounds) = rounds::per_round(&readings, &layout, &world, joints, &opt.nominal, &mut notes);
    let findings = checks(&layout, &readings.means, &xy, &derived, &guides, &labels, opt, noise.sd_um * 1e-3);
    let failures: Vec<String> = findings.iter().filter(|f| f.gross).map(|f| f.text.clone()).collect();
    warnings.extend(findings.into_iter().map(|f| f.text));
    let plane = PlaneStats::of(&labels);
    if !world_from_w_points && plane.max_mm > opt.plane_tol_mm {
        // A 3-D export in the tracker's own frame: every derived length and angle would be
        // of the points' projection on a plane they are not in.
        return Err(AssistError::NoWorldFrame {
            rms_mm: plane.rms_mm,
            max_mm: plane.max_mm,
            label: plane.max_label.clone(),
        });
    }

    let mut report = AssistReport {
        assist: AssistParams::independent(opt.nominal, ParamVector::from_element(f64::INFINITY)),
        derived,
        sigma_propagated: propagated.sigma_points,
        sigma_world_frame: propagated.sigma_world_frame,
        sigma_rounds,
        per_round,
        point_sd_um: noise.sd_um,
        point_sd_from_rounds: noise.from_rounds,
        labels,
        world,
        world_from_w_points,
        z_rms_mm: plane.rms_mm,
        z_max_mm: plane.max_mm,
        z_max_label: plane.max_label,
        warnings,
        failures,
        notes,
        missing,
    };
    let mut params = opt.nominal;
    let mut sigma = ParamVector::from_element(f64::INFINITY);
    for i in 0..N_CHAINS {
        for kind in ParamKind::ALL {
            if let Some(v) = derived.chains[i].param(kind) {
                *params.chains[i].get_mut(kind) = v;
                sigma[param_index(i, kind)] = report.combined(i * PER_DERIVED + kind.offset());
            }
        }
    }
    report.assist = AssistParams { params, sigma, correlation: correlation_of(&propagated.covariance, &sigma) };
    let disagreements = report.rounds_disagreements();
    report.notes.extend(disagreements);
    Ok(report)
}

/// The mean of the joint readings at the assistant pose; `None` without any.
fn mean_joints(joints: &[Joints]) -> Option<Joints> {
    if joints.is_empty() {
        return None;
    }
    let n = joints.len() as f64;
    Some(Joints(std::array::from_fn(|k| joints.iter().map(|q| q.0[k]).sum::<f64>() / n)))
}

/// A paper table as assistant input (tests).
#[cfg(test)]
fn paper_fixture(name: &str) -> AssistInput {
    let p = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("fixtures/paper").join(name);
    AssistInput::from_file(&super::tracker_csv::read_tracker_csv(&p).unwrap(), vec![])
}
