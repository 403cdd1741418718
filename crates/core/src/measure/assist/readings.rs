//! The readings of each label: grouped, outliers rejected against the label's median, the
//! mean point kept, and the point noise pooled over the repeated readings.

use super::options::AssistOptions;
use super::summary::LabelSummary;
use crate::measure::tracker_csv::TrackerReading;
use crate::measure::world_frame::WorldFrame;

/// Distance between two 3D points (mm).
pub(super) fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Median (the mean of the middle two for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Component-wise mean of 3D points.
fn mean3(v: &[[f64; 3]]) -> [f64; 3] {
    let n = v.len() as f64;
    let mut s = [0.0; 3];
    for p in v {
        for k in 0..3 {
            s[k] += p[k];
        }
    }
    s.map(|x| x / n)
}

/// One label's readings in file order, with outliers marked.
pub(super) struct Group {
    pub(super) label: String,
    pub(super) values: Vec<[f64; 3]>,
    /// File line of each reading, 0 when not known.
    pub(super) lines: Vec<usize>,
    /// Place of each reading among all the readings given (file order).
    pub(super) order: Vec<usize>,
    /// The group of each reading (SpatialAnalyzer's Collection::Group), when the file has them.
    pub(super) groups: Vec<Option<String>>,
    pub(super) kept: Vec<bool>,
}

impl Group {
    fn kept_values(&self) -> Vec<[f64; 3]> {
        self.values.iter().zip(&self.kept).filter(|(_, k)| **k).map(|(v, _)| *v).collect()
    }

    /// Component-wise median of the readings.
    fn median(&self) -> [f64; 3] {
        std::array::from_fn(|k| median(self.values.iter().map(|v| v[k]).collect()))
    }

    /// A W point (builds the world frame, or is named like one).
    pub(super) fn is_world_point(&self) -> bool {
        self.label.starts_with("W_cs")
    }
}

/// The readings of every label and their means.
pub(super) struct Readings {
    /// Labels in first-seen order.
    pub(super) groups: Vec<Group>,
    /// `slot[k]`: group k's place in sorted label order.
    pub(super) slot: Vec<usize>,
    /// Mean of the kept readings by slot (tracker frame).
    pub(super) means: Vec<[f64; 3]>,
}

/// The point noise the propagation uses (um per coordinate) and where it came from.
#[derive(Debug, Clone, Copy)]
pub(super) struct PointNoise {
    pub(super) sd_um: f64,
    pub(super) from_rounds: bool,
}

impl Readings {
    /// Group the readings by label and reject outliers: a reading farther from the
    /// component-wise median than a multiple of the median distance (three readings or more).
    pub(super) fn new(readings: &[TrackerReading], opt: &AssistOptions) -> Readings {
        let mut groups: Vec<Group> = Vec::new();
        for (at, r) in readings.iter().enumerate() {
            let v = [r.point.x_mm, r.point.y_mm, r.point.z_mm];
            match groups.iter_mut().find(|g| g.label == r.point.label) {
                Some(g) => {
                    g.values.push(v);
                    g.lines.push(r.line);
                    g.order.push(at);
                    g.groups.push(r.group.clone());
                }
                None => groups.push(Group {
                    label: r.point.label.clone(),
                    values: vec![v],
                    lines: vec![r.line],
                    order: vec![at],
                    groups: vec![r.group.clone()],
                    kept: vec![],
                }),
            }
        }
        for g in &mut groups {
            g.kept = vec![true; g.values.len()];
            if g.values.len() >= 3 {
                let med = g.median();
                let d: Vec<f64> = g.values.iter().map(|v| dist3(*v, med)).collect();
                let thr = (opt.outlier_factor * median(d.clone())).max(opt.outlier_floor_mm);
                for (k, dk) in d.iter().enumerate() {
                    g.kept[k] = *dk <= thr;
                }
            }
        }
        let mut order: Vec<usize> = (0..groups.len()).collect();
        order.sort_by(|&a, &b| groups[a].label.cmp(&groups[b].label));
        let mut slot = vec![0; groups.len()];
        for (s, &k) in order.iter().enumerate() {
            slot[k] = s;
        }
        let means = order.iter().map(|&k| mean3(&groups[k].kept_values())).collect();
        Readings { groups, slot, means }
    }

    /// Labels by slot (sorted, unique).
    pub(super) fn sorted_labels(&self) -> Vec<String> {
        let mut labels: Vec<String> = self.groups.iter().map(|g| g.label.clone()).collect();
        labels.sort();
        labels
    }

    /// Each label's summary in first-seen order, warnings for outliers, pairs that disagree
    /// and wide spreads, and the point noise pooled over every label's repeated readings.
    pub(super) fn summaries(
        &self,
        world: &WorldFrame,
        opt: &AssistOptions,
        warnings: &mut Vec<String>,
    ) -> (Vec<LabelSummary>, PointNoise) {
        let mut labels = Vec::new();
        let (mut ss, mut dof) = (0.0, 0usize);
        for (gk, g) in self.groups.iter().enumerate() {
            let m = self.means[self.slot[gk]];
            let kept = g.kept_values();
            let spread = (kept.iter().map(|v| dist3(*v, m).powi(2)).sum::<f64>() / kept.len() as f64).sqrt();
            ss += kept.iter().map(|v| dist3(*v, m).powi(2)).sum::<f64>();
            dof += kept.len() - 1;
            let med = g.median();
            let excluded: Vec<(usize, f64)> = (0..g.values.len())
                .filter(|&k| !g.kept[k])
                .map(|k| (if g.lines[k] > 0 { g.lines[k] } else { k + 1 }, dist3(g.values[k], med)))
                .collect();
            for (at, d) in &excluded {
                let where_ =
                    if g.lines.iter().any(|l| *l > 0) { format!("line {at}") } else { format!("reading {at}") };
                warnings.push(format!(
                    "{}: {where_} is {d:.3} mm from the median of its {} readings; excluded as an outlier",
                    g.label,
                    g.values.len()
                ));
            }
            if g.values.len() == 2 && dist3(g.values[0], g.values[1]) > opt.outlier_floor_mm {
                warnings.push(format!(
                    "{}: its two readings are {:.3} mm apart; cannot tell which is wrong (measure it a third time)",
                    g.label,
                    dist3(g.values[0], g.values[1])
                ));
            }
            if spread > opt.spread_tol_mm {
                warnings.push(format!(
                    "{}: kept readings spread {:.3} mm rms (tolerance {:.3} mm)",
                    g.label, spread, opt.spread_tol_mm
                ));
            }
            labels.push(LabelSummary {
                label: g.label.clone(),
                readings: g.values.len(),
                excluded,
                mean_tracker: m,
                world: world.to_world(m),
                spread_mm: spread,
            });
        }
        let noise = if dof >= 3 {
            PointNoise { sd_um: (ss / (3.0 * dof as f64)).sqrt() * 1e3, from_rounds: true }
        } else {
            PointNoise { sd_um: opt.tracker_sd_um, from_rounds: false }
        };
        (labels, noise)
    }
}
