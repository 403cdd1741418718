//! A Galil controller and the tracker's export file behind the one [`Bench`] seam: each stop
//! is commanded over the link (host-driven), the encoders read, and the file's rows paired
//! with the stop ([`super::pairing`]). The link is opened on demand: after a lost link the
//! next move connects again, and after any fault the axes are servoed and checked homed
//! again before they move. `prrcal run` and the workbench both drive it.

use super::emscon::EmsconTracker;
use super::galil::{Axes, LinkError, LinkTimeouts};
use super::host_moves::{HostMoves, MoveSettings, Safety, Stopped};
use super::pairing::{Pairer, PairingError, PointModel, StopMade};
use super::seam::{Bench, BenchError, LinkState, Stop, StopCapture};
use super::tracker_file::TrackerFile;
use crate::measure::TrackerPoint;
use crate::model::{Joints, Pose};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A controller, connected on demand, and (optionally) the tracker file.
#[derive(Debug)]
pub struct GalilBench {
    addr: SocketAddr,
    axes: Axes,
    pub settings: MoveSettings,
    timeouts: LinkTimeouts,
    moves: Option<HostMoves>,
    /// The tracker file followed; `None`: the joints are recorded, the readings come later.
    pub pairer: Option<Pairer>,
    /// Servoed and checked homed since the last connect or fault.
    prepared: bool,
    plan: Vec<Joints>,
    link: LinkState,
    /// Set by Ctrl-C or a signal: the move in progress stops, the axes are made safe.
    cancel: Arc<AtomicBool>,
    /// The tracker driven over emScon (instead of a file): each point measured on request.
    pub emscon: Option<EmsconTracker>,
    /// Where the model puts the platform's points (the emScon tracker is pointed there).
    model: Option<PointModel>,
}

fn reading_error(e: PairingError) -> BenchError {
    BenchError::Reading { missing: e.is_missing(), text: e.to_string() }
}

impl GalilBench {
    /// A bench not connected yet ([`GalilBench::connect`] opens the link).
    pub fn new(
        addr: SocketAddr,
        axes: Axes,
        settings: MoveSettings,
        timeouts: LinkTimeouts,
        tracker: Option<TrackerFile>,
    ) -> GalilBench {
        GalilBench {
            addr,
            axes,
            settings,
            timeouts,
            moves: None,
            pairer: tracker.map(Pairer::new),
            prepared: false,
            plan: Vec::new(),
            link: LinkState { connected: false, text: format!("not connected yet to {addr}") },
            cancel: Arc::new(AtomicBool::new(false)),
            emscon: None,
            model: None,
        }
    }

    /// This bench with its tracker on emScon (measured on request, no file).
    pub fn with_emscon(mut self, tracker: EmsconTracker) -> GalilBench {
        self.pairer = None;
        self.emscon = Some(tracker);
        self
    }

    /// Open the link now (the revision is in [`GalilBench::revision`]).
    pub fn connect(&mut self) -> Result<&mut HostMoves, LinkError> {
        if self.moves.is_none() {
            match HostMoves::connect(self.addr, self.axes, self.settings, self.timeouts) {
                Ok(m) => {
                    self.link =
                        LinkState { connected: true, text: format!("connected to {} at {}", m.revision(), self.addr) };
                    self.moves = Some(m);
                    self.prepared = false;
                }
                Err(e) => {
                    self.link = LinkState { connected: false, text: format!("disconnected: {e}") };
                    return Err(e);
                }
            }
        }
        Ok(self.moves.as_mut().expect("connected just above"))
    }

    /// The controller's revision string, once connected.
    pub fn revision(&self) -> Option<&str> {
        self.moves.as_ref().map(HostMoves::revision)
    }

    pub fn moves(&mut self) -> Option<&mut HostMoves> {
        self.moves.as_mut()
    }

    /// The flag that interrupts a move (a signal handler sets it).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Connected, servoed and checked homed over the plan's span and `q`.
    fn ready(&mut self, q: &Joints) -> Result<&mut HostMoves, BenchError> {
        let mut span = self.plan.clone();
        span.push(*q);
        let prepared = self.prepared;
        let moves = self.connect().map_err(|e| BenchError::Stopped(Stopped::unsafe_link(e)))?;
        if !prepared {
            let r = moves.prepare(&span);
            if let Err(s) = r {
                return Err(self.lost(s));
            }
            self.prepared = true;
        }
        Ok(self.moves.as_mut().expect("connected"))
    }

    /// After a fault the axes are off (servoed again before the next move); a link that is
    /// gone is opened again at the next move.
    fn lost(&mut self, s: Stopped) -> BenchError {
        self.prepared = false;
        if let super::host_moves::BenchFault::Link(e) = &s.fault
            && e.is_lost()
        {
            self.moves = None;
            self.link = LinkState { connected: false, text: format!("disconnected: {e}") };
        }
        BenchError::Stopped(s)
    }

    /// One host move, interruptible; `polled(moving)` after each status poll.
    fn host_move(&mut self, q: &Joints, polled: &mut dyn FnMut(bool)) -> Result<Joints, BenchError> {
        let cancel = self.cancel.clone();
        let r = self.ready(q)?.move_with(q, &mut |moving| {
            polled(moving);
            !cancel.load(Ordering::Relaxed)
        });
        r.map(|m| m.read).map_err(|s| self.lost(s))
    }
}

impl GalilBench {
    /// The stop stands: point the emScon tracker at each platform point where the model puts
    /// it at the joints read, and measure it. A point that fails twice stops the run, the axes
    /// made safe, as a fault of the controller does.
    fn measure_stop(&mut self, stop: &Stop, pre_read: Joints, q_read: Joints) -> Result<StopCapture, BenchError> {
        let Some(model) = self.model else {
            return Err(BenchError::Reading {
                missing: false,
                text: "the tracker is pointed where the model puts each point, in the world frame of the W points: \
                       measure W_cso, W_csx, W_csy (and P, C1, C2, C3 at home) first"
                    .into(),
            });
        };
        let xy = model
            .predict(&q_read, &stop.target)
            .map_err(|e| BenchError::Reading { missing: false, text: e.to_string() })?;
        let mut points = Vec::new();
        let mut stats = Vec::new();
        for _ in 0..stop.readings.max(1) {
            for (k, label) in crate::measure::labels::PLATFORM_LABELS.iter().enumerate() {
                // Ctrl-C between two points: the stage stands; it is made safe at once.
                if self.cancelled() {
                    let safety = self.make_safe().unwrap_or(Safety::MotorsOff);
                    return Err(BenchError::Stopped(Stopped {
                        fault: super::host_moves::BenchFault::Interrupted,
                        safety,
                    }));
                }
                let Some(w) = xy[k] else { continue };
                let c = model.home.map_or([0.0; 2], |h| h[k]);
                let at = model.world.to_tracker([w[0] + c[0], w[1] + c[1], 0.0]);
                let tracker = self.emscon.as_mut().expect("an emScon bench");
                match tracker.measure_point(label, at) {
                    Ok((p, s)) => {
                        points.push(p);
                        stats.push(s);
                    }
                    Err(text) => {
                        let safety = self.make_safe().unwrap_or(Safety::MotorsOff);
                        return Err(BenchError::Stopped(Stopped {
                            fault: super::host_moves::BenchFault::Tracker(text),
                            safety,
                        }));
                    }
                }
            }
        }
        Ok(StopCapture { q_read, pre_read, points, evidence: None, stats })
    }
}

impl Bench for GalilBench {
    fn move_to(&mut self, q: &Joints, _expected: &Pose) -> Result<Joints, BenchError> {
        self.host_move(q, &mut |_| {})
    }

    fn measure(&mut self, label: &str) -> Result<TrackerPoint, BenchError> {
        Err(BenchError::Unsupported(format!(
            "a Galil bench reads {label} from the tracker's export file, not on request: measure it with the \
             tracker software, and the file's row is taken"
        )))
    }

    fn capture(&mut self, stop: &Stop) -> Result<StopCapture, BenchError> {
        let pre_q = stop.approach.pre_position(&stop.q);
        let pre_read = self.host_move(&pre_q, &mut |_| {})?;
        // The file's lines just before the last status poll that saw the stage move toward
        // the target: rows up to there arrived while it moved (a row that arrives between a
        // poll and its answer is not counted as moving).
        let mut before = match self.pairer.as_mut() {
            Some(p) => Some(p.mark().map_err(reading_error)?),
            None => None,
        };
        let mut moving_line = before;
        let mut pairer = self.pairer.take();
        let moved = self.host_move(&stop.q, &mut |moving| {
            if moving {
                moving_line = before;
            }
            if let Some(p) = pairer.as_mut() {
                before = p.mark().ok().or(before);
            }
        });
        self.pairer = pairer;
        let q_read = moved?;
        if self.emscon.is_some() {
            return self.measure_stop(stop, pre_read, q_read);
        }
        let cancel = self.cancel.clone();
        let Some(pairer) = self.pairer.as_mut() else {
            return Ok(StopCapture { q_read, pre_read, points: Vec::new(), evidence: None, stats: Vec::new() });
        };
        let pre = StopMade { q: pre_read, near: stop.target };
        let at = StopMade { q: q_read, near: stop.target };
        match pairer.pair(&pre, &at, moving_line, &|| cancel.load(Ordering::Relaxed)) {
            Ok(p) => {
                Ok(StopCapture { q_read, pre_read, points: p.points, evidence: Some(p.evidence), stats: Vec::new() })
            }
            // Interrupted while waiting for the reading: the stage stands; make it safe.
            Err(_) if self.cancelled() => {
                let safety = self.make_safe().unwrap_or(Safety::MotorsOff);
                Err(BenchError::Stopped(Stopped { fault: super::host_moves::BenchFault::Interrupted, safety }))
            }
            Err(e) => Err(reading_error(e)),
        }
    }

    fn prepare(&mut self, plan: &[Joints]) -> Result<(), BenchError> {
        self.plan = plan.to_vec();
        self.prepared = false;
        if let Some(q) = plan.first() {
            self.ready(q)?;
        }
        Ok(())
    }

    fn set_cancel(&mut self, flag: Arc<AtomicBool>) {
        self.cancel = flag;
    }

    fn set_model(&mut self, model: Option<PointModel>) {
        self.model = model;
        if let Some(p) = self.pairer.as_mut() {
            p.model = model;
        }
    }

    fn begin_step(&mut self) -> Result<(), BenchError> {
        if let Some(p) = self.pairer.as_mut() {
            p.begin().map_err(reading_error)?;
        }
        Ok(())
    }

    fn make_safe(&mut self) -> Option<Safety> {
        self.prepared = false;
        let safety = match self.moves.as_mut() {
            Some(m) => match m.make_safe() {
                Ok(()) => Safety::MotorsOff,
                Err(e) => Safety::Unknown(e.to_string()),
            },
            None => match self.connect() {
                Ok(m) => match m.make_safe() {
                    Ok(()) => Safety::MotorsOff,
                    Err(e) => Safety::Unknown(e.to_string()),
                },
                Err(e) => Safety::Unknown(e.to_string()),
            },
        };
        Some(safety)
    }

    fn stops_on_failure(&self) -> bool {
        true
    }

    fn link(&self) -> Option<LinkState> {
        let mut l = self.link.clone();
        if let Some(t) = &self.emscon {
            l.text.push_str(&match &t.info {
                Some(_) => format!("; emScon tracker at {}", t.addr()),
                None => format!("; emScon tracker at {} not connected", t.addr()),
            });
        }
        Some(l)
    }
}
