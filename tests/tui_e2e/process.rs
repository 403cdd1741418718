//! The binary's processes beside the pane: prrcal run to its end, its process id and exit
//! status, signals, and the simulated Galil controller (with its emScon tracker) it drives.

use super::driver::{Tmux, prrcal};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// prrcal run in `dir` to its end: whether it succeeded, and what it wrote (stdout, stderr).
pub fn run(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(prrcal()).current_dir(dir).args(args).output().expect("prrcal runs");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

/// prrcal in a pane, its process id written to `pid` (`exec` keeps it), the terminal's mode
/// said after it ends.
pub fn start_with_pid(dir: &Path, args: &str) -> Tmux {
    let cmd = format!(
        "sh -c 'echo $$ > pid; exec {} {args}'; echo sig-exit-$?; stty -a | tr ' ' '\\n' | grep -x -e icanon -e -icanon | sed 's/^/mode-/'",
        prrcal().display()
    );
    Tmux::start(dir, &cmd, 100, 30)
}

pub fn signal(dir: &Path, sig: &str) {
    let pid = std::fs::read_to_string(dir.join("pid")).unwrap();
    let ok = Command::new("kill").args([sig, pid.trim()]).status().unwrap();
    assert!(ok.success(), "kill {sig} {pid}");
}

/// prrcal's process id: the one child of the shell whose id is in `shpid`.
pub fn prrcal_pid(dir: &Path) -> String {
    let t0 = Instant::now();
    loop {
        if let Ok(sh) = std::fs::read_to_string(dir.join("shpid")) {
            let sh = sh.trim();
            let children = std::fs::read_to_string(format!("/proc/{sh}/task/{sh}/children")).unwrap_or_default();
            if let Some(pid) = children.split_whitespace().next() {
                return pid.to_string();
            }
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "prrcal's process was not found");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The exit status prrcal ended with (the shell writes it), waited for a little.
pub fn exit_status(dir: &Path) -> String {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(5) {
        if let Ok(rc) = std::fs::read_to_string(dir.join("rc"))
            && !rc.trim().is_empty()
        {
            return rc.trim().to_string();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    "(none: the shell wrote no status)".into()
}

/// The process is gone: no /proc entry, or a zombie nobody has reaped yet (it has ended).
fn process_gone(pid: &str) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
    }
}

/// Wait until the process is gone; how long it took, or None after `timeout`.
pub fn gone_within(pid: &str, timeout: Duration) -> Option<Duration> {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if process_gone(pid) {
            return Some(t0.elapsed());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// `prrcal simulate-controller` with its emScon tracker in `d` (the tracker file `track.csv`
/// with 4 assistant rounds), killed when dropped; the controller's and the tracker's addresses.
pub fn galil_and_emscon(d: &Path, stage: &[&str]) -> (Kill, String, String) {
    use std::io::BufRead;
    let mut ctl = Command::new(prrcal())
        .args(["simulate-controller", "--listen", "127.0.0.1:0", "--assist-rounds", "4", "--max-runtime-s", "600"])
        .args(["--emscon-listen", "127.0.0.1:0"])
        .args(stage)
        .arg("--tracker-out")
        .arg(d.join("track.csv"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("simulate-controller starts");
    let mut out = std::io::BufReader::new(ctl.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("listening on ").expect("the port").to_string();
    line.clear();
    out.read_line(&mut line).unwrap();
    let emscon = line.trim().strip_prefix("emscon listening on ").expect("the emScon port").to_string();
    (Kill(ctl), addr, emscon)
}

/// `prrcal simulate-controller` in `d` (its tracker file `track.csv` with 4 assistant rounds,
/// its log `log.csv`), killed when dropped; and its address.
pub fn galil_controller(d: &Path, stage: &[&str], tracker: &[&str]) -> (Kill, String) {
    use std::io::BufRead;
    let mut ctl = Command::new(prrcal())
        .args(["simulate-controller", "--listen", "127.0.0.1:0", "--assist-rounds", "4", "--max-runtime-s", "600"])
        .args(stage)
        .args(tracker)
        .arg("--tracker-log")
        .arg(d.join("log.csv"))
        .arg("--tracker-out")
        .arg(d.join("track.csv"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("simulate-controller starts");
    let mut line = String::new();
    std::io::BufReader::new(ctl.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("listening on ").expect("the port").to_string();
    (Kill(ctl), addr)
}

/// A child process, killed (and reaped) when dropped.
pub struct Kill(std::process::Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One command to the controller at `addr` on a handle of its own; the reply's data.
pub fn ask(addr: &str, cmd: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(format!("{cmd}\r").as_bytes()).unwrap();
    let mut buf = Vec::new();
    let mut b = [0u8; 1];
    while s.read(&mut b).unwrap_or(0) == 1 {
        buf.push(b[0]);
        if buf == b":" || buf == b"?" || buf.ends_with(b"\r\n:") {
            break;
        }
    }
    String::from_utf8_lossy(&buf).trim_end_matches(':').trim().to_string()
}
