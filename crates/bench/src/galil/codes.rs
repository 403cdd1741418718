//! The controller's error codes (`TC`) and the error a refused command or program line
//! carries. Texts verbatim from the Galil DMC-41x3 command reference, TC entry ("TC Error
//! Code List"), which lists the codes of the DMC4000 firmware; only the codes prrcal reads or
//! its controller emulator (`prrcal-galil-emu`) can raise are listed here, one list for both.

use thiserror::Error;

/// A command the controller refused: the `TC` code and, for people and tests, what exactly
/// was wrong (the controller itself only keeps the code).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{} {} ({detail})", code, tc_text(*code))]
pub struct DmcError {
    pub code: u16,
    pub detail: String,
}

impl DmcError {
    pub fn new(code: u16, detail: impl Into<String>) -> DmcError {
        DmcError { code, detail: detail.into() }
    }
}

pub const UNRECOGNIZED: u16 = 1;
pub const ONLY_IN_PROGRAM: u16 = 2;
pub const NOT_IN_PROGRAM: u16 = 3;
pub const OPERAND: u16 = 4;
pub const INPUT_BUFFER_FULL: u16 = 5;
pub const OUT_OF_RANGE: u16 = 6;
pub const WHILE_RUNNING: u16 = 7;
pub const VARIABLE: u16 = 9;
pub const UNDEFINED_LABEL: u16 = 10;
pub const SUB_TOO_DEEP: u16 = 12;
pub const DL_WHILE_RUNNING: u16 = 17;
pub const ALREADY_EXECUTING: u16 = 19;
pub const BEGIN_MOTOR_OFF: u16 = 20;
pub const BEGIN_RUNNING: u16 = 21;
pub const BEGIN_LIMIT: u16 = 22;
pub const MISSING_QUOTE: u16 = 52;
pub const FORMAT: u16 = 53;
pub const MISSING_BRACKET: u16 = 55;
pub const INDEX: u16 = 56;
pub const BAD_FUNCTION: u16 = 57;
pub const PARENTHESES: u16 = 59;
pub const DOWNLOAD: u16 = 60;
pub const BAD_LABEL: u16 = 61;
pub const TOO_MANY_LABELS: u16 = 62;
pub const IF_WITHOUT_ENDIF: u16 = 63;
pub const ARRAY_SPACE: u16 = 66;
pub const TOO_MANY_NAMES: u16 = 67;
pub const UNDEFINED_ARRAY: u16 = 82;
pub const NOT_A_NUMBER: u16 = 83;
pub const TOO_MANY_ELEMENTS: u16 = 84;
pub const ONLY_ABCD: u16 = 90;

/// The human-readable text `TC 1` gives for a code (command reference, TC entry).
pub fn tc_text(code: u16) -> &'static str {
    match code {
        0 => "",
        1 => "Unrecognized command",
        2 => "Command only valid from program",
        3 => "Command not valid in program",
        4 => "Operand error",
        5 => "Input buffer full",
        6 => "Number out of range",
        7 => "Command not valid while running",
        8 => "Command not valid while not running",
        9 => "Variable error",
        10 => "Empty program line or undefined label",
        11 => "Invalid label or line number",
        12 => "Subroutine more than 16 deep",
        17 => "ED, BN and DL not valid while program running",
        19 => "Application strand already executing",
        20 => "Begin not valid with motor off",
        21 => "Begin not valid while running",
        22 => "Begin not possible due to Limit Switch",
        52 => "Missing \" or string too long",
        53 => "Error in {}",
        55 => "Missing [ or []",
        56 => "Array index invalid or out of range",
        57 => "Bad function or array",
        59 => "Mismatched parentheses",
        60 => "Download error - line too long or too many lines",
        61 => "Duplicate or bad label",
        62 => "Too many labels",
        63 => "IF statement without ENDIF",
        66 => "Array space full",
        67 => "Too many arrays or variables",
        82 => "Undefined Array",
        83 => "Not a valid number",
        84 => "Too many elements",
        90 => "Only A B C D valid operand",
        _ => "Unknown error",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_are_the_command_references() {
        // Verbatim from the TC entry's table.
        assert_eq!(tc_text(1), "Unrecognized command");
        assert_eq!(tc_text(20), "Begin not valid with motor off");
        assert_eq!(tc_text(21), "Begin not valid while running");
        assert_eq!(tc_text(22), "Begin not possible due to Limit Switch");
        assert_eq!(tc_text(60), "Download error - line too long or too many lines");
        assert_eq!(tc_text(82), "Undefined Array");
        let e = DmcError::new(BEGIN_MOTOR_OFF, "axis A");
        assert_eq!(e.to_string(), "20 Begin not valid with motor off (axis A)");
    }
}
