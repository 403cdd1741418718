//! The check that numbers with no unit named are mm, from the distances the set-up was built
//! with (W points, linkages, platform radii).

use super::TrackerReadings;
use super::units::{Unit, UnitSource};
use crate::files::FileError;
use crate::model::Params;
use std::path::Path;

/// Mean reading of a label (mm), if read.
fn mean(file: &TrackerReadings, label: &str) -> Option<[f64; 3]> {
    let pts: Vec<[f64; 3]> = file
        .readings
        .iter()
        .filter(|r| r.point.label == label)
        .map(|r| [r.point.x_mm, r.point.y_mm, r.point.z_mm])
        .collect();
    (!pts.is_empty()).then(|| std::array::from_fn(|k| pts.iter().map(|p| p[k]).sum::<f64>() / pts.len() as f64))
}

/// Pairs of labels whose distance the design fixes: the W points' (`w_axis_mm`), the linkages
/// B_i-C_i (l2) and the platform radii P-C_i (l3).
fn design_distances(w_axis_mm: f64, nominal: &Params) -> Vec<(String, String, f64)> {
    let mut v = vec![
        ("W_cso".to_string(), "W_csx".to_string(), w_axis_mm),
        ("W_cso".to_string(), "W_csy".to_string(), w_axis_mm),
    ];
    for (i, ch) in nominal.chains.iter().enumerate() {
        v.push((format!("B{}", i + 1), format!("C{}", i + 1), ch.l2));
        v.push(("P".to_string(), format!("C{}", i + 1), ch.l3));
    }
    v
}

/// How far apart two scales may be and still be called the same (a factor of 1.15): the
/// candidate units differ by 2.5x at least, and a design distance is off by a few % at most.
const SAME_SCALE: f64 = 0.14;

/// Check that the readings (converted to mm) have the scale of the design: the median ratio
/// of the measured to the design distances (W points, B_i-C_i, P-C_i). A scale that another
/// unit explains is refused, naming that unit and how to declare it; `Ok(Some(text))` says
/// what agreed, `Ok(None)` when no such pair was read or no unit explains the scale (the
/// consistency checks then say what is wrong).
pub fn check_scale(
    file: &TrackerReadings,
    path: &Path,
    w_axis_mm: f64,
    nominal: &Params,
) -> Result<Option<String>, FileError> {
    let mut ratios: Vec<(f64, String, f64, f64)> = Vec::new();
    for (a, b, design) in design_distances(w_axis_mm, nominal) {
        if let (Some(p), Some(q)) = (mean(file, &a), mean(file, &b)) {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            if design > 0.0 && d > 0.0 {
                ratios.push((d / design, format!("{a}-{b}"), d, design));
            }
        }
    }
    if ratios.is_empty() {
        return Ok(None);
    }
    ratios.sort_by(|x, y| x.0.total_cmp(&y.0));
    let ratio = ratios[ratios.len() / 2].0;
    // The verdict is the median's; the W points are cited when they say the same (they build
    // the world frame), else the median pair.
    let (_, pair, d, design) = ratios
        .iter()
        .find(|r| r.1 == "W_cso-W_csx" && (r.0 / ratio).ln().abs() < SAME_SCALE)
        .unwrap_or(&ratios[ratios.len() / 2])
        .clone();
    let current = file.detected.units.unit();
    // The unit that would make the distances those of the design.
    let best = Unit::ALL
        .into_iter()
        .map(|u| (u, (ratio * u.mm() / current.mm()).ln().abs()))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .filter(|(_, err)| *err < SAME_SCALE);
    let raw = d / current.mm();
    match best {
        Some((u, _)) if u == current => Ok(Some(format!(
            "the geometry agrees with {}: {pair} {d:.3} mm (design {design:.3} mm; median of {} design distances)",
            current.name(),
            ratios.len()
        ))),
        Some((u, _)) => {
            let said = match &file.detected.units {
                UnitSource::Unstated => "no unit is named".to_string(),
                s => format!("the file says {s}"),
            };
            Err(FileError::bad(
                path,
                None,
                Some("units"),
                format!(
                    "the numbers look like {}, not {}: {pair} is {raw:.4} apart in the file's numbers where the design has {design:.3} mm \
                     ({:.3} mm if read as {}; the median of {} design distances says the same) and {said}. Name the unit in the header \
                     (`x_{}`, `X [{}]`, or a line `// Units: {}`) so it is converted",
                    u.name(),
                    current.name(),
                    raw * u.mm(),
                    u.name(),
                    ratios.len(),
                    u.suffix(),
                    u.suffix(),
                    u.name()
                ),
            ))
        }
        None => Ok(None),
    }
}
