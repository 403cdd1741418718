//! Repeated rounds: the derivation of each round on its own (the k-th reading of every
//! label) and the standard error of the mean over rounds.

use super::derive::{Layout, derive, world_xy};
use super::readings::Readings;
use super::report::{Derived, N_DERIVED};
use crate::measure::world_frame::WorldFrame;
use crate::model::{Joints, Params};

/// Each round's derivation and the standard error of the mean of each flat value over them;
/// `None` when the labels were measured different numbers of times (said in `notes`).
pub(super) fn per_round(
    readings: &Readings,
    layout: &Layout,
    world: &WorldFrame,
    joints: Option<Joints>,
    nominal: &Params,
    notes: &mut Vec<String>,
) -> (Vec<Derived>, Option<Vec<f64>>) {
    let groups = &readings.groups;
    let n_rounds = groups.iter().map(|g| g.values.len()).max().unwrap_or(0);
    if n_rounds < 2 {
        return (Vec::new(), None);
    }
    if !groups.iter().all(|g| g.values.len() == n_rounds) {
        notes.push("labels were measured different numbers of times: no per-round derivation".to_string());
        return (Vec::new(), None);
    }
    let mut points = readings.means.clone();
    let rounds: Vec<Derived> = (0..n_rounds)
        .map(|r| {
            for (gk, g) in groups.iter().enumerate() {
                // Every round in the one world frame of the mean W points (an excluded
                // reading is replaced by its label's mean).
                let own = g.kept[r] && !g.is_world_point();
                points[readings.slot[gk]] = if own { g.values[r] } else { readings.means[readings.slot[gk]] };
            }
            derive(layout, &world_xy(world, &points), joints, nominal).0
        })
        .collect();
    let nr = rounds.len() as f64;
    let flats: Vec<[Option<f64>; N_DERIVED]> = rounds.iter().map(Derived::flat).collect();
    let sigma = (0..N_DERIVED)
        .map(|j| {
            let vals: Vec<f64> = flats.iter().filter_map(|f| f[j]).collect();
            if vals.len() < 2 {
                return f64::INFINITY;
            }
            let mu = vals.iter().sum::<f64>() / vals.len() as f64;
            let var = vals.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / (vals.len() as f64 - 1.0);
            (var / nr).sqrt()
        })
        .collect();
    (rounds, Some(sigma))
}
