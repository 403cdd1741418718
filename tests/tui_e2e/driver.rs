//! The tmux driver of the real terminal: a session per pane that the binary runs in, its
//! screen polled (never a blind sleep), keys sent; and a tmux server of its own for the
//! tests that take the terminal away.

use super::audit;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The binary under test.
pub fn prrcal() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_prrcal"))
}

fn have_tmux() -> bool {
    Command::new("tmux").arg("-V").output().is_ok_and(|o| o.status.success())
}

pub fn ensure_tmux() -> bool {
    if have_tmux() {
        return true;
    }
    let _ = Command::new("apt-get").args(["install", "-y", "tmux"]).output();
    have_tmux()
}

pub struct Tmux {
    name: String,
}

impl Tmux {
    pub fn start(dir: &Path, cmd: &str, w: u16, h: u16) -> Tmux {
        Tmux::start_with(dir, cmd, w, h, &[])
    }

    pub fn start_with(dir: &Path, cmd: &str, w: u16, h: u16, env: &[(&str, &str)]) -> Tmux {
        // A new name per session: a killed session's server may still be shutting down
        // when the next one starts, and a reused name would race with it.
        static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = STARTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let name = format!("prrcal-e2e-{}-{k}", std::process::id());
        let vars: String = env.iter().map(|(k, v)| format!("{k}='{v}' ")).collect();
        let full = format!("cd '{}' && {vars}{cmd}; echo prrcal-exited-$?; sleep 600", dir.display());
        let mut last = String::new();
        // On a loaded machine tmux's server start can fail transiently: try a few times.
        for attempt in 0..5 {
            let out = Command::new("tmux")
                .args(["new-session", "-d", "-s", &name, "-x", &w.to_string(), "-y", &h.to_string(), &full])
                .env("NO_COLOR", "1")
                .output()
                .expect("tmux runs");
            if out.status.success() {
                return Tmux { name };
            }
            last = format!("attempt {}: {}", attempt + 1, String::from_utf8_lossy(&out.stderr));
            std::thread::sleep(Duration::from_millis(300));
        }
        panic!("tmux new-session failed five times; last: {last}");
    }

    pub fn screen(&self) -> String {
        let out = Command::new("tmux").args(["capture-pane", "-p", "-t", &self.name]).output().expect("capture-pane");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    pub fn keys(&self, keys: &[&str]) {
        for k in keys {
            let ok = Command::new("tmux").args(["send-keys", "-t", &self.name, k]).status().expect("send-keys");
            assert!(ok.success());
        }
    }

    /// Poll the screen until it shows `text` (never a blind sleep).
    pub fn wait_for(&self, text: &str, timeout: Duration) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(text) {
                return s;
            }
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}`; the screen shows:\n{s}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Tmux {
    /// Poll until the screen is the same twice, 250 ms apart, with no job running (the
    /// sidebar says "running:" while one is).
    pub fn settle(&self, timeout: Duration) -> String {
        let t0 = Instant::now();
        let mut last = self.screen();
        loop {
            std::thread::sleep(Duration::from_millis(250));
            let now = self.screen();
            if now == last && !now.contains("running:") {
                return now;
            }
            assert!(t0.elapsed() < timeout, "the screen did not settle in {timeout:?}:\n{now}");
            last = now;
        }
    }

    /// Poll until the screen is not `before` (a key took effect), at most `timeout`.
    pub fn changed_from(&self, before: &str, timeout: Duration) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if self.screen() != before {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }

    /// The settled screen has no cut line: each row the binary recorded (audit) is whole on
    /// the real terminal. Retried while the screen and the records are mid-frame.
    pub fn assert_whole(&self, audit_file: &Path, what: &str) {
        let t0 = Instant::now();
        loop {
            let before = self.settle(Duration::from_secs(120));
            let records = audit::decode(&std::fs::read_to_string(audit_file).unwrap_or_default());
            let after = self.screen();
            let rows: Vec<String> = after.lines().map(str::to_string).collect();
            let cuts = audit::check(&rows, &records);
            if before == after && !records.is_empty() && cuts.is_empty() {
                return;
            }
            assert!(t0.elapsed() < Duration::from_secs(20), "{what}: cut lines {cuts:#?}\n{after}");
            std::thread::sleep(Duration::from_millis(300));
        }
    }

    /// Poll until the screen no longer shows `text`.
    pub fn wait_gone(&self, text: &str, timeout: Duration) {
        let t0 = Instant::now();
        while self.screen().contains(text) {
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}` to go");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux").args(["kill-session", "-t", &self.name]).status();
    }
}

/// The pane's state after prrcal ended: the shell prints whether the terminal is in
/// canonical (cooked) mode, and tmux whether the pane is still on the alternate screen.
pub fn terminal_after(t: &Tmux) -> (bool, String) {
    let out = Command::new("tmux").args(["display", "-p", "-t", &t.name, "#{alternate_on}"]).output().unwrap();
    let alternate = String::from_utf8_lossy(&out.stdout).trim() == "1";
    (alternate, t.screen())
}

/// A tmux server of its own (`-L`): the test kills it whole, as an SSH drop or `tmux
/// kill-server` takes the terminal away, without touching any other tmux server.
pub struct OwnServer {
    socket: String,
}

impl OwnServer {
    pub fn start(dir: &Path, args: &str) -> OwnServer {
        static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = STARTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let socket = format!("prrcal-gone-{}-{k}", std::process::id());
        // The shell ignores SIGHUP, waits for prrcal and writes its exit status to `rc`.
        let cmd = format!(
            "cd '{}' && sh -c 'trap \"\" HUP; echo $$ > shpid; {} {args}; echo $? > rc'",
            dir.display(),
            prrcal().display()
        );
        let ok = Command::new("tmux")
            .args(["-L", &socket, "new-session", "-d", "-s", "s", "-x", "100", "-y", "30", &cmd])
            .env("NO_COLOR", "1")
            .status()
            .expect("tmux runs");
        assert!(ok.success(), "tmux -L {socket} new-session");
        OwnServer { socket }
    }

    pub fn screen(&self) -> String {
        let out = Command::new("tmux").args(["-L", &self.socket, "capture-pane", "-p", "-t", "s"]).output().unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    pub fn wait_for(&self, text: &str, timeout: Duration) {
        let t0 = Instant::now();
        while !self.screen().contains(text) {
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}`:\n{}", self.screen());
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    pub fn keys(&self, k: &str) {
        assert!(Command::new("tmux").args(["-L", &self.socket, "send-keys", "-t", "s", k]).status().unwrap().success());
    }

    pub fn kill(&self) {
        let _ =
            Command::new("tmux").args(["-L", &self.socket, "kill-server"]).stderr(std::process::Stdio::null()).status();
    }
}

impl Drop for OwnServer {
    fn drop(&mut self) {
        self.kill();
    }
}
