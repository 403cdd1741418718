//! Identifiability in words: each direction the data hardly see named by what it means
//! physically, and why an identified value is implausible.

use super::rank::{NullDirection, dominant};
use super::types::{CONFIRM_K, Direction, DirectionKind, GUIDE, Implausible};
use crate::identify::covariance::ParamCovariance;
use crate::model::kinematics::u;
use crate::model::params::wrap_pi;
use crate::model::{PER_CHAIN, ParamKind, Params, param_label};

/// A null direction with its words.
pub(super) fn null_direction(n: NullDirection, p: &Params) -> Direction {
    match n {
        NullDirection::Pair { chain, kind, shift, relative_sv, direction } => Direction {
            kind: DirectionKind::Unobservable,
            relative_sv,
            dominant: dominant(&direction),
            text: describe_pair(chain, kind, shift, p),
        },
        NullDirection::Combination { direction } => {
            let dom = dominant(&direction);
            Direction {
                kind: DirectionKind::Unobservable,
                relative_sv: 0.0,
                text: format!("the combination of {} is not seen by the data at all", labels(&dom)),
                dominant: dom,
            }
        }
    }
}

fn labels(ix: &[(usize, f64)]) -> String {
    ix.iter().map(|(j, _)| param_label(*j)).collect::<Vec<_>>().join(", ")
}

/// Words for a pair (parameter of chain i, A_i) that the data cannot separate. `shift` is
/// the move of A_i (mm per unit of the parameter: mm/mm or mm/rad) that the data confuse
/// with it.
fn describe_pair(i: usize, kind: ParamKind, shift: [f64; 2], p: &Params) -> String {
    let ch = &p.chains[i];
    let g = GUIDE[i];
    let n = i + 1;
    let ua = u(ch.alpha);
    let norm = shift[0].hypot(shift[1]);
    let along = norm > 0.0 && (shift[0] * ua[1] - shift[1] * ua[0]).abs() < 1e-3 * norm;
    match kind {
        ParamKind::D0 if along => format!(
            "d0_{n} and A_{n} along guide {g} cannot be told apart: +1 mm of d0_{n} is A_{n} moved ({:+.3}, {:+.3}) mm along the guide; the gauge (A_{n} on the guide intersection) fixes it",
            shift[0], shift[1]
        ),
        ParamKind::Beta => format!(
            "beta_{n} cannot be told from a shift of A_{n} (+0.01 deg of beta_{n} = A_{n} moved ({:+.4}, {:+.4}) mm, {:.2} um): at one orientation the vertex offset l3 u(beta + theta) is a constant vector; beta_{n} needs poses at a second orientation or the assistant points C{n}, P",
            shift[0] * 1e-2f64.to_radians(),
            shift[1] * 1e-2f64.to_radians(),
            norm * 1e-2f64.to_radians() * 1e3
        ),
        ParamKind::L3 => format!(
            "l3_{n} cannot be told from a shift of A_{n} (+1 mm of l3_{n} = A_{n} moved ({:+.3}, {:+.3}) mm): at one orientation the vertex offset is constant; l3_{n} needs poses at a second orientation or the assistant points C{n}, P",
            shift[0], shift[1]
        ),
        _ => format!(
            "{}_{n} cannot be told from a shift of A_{n} by ({:+.4}, {:+.4}) {} per {}{}",
            kind.name(),
            shift[0],
            shift[1],
            "mm",
            kind.display_unit(),
            if kind == ParamKind::Alpha {
                " (the alpha column is collinear with the A columns: s_i constant over the poses)"
            } else {
                ""
            }
        ),
    }
}

pub(super) fn describe_weak(dom: &[(usize, f64)], s: f64, cov: Option<&ParamCovariance>) -> String {
    let lead = dom[0].0;
    let kind = ParamKind::ALL[lead % PER_CHAIN];
    let n = lead / PER_CHAIN + 1;
    // The four strongest partners say enough.
    let others: Vec<(usize, f64)> = dom[1..].iter().take(4).copied().collect();
    let with = if others.is_empty() { String::new() } else { format!(" against {}", labels(&others)) };
    let sig = cov
        .map(|c| {
            let sd = c[(lead, lead)].max(0.0).sqrt();
            format!("; {} known to +-{:.4} {}", param_label(lead), kind.to_display(sd), kind.display_unit())
        })
        .unwrap_or_default();
    let why = if kind == ParamKind::Alpha {
        format!(
            " (over the grid s_{n} hardly varies, so the alpha_{n} column is close to the A_{n} columns; the assistant's line fit of guide {} pins it)",
            GUIDE[n - 1]
        )
    } else {
        String::new()
    };
    format!("{} is weak{with} (relative singular value {s:.1e}){why}{sig}", param_label(lead))
}

/// Why an identified value is implausible: how far off nominal it is, what it traded against
/// (or what the method held), and the assistant's value beside it.
pub(super) fn implausible(
    j: usize,
    value: f64,
    dev: f64,
    limit: f64,
    absorbed_from: &[usize],
    held: &[usize],
    assist: Option<&Params>,
) -> String {
    let kind = ParamKind::ALL[j % PER_CHAIN];
    let held_names = || held.iter().map(|k| param_label(*k)).collect::<Vec<_>>().join(", ");
    let from = if absorbed_from.is_empty() && !held.is_empty() {
        format!(
            "no weak direction of the data contains it: it absorbed the error of what the method held fixed ({})",
            held_names()
        )
    } else if absorbed_from.is_empty() {
        "no weak direction of the data contains it and the method held nothing fixed: the data put it there (check the nominal stage file against the stage, and the assistant points that locate it)".to_string()
    } else {
        format!(
            "it trades against {} in a weak direction of the data and absorbed their error",
            absorbed_from.iter().map(|k| param_label(*k)).collect::<Vec<_>>().join(", ")
        )
    };
    let a = assist
        .map(|a| format!("; the assistant measured {:.4} {}", kind.to_display(a.to_vector()[j]), kind.display_unit()))
        .unwrap_or_default();
    format!(
        "{} = {:.4} {} is {:.3} {} off nominal (more than the {:.2} {} a manufacturing error can be): physically implausible; {from}{a}",
        param_label(j),
        kind.to_display(value),
        kind.display_unit(),
        kind.to_display(dev.abs()),
        kind.display_unit(),
        kind.to_display(limit),
        kind.display_unit()
    )
}

/// A value far off nominal that the assistant measured too: what it is and why it is no check.
pub(super) fn confirmed(f: &Implausible, assist: f64, diff: f64, combined: f64) -> String {
    let kind = ParamKind::ALL[f.index % PER_CHAIN];
    let dev = if kind.is_angle() { wrap_pi(f.value - f.nominal) } else { f.value - f.nominal };
    // Differences shown in the unit a person compares them in: um for lengths, arcsec for angles.
    let small = |v: f64| {
        if kind.is_angle() { format!("{:.1} arcsec", v.to_degrees() * 3600.0) } else { format!("{:.1} um", v * 1e3) }
    };
    format!(
        "{} = {:.4} {} is {:.3} {} off nominal, and the assistant points measured {:.4} {} ({} apart, within {CONFIRM_K} x \
         their combined uncertainty {}): the stage is there in this world frame; no check",
        param_label(f.index),
        kind.to_display(f.value),
        kind.display_unit(),
        kind.to_display(dev.abs()),
        kind.display_unit(),
        kind.to_display(assist),
        kind.display_unit(),
        small(diff),
        small(combined)
    )
}
