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

use super::galil::codes;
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
    /// How far short of its target an axis may stand and count as in position (counts).
    /// An axis that reached or passed its target is in position whatever its overshoot
    /// ([`in_position`]).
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
        "not homed: axis {axis} (chain {chain}) reads {read_mm:.3} mm, outside the {lo_mm:.3} .. {hi_mm:.3} mm its \
         joint reaches anywhere in the stage's workspace (widened by {tolerance_mm} mm): home the axes and set their \
         positions (DP) first"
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
    #[error(
        "stall: the profile of axis {axis} (chain {chain}) did not end within {waited_ms} ms (TS bit 7 still set; \
         {travelled_counts} of {distance_counts} counts travelled)"
    )]
    NoMotionComplete { axis: char, chain: usize, waited_ms: u64, travelled_counts: i64, distance_counts: i64 },
    /// Interrupted by the operator (Ctrl-C) or a signal.
    #[error("interrupted (Ctrl-C or a signal)")]
    Interrupted,
    /// The controller's own program stopped (its handler's report) or could not be run.
    #[error("program: {0}")]
    Program(String),
    #[error("controller: {0}")]
    Link(#[from] LinkError),
    /// The tracker could not measure a point, twice (emScon: a broken beam, no reflector, a
    /// busy server, a lost connection).
    #[error("tracker: {0}")]
    Tracker(String),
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
            BenchFault::Tracker(_) => "tracker",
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

/// The joint range (mm) each chain reaches anywhere in the stage's workspace: the least and
/// greatest IK joint over a lattice of poses (every 2 mm over +-80 mm, every 3 deg over the
/// home orientation +-45 deg) the model reaches.
pub fn reachable_joint_span(p: &crate::model::Params) -> [(f64, f64); 3] {
    let mut span = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    let t0 = crate::model::home().theta.to_degrees();
    for it in -15..=15 {
        for ix in -40..=40 {
            for iy in -40..=40 {
                let pose = crate::model::Pose::from_deg(2.0 * ix as f64, 2.0 * iy as f64, t0 + 3.0 * it as f64);
                if let Ok(j) = crate::model::inverse(p, &pose) {
                    for (s, v) in span.iter_mut().zip(j.0) {
                        *s = (s.0.min(v), s.1.max(v));
                    }
                }
            }
        }
    }
    span
}

/// Homed: every encoder reads a joint the stage can be at. Within the plan's own span
/// widened by `tol` at once; else within the joints the stage reaches anywhere (`reach`,
/// asked only then) widened by `tol`: a homed stage parked away from a small plan is not
/// refused, an axis that was never homed (it reads near 0, far from the stage's ~126 mm)
/// is.
fn homed(
    letters: [char; 3],
    q: &Joints,
    plan: &[Joints],
    tol: f64,
    reach: &dyn Fn() -> [(f64, f64); 3],
) -> Result<(), BenchFault> {
    let mut span: Option<[(f64, f64); 3]> = None;
    for (k, &axis) in letters.iter().enumerate() {
        let lo = plan.iter().map(|j| j.0[k]).fold(f64::INFINITY, f64::min);
        let hi = plan.iter().map(|j| j.0[k]).fold(f64::NEG_INFINITY, f64::max);
        let near_plan = lo.is_finite() && hi.is_finite() && (lo - tol..=hi + tol).contains(&q.0[k]);
        if near_plan {
            continue;
        }
        let (rlo, rhi) = span.get_or_insert_with(reach)[k];
        let (lo, hi) = (rlo.min(lo), rhi.max(hi));
        if !(lo.is_finite() && hi.is_finite() && (lo - tol..=hi + tol).contains(&q.0[k])) {
            return Err(BenchFault::NotHomed {
                axis,
                chain: chain_of(k),
                read_mm: q.0[k],
                lo_mm: lo,
                hi_mm: hi,
                tolerance_mm: tol,
            });
        }
    }
    Ok(())
}

/// The host's in-position rule for an axis whose profile has ended, `te` its error
/// (commanded - read, counts) and `dir` the sign of its move. `MC` waits until "the motor
/// encoder has reached the specified position" and #MCTIME runs "if the motor position does
/// not reach or pass the target within the specified timeout (TW)" (command reference, MC and
/// #MCTIME entries): reaching or passing is what counts, not a band around the target, so an
/// overshoot of any size is in position (`te * dir <= 0`). A host polls and cannot see a
/// crossing between two polls (a servo that passed the target and came back to rest a few
/// counts short), so an axis standing within `band` counts short counts too. An axis that
/// does not move (`dir` 0) is in position within `band` either side.
pub fn in_position(te: i64, dir: i64, band: i64) -> bool {
    match dir.signum() {
        0 => te.abs() <= band,
        d => te * d <= band,
    }
}

/// A limit switch active in the direction an axis moves: #LIMSWI entry, a limit event needs
/// "Motion profiling in the direction of the given limit": an axis that does not move (from
/// = to) is judged by no limit, and one moving forward only by its forward limit.
fn limit_toward(letters: [char; 3], st: &[AxisStatus; 3], from: &[i64; 3], to: &[i64; 3]) -> Option<BenchFault> {
    (0..3).find_map(|k| {
        let (active, side) = match (to[k] - from[k]).signum() {
            1 => (st[k].forward_limit(), "forward"),
            -1 => (st[k].reverse_limit(), "reverse"),
            _ => (false, ""),
        };
        active.then_some(BenchFault::Limit { axis: letters[k], chain: chain_of(k), side })
    })
}

impl HostMoves {
    /// Open the link (message routing, revision) and refuse a controller another client is
    /// connected to: `TH` lists a handle in use that is not this link's (the controller has 8,
    /// and a second client could command the same axes or take `CF`). A handle of a link
    /// just closed may take a moment to be freed: `TH` is asked again for up to 0.5 s.
    pub fn connect(
        addr: SocketAddr,
        axes: Axes,
        settings: MoveSettings,
        timeouts: LinkTimeouts,
    ) -> Result<HostMoves, LinkError> {
        let mut link = Link::connect(addr, timeouts)?;
        let mut others = link.other_clients().to_vec();
        let start = Instant::now();
        while !others.is_empty() && start.elapsed() < Duration::from_millis(500) {
            std::thread::sleep(Duration::from_millis(50));
            others = link.read_other_clients()?;
        }
        if !others.is_empty() {
            let list = others.iter().map(|o| o.to_string()).collect::<Vec<_>>().join("; ");
            return Err(LinkError::OtherClients { list });
        }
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
        homed(self.ctl.axes.letters, &q, plan, self.settings.home_tolerance_mm, &|| {
            reachable_joint_span(&crate::model::Params::nominal())
        })?;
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
        self.begin(&from, &target)?;
        self.await_profile_end(&from, &target, polled)?;
        self.await_in_position(&from, &target, polled)?;
        let read = self.ctl.positions()?;
        self.last = Some(read);
        Ok(Moved { commanded_counts: target, read_counts: read, read: self.mm(read) })
    }

    /// The absolute move from `from` to `target` (counts) commanded (`PAm=`) and begun
    /// (`BG`); a refused `BG` named by its code (a motor off, a limit).
    fn begin(&mut self, from: &[i64; 3], target: &[i64; 3]) -> Result<(), BenchFault> {
        self.ctl.per_axis("PA", *target)?;
        let letters = self.ctl.axes.letters;
        if let Err(e) = self.ctl.all("BG") {
            // The command reference's codes for a refused BG.
            return Err(match e.code().and_then(|c| u16::try_from(c).ok()) {
                Some(codes::BEGIN_MOTOR_OFF) => {
                    let st = self.ctl.status()?;
                    let k = (0..3).find(|&k| st[k].motor_off()).unwrap_or(0);
                    BenchFault::MotorOff { axis: letters[k], chain: chain_of(k) }
                }
                Some(codes::BEGIN_LIMIT) => {
                    let st = self.ctl.status()?;
                    self.limit_in(&st, from, target).unwrap_or(BenchFault::Link(e))
                }
                _ => BenchFault::Link(e),
            });
        }
        Ok(())
    }

    /// Poll the status until no axis is in motion (the profile has ended), a fault shows, the
    /// operator interrupts (`polled(moving)` false), or the profile takes three times its
    /// time and 2 s more.
    fn await_profile_end(
        &mut self,
        from: &[i64; 3],
        target: &[i64; 3],
        polled: &mut dyn FnMut(bool) -> bool,
    ) -> Result<(), BenchFault> {
        let letters = self.ctl.axes.letters;
        let distance = (0..3).map(|k| (target[k] - from[k]).abs()).max().unwrap_or(0) as f64;
        let profile_limit = self.profile_time(distance).mul_f64(3.0) + Duration::from_secs(2);
        let start = Instant::now();
        loop {
            let st = self.ctl.status()?;
            if let Some(f) = self.fault_in(&st, from, target) {
                return Err(f);
            }
            let moving = st.iter().any(|s| s.moving());
            if !polled(moving) {
                return Err(BenchFault::Interrupted);
            }
            if !moving {
                return Ok(());
            }
            if start.elapsed() > profile_limit {
                let k = (0..3).find(|&k| st[k].moving()).unwrap_or(0);
                let now = self.ctl.positions().unwrap_or(*from);
                return Err(BenchFault::NoMotionComplete {
                    axis: letters[k],
                    chain: chain_of(k),
                    waited_ms: profile_limit.as_millis() as u64,
                    travelled_counts: (now[k] - from[k]).abs(),
                    distance_counts: (target[k] - from[k]).abs(),
                });
            }
            std::thread::sleep(self.settings.poll);
        }
    }

    /// In position ([`in_position`]): what MC waits for in a program, as a host can see it,
    /// and the encoders still (two polls alike); a stall once the settle timeout has passed.
    fn await_in_position(
        &mut self,
        from: &[i64; 3],
        target: &[i64; 3],
        polled: &mut dyn FnMut(bool) -> bool,
    ) -> Result<(), BenchFault> {
        let letters = self.ctl.axes.letters;
        let settled = Instant::now();
        let dir: [i64; 3] = std::array::from_fn(|k| (target[k] - from[k]).signum());
        let band = self.settings.in_position_counts;
        let mut previous: Option<[i64; 3]> = None;
        loop {
            let te = self.ctl.errors()?;
            let open: Vec<usize> = (0..3).filter(|&k| !in_position(te[k], dir[k], band)).collect();
            if open.is_empty() && previous == Some(te) {
                return Ok(());
            }
            if !polled(false) {
                return Err(BenchFault::Interrupted);
            }
            previous = Some(te);
            let worst = open.iter().copied().max_by_key(|&k| te[k].abs()).unwrap_or(0);
            let st = self.ctl.status()?;
            if let Some(f) = self.fault_in(&st, from, target) {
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
    }

    /// How long `ST` may take to bring the chains' axes to rest: for each axis its speed over
    /// its deceleration (`_SPm`, `_DCm`, counts/s and counts/s^2: SP and DC entries; ST entry:
    /// "Motors will come to a decelerated stop"), the longest of them, doubled, plus a second
    /// for the polls. The plan's settings stand in for a value the controller does not give.
    fn stop_bound(&mut self) -> Duration {
        let cpm = self.settings.counts_per_mm;
        let (v0, a0) = (self.settings.speed_mm_s * cpm, self.settings.accel_mm_s2 * cpm);
        let mut worst = 0.0f64;
        for l in self.ctl.axes.letters {
            let ask = |ctl: &mut Controller, what: &str| -> Option<f64> {
                let d = ctl.link.command(&format!("MG _{what}{l}")).ok()?;
                super::galil::reply::numbers(&d)?.first().copied().filter(|v| v.is_finite() && *v > 0.0)
            };
            let v = ask(&mut self.ctl, "SP").unwrap_or(v0);
            let a = ask(&mut self.ctl, "DC").unwrap_or(a0);
            if a > 0.0 {
                worst = worst.max(v / a);
            }
        }
        Duration::from_secs_f64((2.0 * worst).min(600.0)) + Duration::from_secs(1)
    }

    /// Profile time of a trapezoidal move of `d` counts at the plan's speed and acceleration.
    fn profile_time(&self, d: f64) -> Duration {
        let cpm = self.settings.counts_per_mm;
        let (v, a) = (self.settings.speed_mm_s * cpm, self.settings.accel_mm_s2 * cpm);
        let t = if d < v * v / a { 2.0 * (d / a).sqrt() } else { d / v + v / a };
        Duration::from_secs_f64(t.max(0.0))
    }

    fn limit_in(&self, st: &[AxisStatus; 3], from: &[i64; 3], to: &[i64; 3]) -> Option<BenchFault> {
        limit_toward(self.ctl.axes.letters, st, from, to)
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

    /// `ST`, wait for the profiles to end, `MO`, and confirm every motor is off. The wait
    /// reads the profile state (`TS` bit 7) until no axis is in motion, bounded by the
    /// longest deceleration the controller's own settings allow ([`stop_bound`]): `MO`
    /// before that would cut the deceleration short (a motor off coasts).
    pub fn make_safe(&mut self) -> Result<(), LinkError> {
        let _ = self.ctl.all("ST");
        let bound = self.stop_bound();
        let start = Instant::now();
        loop {
            if self.ctl.status()?.iter().all(|s| !s.moving()) {
                break;
            }
            if start.elapsed() > bound {
                // Still profiling after the longest deceleration DC allows: MO stops it now.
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

#[cfg(test)]
mod tests;
