//! The link to a Galil controller over Ethernet: two TCP handles, as Galil recommends (DMC-41x3
//! command reference, `CF`: "two Ethernet handles should be used: 1.) The first handle should
//! be used for command-and-response traffic ... 2.) The second handle should be used for
//! unsolicited traffic"). Port 23 (Galil, "Using Socket (TCP/IP or UDP) Communication": "the
//! user should connect on port number 23"); each command ends with a carriage return.
//!
//! `CF` is one setting of the whole controller, not of a handle: it may still name the handle
//! this link has just been given (another client's, or an earlier run's, `CF`), so
//! unsolicited output can arrive on the command handle from the first byte. Hence, on
//! connect, routing comes first: the message handle asks `WH` which handle it is, and the
//! command handle's first command is `CF m`, then `CW 1` (CW entry: "will set the MSB of
//! unsolicited message characters"; solicited characters are never changed), so that any
//! unsolicited byte that still reaches the command handle has its top bit set and is
//! skipped there; the message reader clears the bit. Then the revision string (`^R^V`, the
//! bytes 0x12 0x16), `WH` and `TH` (the other handles in use: another client). Every
//! exchange has a timeout; a `?` is followed by `TC1`, whose text the error carries. A reply
//! that does not come in time leaves the stream out of step (a late `:` would answer the
//! next command), so the link is then closed: the caller reconnects.

use super::reply::{OtherHandle, Reply, complete_reply, error_code, message_lines, other_handles};
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Galil's command port.
pub const GALIL_PORT: u16 = 23;

/// What an exchange with the controller can fail with; each names the command.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinkError {
    #[error("cannot reach the controller at {addr}: {detail}")]
    Connect { addr: String, detail: String },
    #[error("the controller refused `{command}`: error {code} {text}")]
    Refused { command: String, code: u32, text: String },
    #[error("no reply to `{command}` within {waited_ms} ms (the link was closed; reconnect)")]
    Timeout { command: String, waited_ms: u64 },
    #[error("the connection to the controller was lost at `{command}`: {detail}")]
    Lost { command: String, detail: String },
    #[error("`{command}` answered `{data}`: {expected}")]
    Unexpected { command: String, data: String, expected: String },
    #[error(
        "another client is connected to the controller ({list}; TH): it can command the same axes and take the \
         message routing (CF) while prrcal moves them. Close that client (another prrcal run or workbench, a \
         terminal) and connect again"
    )]
    OtherClients { list: String },
    #[error(
        "the controller's unsolicited messages were routed away from prrcal's message handle {ours} to {now} \
         (`_CF`): another client sent CF; the program's lines since then are lost"
    )]
    Rerouted { ours: String, now: String },
}

impl LinkError {
    /// The controller's error code of a refusal.
    pub fn code(&self) -> Option<u32> {
        match self {
            LinkError::Refused { code, .. } => Some(*code),
            _ => None,
        }
    }

    /// The link is gone (or out of step) and must be reopened.
    pub fn is_lost(&self) -> bool {
        matches!(self, LinkError::Timeout { .. } | LinkError::Lost { .. } | LinkError::Connect { .. })
    }
}

/// Timeouts of the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkTimeouts {
    pub connect: Duration,
    /// Of one command's reply.
    pub reply: Duration,
}

impl Default for LinkTimeouts {
    fn default() -> Self {
        LinkTimeouts { connect: Duration::from_secs(3), reply: Duration::from_secs(2) }
    }
}

/// `HOST`, `HOST:PORT` or `[::1]:PORT` (port 23 when none is given) to an address.
pub fn parse_address(text: &str) -> Result<SocketAddr, LinkError> {
    let bad = |detail: String| LinkError::Connect { addr: text.to_string(), detail };
    let t = text.trim();
    if let Ok(a) = t.parse::<SocketAddr>() {
        return Ok(a);
    }
    if let Ok(ip) = t.trim_start_matches('[').trim_end_matches(']').parse::<std::net::IpAddr>() {
        return Ok(SocketAddr::new(ip, GALIL_PORT));
    }
    let with_port = if t.matches(':').count() == 1 { t.to_string() } else { format!("{t}:{GALIL_PORT}") };
    with_port
        .to_socket_addrs()
        .map_err(|e| bad(format!("{e}; expected HOST, HOST:PORT or [IPv6]:PORT")))?
        .next()
        .ok_or_else(|| bad("the name has no address".into()))
}

/// An open link: the command handle and the lines of the message handle.
pub struct Link {
    addr: SocketAddr,
    cmd: TcpStream,
    buf: Vec<u8>,
    messages: Receiver<Result<String, String>>,
    /// The message handle, kept to close it (its reader thread owns a clone).
    message_stream: TcpStream,
    timeouts: LinkTimeouts,
    /// What the controller says it is (`^R^V`).
    pub revision: String,
    /// The handles, as the controller names them (`IHA`, `IHB`).
    pub command_handle: String,
    pub message_handle: String,
    /// Handles other clients held at connect (`TH`).
    others: Vec<OtherHandle>,
    skipped: usize,
    closed: bool,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Link({} {}, {})", self.addr, self.revision, self.command_handle)
    }
}

/// `IHB` to `B`.
fn handle_letter(name: &str) -> Option<char> {
    let l = name.strip_prefix("IH")?;
    let mut c = l.chars();
    let letter = c.next().filter(|c| ('A'..='H').contains(c))?;
    c.next().is_none().then_some(letter)
}

fn open(addr: &SocketAddr, t: &LinkTimeouts) -> Result<TcpStream, LinkError> {
    let s = TcpStream::connect_timeout(addr, t.connect)
        .map_err(|e| LinkError::Connect { addr: addr.to_string(), detail: e.to_string() })?;
    let _ = s.set_nodelay(true);
    Ok(s)
}

/// Send `command` and read its reply on `stream`, with `buf` holding bytes already read.
/// Bytes with the top bit set are unsolicited (`CW 1`), never part of a reply: they go to
/// `unsolicited` (the message handle's reader takes them) and are skipped here.
fn exchange(
    stream: &mut TcpStream,
    buf: &mut Vec<u8>,
    unsolicited: &mut Vec<u8>,
    command: &[u8],
    shown: &str,
    timeout: Duration,
) -> Result<Reply, LinkError> {
    let lost = |e: std::io::Error| LinkError::Lost { command: shown.to_string(), detail: e.to_string() };
    stream.write_all(command).map_err(lost)?;
    let start = Instant::now();
    let mut chunk = [0u8; 4096];
    loop {
        if let Some((reply, used)) = complete_reply(buf) {
            buf.drain(..used);
            return Ok(reply);
        }
        let left = timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Err(LinkError::Timeout { command: shown.to_string(), waited_ms: timeout.as_millis() as u64 });
        }
        stream.set_read_timeout(Some(left.max(Duration::from_millis(1)))).map_err(lost)?;
        match stream.read(&mut chunk) {
            Ok(0) => {
                return Err(LinkError::Lost { command: shown.to_string(), detail: "the controller closed it".into() });
            }
            Ok(n) => {
                for &b in &chunk[..n] {
                    if b & 0x80 != 0 { unsolicited.push(b) } else { buf.push(b) }
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
            Err(e) => return Err(lost(e)),
        }
    }
}

/// The command handle while the link is set up: bytes read ahead of a reply, and the
/// unsolicited bytes read on it (CF still naming it), skipped.
struct Setup {
    cmd: TcpStream,
    buf: Vec<u8>,
    skipped: Vec<u8>,
    timeout: Duration,
}

impl Setup {
    /// The data of `command`'s reply (`refused` when it is refused).
    fn answer(&mut self, command: &[u8], shown: &str, refused: &str) -> Result<String, LinkError> {
        Ok(match exchange(&mut self.cmd, &mut self.buf, &mut self.skipped, command, shown, self.timeout)? {
            Reply::Done(d) => d,
            Reply::Refused => refused.to_string(),
        })
    }

    /// A setting that must take; its `:` may come after unsolicited bytes, skipped by their
    /// top bit.
    fn set(&mut self, c: &str) -> Result<(), LinkError> {
        let bytes = format!("{c}\r");
        match exchange(&mut self.cmd, &mut self.buf, &mut self.skipped, bytes.as_bytes(), c, self.timeout)? {
            Reply::Done(_) => Ok(()),
            Reply::Refused => {
                // TC1 says why, as for any refused command.
                let tc1 = exchange(&mut self.cmd, &mut self.buf, &mut self.skipped, b"TC1\r", "TC1", self.timeout);
                let (code, text) = match tc1 {
                    Ok(Reply::Done(d)) => error_code(&d),
                    _ => (None, "(TC1 gave no reason)".into()),
                };
                Err(LinkError::Refused { command: c.into(), code: code.unwrap_or(0), text })
            }
        }
    }
}

/// Ask the message handle which handle it is (`WH`); what else it reads goes to `early`.
fn ask_message_handle(
    msg: &mut TcpStream,
    mbuf: &mut Vec<u8>,
    early: &mut Vec<u8>,
    addr: &SocketAddr,
    timeout: Duration,
) -> Result<String, LinkError> {
    // A controller has 8 handles; a connection beyond them is closed at once (TH entry:
    // with none AVAILABLE "the controller will be unable to create or accept more
    // Ethernet connections").
    let full = |e: LinkError| match e {
        LinkError::Lost { .. } => LinkError::Connect {
            addr: addr.to_string(),
            detail: "the controller closed the connection at once: its 8 Ethernet handles are all in use \
                     (other clients; TH lists them)"
                .into(),
        },
        e => e,
    };
    Ok(match exchange(msg, mbuf, early, b"WH\r", "WH (message handle)", timeout).map_err(full)? {
        Reply::Done(d) => d.trim().to_string(),
        Reply::Refused => String::new(),
    })
}

/// The message handle's reader thread: `read` (bytes read on it during the setup) and then
/// every line it brings, sent on the returned channel; the stream returned is a clone of
/// `msg`, kept to close it.
fn spawn_message_reader(
    msg: TcpStream,
    read: Vec<u8>,
    addr: &SocketAddr,
) -> Result<(Receiver<Result<String, String>>, TcpStream), LinkError> {
    let (tx, rx) = channel();
    let message_stream =
        msg.try_clone().map_err(|e| LinkError::Connect { addr: addr.to_string(), detail: e.to_string() })?;
    std::thread::Builder::new()
        .name("galil-messages".into())
        .spawn(move || read_messages(msg, &read, &tx))
        .map_err(|e| LinkError::Connect { addr: addr.to_string(), detail: e.to_string() })?;
    Ok((rx, message_stream))
}

/// Send the lines of `read`, then of every byte `msg` brings, until the stream ends or
/// nobody listens.
fn read_messages(mut msg: TcpStream, read: &[u8], tx: &Sender<Result<String, String>>) {
    let mut pending = Vec::new();
    let mut first = message_lines(&mut pending, read);
    for l in first.drain(..) {
        if tx.send(Ok(l)).is_err() {
            return;
        }
    }
    let _ = msg.set_read_timeout(None);
    let mut chunk = [0u8; 4096];
    loop {
        match msg.read(&mut chunk) {
            Ok(0) => {
                let _ = tx.send(Err("the controller closed the message handle".into()));
                return;
            }
            Ok(n) => {
                for l in message_lines(&mut pending, &chunk[..n]) {
                    if tx.send(Ok(l)).is_err() {
                        return;
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = tx.send(Err(e.to_string()));
                return;
            }
        }
    }
}

impl Link {
    /// Connect both handles and set the message routing before anything else is asked.
    pub fn connect(addr: SocketAddr, timeouts: LinkTimeouts) -> Result<Link, LinkError> {
        let cmd = open(&addr, &timeouts)?;
        let mut msg = open(&addr, &timeouts)?;
        let mut mbuf = Vec::new();
        let mut early = Vec::new();
        let message_handle = ask_message_handle(&mut msg, &mut mbuf, &mut early, &addr, timeouts.reply)?;
        let letter = handle_letter(&message_handle).ok_or_else(|| LinkError::Unexpected {
            command: "WH (message handle)".into(),
            data: message_handle.clone(),
            expected: "IHA .. IHH (an Ethernet handle)".into(),
        })?;
        let mut setup = Setup { cmd, buf: Vec::new(), skipped: Vec::new(), timeout: timeouts.reply };
        // Routing first (CF entry: one handle for both kinds of traffic is "NOT recommended").
        setup.set(&format!("CF {letter}"))?;
        setup.set("CW 1")?;
        // ^R^V: "Do not use ^ symbols to send ^R^V command. ^ symbols denote using the control
        // (Ctrl) key" (command reference, ^R^V).
        let revision = setup.answer(b"\x12\x16\r", "^R^V", "(no revision string)")?.trim().to_string();
        let command_handle = setup.answer(b"WH\r", "WH", "")?.trim().to_string();
        // A command handle that does not name itself is out of step: plain unsolicited text
        // (another client's CW 2) reached it before the routing took effect.
        if handle_letter(&command_handle).is_none() {
            return Err(LinkError::Unexpected {
                command: "WH".into(),
                data: command_handle,
                expected: "IHA .. IHH: the command handle is out of step (unsolicited output reached it before \
                           CF did); connect again"
                    .into(),
            });
        }
        let th = setup.answer(b"TH\r", "TH", "")?;
        mbuf.extend(early);
        let (messages, message_stream) = spawn_message_reader(msg, mbuf, &addr)?;
        let others = other_handles(&th, &[command_handle.as_str(), message_handle.as_str()]);
        Ok(Link {
            addr,
            cmd: setup.cmd,
            buf: setup.buf,
            skipped: setup.skipped.len(),
            messages,
            message_stream,
            timeouts,
            revision,
            command_handle,
            message_handle,
            others,
            closed: false,
        })
    }

    /// The unsolicited port prrcal routed messages to (its message handle's letter).
    pub fn message_letter(&self) -> char {
        handle_letter(&self.message_handle).unwrap_or('?')
    }

    /// How many unsolicited bytes reached the command handle and were skipped (top bit set).
    pub fn skipped_bytes(&self) -> usize {
        self.skipped
    }

    /// The handles other clients held when this link connected (`TH`).
    pub fn other_clients(&self) -> &[OtherHandle] {
        &self.others
    }

    /// Ask `TH` again: the handles other clients hold now.
    pub fn read_other_clients(&mut self) -> Result<Vec<OtherHandle>, LinkError> {
        let th = self.command("TH")?;
        let ours = [self.command_handle.clone(), self.message_handle.clone()];
        Ok(other_handles(&th, &[ours[0].as_str(), ours[1].as_str()]))
    }

    pub fn address(&self) -> SocketAddr {
        self.addr
    }

    /// Send one command (no `;`: one reply per exchange) and return its data (`""` for `:`).
    /// A `?` is an error with the controller's own code and text (`TC1`).
    pub fn command(&mut self, command: &str) -> Result<String, LinkError> {
        self.command_within(command, self.timeouts.reply)
    }

    /// [`Link::command`] with its own timeout (a download of many lines).
    pub fn command_within(&mut self, command: &str, timeout: Duration) -> Result<String, LinkError> {
        let mut bytes = command.as_bytes().to_vec();
        bytes.push(b'\r');
        self.send_raw(&bytes, command, timeout)
    }

    /// Send bytes as they are (a download's lines and its `\`) and read the one reply.
    pub fn send_raw(&mut self, bytes: &[u8], shown: &str, timeout: Duration) -> Result<String, LinkError> {
        if self.closed {
            return Err(LinkError::Lost { command: shown.into(), detail: "the link was closed after an error".into() });
        }
        let mut skipped = Vec::new();
        let r = exchange(&mut self.cmd, &mut self.buf, &mut skipped, bytes, shown, timeout);
        self.skipped += skipped.len();
        match r {
            Ok(Reply::Done(d)) => Ok(d),
            Ok(Reply::Refused) => {
                let tc1 = exchange(&mut self.cmd, &mut self.buf, &mut skipped, b"TC1\r", "TC1", self.timeouts.reply);
                let (code, text) = match tc1 {
                    Ok(Reply::Done(d)) => error_code(&d),
                    Ok(Reply::Refused) => (None, "TC1 was refused too".into()),
                    Err(e) => (None, format!("and TC1 failed: {e}")),
                };
                Err(LinkError::Refused { command: shown.into(), code: code.unwrap_or(0), text })
            }
            Err(e) => {
                self.close();
                Err(e)
            }
        }
    }

    /// The next line of unsolicited output (program `MG`), or `None` after `wait`.
    pub fn message(&mut self, wait: Duration) -> Result<Option<String>, LinkError> {
        match self.messages.recv_timeout(wait) {
            Ok(Ok(l)) => Ok(Some(l)),
            Ok(Err(e)) => Err(LinkError::Lost { command: "(reading messages)".into(), detail: e }),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => {
                Err(LinkError::Lost { command: "(reading messages)".into(), detail: "the message reader ended".into() })
            }
        }
    }

    /// Close both handles (the controller frees them).
    pub fn close(&mut self) {
        self.closed = true;
        let _ = self.cmd.shutdown(std::net::Shutdown::Both);
        let _ = self.message_stream.shutdown(std::net::Shutdown::Both);
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    /// A scripted controller on 127.0.0.1: each accepted connection answers each CR-ended
    /// command with `reply(handle, command)` (None: no answer at all).
    fn scripted(reply: fn(usize, &str) -> Option<Vec<u8>>) -> SocketAddr {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap();
        std::thread::spawn(move || {
            for (handle, conn) in l.incoming().take(4).enumerate() {
                let Ok(mut c) = conn else { return };
                std::thread::spawn(move || {
                    let mut buf = Vec::new();
                    let mut chunk = [0u8; 256];
                    while let Ok(n) = c.read(&mut chunk) {
                        if n == 0 {
                            return;
                        }
                        buf.extend_from_slice(&chunk[..n]);
                        while let Some(i) = buf.iter().position(|&b| b == b'\r') {
                            let cmd: Vec<u8> = buf.drain(..=i).collect();
                            let cmd = String::from_utf8_lossy(&cmd[..cmd.len() - 1]).into_owned();
                            match reply(handle, &cmd) {
                                Some(r) if c.write_all(&r).is_err() => return,
                                Some(_) => {}
                                None if cmd == "QUIT" => return,
                                None => {}
                            }
                        }
                    }
                });
            }
        });
        addr
    }

    fn controller(handle: usize, cmd: &str) -> Option<Vec<u8>> {
        let r: &[u8] = match cmd {
            "\x12\x16" => b"DMC4040 Rev 1.2d\r\n:",
            "WH" if handle == 0 => b"IHA\r\n:",
            "WH" => b"IHB\r\n:",
            "CF B" | "CW 1" | "SH ABC" => b":",
            "TH" => {
                b"CONTROLLER IP ADDRESS 127,0,0,1 ETHERNET ADDRESS 00-00-00-00-00-00\r\nIHA TCP PORT 23 TO IP \
                     ADDRESS 127,0,0,1 PORT 5000\r\nIHB TCP PORT 23 TO IP ADDRESS 127,0,0,1 PORT 5001\r\nIHC \
                     AVAILABLE\r\n:"
            }
            "TP" => b" 2524480, 2524490, -12, 0\r\n:",
            "BG ABC" => b"?",
            "TC1" => b"20 Begin not valid with motor off\r\n:",
            "XQ #GRID" => b":",
            "SLOW" | "QUIT" => return None,
            _ => b"?",
        };
        let mut v = r.to_vec();
        if cmd == "XQ #GRID" {
            // Nothing for the command handle; the program's MG goes to the message handle.
            v = b":".to_vec();
        }
        Some(v)
    }

    #[test]
    fn connects_routes_messages_and_names_refusals() {
        let addr = scripted(controller);
        let t = LinkTimeouts { connect: Duration::from_secs(2), reply: Duration::from_millis(300) };
        let mut link = Link::connect(addr, t).unwrap();
        assert_eq!(link.revision, "DMC4040 Rev 1.2d");
        assert_eq!((link.command_handle.as_str(), link.message_handle.as_str()), ("IHA", "IHB"));
        assert_eq!(link.command("TP").unwrap(), " 2524480, 2524490, -12, 0");
        assert_eq!(link.command("SH ABC").unwrap(), "");
        // `?` then TC1: the controller's own code and text, with the command.
        let e = link.command("BG ABC").unwrap_err();
        assert_eq!(e.code(), Some(u32::from(crate::galil::codes::BEGIN_MOTOR_OFF)));
        assert!(e.to_string().contains("`BG ABC`") && e.to_string().contains("Begin not valid with motor off"), "{e}");
        // No reply within the timeout: named, and the link closed (a late reply would answer
        // the next command).
        let e = link.command("SLOW").unwrap_err();
        assert!(matches!(e, LinkError::Timeout { waited_ms: 300, .. }) && e.is_lost(), "{e}");
        assert!(link.command("TP").unwrap_err().is_lost());
    }

    /// `controller`, with another program's unsolicited line (CW 1: top bit set) before
    /// every reply on the command handle, as when CF still names that handle.
    fn chatty(handle: usize, cmd: &str) -> Option<Vec<u8>> {
        let mut r: Vec<u8> =
            if handle == 0 { b"PRR T 7 1:2 ?3\r\n".iter().map(|b| b | 0x80).collect() } else { vec![] };
        r.extend(controller(handle, cmd)?);
        Some(r)
    }

    #[test]
    fn unsolicited_bytes_on_the_command_handle_are_skipped() {
        let addr = scripted(chatty);
        let mut link = Link::connect(addr, LinkTimeouts::default()).unwrap();
        assert_eq!(link.revision, "DMC4040 Rev 1.2d");
        assert_eq!(link.command_handle, "IHA");
        assert_eq!(link.command("TP").unwrap(), " 2524480, 2524490, -12, 0");
        assert_eq!(link.command("BG ABC").unwrap_err().code(), Some(u32::from(crate::galil::codes::BEGIN_MOTOR_OFF)));
        assert!(link.skipped_bytes() >= 6 * 16, "{}", link.skipped_bytes());
        assert!(link.other_clients().is_empty(), "{:?}", link.other_clients());
    }

    #[test]
    fn a_closed_connection_is_lost_naming_the_command() {
        let addr = scripted(controller);
        let mut link = Link::connect(addr, LinkTimeouts::default()).unwrap();
        let e = link.command("QUIT").unwrap_err();
        assert!(matches!(e, LinkError::Lost { ref command, .. } if command == "QUIT"), "{e}");
        let closed = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap();
        let e = Link::connect(closed, LinkTimeouts::default()).unwrap_err();
        assert!(matches!(e, LinkError::Connect { .. }), "{e}");
    }

    #[test]
    fn addresses_default_to_galils_port() {
        assert_eq!(parse_address("127.0.0.1").unwrap().port(), 23);
        assert_eq!(parse_address("127.0.0.1:5023").unwrap().port(), 5023);
        assert_eq!(parse_address("::1").unwrap().port(), 23);
        assert_eq!(parse_address("[::1]:24").unwrap().port(), 24);
        assert!(parse_address("localhost").is_ok());
        assert!(parse_address("no such host.invalid:x").is_err());
    }
}
