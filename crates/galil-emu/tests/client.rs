//! The link and the host's moves against the simulated controller, where it follows Galil's
//! documents rather than prrcal's habits: a controller left with `CF` on a handle, another
//! client, `MC`'s "reach or pass", a limit judged by the axis's own direction, `ST` then `MO`.

use prrcal_bench::galil::{Axes, LinkError, LinkTimeouts};
use prrcal_bench::host_moves::{BenchFault, HostMoves, MoveSettings};
use prrcal_galil_emu::{ControllerConfig, SimController};
use prrcal_sim::scenario::Scenario;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

fn controller(f: impl FnOnce(&mut ControllerConfig)) -> SimController {
    let mut cfg = ControllerConfig::new("127.0.0.1:0".parse().unwrap(), Scenario::Fig4, 5);
    cfg.time_scale = 50.0;
    cfg.max_runtime = Duration::from_secs(120);
    f(&mut cfg);
    SimController::start(cfg).unwrap()
}

/// Another client's raw connection: one command, its whole reply.
struct Raw(TcpStream);

impl Raw {
    fn open(ctl: &SimController) -> Raw {
        let s = TcpStream::connect(ctl.local_addr()).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        Raw(s)
    }

    fn send(&mut self, bytes: &[u8]) -> String {
        self.0.write_all(bytes).unwrap();
        let mut got = Vec::new();
        let mut b = [0u8; 1];
        loop {
            match self.0.read(&mut b) {
                Ok(1) if b[0] & 0x80 != 0 => continue,
                Ok(1) => got.push(b[0]),
                _ => return String::from_utf8_lossy(&got).into_owned() + "<no reply>",
            }
            if got.ends_with(b"\r\n:") || got == b":" || got == b"?" {
                return String::from_utf8_lossy(&got).into_owned();
            }
        }
    }

    fn cmd(&mut self, c: &str) -> String {
        self.send(format!("{c}\r").as_bytes())
    }
}

fn moves(ctl: &SimController) -> Result<HostMoves, LinkError> {
    let t = LinkTimeouts { connect: Duration::from_secs(2), reply: Duration::from_secs(2) };
    HostMoves::connect(ctl.local_addr(), Axes::default(), MoveSettings::default(), t)
}

/// A program left running by another client, talking every 10 ms of simulated time.
fn leave_a_talking_program(ctl: &SimController) {
    let mut other = Raw::open(ctl);
    assert_eq!(other.send(b"DL\r#TALK\rMG \"PRR T 9 1 2 3\"\rWT 10\rJP #TALK\r\\"), ":");
    assert_eq!(other.cmd("XQ #TALK"), ":");
    drop(other);
    std::thread::sleep(Duration::from_millis(200));
}

#[test]
fn a_controller_left_with_cf_on_the_new_command_handle_connects_every_time() {
    // CF is the controller's, not a handle's: here it names A, the handle prrcal is given
    // first, and a program talks all the while (CW 1 at power-up: top bit set).
    let ctl = controller(|c| c.cf_at_start = 'A');
    leave_a_talking_program(&ctl);
    for attempt in 1..=3 {
        let m = moves(&ctl).unwrap_or_else(|e| panic!("connect {attempt}: {e}"));
        assert_eq!(m.revision(), ctl.revision(), "connect {attempt}");
        assert_eq!(m.handles(), ("IHA", "IHB"), "connect {attempt}");
        let s = ctl.state();
        assert_eq!((s.unsolicited_port, s.cw), ('B', 1), "routed to the message handle, top bit kept");
        assert!(s.program_running);
    }
}

#[test]
fn a_second_client_is_refused_naming_its_handle() {
    let ctl = controller(|_| {});
    let first = moves(&ctl).unwrap();
    let e = moves(&ctl).unwrap_err();
    assert!(matches!(e, LinkError::OtherClients { .. }), "{e}");
    let text = e.to_string();
    assert!(text.contains("IHA TCP PORT") && text.contains("another client"), "{text}");
    drop(first);
    assert!(moves(&ctl).is_ok(), "the controller is free again once the first client closed");
}

#[test]
fn another_clients_cf_stops_a_program_run_at_once_naming_it() {
    let ctl = controller(|_| {});
    let mut m = moves(&ctl).unwrap();
    let program = "#DIMS\rEN\r#GRID\rWT 600000\rEN";
    let started = Instant::now();
    let thief = std::thread::spawn({
        let addr = ctl.local_addr();
        move || {
            std::thread::sleep(Duration::from_millis(500));
            let s = TcpStream::connect(addr).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
            let mut r = Raw(s);
            assert_eq!(r.cmd("CF I"), ":");
            std::thread::sleep(Duration::from_secs(3));
        }
    });
    let r = prrcal_bench::program_mode::run_program(&mut m, program, &[], Duration::from_secs(60), &mut |_| Ok(()));
    let e = r.unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(4), "seen within the routing check: {:?}", started.elapsed());
    let text = e.to_string();
    assert!(matches!(e.fault, BenchFault::Link(LinkError::Rerouted { .. })), "{text}");
    assert!(text.contains("IHB") && text.contains("IHC") && text.contains("CF"), "{text}");
    assert!(!ctl.state().program_running, "the program was halted");
    thief.join().unwrap();
}

/// A servo that comes to rest `by` counts past every target (an overshoot that stays).
struct Overshoot {
    by: i64,
}

impl prrcal_galil_emu::plant::Plant for Overshoot {
    fn settle(&mut self, _: usize, axes: &[prrcal_galil_emu::plant::AxisNow]) -> Vec<i64> {
        axes.iter()
            .map(|a| if a.settling { a.proposed + self.by * (a.commanded - a.before).signum() } else { a.proposed })
            .collect()
    }
}

#[test]
fn the_emulators_mc_is_satisfied_by_an_overshoot_and_not_by_falling_short() {
    use prrcal_galil_emu::dmc::{Dmc, DmcConfig};
    const HOME: i64 = 2_524_480;
    let program = |target: i64| {
        format!(
            "#M\rSH ABC\rTWA=2000\rPAA={target}\rBGA\rMCA\rMG \"AFTER MC \",_SCA{{F2.0}}\rEN\r\
             #MCTIME\rMG \"MCTIME \",_TEA{{F5.0}}\rEN\r"
        )
    };
    let run = |by: i64, faults: &[&str]| -> Vec<String> {
        let faults = faults.iter().map(|f| f.parse().unwrap()).collect();
        let cfg = DmcConfig::dmc4040("DMC4040 (test)".into(), faults);
        let mut d = Dmc::new(cfg, Overshoot { by }, &[HOME, HOME, HOME, 0]);
        assert_eq!(d.download(&program(HOME + 40_000), false), prrcal_galil_emu::dmc::Reply::Ok);
        let _ = d.host_command(0, "XQ #M");
        d.advance_to(30_000.0);
        d.take_unsolicited().into_iter().map(|u| u.text.trim_end().to_string()).collect()
    };
    // MC entry: profile done AND the encoder "has reached the specified position"; #MCTIME
    // runs when it does "not reach or pass the target": 500 counts past has passed it.
    assert_eq!(run(500, &[]), ["AFTER MC 01"]);
    assert_eq!(run(3, &[]), ["AFTER MC 01"]);
    // 1,000 counts short (the stall fault) never reaches it: TW, stop code 99, #MCTIME.
    assert_eq!(run(0, &["stall@1"]), ["MCTIME 01000", "AFTER MC 99"]);
}

#[test]
fn st_then_mo_waits_for_the_whole_deceleration() {
    // Real time (scale 1): a deceleration of 6.5 s, longer than the fixed 5 s prrcal used to
    // allow before MO (which would cut it: stop code 1 instead of ST's 4).
    let ctl = controller(|c| c.time_scale = 1.0);
    let mut m = moves(&ctl).unwrap();
    let link = &mut m.controller().link;
    let a = ctl.state().encoders[0];
    for c in ["SH ABC", "SPA=20000", "ACA=1024000", "DCA=3072", &format!("PAA={}", a + 400_000), "BG A"] {
        link.command(c).unwrap_or_else(|e| panic!("{c}: {e}"));
    }
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    m.make_safe().unwrap();
    let took = t0.elapsed();
    let s = ctl.state();
    assert!(!s.moving[0] && s.motors_off[0], "{s:?}");
    assert_eq!(s.stop_codes[0], 4, "ST's decelerated stop ran to its end (MO on a moving axis gives 1)");
    assert!(took > Duration::from_secs(6), "waited for the deceleration: {took:?}");
}

/// A controller whose axis B profiles for ever (`TS` bit 7 stays set until `MO`), on
/// 127.0.0.1: the command handle (first connection) and the message handle.
fn never_ending_profile() -> std::net::SocketAddr {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    std::thread::spawn(move || {
        for (handle, conn) in l.incoming().take(2).enumerate() {
            let Ok(mut c) = conn else { return };
            std::thread::spawn(move || {
                let (mut buf, mut chunk, mut off) = (Vec::new(), [0u8; 256], false);
                while let Ok(n @ 1..) = c.read(&mut chunk) {
                    buf.extend_from_slice(&chunk[..n]);
                    while let Some(i) = buf.iter().position(|&b| b == b'\r') {
                        let cmd: Vec<u8> = buf.drain(..=i).collect();
                        let cmd = String::from_utf8_lossy(&cmd[..cmd.len() - 1]).into_owned();
                        off |= cmd.starts_with("MO");
                        let r = match cmd.as_str() {
                            "WH" => format!("IH{}\r\n:", ['A', 'B'][handle]),
                            "\x12\x16" => "DMC4040 Rev 1.3h (never-ending B)\r\n:".into(),
                            "TH" => "IHA TCP PORT 23 TO IP ADDRESS 127,0,0,1 PORT 1\r\nIHB TCP PORT 23 TO IP ADDRESS \
                                     127,0,0,1 PORT 2\r\nIHC AVAILABLE\r\n:"
                                .into(),
                            "TP" => " 2524480, 2524480, 2524480, 0\r\n:".into(),
                            "TE" => " 0, 0, 0, 0\r\n:".into(),
                            "TS" if off => " 47, 47, 47, 47\r\n:".into(),
                            "TS" => " 15, 143, 15, 15\r\n:".into(),
                            c if c.starts_with("MG _SP") => " 40000.0000\r\n:".into(),
                            c if c.starts_with("MG _DC") => " 400000.0000\r\n:".into(),
                            _ => ":".into(),
                        };
                        if c.write_all(r.as_bytes()).is_err() {
                            return;
                        }
                    }
                }
            });
        }
    });
    addr
}

#[test]
fn a_profile_that_never_ends_names_its_axis() {
    let t = LinkTimeouts { connect: Duration::from_secs(2), reply: Duration::from_secs(2) };
    let mut m = HostMoves::connect(never_ending_profile(), Axes::default(), MoveSettings::default(), t).unwrap();
    let q = prrcal_core::model::Joints([126.224, 126.2245, 126.224]);
    let e = m.move_to(&q).unwrap_err();
    assert!(matches!(e.fault, BenchFault::NoMotionComplete { axis: 'B', chain: 2, .. }), "{e}");
    let text = e.to_string();
    assert!(text.starts_with("stall: the profile of axis B (chain 2) did not end"), "{text}");
    assert!(text.contains("motors off"), "made safe: {text}");
}
