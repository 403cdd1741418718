//! Repeated rounds: the derivation of each round on its own (the k-th reading of every
//! label) and the standard error of the mean over rounds.

use super::geometry::{Layout, derive, world_xy};
use super::readings::Readings;
use super::summary::{Derived, N_DERIVED};
use crate::measure::world_frame::WorldFrame;
use crate::model::{Joints, Params};

/// What is missing of a label read fewer times than the most-read ones: the groups (rounds)
/// without it when the readings have groups, else its count and lines.
fn missing_rounds(g: &super::readings::Group, groups: &[super::readings::Group], n_rounds: usize) -> String {
    let mut all_groups: Vec<&str> = Vec::new();
    for other in groups {
        for x in other.groups.iter().flatten() {
            if !all_groups.contains(&x.as_str()) {
                all_groups.push(x);
            }
        }
    }
    let missing: Vec<(usize, &str)> = all_groups
        .iter()
        .enumerate()
        .filter(|(_, x)| !g.groups.iter().any(|y| y.as_deref() == Some(**x)))
        .map(|(k, x)| (k + 1, *x))
        .collect();
    if g.groups.iter().all(Option::is_some) && !missing.is_empty() {
        let which: Vec<String> = missing.iter().map(|(k, x)| format!("round {k} (group `{x}`)")).collect();
        return format!("{} has no reading in {}", g.label, which.join(", "));
    }
    let lines: Vec<String> = g.lines.iter().filter(|l| **l > 0).map(|l| l.to_string()).collect();
    let at = if lines.is_empty() { String::new() } else { format!(" (line {})", lines.join(", ")) };
    let head =
        format!("{} is read {} time(s){at} where other labels are read {n_rounds} times", g.label, g.values.len());
    match rounds_in_file_order(g, groups, n_rounds) {
        Some(missing) => format!(
            "{head}: round{} {} of {} missing (rounds in the file's order)",
            if missing.len() > 1 { "s" } else { "" },
            missing.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
            g.label
        ),
        None => format!("{head}: which of its rounds lack it cannot be told from the file's order"),
    }
}

/// The rounds (1-based) a label read fewer times lacks, from where its readings fall in the
/// file. Each round reads the labels in one sequence (their first-seen order): a reading
/// belongs to the round of the nearest label read every round that comes before it in that
/// sequence (the round of its last reading before it), or, for a label first in the
/// sequence, the round after the next one's readings before it. `None` when two of its
/// readings fall in one round (the order does not tell which round lacks it).
fn rounds_in_file_order(
    g: &super::readings::Group,
    groups: &[super::readings::Group],
    n_rounds: usize,
) -> Option<Vec<usize>> {
    let me = groups.iter().position(|o| o.label == g.label)?;
    let full = |o: &&super::readings::Group| o.values.len() == n_rounds;
    let before = groups[..me].iter().rev().find(full);
    let after = groups[me + 1..].iter().find(full);
    let mut hit = vec![false; n_rounds];
    for &at in &g.order {
        let k = match (before, after) {
            // Its k-th reading is the last before this one: round k (1-based).
            (Some(b), _) => b.order.iter().filter(|&&o| o < at).count().checked_sub(1)?,
            (None, Some(a)) => a.order.iter().filter(|&&o| o < at).count(),
            (None, None) => return None,
        };
        if k >= n_rounds || std::mem::replace(&mut hit[k], true) {
            return None;
        }
    }
    Some((1..=n_rounds).filter(|k| !hit[k - 1]).collect())
}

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
        notes.push(format!(
            "no per-round derivation: {}",
            groups
                .iter()
                .filter(|g| g.values.len() < n_rounds)
                .map(|g| missing_rounds(g, groups, n_rounds))
                .collect::<Vec<_>>()
                .join("; ")
        ));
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
