//! The error handlers every moving program ends with, and the one way it stops.
//!
//! Galil's command reference (DMC-41x3 rev 1840, the entries of each label and of `EN` and
//! `RE`): `#POSERR` and `#LIMSWI` return with `RE`, `#MCTIME` and `#CMDERR` with `EN`; `RE`
//! (that is `RE 0`) clears the trippoint it interrupted, and `EN` in `#CMDERR` restarts thread
//! 0 where it left off. `AB` stops without a controlled deceleration and leaves the motors
//! servoed, so no handler uses it. Each handler instead stops the axes with a decelerated
//! `ST`, waits for the profile to end (`AM`), turns the motors off (`MO`), reports with `MG`,
//! sets `PRRSTOP=1` and returns as documented; the program checks `PRRSTOP` after every
//! trippoint and goes to `#HALT`, which reports and ends. So a fault never lets the loop
//! command the next target.

/// The flag a handler sets; the loop checks it after every trippoint.
pub const STOP_FLAG: &str = "PRRSTOP";

/// The label the loop jumps to when a handler stopped the run.
pub const HALT_LABEL: &str = "HALT";

/// How each automatic subroutine must end (command reference, the label's entry).
pub const ENDINGS: [(&str, &str); 4] = [("POSERR", "RE"), ("LIMSWI", "RE"), ("MCTIME", "EN"), ("CMDERR", "EN")];

/// `JP #HALT,PRRSTOP=1`: where a trippoint may have been cut short by a handler.
pub fn stop_check() -> String {
    format!("JP #{HALT_LABEL},{STOP_FLAG}=1")
}

/// `_XXA{Fn.0}," ",_XXB{..},...`: one operand of each axis in a message.
fn per_axis(op: &str, fmt: &str, ax: &[char]) -> String {
    ax.iter().map(|a| format!("_{op}{a}{{{fmt}}}")).collect::<Vec<_>>().join(",\" \",")
}

/// The `#HALT` block and the four handlers for the axes `ax` (chains 1, 2, 3). The messages
/// name the target (`TNUM`, which every program assigns before its first move) so that a
/// person, the encoder-log reader and the link all know where the run stopped.
pub fn handler_lines(ax: &[char]) -> Vec<String> {
    let axes: String = ax.iter().collect();
    let safe = [format!("ST {axes}"), format!("AM {axes}"), format!("MO {axes}")];
    let mut l = vec![
        "REM a handler stopped the run: the axes are stopped and off".to_string(),
        format!("#{HALT_LABEL}"),
        "MG \"PRR HALT \",TNUM{F5.0}".into(),
        "EN".into(),
        "REM automatic subroutines: stop (ST, AM), motors off (MO), report,".into(),
        format!("REM set {STOP_FLAG}, return as the command reference says"),
    ];
    let mut handler = |name: &str, report: String, end: &str| {
        l.push(format!("#{name}"));
        l.extend(safe.iter().cloned());
        l.push(report);
        l.push(format!("{STOP_FLAG}=1"));
        l.push(end.to_string());
    };
    handler("POSERR", format!("MG \"PRR ERR POSERR \",TNUM{{F5.0}},\" \",{}", per_axis("TE", "F8.0", ax)), "RE");
    handler("LIMSWI", format!("MG \"PRR ERR LIMSWI \",TNUM{{F5.0}},\" \",{}", per_axis("TP", "F10.0", ax)), "RE");
    handler("MCTIME", format!("MG \"PRR ERR MCTIME \",TNUM{{F5.0}},\" \",{}", per_axis("TE", "F8.0", ax)), "EN");
    handler("CMDERR", "MG \"PRR ERR CMDERR \",TNUM{F5.0},\" \",_TC{F4.0},\" \",_ED{F5.0}".into(), "EN");
    l
}
