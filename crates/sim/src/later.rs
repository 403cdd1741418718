//! The simulated stage later: the same stage some hours on (its drift accumulated on the
//! stage's clock) and, when asked for, after a knock (one chain's joint offset, angle or
//! length changed by a given amount), so that a check of a calibration can be tested end to
//! end against a known change.

use crate::model::{ParamKind, Params};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// What a knock changes: a chain's joint offset (d0), its guide angle (alpha) or its
/// linkage's length (l2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum KnockKind {
    JointOffset,
    Angle,
    Length,
}

impl KnockKind {
    /// The parameter the knock changes.
    pub fn param(self) -> ParamKind {
        match self {
            KnockKind::JointOffset => ParamKind::D0,
            KnockKind::Angle => ParamKind::Alpha,
            KnockKind::Length => ParamKind::L2,
        }
    }

    /// `joint-offset`, `angle`, `length`.
    pub fn name(self) -> &'static str {
        match self {
            KnockKind::JointOffset => "joint-offset",
            KnockKind::Angle => "angle",
            KnockKind::Length => "length",
        }
    }
}

/// A knock: `kind` of chain `chain` (1-based) changed by `amount` (um for a joint offset or a
/// length, arcsec for an angle).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Knock {
    pub kind: KnockKind,
    pub chain: usize,
    pub amount: f64,
}

/// A knock that cannot be read, with what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "knock `{text}`: {why}; expected KIND:CHAIN:AMOUNT such as joint-offset:2:20um, angle:1:30arcsec or length:3:5um"
)]
pub struct KnockError {
    pub text: String,
    pub why: String,
}

impl Knock {
    /// Parse `joint-offset:2:20um`, `angle:1:30arcsec`, `length:3:-5um` (the unit may be left
    /// out: um, or arcsec for an angle).
    pub fn parse(text: &str) -> Result<Knock, KnockError> {
        let bad = |why: &str| KnockError { text: text.to_string(), why: why.to_string() };
        let parts: Vec<&str> = text.trim().split(':').collect();
        let [kind, chain, amount] = parts[..] else { return Err(bad("three fields separated by `:`")) };
        let kind = match kind.trim().to_ascii_lowercase().as_str() {
            "joint-offset" | "d0" => KnockKind::JointOffset,
            "angle" | "alpha" => KnockKind::Angle,
            "length" | "l2" => KnockKind::Length,
            _ => return Err(bad("the kind is one of joint-offset, angle, length")),
        };
        let chain = match chain.trim().parse::<usize>() {
            Ok(c @ 1..=3) => c,
            _ => return Err(bad("the chain is 1, 2 or 3")),
        };
        let unit = if kind == KnockKind::Angle { "arcsec" } else { "um" };
        let number = amount.trim();
        let number = number.strip_suffix(unit).unwrap_or(number).trim();
        let amount =
            crate::files::parse_finite(number).map_err(|_| bad(&format!("the amount is a number of {unit}")))?;
        Ok(Knock { kind, chain, amount })
    }

    /// `joint-offset:2:20um`.
    pub fn label(&self) -> String {
        let unit = if self.kind == KnockKind::Angle { "arcsec" } else { "um" };
        format!("{}:{}:{}{unit}", self.kind.name(), self.chain, self.amount)
    }

    /// The parameters after the knock.
    pub fn apply(&self, p: &Params) -> Params {
        let mut q = *p;
        let k = self.kind.param();
        let v = q.chains[self.chain - 1].get_mut(k);
        *v += if k.is_angle() { (self.amount / 3600.0).to_radians() } else { self.amount * 1e-3 };
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_knock_reads_its_kind_chain_and_amount_and_changes_that_parameter() {
        let k = Knock::parse("joint-offset:2:20um").unwrap();
        assert_eq!(k, Knock { kind: KnockKind::JointOffset, chain: 2, amount: 20.0 });
        assert_eq!(k.label(), "joint-offset:2:20um");
        let p = Params::nominal();
        let q = k.apply(&p);
        assert!(((q.chains[1].d0 - p.chains[1].d0) * 1e3 - 20.0).abs() < 1e-9);
        assert_eq!(q.chains[0], p.chains[0]);
        let a = Knock::parse("angle:1:-36").unwrap();
        assert!(((a.apply(&p).chains[0].alpha - p.chains[0].alpha).to_degrees() + 0.01).abs() < 1e-12);
        assert_eq!(Knock::parse("length:3:5um").unwrap().kind, KnockKind::Length);
        for bad in ["joint-offset:4:20um", "twist:1:3", "angle:1", "length:1:lots"] {
            let e = Knock::parse(bad).unwrap_err();
            assert!(e.to_string().contains(bad) && e.to_string().contains("expected KIND"), "{e}");
        }
    }
}
