//! TCP for the simulated controller: up to 8 handles A-H, each a thread reading its
//! commands; a clock thread moving simulated time and delivering unsolicited output.
//!
//! Sources: "Each controller may have 8 handles open at any given time. They are designated
//! by the letters A through H" (DMC-40x0 command reference, IH); "If no handles are shown
//! as AVAILABLE, the controller will be unable to create or accept more Ethernet
//! connections" (TH); replies go back where the command came from (user manual [UM-56]);
//! "The ethernet port will not echo commands" (EO). Where they are silent (stated): a
//! handle's letter is the lowest one free; a ninth connection is accepted and closed at
//! once; unsolicited output to a handle that is not connected is lost; a handle whose
//! unsolicited output cannot be written within a second is closed (as #TCPERR describes a
//! handle that does not acknowledge: "the handle the message was sent out is closed").

use super::dmc::{Dmc, Event, HandleInfo, Port, Reply};
use super::framing::{Framer, Item};
use super::plant::Plant;
use crate::bench::galil::codes::{self, DmcError};
use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the clock thread moves time and delivers unsolicited output (real time).
const TICK: Duration = Duration::from_millis(1);
/// How long a blocked read waits before looking at the stop flag.
const POLL: Duration = Duration::from_millis(50);

/// One connected handle.
struct Slot {
    stream: Arc<Mutex<TcpStream>>,
    slow: bool,
}

/// What the server's threads share.
pub struct Shared<P: Plant> {
    pub dmc: Mutex<Dmc<P>>,
    slots: Mutex<[Option<Slot>; 8]>,
    pub stop: AtomicBool,
    start: Instant,
    scale: f64,
    slow_ms: u64,
}

/// Lock, carrying on past a thread that panicked while holding it (the state is plain data).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl<P: Plant + Send + 'static> Shared<P> {
    pub fn new(dmc: Dmc<P>, scale: f64, slow_ms: u64) -> Arc<Shared<P>> {
        Arc::new(Shared {
            dmc: Mutex::new(dmc),
            slots: Mutex::new(Default::default()),
            stop: AtomicBool::new(false),
            start: Instant::now(),
            scale,
            slow_ms,
        })
    }

    /// How many times faster than real time the simulation runs.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Simulated time now (ms).
    pub fn sim_now_ms(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * 1e3 * self.scale
    }

    /// The controller, brought to now.
    pub fn controller(&self) -> MutexGuard<'_, Dmc<P>> {
        let mut d = lock(&self.dmc);
        d.advance_to(self.sim_now_ms());
        d
    }

    /// The letters of the handles connected.
    pub fn connected(&self) -> Vec<char> {
        lock(&self.slots)
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_some())
            .map(|(k, _)| (b'A' + k as u8) as char)
            .collect()
    }

    fn close(&self, h: usize) {
        if let Some(s) = &lock(&self.slots)[h] {
            let _ = lock(&s.stream).shutdown(Shutdown::Both);
        }
    }

    fn is_slow(&self, h: usize) -> bool {
        lock(&self.slots)[h].as_ref().is_some_and(|s| s.slow)
    }

    fn handle_events(&self, events: Vec<Event>) {
        for e in events {
            match e {
                Event::CloseHandle(h) => self.close(h),
                Event::SlowHandle(h) => {
                    if let Some(s) = &mut lock(&self.slots)[h] {
                        s.slow = true;
                    }
                }
            }
        }
    }
}

/// Start the acceptor and the clock threads; they run until `stop` is set (or `deadline`).
pub fn start<P: Plant + Send + 'static>(
    listener: TcpListener,
    shared: Arc<Shared<P>>,
    deadline: Instant,
) -> std::io::Result<Vec<JoinHandle<()>>> {
    listener.set_nonblocking(true)?;
    let s = shared.clone();
    let acceptor = std::thread::Builder::new().name("dmc-accept".into()).spawn(move || accept(listener, s))?;
    let s = shared;
    let clock = std::thread::Builder::new().name("dmc-clock".into()).spawn(move || clock(s, deadline))?;
    Ok(vec![acceptor, clock])
}

fn accept<P: Plant + Send + 'static>(listener: TcpListener, shared: Arc<Shared<P>>) {
    let mut children: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let _ = stream.set_nonblocking(false);
                let free = {
                    let slots = lock(&shared.slots);
                    slots.iter().position(Option::is_none)
                };
                let Some(h) = free else {
                    // No handle AVAILABLE: the connection is refused (closed at once).
                    let _ = stream.shutdown(Shutdown::Both);
                    continue;
                };
                let Ok(writer) = stream.try_clone() else { continue };
                let _ = writer.set_write_timeout(Some(Duration::from_secs(1)));
                let _ = stream.set_nodelay(true);
                let local = stream.local_addr().unwrap_or(peer);
                lock(&shared.slots)[h] = Some(Slot { stream: Arc::new(Mutex::new(writer)), slow: false });
                lock(&shared.dmc).connect(h, HandleInfo { local, peer });
                let s = shared.clone();
                match std::thread::Builder::new().name(format!("dmc-handle-{}", (b'A' + h as u8) as char)).spawn(
                    move || {
                        connection(&s, stream, h);
                        lock(&s.slots)[h] = None;
                        lock(&s.dmc).disconnect(h);
                    },
                ) {
                    Ok(j) => children.push(j),
                    Err(_) => {
                        lock(&shared.slots)[h] = None;
                        lock(&shared.dmc).disconnect(h);
                    }
                }
                children.retain(|j| !j.is_finished());
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(5)),
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    for s in lock(&shared.slots).iter().flatten() {
        let _ = lock(&s.stream).shutdown(Shutdown::Both);
    }
    for j in children {
        let _ = j.join();
    }
}

/// Move simulated time, deliver unsolicited output, stop at the deadline.
fn clock<P: Plant + Send + 'static>(shared: Arc<Shared<P>>, deadline: Instant) {
    while !shared.stop.load(Ordering::Relaxed) {
        if Instant::now() >= deadline {
            shared.stop.store(true, Ordering::Relaxed);
            break;
        }
        let (out, events) = {
            let mut d = shared.controller();
            (d.take_unsolicited(), d.take_events())
        };
        shared.handle_events(events);
        for u in out {
            let Port::Handle(h) = u.port else { continue };
            let stream = lock(&shared.slots)[h].as_ref().map(|s| s.stream.clone());
            let Some(stream) = stream else { continue };
            // CW entry: CW 1 "Controller will set the MSB of unsolicited message characters".
            let bytes: Vec<u8> = u.text.bytes().map(|b| if u.top_bit { b | 0x80 } else { b }).collect();
            let failed = lock(&stream).write_all(&bytes).is_err();
            if failed {
                shared.close(h);
            }
        }
        std::thread::sleep(TICK);
    }
}

/// One handle: read, frame, execute, answer.
fn connection<P: Plant + Send + 'static>(shared: &Shared<P>, mut stream: TcpStream, h: usize) {
    let _ = stream.set_read_timeout(Some(POLL));
    let mut framer = Framer::default();
    let mut buf = [0u8; 4096];
    let mut download_append = false;
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            return;
        }
        match stream.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => framer.push(&buf[..n]),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => continue,
            Err(_) => return,
        }
        while let Some(item) = framer.next_item() {
            let (reply, line_end, events) = {
                let mut d = shared.controller();
                let (reply, line_end) = match item {
                    Item::Command { text, line_end } if is_command(&text, "DL") => match d.begin_download(&text) {
                        Ok(append) => {
                            download_append = append;
                            framer.enter_download();
                            (None, line_end)
                        }
                        Err(e) => (Some(Reply::Error(e)), line_end),
                    },
                    Item::Command { text, line_end } if is_command(&text, "QD") => {
                        framer.enter_array_data(text);
                        (None, line_end)
                    }
                    Item::Command { text, line_end } => (Some(d.host_command(h, &text)), line_end),
                    Item::Download(text) => (Some(d.download(&text, download_append)), true),
                    Item::ArrayData { cmd, data } => (Some(d.array_download(&cmd, &data)), true),
                    Item::TooLong => (Some(d.refuse(DmcError::new(codes::INPUT_BUFFER_FULL, "line too long"))), true),
                };
                (reply, line_end, d.take_events())
            };
            let close_own = events.contains(&Event::CloseHandle(h));
            shared.handle_events(events);
            if close_own {
                // The `drop` fault: the connection ends as the BG is accepted (its reply and
                // the rest of the line are lost; the controller carries on).
                let _ = stream.shutdown(Shutdown::Both);
                return;
            }
            let Some(reply) = reply else { continue };
            if matches!(reply, Reply::Error(_)) {
                framer.skip_rest_of_line(line_end);
            }
            if shared.is_slow(h) && !slow_reply_wait(shared, &stream) {
                // The client gave up and closed: the handle is freed at once, as a
                // controller's TCP stack frees it on the client's FIN (TH lists it AVAILABLE).
                return;
            }
            let writer = lock(&shared.slots)[h].as_ref().map(|s| s.stream.clone());
            let Some(writer) = writer else { return };
            if lock(&writer).write_all(&reply.bytes()).is_err() {
                return;
            }
        }
    }
}

/// The `slow` fault's delay before a reply, watching the connection: false when the client
/// closed it meanwhile.
fn slow_reply_wait<P: Plant + Send + 'static>(shared: &Shared<P>, stream: &TcpStream) -> bool {
    let until = Instant::now() + Duration::from_millis(shared.slow_ms);
    let mut b = [0u8; 1];
    while Instant::now() < until && !shared.stop.load(Ordering::Relaxed) {
        // peek waits up to the read timeout (POLL) for a byte or the end of the stream.
        match stream.peek(&mut b) {
            Ok(0) => return false,
            Ok(_) => std::thread::sleep(POLL.min(until.saturating_duration_since(Instant::now()))),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
            Err(_) => return false,
        }
    }
    true
}

/// `text` is the command `cmd` (`DL`, `DL #`; `QD name[]...`), not a longer word.
fn is_command(text: &str, cmd: &str) -> bool {
    text.strip_prefix(cmd).is_some_and(|r| {
        r.is_empty() || r.starts_with([' ', '#']) || (cmd == "QD" && r.starts_with(|c: char| c.is_ascii_alphabetic()))
    })
}

#[cfg(test)]
mod tests {
    use super::is_command;

    #[test]
    fn download_commands_are_told_apart() {
        assert!(is_command("DL", "DL") && is_command("DL #", "DL") && is_command("DL#", "DL"));
        assert!(!is_command("DLX=1", "DL"));
        assert!(is_command("QD QA[],0,3", "QD") && is_command("QDQA[]", "QD"));
        assert!(!is_command("QD=1", "QD"));
    }
}
