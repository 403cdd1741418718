//! The controller over TCP, in-process: moves, handles, the faults a polling host sees.

use super::*;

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
