//! Whether the workbench's terminal is still there. When it goes away (an SSH session
//! dropped, `tmux kill-server`) the tty hangs up: a read returns end of file or EIO from then
//! on, and poll(2) reports POLLHUP. crossterm's reader neither reports nor stops on either (it
//! reads again at once, for ever: a core spun at 100 % with the loops that would see a signal
//! never reached), so the workbench asks the tty itself before it lets crossterm read, and
//! each screen's loop asks again on every tick.

use std::time::Duration;

/// What the tty has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TtyState {
    /// Bytes to read (a key).
    Input,
    /// Nothing within the wait.
    Idle,
    /// Hung up or closed: the terminal is gone.
    Gone,
}

/// The terminal crossterm reads: standard input when it is a terminal, else `/dev/tty` (as
/// crossterm chooses).
pub struct Tty {
    #[cfg(unix)]
    fd: std::os::fd::RawFd,
    #[cfg(unix)]
    _file: Option<std::fs::File>,
}

impl Tty {
    #[cfg(unix)]
    pub fn open() -> Option<Tty> {
        use std::io::IsTerminal;
        use std::os::fd::AsRawFd;
        if std::io::stdin().is_terminal() {
            return Some(Tty { fd: std::io::stdin().as_raw_fd(), _file: None });
        }
        let f = std::fs::OpenOptions::new().read(true).open("/dev/tty").ok()?;
        Some(Tty { fd: f.as_raw_fd(), _file: Some(f) })
    }

    #[cfg(not(unix))]
    pub fn open() -> Option<Tty> {
        None
    }

    /// Wait up to `wait` for input, or see that the terminal is gone.
    #[cfg(unix)]
    pub fn wait(&self, wait: Duration) -> TtyState {
        let mut p = libc::pollfd { fd: self.fd, events: libc::POLLIN, revents: 0 };
        let ms = wait.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: one pollfd, valid for the call; the descriptor is owned by this Tty (or is
        // standard input, open for the whole process).
        let n = unsafe { libc::poll(&mut p, 1, ms) };
        if n < 0 {
            return match std::io::Error::last_os_error().kind() {
                std::io::ErrorKind::Interrupted => TtyState::Idle,
                _ => TtyState::Gone,
            };
        }
        if p.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
            TtyState::Gone
        } else if p.revents & libc::POLLIN != 0 {
            TtyState::Input
        } else {
            TtyState::Idle
        }
    }

    #[cfg(not(unix))]
    pub fn wait(&self, _: Duration) -> TtyState {
        TtyState::Idle
    }
}
