//! Host-driven moves, the seed's own way of running the bench (its PC program commanded the
//! Galil card move by move and read its encoders): for each target an absolute move in
//! counts (`PAm=`, `BG`), a wait for the profile to end and the axes to be in position, the
//! encoders read (`TP`), the settle error (commanded - read) kept.
//!
//! Faults stop the run with the motors safe: a decelerated stop (`ST`), the profile's end
//! awaited, the motors off (`MO`), confirmed by `TS` bit 5 where the link still works.
//! A stall (no in-position within the timeout), a limit switch (`TS` bits 3 and 2, or `BG`'s
//! error 22), a position error beyond `ER` (`TS` bit 6), a motor found off, and a lost or
//! silent link are each named with the axis and the numbers.

use super::galil::controller::{Axes, AxisStatus, Controller};
use super::galil::link::{Link, LinkError, LinkTimeouts};
use crate::model::Joints;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use thiserror::Error;

/// How moves are made and judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveSettings {
    pub counts_per_mm: f64,
    pub speed_mm_s: f64,
    pub accel_mm_s2: f64,
    /// An axis is in position when |commanded - read| is at most this (counts).
    pub in_position_counts: i64,
    /// How long an axis may take to come into position once its profile has ended (what
    /// `TW` is to `MC` in a program).
    pub settle_timeout: Duration,
    /// Between two status polls.
    pub poll: Duration,
    /// Before the first move every encoder must read within this of the plan's home (mm).
    pub home_tolerance_mm: f64,
}

impl Default for MoveSettings {
    fn default() -> Self {
        MoveSettings {
            counts_per_mm: crate::export::galil::PAPER_COUNTS_PER_MM,
            speed_mm_s: 2.0,
            accel_mm_s2: 20.0,
            in_position_counts: 20,
            settle_timeout: Duration::from_millis(crate::export::galil::DEFAULT_MC_TIMEOUT_MS as u64),
            poll: Duration::from_millis(10),
            home_tolerance_mm: 10.0,
        }
    }
}

/// What stopped a move or the preparation for one.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BenchFault {
    #[error(
        "not homed: axis {axis} (chain {chain}) reads {read_mm:.3} mm, outside the plan's {lo_mm:.3} .. {hi_mm:.3} mm \
         widened by {tolerance_mm} mm: home the axes and set their positions (DP) first"
    )]
    NotHomed { axis: char, chain: usize, read_mm: f64, lo_mm: f64, hi_mm: f64, tolerance_mm: f64 },
    #[error("axis {axis} (chain {chain}) is off (motor off): servo it (SH) and check its amplifier")]
    MotorOff { axis: char, chain: usize },
    #[error(
        "stall: axis {axis} (chain {chain}) stayed {error_counts} counts ({error_um:.2} um) from its target \
         {waited_ms} ms after its profile ended"
    )]
    Stall { axis: char, chain: usize, error_counts: i64, error_um: f64, waited_ms: u64 },
    #[error("limit switch: the {side} limit of axis {axis} (chain {chain}) is active")]
    Limit { axis: char, chain: usize, side: &'static str },
    #[error("position error: axis {axis} (chain {chain}) is {error_counts} counts off, beyond its error limit (ER)")]
    PositionError { axis: char, chain: usize, error_counts: i64 },
    #[error("the profile of the move did not end within {waited_ms} ms")]
    NoMotionComplete { waited_ms: u64 },
    /// Interrupted by the operator (Ctrl-C) or a signal.
    #[error("interrupted (Ctrl-C or a signal)")]
    Interrupted,
    /// The controller's own program stopped (its handler's report) or could not be run.
    #[error("program: {0}")]
    Program(String),
    #[error("controller: {0}")]
    Link(#[from] LinkError),
}

impl BenchFault {
    /// A short name for a fault kind (`stall`, `limit`, `poserr`, `connection`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            BenchFault::NotHomed { .. } => "not homed",
            BenchFault::MotorOff { .. } => "motor off",
            BenchFault::Stall { .. } | BenchFault::NoMotionComplete { .. } => "stall",
            BenchFault::Limit { .. } => "limit",
            BenchFault::PositionError { .. } => "poserr",
            BenchFault::Program(_) => "program",
            BenchFault::Interrupted => "interrupted",
            BenchFault::Link(e) if e.is_lost() => "connection",
            BenchFault::Link(_) => "controller error",
        }
    }
}

/// What the motors are after a fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Safety {
    /// `TS` reports every chain's motor off.
    MotorsOff,
    /// The controller could not be asked: the last state it was in stands.
    Unknown(String),
}

impl std::fmt::Display for Safety {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Safety::MotorsOff => write!(f, "the axes are stopped and their motors off"),
            Safety::Unknown(why) => write!(f, "the motors' state is unknown ({why}): check the stage"),
        }
    }
}

/// A fault and what it left the motors in.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{fault}; {safety}")]
pub struct Stopped {
    pub fault: BenchFault,
    pub safety: Safety,
}

impl Stopped {
    /// The link could not be opened: nothing was commanded, the motors are as they were.
    pub fn unsafe_link(e: LinkError) -> Stopped {
        Stopped {
            fault: BenchFault::Link(e),
            safety: Safety::Unknown("the controller could not be reached, nothing was sent".into()),
        }
    }
}

/// A move made: the joints as the encoders read them, and how far each axis settled from
/// its command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moved {
    pub commanded_counts: [i64; 3],
    pub read_counts: [i64; 3],
    pub read: Joints,
}

impl Moved {
    /// Commanded - read, in um.
    pub fn settle_um(&self, counts_per_mm: f64) -> [f64; 3] {
        std::array::from_fn(|k| (self.commanded_counts[k] - self.read_counts[k]) as f64 / counts_per_mm * 1e3)
    }
}

/// A connected controller that moves the stage target by target.
#[derive(Debug)]
pub struct HostMoves {
    ctl: Controller,
    addr: SocketAddr,
    timeouts: LinkTimeouts,
    pub settings: MoveSettings,
    /// Encoder counts at the last read.
    last: Option<[i64; 3]>,
}

fn chain_of(k: usize) -> usize {
    k + 1
}

impl HostMoves {
    /// Open the link (revision, message routing).
    pub fn connect(
        addr: SocketAddr,
        axes: Axes,
        settings: MoveSettings,
        timeouts: LinkTimeouts,
    ) -> Result<HostMoves, LinkError> {
        let link = Link::connect(addr, timeouts)?;
        Ok(HostMoves { ctl: Controller::new(link, axes), addr, timeouts, settings, last: None })
    }

    pub fn revision(&self) -> &str {
        &self.ctl.link.revision
    }

    /// The command and message handles, as the controller names them (`IHA`, `IHB`).
    pub fn handles(&self) -> (&str, &str) {
        (&self.ctl.link.command_handle, &self.ctl.link.message_handle)
    }

    pub fn axes(&self) -> Axes {
        self.ctl.axes
    }

    pub fn controller(&mut self) -> &mut Controller {
        &mut self.ctl
    }

    fn counts(&self, q: &Joints) -> [i64; 3] {
        q.0.map(|v| (v * self.settings.counts_per_mm).round() as i64)
    }

    fn mm(&self, c: [i64; 3]) -> Joints {
        Joints(c.map(|v| v as f64 / self.settings.counts_per_mm))
    }

    /// Before the first move: every encoder within the span of the plan's joints widened by
    /// the home tolerance (else refused: not homed; an axis that was not homed reads near 0,
    /// far from the ~126 mm of the stage), every chain's motor servoed (`SH`), and the plan's
    /// speed and acceleration set. Returns the encoder readings.
    pub fn prepare(&mut self, plan: &[Joints]) -> Result<Joints, Stopped> {
        self.prepare_inner(plan).map_err(|fault| self.stop(fault))
    }

    fn prepare_inner(&mut self, plan: &[Joints]) -> Result<Joints, BenchFault> {
        let read = self.ctl.positions()?;
        let q = self.mm(read);
        let tol = self.settings.home_tolerance_mm;
        for k in 0..3 {
            let lo = plan.iter().map(|j| j.0[k]).fold(f64::INFINITY, f64::min);
            let hi = plan.iter().map(|j| j.0[k]).fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() && hi.is_finite() && !(lo - tol..=hi + tol).contains(&q.0[k]) {
                return Err(BenchFault::NotHomed {
                    axis: self.ctl.axes.letters[k],
                    chain: chain_of(k),
                    read_mm: q.0[k],
                    lo_mm: lo,
                    hi_mm: hi,
                    tolerance_mm: tol,
                });
            }
        }
        self.ctl.all("SH")?;
        let st = self.ctl.status()?;
        if let Some(k) = (0..3).find(|&k| st[k].motor_off()) {
            return Err(BenchFault::MotorOff { axis: self.ctl.axes.letters[k], chain: chain_of(k) });
        }
        let cpm = self.settings.counts_per_mm;
        let sp = (self.settings.speed_mm_s * cpm).round() as i64;
        let ac = (self.settings.accel_mm_s2 * cpm).round() as i64;
        self.ctl.per_axis("SP", [sp; 3])?;
        self.ctl.per_axis("AC", [ac; 3])?;
        self.ctl.per_axis("DC", [ac; 3])?;
        self.last = Some(read);
        Ok(q)
    }

    /// Move to `q` (joint readings, mm) and read the encoders there.
    pub fn move_to(&mut self, q: &Joints) -> Result<Moved, Stopped> {
        self.move_with(q, &mut |_| true)
    }

    /// [`HostMoves::move_to`], calling `polled(moving)` after every status poll until the
    /// profile ends (`moving` false once the controller reports no axis in motion) and during
    /// the settle; `polled` returning false interrupts the move (the stage is made safe).
    pub fn move_with(&mut self, q: &Joints, polled: &mut dyn FnMut(bool) -> bool) -> Result<Moved, Stopped> {
        self.move_inner(q, polled).map_err(|fault| self.stop(fault))
    }

    fn move_inner(&mut self, q: &Joints, polled: &mut dyn FnMut(bool) -> bool) -> Result<Moved, BenchFault> {
        let target = self.counts(q);
        let from = match self.last {
            Some(c) => c,
            None => self.ctl.positions()?,
        };
        self.ctl.per_axis("PA", target)?;
        let letters = self.ctl.axes.letters;
        if let Err(e) = self.ctl.all("BG") {
            // The command reference's codes for a refused BG.
            return Err(match e.code() {
                Some(20) => {
                    let st = self.ctl.status()?;
                    let k = (0..3).find(|&k| st[k].motor_off()).unwrap_or(0);
                    BenchFault::MotorOff { axis: letters[k], chain: chain_of(k) }
                }
                Some(22) => {
                    let st = self.ctl.status()?;
                    self.limit_in(&st, &from, &target).unwrap_or(BenchFault::Link(e))
                }
                _ => BenchFault::Link(e),
            });
        }
        let distance = (0..3).map(|k| (target[k] - from[k]).abs()).max().unwrap_or(0) as f64;
        let profile_limit = self.profile_time(distance).mul_f64(3.0) + Duration::from_secs(2);
        let start = Instant::now();
        loop {
            let st = self.ctl.status()?;
            if let Some(f) = self.fault_in(&st, &from, &target) {
                return Err(f);
            }
            let moving = st.iter().any(|s| s.moving());
            if !polled(moving) {
                return Err(BenchFault::Interrupted);
            }
            if !moving {
                break;
            }
            if start.elapsed() > profile_limit {
                return Err(BenchFault::NoMotionComplete { waited_ms: profile_limit.as_millis() as u64 });
            }
            std::thread::sleep(self.settings.poll);
        }
        // In position: what MC waits for in a program (profile done and the encoder there).
        let settled = Instant::now();
        loop {
            let te = self.ctl.errors()?;
            let worst = (0..3).max_by_key(|&k| te[k].abs()).unwrap_or(0);
            if te[worst].abs() <= self.settings.in_position_counts {
                break;
            }
            if !polled(false) {
                return Err(BenchFault::Interrupted);
            }
            let st = self.ctl.status()?;
            if let Some(f) = self.fault_in(&st, &from, &target) {
                return Err(f);
            }
            if settled.elapsed() > self.settings.settle_timeout {
                return Err(BenchFault::Stall {
                    axis: letters[worst],
                    chain: chain_of(worst),
                    error_counts: te[worst],
                    error_um: te[worst] as f64 / self.settings.counts_per_mm * 1e3,
                    waited_ms: self.settings.settle_timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(self.settings.poll);
        }
        let read = self.ctl.positions()?;
        self.last = Some(read);
        Ok(Moved { commanded_counts: target, read_counts: read, read: self.mm(read) })
    }

    /// Profile time of a trapezoidal move of `d` counts at the plan's speed and acceleration.
    fn profile_time(&self, d: f64) -> Duration {
        let cpm = self.settings.counts_per_mm;
        let (v, a) = (self.settings.speed_mm_s * cpm, self.settings.accel_mm_s2 * cpm);
        let t = if d < v * v / a { 2.0 * (d / a).sqrt() } else { d / v + v / a };
        Duration::from_secs_f64(t.max(0.0))
    }

    /// A limit active in the direction an axis moves.
    fn limit_in(&self, st: &[AxisStatus; 3], from: &[i64; 3], to: &[i64; 3]) -> Option<BenchFault> {
        let letters = self.ctl.axes.letters;
        (0..3).find_map(|k| {
            let fwd = to[k] >= from[k];
            let active = if fwd { st[k].forward_limit() } else { st[k].reverse_limit() };
            active.then_some(BenchFault::Limit {
                axis: letters[k],
                chain: chain_of(k),
                side: if fwd { "forward" } else { "reverse" },
            })
        })
    }

    fn fault_in(&mut self, st: &[AxisStatus; 3], from: &[i64; 3], to: &[i64; 3]) -> Option<BenchFault> {
        let letters = self.ctl.axes.letters;
        if let Some(k) = (0..3).find(|&k| st[k].position_error()) {
            let error_counts = self.ctl.errors().map(|e| e[k]).unwrap_or(0);
            return Some(BenchFault::PositionError { axis: letters[k], chain: chain_of(k), error_counts });
        }
        if let Some(f) = self.limit_in(st, from, to) {
            return Some(f);
        }
        (0..3).find(|&k| st[k].motor_off()).map(|k| BenchFault::MotorOff { axis: letters[k], chain: chain_of(k) })
    }

    /// Make the stage safe after `fault` and say how it was left. A link that is gone is
    /// opened again once to do it.
    pub fn stop(&mut self, fault: BenchFault) -> Stopped {
        let safety = match self.make_safe() {
            Ok(()) => Safety::MotorsOff,
            Err(e) if e.is_lost() => match Link::connect(self.addr, self.timeouts) {
                Ok(link) => {
                    self.ctl.link = link;
                    match self.make_safe() {
                        Ok(()) => Safety::MotorsOff,
                        Err(e) => Safety::Unknown(e.to_string()),
                    }
                }
                Err(e) => Safety::Unknown(e.to_string()),
            },
            Err(e) => Safety::Unknown(e.to_string()),
        };
        self.last = None;
        Stopped { fault, safety }
    }

    /// `ST`, wait for the profiles to end (bounded), `MO`, and confirm every motor is off.
    pub fn make_safe(&mut self) -> Result<(), LinkError> {
        let _ = self.ctl.all("ST");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if self.ctl.status()?.iter().all(|s| !s.moving()) {
                break;
            }
            std::thread::sleep(self.settings.poll);
        }
        self.ctl.all("MO")?;
        let st = self.ctl.status()?;
        match (0..3).find(|&k| !st[k].motor_off()) {
            None => Ok(()),
            Some(k) => Err(LinkError::Unexpected {
                command: format!("MO {}", self.ctl.axes.text()),
                data: format!("TS {}", st[k].0),
                expected: format!("axis {} reporting motor off (TS bit 5)", self.ctl.axes.letters[k]),
            }),
        }
    }
}
