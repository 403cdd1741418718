//! What the verdict names as suspect: grid poses far off, assistant points, angles that disagree.

use super::terms::{Floor, NumberedPose, OUTLIER_DP, OUTLIER_DTHETA, pose_name};
use crate::identify::reached_prepared;
use crate::measure::labels::ASSIST_LABELS;
use crate::model::kinematics::Prepared;
use crate::model::params::wrap_pi;
use crate::model::{N_CHAINS, PER_CHAIN, ParamKind, Params, param_index};
use crate::session::schema::{ParamTable, Results};

/// The assistant points a parameter is derived from (docs/model.md#assistant-measurements).
pub fn assist_labels_of(j: usize) -> Vec<&'static str> {
    use crate::measure::labels::{GUIDE_LABELS as GUIDES, SLIDER_LABELS as B};
    const C: [&str; 3] = ["C1", "C2", "C3"];
    let (c, k) = (j / PER_CHAIN, ParamKind::ALL[j % PER_CHAIN]);
    let prev = (c + N_CHAINS - 1) % N_CHAINS;
    match k {
        ParamKind::Alpha => GUIDES[c].to_vec(),
        ParamKind::Xa | ParamKind::Ya => [GUIDES[prev], GUIDES[c]].concat(),
        ParamKind::D0 => [B[c], GUIDES[c][0], GUIDES[c][1]].to_vec(),
        ParamKind::L2 => vec![B[c], C[c]],
        ParamKind::L3 => vec!["P", C[c]],
        ParamKind::Beta => in_checklist_order(vec!["P", C[c], "C1", "C2"]),
    }
}

/// Labels in the checklist's order, once each.
pub(super) fn in_checklist_order(mut labels: Vec<&'static str>) -> Vec<&'static str> {
    labels.sort_by_key(|l| ASSIST_LABELS.iter().position(|o| o == l).unwrap_or(ASSIST_LABELS.len()));
    labels.dedup();
    labels
}

/// The assistant-point labels a warning names (whole words only: `P` is a label).
pub fn labels_in(text: &str) -> Vec<&'static str> {
    let words: Vec<&str> = text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).collect();
    ASSIST_LABELS.into_iter().filter(|l| words.contains(l)).collect()
}

/// Identified alpha and beta that differ from the assistant's by more than two combined
/// standard uncertainties (the Identify step's "DIFFER"), as parameter indices.
pub fn disagreeing_angles(identified: &ParamTable, assist: &ParamTable) -> Vec<usize> {
    let (pi, pa) = (identified.params().to_vector(), assist.params().to_vector());
    let sigma = |t: &ParamTable, j: usize| t.sigma[j / PER_CHAIN].values()[j % PER_CHAIN];
    (0..N_CHAINS)
        .flat_map(|c| [ParamKind::Alpha, ParamKind::Beta].map(|k| param_index(c, k)))
        .filter(|&j| match (sigma(identified, j), sigma(assist, j)) {
            (Some(s1), Some(s2)) if s1.is_finite() && s2.is_finite() => {
                wrap_pi(pi[j] - pa[j]).to_degrees().abs() > 2.0 * s1.hypot(s2)
            }
            _ => false,
        })
        .collect()
}

/// Per-pose error in um and arcsec.
pub(super) fn dp_dtheta(e: [f64; 3]) -> (f64, f64) {
    (e[0].hypot(e[1]) * 1e3, e[2].to_degrees() * 3600.0)
}

/// Poses whose error is beyond the outlier limits of `floor`, worst first.
pub(super) fn far_off(errors: &[(String, [f64; 3])], floor: &Floor) -> Vec<String> {
    let mut out: Vec<(f64, String)> = errors
        .iter()
        .filter_map(|(name, e)| {
            let (dp, dth) = dp_dtheta(*e);
            let score = (dp / (OUTLIER_DP * floor.rms_um)).max(dth.abs() / (OUTLIER_DTHETA * floor.rms_arcsec));
            (score > 1.0).then(|| (score, name.clone()))
        })
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.into_iter().map(|(_, n)| n).collect()
}

/// At most this many far-off poses are "a few" (more is not a pose problem).
pub(super) fn few(n: usize) -> usize {
    (n / 10).max(2)
}

/// Distinct orientations of the grid's targets.
pub fn orientation_layers(grid: &[NumberedPose]) -> usize {
    let mut t: Vec<i64> = grid.iter().map(|p| (p.obs.target.theta * 1e6).round() as i64).collect();
    t.sort_unstable();
    t.dedup();
    t.len()
}

/// The grid's model residuals with the identified parameters (measured - FK(p, q)).
pub(super) fn grid_residuals(p: &Params, grid: &[NumberedPose]) -> Vec<(String, [f64; 3])> {
    let k = Prepared::new(p);
    grid.iter()
        .filter_map(|g| {
            let reached = reached_prepared(&k, &g.obs).ok()?;
            Some((pose_name("grid", g), g.obs.measured.minus(&reached)))
        })
        .collect()
}

/// The assistant points to check: those named by the assistant's consistency warnings and
/// those behind identified angles that disagree with the assistant's; sorted, once each.
pub(super) fn assist_suspects(r: &Results) -> Vec<String> {
    let mut labels: Vec<&'static str> = Vec::new();
    if let Some(a) = &r.assist {
        for w in &a.warnings {
            labels.extend(labels_in(w));
        }
        if let Some(id) = &r.identification {
            for j in disagreeing_angles(&id.params, &a.params) {
                labels.extend(assist_labels_of(j));
            }
        }
    }
    in_checklist_order(labels).into_iter().map(str::to_string).collect()
}

/// The platform points the measured poses are fitted to (a bad template is wrong everywhere).
pub(super) fn platform_points() -> Vec<String> {
    ["C1", "C2", "C3", "P"].map(String::from).to_vec()
}
