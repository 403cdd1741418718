//! The automatic subroutines, the trippoints and the faults, on the controller itself.

use super::*;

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
