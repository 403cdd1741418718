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

/// A program moving axis A to `target` and waiting there, with the automatic subroutines.
fn handlers(target: i64) -> String {
    format!(
        "#M\rSH ABC\rTWA=2000\rPAA={target}\rBGA\rMCA\rMG \"AFTER MC \",_SCA{{F2.0}}\rEN\r\
         #MCTIME\rMG \"MCTIME \",_TEA{{F5.0}}\rEN\r\
         #LIMSWI\rMG \"LIMSWI \",_LFA{{F1.0}},\" \",_SCA{{F1.0}}\rRE\r\
         #POSERR\rMG \"POSERR \",_TSB{{F3.0}}\rSTB\rAMB\rMOB\rRE\r"
    )
}

fn texts(d: &mut Dmc<Exact>) -> Vec<String> {
    said(d).into_iter().map(|(_, t)| t.trim_end().to_string()).collect()
}

#[test]
fn stall_times_out_mc_into_mctime_which_ends_with_en() {
    let mut d = dmc(&["stall@1"]);
    load(&mut d, &handlers(HOME + 40_000));
    ask(&mut d, "XQ #M");
    d.advance_to(30_000.0);
    // MC entry: "When a timeout occurs, the trippoint will clear and the stop code will be set
    // to 99. Thread 0 ... will also jump to the special label #MCTIME"; EN returns after MC.
    assert_eq!(texts(&mut d), ["MCTIME 01000", "AFTER MC 99"]);
    assert!(!d.program_running());
    assert_eq!(d.te(0), 1000, "short of the target by 1,000 counts");
    assert_eq!(ask(&mut d, "TS A"), " 15\r\n:", "not in motion, not beyond ER, limits inactive");
    assert!(d.notes().is_empty(), "{:?}", d.notes());
}

#[test]
fn limit_stops_the_axis_runs_limswi_and_clears_after_mo_sh() {
    let mut d = dmc(&["limit@1"]);
    load(&mut d, &handlers(HOME + 40_000));
    ask(&mut d, "XQ #M");
    d.advance_to(30_000.0);
    // The controller stops the axis itself (#LIMSWI entry), stop code 2; the routine ends with
    // RE (the MC trippoint cleared: RE 0), and the program goes on after MC.
    let said = texts(&mut d);
    assert_eq!(said, ["LIMSWI 0 2", "AFTER MC 02"]);
    let tpa = d.tp(0);
    assert!(tpa > HOME + 10_000 && tpa < HOME + 40_000, "stopped about halfway: {tpa}");
    assert_eq!(ask(&mut d, "MG _LFA,_LRA"), " 0.0000 1.0000\r\n:");
    assert_eq!(ask(&mut d, "TS A"), " 7\r\n:", "bit 3 clear: the forward limit is active");
    ask(&mut d, "PAA=2600000");
    assert_eq!(ask(&mut d, "BGA"), "?");
    assert_eq!(ask(&mut d, "TC1"), "22 Begin not possible due to Limit Switch\r\n:");
    ask(&mut d, "PAA=2524480");
    assert_eq!(ask(&mut d, "BGA"), ":", "away from the limit is allowed");
    d.advance_to(40_000.0);
    ask(&mut d, "SH A");
    assert_eq!(ask(&mut d, "MG _LFA"), " 0.0000\r\n:", "SH on a servoed axis clears nothing");
    ask(&mut d, "MO A");
    ask(&mut d, "SH A");
    assert_eq!(ask(&mut d, "MG _LFA"), " 1.0000\r\n:", "cleared when servoed again after MO");
    assert!(d.notes().is_empty(), "{:?}", d.notes());
}

#[test]
fn poserr_sets_ts_bit_6_and_runs_poserr_which_ends_with_re() {
    let mut d = dmc(&["poserr@1"]);
    // A move of B with the handlers of the program above.
    let text = handlers(HOME).replace("TWA=2000\rPAA=", "PAB=2564480\rPAA=").replace("BGA\rMCA", "BG AB\rMC AB");
    load(&mut d, &text);
    ask(&mut d, "XQ #M");
    d.advance_to(1_200.0);
    // Halfway through, B's error jumps beyond ER: TS bit 6, #POSERR; the routine stops and
    // turns B off, RE returns to the MC, which clears (B is not profiling any more).
    let said = texts(&mut d);
    assert_eq!(said[0], "POSERR 207", "bit 7 moving, bit 6, limits inactive, home high, latch");
    d.advance_to(5_000.0);
    assert!(d.te(1) > 16_384, "{}", d.te(1));
    assert_eq!(ask(&mut d, "MG _MOB"), " 1.0000\r\n:");
    assert!(!d.program_running());
    assert_eq!(ask(&mut d, "TS B"), " 111\r\n:", "off, error beyond ER");
    ask(&mut d, "SH B");
    assert_eq!(ask(&mut d, "TE B"), " 0\r\n:", "SH takes the command at the encoder");
}

#[test]
fn an_ending_against_the_reference_is_noted_and_re_1_restores_the_trippoint() {
    let mut d = dmc(&["limit@1"]);
    let text = handlers(HOME + 40_000).replace("MG \"LIMSWI \",_LFA{F1.0},\" \",_SCA{F1.0}\rRE\r", "EN\r");
    load(&mut d, &text);
    ask(&mut d, "XQ #M");
    d.advance_to(30_000.0);
    assert_eq!(d.notes(), ["#LIMSWI ended with EN; the reference says RE"]);
    // RE 1: "restores the interrupted trippoint": the WT goes on to its end.
    let mut d = dmc(&[]);
    load(&mut d, "#M\rSB 1\rWT 1000\rMG \"DONE \",TIME{F4.0}\rEN\r#POSERR\rMG \"P\"\rSHB\rRE 1\r");
    ask(&mut d, "XQ #M");
    d.advance_to(100.0);
    d.axes[1].tp -= 20_000;
    d.axes[1].motor_off = false;
    d.advance_to(2_000.0);
    let said = texts(&mut d);
    assert_eq!(said[0], "P");
    assert!(said[1].starts_with("DONE 10"), "the wait ran to its end: {said:?}");
}

#[test]
fn cmderr_takes_a_program_error_and_en_resumes_after_it() {
    let mut d = dmc(&[]);
    load(&mut d, "#M\rPA 1.5\rMG \"NEXT\"\rEN\r#CMDERR\rMG \"CMDERR \",_TC{F2.0},\" \",_ED{F2.0}\rEN\r");
    ask(&mut d, "XQ #M");
    d.advance_to(100.0);
    assert_eq!(texts(&mut d), ["CMDERR 06 01", "NEXT"]);
    // #CMDERR "will only run from errors generated within embedded DMC code".
    load(&mut d, "#CMDERR\rMG \"NO\"\rEN\r");
    ask(&mut d, "PA 1.5");
    d.advance_to(200.0);
    assert!(texts(&mut d).is_empty());
}

#[test]
fn ai_waits_on_the_input_level_and_flow_commands_run() {
    let mut d = dmc(&[]);
    // AI: a level ("until specified input is at desired logic level"); inputs read high idle.
    load(
        &mut d,
        "#M\rAI -3\rMG \"LOW\"\rAI 3\rMG \"HIGH\"\rN=0\r#L\rN=N+1\rIF (N=2)\rMG \"TWO\"\rELSE\rJS #S\rENDIF\r\
         JP #L,N<3\rEN\r#S\rMG \"S\",N{F1.0}\rEN\r",
    );
    ask(&mut d, "XQ #M");
    d.advance_to(100.0);
    assert!(texts(&mut d).is_empty(), "input 3 is high: AI -3 waits");
    assert_eq!(d.waiting_for_input(), Some((3, false)));
    ask(&mut d, "SIMIN 3,0");
    d.advance_to(200.0);
    assert_eq!(texts(&mut d), ["LOW"]);
    d.set_input(3, true);
    d.advance_to(300.0);
    assert_eq!(texts(&mut d), ["HIGH", "S1", "TWO", "S3"]);
    assert_eq!(ask(&mut d, "AI 3"), "?", "a trippoint from the host");
    assert_eq!(ask(&mut d, "SB 9"), "?", "SB entry: at most 8 on a 1-4 axis controller");
    // JS "can be nested, called up to 16 deep".
    load(&mut d, "#M\rJS #M\rEN\r");
    ask(&mut d, "XQ #M");
    d.advance_to(1_000.0);
    assert_eq!(ask(&mut d, "TC1"), "12 Subroutine more than 16 deep\r\n:");
}

#[test]
fn the_drop_and_slow_faults_name_the_commanding_handle() {
    let mut d = dmc(&["drop@1", "slow@2", "stall@3"]);
    ask(&mut d, "SH ABC");
    assert_eq!(String::from_utf8(d.host_command(2, "BG A").bytes()).unwrap(), ":");
    assert_eq!(d.take_events(), [dmc::Event::CloseHandle(2)]);
    d.advance_to(100.0);
    d.host_command(4, "BG A");
    assert_eq!(d.take_events(), [dmc::Event::SlowHandle(4)]);
    d.advance_to(200.0);
    ask(&mut d, "BG B");
    assert_eq!(d.notes(), ["fault stall@3: axis A is not in move 3"]);
}

// ----- over TCP, in-process -----

/// A raw test link: one command, its whole reply.
struct Link(TcpStream);

impl Link {
    fn open(ctl: &SimController) -> Link {
        let s = TcpStream::connect(ctl.local_addr()).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        Link(s)
    }

    fn cmd(&mut self, c: &str) -> String {
        self.0.write_all(format!("{c}\r").as_bytes()).unwrap();
        self.reply()
    }

    /// Bytes up to a reply's end: `:` or `?` with nothing pending.
    fn reply(&mut self) -> String {
        let mut got = Vec::new();
        let mut b = [0u8; 1];
        loop {
            match self.0.read(&mut b) {
                Ok(1) => got.push(b[0]),
                _ => return String::from_utf8_lossy(&got).into_owned() + "<no reply>",
            }
            let end = got.ends_with(b"\r\n:") || got == b":" || got == b"?";
            if end {
                return String::from_utf8_lossy(&got).into_owned();
            }
        }
    }

    /// One unsolicited line (raw bytes, line end included).
    fn line(&mut self) -> Vec<u8> {
        let mut got = Vec::new();
        let mut b = [0u8; 1];
        while !got.ends_with(b"\n") && !got.ends_with(&[b'\n' | 0x80]) {
            match self.0.read(&mut b) {
                Ok(1) => got.push(b[0]),
                _ => break,
            }
        }
        got
    }
}

fn number(reply: &str) -> f64 {
    reply.trim_end_matches("\r\n:").trim().parse().unwrap_or_else(|_| panic!("not a number: {reply:?}"))
}

fn controller(f: impl FnOnce(&mut ControllerConfig)) -> SimController {
    let mut cfg = ControllerConfig::new("127.0.0.1:0".parse().unwrap(), Scenario::Fig4, 5);
    cfg.time_scale = 50.0;
    cfg.max_runtime = Duration::from_secs(60);
    f(&mut cfg);
    SimController::start(cfg).unwrap()
}

/// Poll until the predicate holds (bounded).
fn poll(link: &mut Link, cmd: &str, done: impl Fn(&str) -> bool) -> String {
    for _ in 0..500 {
        let r = link.cmd(cmd);
        if done(&r) {
            return r;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("{cmd} never satisfied");
}

#[test]
fn a_whole_move_over_tcp_with_the_tracker_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tracker.csv");
    let mut ctl = controller(|c| {
        c.tracker_out = Some(path.clone());
        c.assist_rounds = 1;
        c.tracker_um = 0.0;
    });
    let pose0 = ctl.state().true_pose;
    let before_rows = std::fs::read_to_string(&path).unwrap().lines().count();
    assert_eq!(before_rows, 1 + crate::sim::stage::assistant_labels().len());
    let mut a = Link::open(&ctl);
    assert!(a.cmd("\u{12}\u{16}").starts_with("DMC4040 Rev 1.3h (prrcal simulated controller, fig4 seed 5)"));
    let home: Vec<i64> = a.cmd("TP").trim_end_matches("\r\n:").split(',').map(|v| v.trim().parse().unwrap()).collect();
    assert_eq!(home.len(), 4);
    assert_eq!(home[3], 0);
    assert_eq!(a.cmd("SH ABC"), ":");
    let target = [home[0] + 20_000, home[1] - 10_000, home[2] + 5_000];
    assert_eq!(a.cmd(&format!("PA {},{},{};BG ABC", target[0], target[1], target[2])), ":");
    assert_eq!(a.reply(), ":", "each command on the line answered");
    poll(&mut a, "MG _BGA+_BGB+_BGC", |r| number(r) == 0.0);
    let ts = a.cmd("TS ABC");
    assert!(ts.split(',').all(|v| number(v) as i64 & 128 == 0), "{ts}");
    let tp: Vec<i64> =
        a.cmd("TP ABC").trim_end_matches("\r\n:").split(',').map(|v| v.trim().parse().unwrap()).collect();
    for k in 0..3 {
        let off = tp[k] - target[k];
        assert!(off.abs() <= bench_plant::SETTLE_COUNTS, "axis {k}: {off} counts off");
    }
    assert!(tp.iter().zip(&target).any(|(t, c)| t != c), "the servo settles a few counts off");
    // The tracker's four rows after the stable-point time.
    for _ in 0..500 {
        if ctl.state().tracker_measurements == 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<&str> = text.lines().skip(before_rows).collect();
    assert_eq!(rows.iter().map(|r| r.split(',').next().unwrap()).collect::<Vec<_>>(), ["P", "C1", "C2", "C3"]);
    let st = ctl.state();
    assert_eq!((st.moves, st.motors_off), (1, [false, false, false, true]));
    assert_eq!(st.handles, ['A']);
    // The platform truly moved: P's displacement in the tracker's (rigid) frame is the true
    // pose's (noise-free tracker here).
    let xyz = |row: &str| -> Vec<f64> { row.split(',').skip(1).map(|v| v.parse().unwrap()).collect() };
    let p_home = text.lines().find(|l| l.starts_with("P,")).map(xyz).unwrap();
    let p_now = xyz(rows[0]);
    let seen = (0..3).map(|i| (p_now[i] - p_home[i]).powi(2)).sum::<f64>().sqrt();
    let truth = (st.true_pose.x - pose0.x).hypot(st.true_pose.y - pose0.y);
    assert!(truth > 0.3 && (seen - truth).abs() < 1e-9, "{seen} {truth}");
    ctl.stop();
    assert!(!ctl.is_running());
}

#[test]
fn handles_cf_routing_and_the_top_bit() {
    let mut ctl = controller(|_| {});
    let mut a = Link::open(&ctl);
    let mut b = Link::open(&ctl);
    assert_eq!(a.cmd("WH"), "IHA\r\n:");
    assert_eq!(b.cmd("WH"), "IHB\r\n:");
    // DL, then QD, then XQ: the program's MG lines arrive on the CF handle.
    a.0.write_all(b"DL\r#P\rMG \"V \",V[0]{F2.0},\" \",V[1]{F2.0}\rEN\r\\").unwrap();
    assert_eq!(a.reply(), ":");
    assert_eq!(a.cmd("DM V[2]"), ":");
    a.0.write_all(b"QD V[],0,1\r4,5\\").unwrap();
    assert_eq!(a.reply(), ":");
    assert_eq!(a.cmd("CF B"), ":");
    assert_eq!(a.cmd("XQ #P"), ":");
    // Power-up CW 1: the top bit of every unsolicited character set.
    let raw = b.line();
    assert_eq!(raw, b"V 04 05\r\n".iter().map(|c| c | 0x80).collect::<Vec<u8>>());
    assert_eq!(a.cmd("CW 2"), ":");
    assert_eq!(a.cmd("XQ #P"), ":");
    assert_eq!(b.line(), b"V 04 05\r\n");
    // Eight handles; a ninth is closed at once; a freed letter is reused.
    let mut more: Vec<Link> = (0..6).map(|_| Link::open(&ctl)).collect();
    assert_eq!(more[5].cmd("WH"), "IHH\r\n:");
    let mut ninth = TcpStream::connect(ctl.local_addr()).unwrap();
    ninth.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let _ = ninth.write_all(b"WH\r");
    let mut buf = [0u8; 8];
    assert!(matches!(ninth.read(&mut buf), Ok(0) | Err(_)), "the ninth connection is closed");
    drop(more.remove(2)); // handle E
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(Link::open(&ctl).cmd("WH"), "IHE\r\n:");
    assert!(a.cmd("TH").contains("IHB TCP PORT"));
    ctl.stop();
}

#[test]
fn the_drop_fault_closes_the_handle_and_the_move_goes_on() {
    let mut ctl = controller(|c| c.faults = vec!["drop@1".parse().unwrap()]);
    let mut a = Link::open(&ctl);
    a.cmd("SH ABC");
    a.cmd("PAA=2600000");
    a.0.write_all(b"BG A\r").unwrap();
    let mut buf = [0u8; 8];
    assert!(matches!(a.0.read(&mut buf), Ok(0) | Err(_)), "the connection ended");
    for _ in 0..200 {
        if ctl.state().handles.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut b = Link::open(&ctl);
    assert_eq!(b.cmd("WH"), "IHA\r\n:", "the freed letter");
    poll(&mut b, "MG _BGA", |r| number(r) == 0.0);
    assert!((number(&b.cmd("TPA")) - 2_600_000.0).abs() <= 5.0, "the controller kept running the move");
    assert_eq!(ctl.state().moves, 1);
    ctl.stop();
}

#[test]
fn the_slow_fault_delays_every_reply_of_that_handle() {
    let mut ctl = controller(|c| {
        c.faults = vec!["slow@1".parse().unwrap()];
        c.slow_ms = 1_500;
    });
    let mut a = Link::open(&ctl);
    let mut b = Link::open(&ctl);
    a.cmd("SH ABC");
    a.0.write_all(b"BG A\r").unwrap();
    a.0.set_read_timeout(Some(Duration::from_millis(300))).unwrap();
    let mut buf = [0u8; 8];
    assert!(a.0.read(&mut buf).is_err(), "no reply yet");
    a.0.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(a.reply(), ":", "the BG's reply, late");
    assert_eq!(b.cmd("WH"), "IHB\r\n:", "other handles answer at once");
    ctl.stop();
}

#[test]
fn stall_and_poserr_are_seen_by_a_polling_host_and_in_the_state() {
    let mut ctl = controller(|c| c.faults = vec!["stall@1".parse().unwrap(), "poserr@2".parse().unwrap()]);
    let mut a = Link::open(&ctl);
    a.cmd("SH ABC");
    a.cmd("PAA=2600000");
    a.cmd("BG A");
    poll(&mut a, "MG _BGA", |r| number(r) == 0.0);
    let te = number(&a.cmd("TEA"));
    assert!((te - 1000.0).abs() <= 5.0, "profile done, 1,000 counts short: {te}");
    assert_eq!(number(&a.cmd("TSA")) as i64 & 64, 0, "within ER");
    a.cmd("SH A");
    a.cmd("PAB=2600000");
    a.cmd("BG B");
    poll(&mut a, "TSB", |r| number(r) as i64 & 64 == 64);
    a.cmd("ST B");
    a.cmd("MO");
    let st = ctl.state();
    assert_eq!(st.motors_off, [true; 4]);
    assert!(st.position_errors[1] > 16_384);
    assert_eq!(st.moves, 2);
    ctl.stop();
}
