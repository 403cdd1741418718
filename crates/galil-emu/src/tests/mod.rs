//! The simulated controller against Galil's documents: the protocol facts one by one on the
//! controller itself (simulated time stepped by hand), then over TCP in-process.

use super::dmc::{Dmc, DmcConfig, Port, Reply};
use super::fault::Fault;
use super::plant::{AxisNow, Plant};
use super::*;
use crate::bench::galil::codes;
use crate::sim::scenario::Scenario;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

mod subroutines;
mod tcp;

const HOME: i64 = 2_524_480;

/// A servo that settles exactly on the command; no tracker.
struct Exact;
impl Plant for Exact {
    fn settle(&mut self, _: usize, axes: &[AxisNow]) -> Vec<i64> {
        axes.iter().map(|a| a.proposed).collect()
    }
}

fn dmc(faults: &[&str]) -> Dmc<Exact> {
    let faults: Vec<Fault> = faults.iter().map(|f| f.parse().unwrap()).collect();
    Dmc::new(DmcConfig::dmc4040("DMC4040 Rev 1.3h (test)".into(), faults), Exact, &[HOME, HOME, HOME, 0])
}

/// The reply's bytes as text.
fn ask(d: &mut Dmc<Exact>, cmd: &str) -> String {
    String::from_utf8(d.host_command(0, cmd).bytes()).unwrap()
}

/// Unsolicited text so far, by port.
fn said(d: &mut Dmc<Exact>) -> Vec<(Port, String)> {
    d.take_unsolicited().into_iter().map(|u| (u.port, u.text)).collect()
}

fn load(d: &mut Dmc<Exact>, text: &str) {
    assert_eq!(d.download(text, false), Reply::Ok, "{text}");
}

#[test]
fn replies_are_colon_data_crlf_colon_or_question_mark() {
    let mut d = dmc(&[]);
    // UM-p83: ": for valid commands and a ? for invalid commands"; UM-56: data "followed by a
    // carriage return, line feed and :".
    assert_eq!(ask(&mut d, "SH ABC"), ":");
    assert_eq!(ask(&mut d, "TPA"), format!(" {HOME}\r\n:"));
    assert_eq!(ask(&mut d, "bg ABC"), "?", "UM-p83: BG in lower case returns ?");
    // TC entry: TC1 gives code and text, reading clears; TC/TC0 the number; _TC does not clear.
    assert_eq!(ask(&mut d, "TC1"), "1 Unrecognized command\r\n:");
    assert_eq!(ask(&mut d, "TC1"), "0\r\n:");
    ask(&mut d, "XYZZY");
    assert_eq!(ask(&mut d, "MG _TC"), " 1.0000\r\n:");
    assert_eq!(ask(&mut d, "MG _TC"), " 1.0000\r\n:", "the operand does not clear it");
    assert_eq!(ask(&mut d, "TC"), "1\r\n:");
    assert_eq!(ask(&mut d, "TC0"), "0\r\n:");
    // ^R^V names the simulation honestly; WH the asking handle.
    assert_eq!(ask(&mut d, "\u{12}\u{16}"), "DMC4040 Rev 1.3h (test)\r\n:");
    assert_eq!(ask(&mut d, "WH"), "IHA\r\n:");
    assert_eq!(String::from_utf8(d.host_command(5, "WH").bytes()).unwrap(), "IHF\r\n:");
    // MG from the host is solicited: answered as data.
    assert_eq!(ask(&mut d, "MG \"x=\",1+2*3"), "x= 9.0000\r\n:");
    assert_eq!(ask(&mut d, "HOSTGO=1"), ":");
    assert_eq!(ask(&mut d, "HOSTGO=?"), " 1.0000\r\n:");
    assert!(said(&mut d).is_empty());
}

#[test]
fn four_axes_answer_tp_and_the_motors_are_off_until_sh() {
    let mut d = dmc(&[]);
    // TP entry: "Omitting mm returns the position of all axes" (` 200, -10, 0, -110`).
    assert_eq!(ask(&mut d, "TP"), format!(" {HOME}, {HOME}, {HOME}, 0\r\n:"));
    assert_eq!(ask(&mut d, "TP ABC"), format!(" {HOME}, {HOME}, {HOME}\r\n:"));
    assert_eq!(ask(&mut d, "TE"), " 0, 0, 0, 0\r\n:");
    assert_eq!(ask(&mut d, "TS"), " 47, 47, 47, 47\r\n:", "bit 5 motor off + the reference's idle 15");
    assert_eq!(ask(&mut d, "TPE"), "?");
    assert_eq!(ask(&mut d, "TC1"), "90 Only A B C D valid operand\r\n:");
    assert_eq!(ask(&mut d, "MG _MOA,_MOD"), " 1.0000 1.0000\r\n:");
    ask(&mut d, "PA 2544480,2524480,2504480");
    assert_eq!(ask(&mut d, "BG ABC"), "?");
    assert_eq!(ask(&mut d, "TC1"), "20 Begin not valid with motor off\r\n:");
    assert_eq!(d.moves(), 0, "a refused BG is no move");
    ask(&mut d, "SH ABC");
    assert_eq!(ask(&mut d, "TS ABC"), " 15, 15, 15\r\n:", "TSB = 15 in the reference's example");
    assert_eq!(ask(&mut d, "BG ABC"), ":");
    assert_eq!(ask(&mut d, "MG _BGA"), " 1.0000\r\n:");
    assert_eq!(ask(&mut d, "BG A"), "?");
    assert_eq!(ask(&mut d, "TC1"), "21 Begin not valid while running\r\n:");
    assert_eq!(ask(&mut d, "PA 0"), "?", "PA entry: not before the previous move finished");
    assert_eq!(ask(&mut d, "MC ABC"), "?", "trippoints are program commands");
    assert_eq!(ask(&mut d, "TC"), "2\r\n:");
    assert_eq!(ask(&mut d, "BG"), "?", "BG alone is every axis, and D is off");
    // Mid-move: in motion, commanded and actual between start and target.
    d.advance_to(100.0);
    let tpa: i64 = ask(&mut d, "TPA").trim_end_matches("\r\n:").trim().parse().unwrap();
    assert!(tpa > HOME && tpa < HOME + 20_000, "{tpa}");
    assert_eq!(ask(&mut d, "TS A"), " 143\r\n:", "bit 7 in motion");
    d.advance_to(5_000.0);
    assert_eq!(ask(&mut d, "MG _BGA"), " 0.0000\r\n:");
    assert_eq!(ask(&mut d, "TP"), " 2544480, 2524480, 2504480, 0\r\n:");
    assert_eq!(ask(&mut d, "SC"), " 1, 1, 1, 1\r\n:");
    assert_eq!(d.moves(), 1);
    // ST: a decelerating stop, code 4; AB instant, code 7; MO turns the motors off.
    ask(&mut d, "PA 2600000");
    ask(&mut d, "BG A");
    d.advance_to(5_500.0);
    ask(&mut d, "ST A");
    assert_eq!(ask(&mut d, "SC A"), " 4\r\n:");
    d.advance_to(7_000.0);
    let stopped: i64 = ask(&mut d, "TPA").trim_end_matches("\r\n:").trim().parse().unwrap();
    assert!(stopped > 2_544_480 && stopped < 2_600_000, "{stopped}");
    ask(&mut d, "PA 2700000");
    ask(&mut d, "BG A");
    d.advance_to(7_100.0);
    ask(&mut d, "AB 1");
    assert_eq!(ask(&mut d, "SC A"), " 7\r\n:");
    ask(&mut d, "MO");
    assert_eq!(ask(&mut d, "MG _MOA+_MOB+_MOC"), " 3.0000\r\n:");
}

#[test]
fn axis_settings_and_their_ranges() {
    let mut d = dmc(&[]);
    assert_eq!(ask(&mut d, "SP ?,?,?,?"), " 25000, 25000, 25000, 25000\r\n:", "SP default 25,000");
    assert_eq!(ask(&mut d, "AC ?"), " 256000\r\n:");
    assert_eq!(ask(&mut d, "ER ?"), " 16384\r\n:", "ER default 16,384");
    assert_eq!(ask(&mut d, "TW ?"), " 32766\r\n:", "TW default 32,766");
    assert_eq!(ask(&mut d, "OE ?"), " 0\r\n:");
    ask(&mut d, "AC 400000,,1000000");
    assert_eq!(ask(&mut d, "AC ?,?,?"), " 399360, 256000, 999424\r\n:", "rounded down to 1024s");
    ask(&mut d, "SPB=40000");
    assert_eq!(ask(&mut d, "SPB=?"), " 40000\r\n:");
    assert_eq!(ask(&mut d, "MG _SPB"), " 40000.0000\r\n:");
    assert_eq!(ask(&mut d, "TWA=5000"), ":");
    assert_eq!(ask(&mut d, "TW 40000"), "?");
    assert_eq!(ask(&mut d, "PA 1.5"), "?", "a fraction of a count is refused");
    assert_eq!(ask(&mut d, "SP ,,,,5"), "?");
    // DP sets the encoder (and the command with it).
    ask(&mut d, "DP 0,100");
    assert_eq!(ask(&mut d, "TP AB"), " 0, 100\r\n:");
    assert_eq!(ask(&mut d, "TE AB"), " 0, 0\r\n:");
}

#[test]
fn downloads_are_checked_and_rem_is_not_a_command() {
    let mut d = dmc(&[]);
    // TC 60: "Download error - line too long or too many lines": refused whole.
    let long = format!("#A\nMG \"{}\"\nEN\n", "x".repeat(80));
    assert_eq!(
        d.download(&long, false),
        Reply::Error(codes::DmcError::new(60, "line 1 has 85 characters; at most 80"))
    );
    assert_eq!(ask(&mut d, "XQ #A"), "?", "nothing loaded");
    assert_eq!(ask(&mut d, "TC1"), "10 Empty program line or undefined label\r\n:");
    assert!(matches!(d.download(&"WT 1\r".repeat(4001), false), Reply::Error(e) if e.code == 60));
    // REM entry: "NOT a controller command"; Galil's software strips REM lines. Raw, it errs.
    load(&mut d, "#A\rREM a comment left in\rEN\r");
    ask(&mut d, "CF A");
    d.connect(0, dmc::HandleInfo { local: "127.0.0.1:23".parse().unwrap(), peer: "127.0.0.1:999".parse().unwrap() });
    ask(&mut d, "XQ #A");
    d.advance_to(10.0);
    assert_eq!(ask(&mut d, "TC1"), "1 Unrecognized command\r\n:");
    assert_eq!(said(&mut d), [(Port::Handle(0), "?1 REM a comment left in\r\n".to_string())]);
    assert!(!d.program_running(), "without #CMDERR the program stops");
    assert_eq!(ask(&mut d, "MG _ED"), " 1.0000\r\n:");
    // ' comments are fine; DL is refused while a program runs (TC 17), XQ too (TC 19).
    load(&mut d, "#A\r'a comment\rWT 1000\rEN\r");
    ask(&mut d, "XQ #A");
    d.advance_to(20.0);
    assert!(d.begin_download("DL").is_err());
    assert_eq!(ask(&mut d, "TC1"), "17 ED, BN and DL not valid while program running\r\n:");
    assert_eq!(ask(&mut d, "XQ #A"), "?");
    assert_eq!(ask(&mut d, "TC"), "19\r\n:");
    assert_eq!(ask(&mut d, "MG _XQ0,_HX0"), " 2.0000 2.0000\r\n:", "at line 2, stopped at a trippoint");
    ask(&mut d, "HX");
    assert_eq!(ask(&mut d, "MG _XQ0,_HX0"), " -1.0000 0.0000\r\n:");
}

#[test]
fn arrays_download_with_qd_and_dm_da_la() {
    let mut d = dmc(&[]);
    assert_eq!(ask(&mut d, "DM QA[4],QB[2]"), ":");
    assert_eq!(ask(&mut d, "DM ?"), " 23994\r\n:");
    // QD entry: "separated by a comma ( , ), a carriage return (\r), or a carriage return and
    // line feed (\r\n). Do not use spaces."
    assert_eq!(d.array_download("QD QA[],0,3", "1,2\r3\r\n4.5"), Reply::Ok);
    assert_eq!(ask(&mut d, "MG QA[0],QA[3],QA[-1]"), " 1.0000 4.5000 4.0000\r\n:");
    assert_eq!(d.array_download("QD QB[]", "7"), Reply::Ok, "first and last default to the whole array");
    assert_eq!(ask(&mut d, "MG QB[0]"), " 7.0000\r\n:");
    let code = |r: Reply| match r {
        Reply::Error(e) => e.code,
        _ => 0,
    };
    assert_eq!(code(d.array_download("QD QZ[],0,1", "1,2")), 82);
    assert_eq!(code(d.array_download("QD QA[],0,4", "1")), 56);
    assert_eq!(code(d.array_download("QD QA[],0,3", "1, 2")), 83, "no spaces");
    assert_eq!(code(d.array_download("QD QA[],2,3", "1,2,3")), 84);
    assert_eq!(ask(&mut d, "LA"), "QA[4]\r\nQB[2]\r\n:");
    assert_eq!(ask(&mut d, "QA[5]=1"), "?");
    assert_eq!(ask(&mut d, "TC1"), "56 Array index invalid or out of range\r\n:");
    // DM of an array that exists keeps it as it was; DA *[0] frees every array.
    ask(&mut d, "DM QA[10]");
    assert_eq!(ask(&mut d, "MG QA[-1],QA[3]"), " 4.0000 4.5000\r\n:");
    assert_eq!(ask(&mut d, "DA *[0]"), ":");
    assert_eq!(ask(&mut d, "LA"), "\r\n:");
    assert_eq!(ask(&mut d, "MG QA[0]"), "?");
    ask(&mut d, "apple=60");
    ask(&mut d, "banana=25");
    assert_eq!(ask(&mut d, "LV"), "apple = 60.0000\r\nbanana = 25.0000\r\n:", "LV entry's form");
}

#[test]
fn program_output_goes_to_the_cf_handle_with_the_top_bit_under_cw_1() {
    let mut d = dmc(&[]);
    load(&mut d, "#A\rMG \"HELLO \",1{F2.0}\rMG {EB}\"TO B\"\rTPA\rEN\r");
    // CF entry: power-up default S (serial): nothing on Ethernet.
    assert_eq!(d.cf(), Port::Serial);
    ask(&mut d, "XQ #A");
    d.advance_to(10.0);
    let out = d.take_unsolicited();
    assert_eq!(out.len(), 3);
    assert_eq!((out[0].port, out[0].text.as_str(), out[0].top_bit), (Port::Serial, "HELLO 01\r\n", true));
    assert_eq!(out[1].port, Port::Handle(1), "{{EB}} overrides CF");
    assert_eq!(out[2].text, format!(" {HOME}\r\n"), "data a program's command returns is unsolicited");
    assert_eq!(d.lost_unsolicited(), 3, "no handle connected");
    ask(&mut d, "CF C");
    ask(&mut d, "CW 2");
    assert_eq!(ask(&mut d, "MG _CF,_CW"), " 67.0000 2.0000\r\n:", "CF entry: 66 is ASCII for B");
    ask(&mut d, "XQ #A");
    d.advance_to(20.0);
    let out = d.take_unsolicited();
    assert_eq!((out[0].port, out[0].top_bit), (Port::Handle(2), false));
    assert_eq!(String::from_utf8(d.host_command(3, "CF I").bytes()).unwrap(), ":");
    assert_eq!(d.cf(), Port::Handle(3), "CF I: the port that sent the command");
}
