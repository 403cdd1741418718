//! Faults the simulated controller injects at a chosen move (`--fault KIND@MOVE`): MOVE is
//! the Nth `BG` the controller executes since it started (1-based); each fault fires once.

use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// Axis A stops 1,000 counts short: |TE| stays between the in-position band and ER, so
    /// MC never completes (TW, or the host's own timeout, catches it).
    Stall,
    /// Halfway through the move the limit switch of axis A in its direction of travel goes
    /// active: the controller stops the axis (stop code 2 forward, 3 reverse).
    Limit,
    /// Halfway through the move axis B's position error jumps beyond ER.
    PosErr,
    /// The handle that commanded the move is closed as the BG is accepted.
    Drop,
    /// Every reply to the handle that commanded the move is delayed, until it closes.
    Slow,
}

impl FaultKind {
    pub const ALL: [FaultKind; 5] =
        [FaultKind::Stall, FaultKind::Limit, FaultKind::PosErr, FaultKind::Drop, FaultKind::Slow];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Stall => "stall",
            FaultKind::Limit => "limit",
            FaultKind::PosErr => "poserr",
            FaultKind::Drop => "drop",
            FaultKind::Slow => "slow",
        }
    }
}

/// A fault and the move it fires at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fault {
    pub kind: FaultKind,
    /// 1-based BG number.
    pub at_move: usize,
}

/// A `--fault` value that is not `KIND@MOVE`.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "fault `{text}`: {why}; expected KIND@MOVE with KIND one of stall, limit, poserr, drop, slow and MOVE 1 or more"
)]
pub struct FaultParseError {
    pub text: String,
    pub why: String,
}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(s: &str) -> Result<Fault, FaultParseError> {
        let err = |why: &str| FaultParseError { text: s.to_string(), why: why.to_string() };
        let (kind, at) = s.split_once('@').ok_or_else(|| err("no `@`"))?;
        let kind = FaultKind::ALL
            .into_iter()
            .find(|k| k.name() == kind.trim())
            .ok_or_else(|| err(&format!("unknown kind `{}`", kind.trim())))?;
        let at_move: usize =
            at.trim().parse().map_err(|_| err(&format!("move `{}` is not a whole number", at.trim())))?;
        if at_move == 0 {
            return Err(err("moves are counted from 1"));
        }
        Ok(Fault { kind, at_move })
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind.name(), self.at_move)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_with_the_expected_form() {
        assert_eq!("stall@3".parse::<Fault>().unwrap(), Fault { kind: FaultKind::Stall, at_move: 3 });
        assert_eq!("poserr@12".parse::<Fault>().unwrap().to_string(), "poserr@12");
        for k in FaultKind::ALL {
            assert_eq!(format!("{}@1", k.name()).parse::<Fault>().unwrap().kind, k);
        }
        let e = "jam@2".parse::<Fault>().unwrap_err().to_string();
        assert!(e.contains("unknown kind `jam`") && e.contains("KIND@MOVE"), "{e}");
        assert!("drop@0".parse::<Fault>().unwrap_err().to_string().contains("from 1"));
        assert!("slow".parse::<Fault>().unwrap_err().to_string().contains("no `@`"));
        assert!("limit@x".parse::<Fault>().unwrap_err().to_string().contains("`x`"));
    }
}
