//! The assistant labels the points lack, and the parameters each one's absence leaves
//! not derived (they keep their nominal value, with no weight as a prior).

use super::geometry::Layout;
use super::guides::GUIDES;
use super::summary::{Derived, MissingLabel};
use crate::measure::labels::ASSIST_LABELS;
use crate::model::{N_CHAINS, ParamKind, param_index, param_label};

/// The labels parameter `kind` of chain `i` (0-based) is derived from.
fn needs(i: usize, kind: ParamKind) -> Vec<String> {
    let guide = |i: usize| [format!("{}_L", GUIDES[i]), format!("{}_R", GUIDES[i])];
    let prev = (i + N_CHAINS - 1) % N_CHAINS;
    let (b, c) = (format!("B{}", i + 1), format!("C{}", i + 1));
    match kind {
        ParamKind::Alpha => guide(i).to_vec(),
        ParamKind::Xa | ParamKind::Ya => [guide(i), guide(prev)].concat(),
        ParamKind::D0 => [vec![b], guide(i).to_vec(), guide(prev).to_vec()].concat(),
        ParamKind::L2 => vec![b, c],
        ParamKind::L3 => vec!["P".into(), c],
        ParamKind::Beta => vec!["P".into(), c, "C1".into(), "C2".into()],
    }
}

/// Each assistant label absent from `layout` that a parameter not derived needs, with
/// those parameters; labels whose absence costs nothing (a guide fitted from numbered
/// points without its `_L`) are not listed.
pub(super) fn missing_labels(layout: &Layout, derived: &Derived) -> Vec<MissingLabel> {
    let has = |l: &str| layout.labels.iter().any(|x| x == l);
    ASSIST_LABELS
        .iter()
        .filter(|l| !has(l))
        .filter_map(|&label| {
            let params: Vec<String> = (0..N_CHAINS)
                .flat_map(|i| ParamKind::ALL.into_iter().map(move |k| (i, k)))
                .filter(|&(i, k)| derived.chains[i].param(k).is_none() && needs(i, k).iter().any(|n| n == label))
                .map(|(i, k)| param_label(param_index(i, k)))
                .collect();
            (!params.is_empty()).then(|| MissingLabel { label: label.to_string(), params })
        })
        .collect()
}
