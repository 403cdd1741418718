//! Simulated time: what is due next, the clock moved, settling, the faults that strike halfway
//! through a move, the automatic subroutines taking thread 0.

use super::super::axes::{Armed, Profile};
use super::super::plant::{AxisNow, Plant};
use super::{AutoSub, Dmc, Frame, Pc, Thread, Wait};

impl<P: Plant> Dmc<P> {
    /// The earliest thing due after now (ms).
    pub fn next_event(&self) -> Option<f64> {
        let now = self.now;
        let mut t = f64::INFINITY;
        // Only what is still ahead (what is due now is handled by process_events).
        let mut at = |x: f64| {
            if x > now {
                t = t.min(x);
            }
        };
        for ax in &self.axes {
            if let Some(p) = &ax.profile {
                at(p.end());
                if matches!(ax.armed, Some(Armed::Limit | Armed::PosErr(_))) {
                    at(halfway(p));
                }
            }
        }
        if let Some(d) = self.plant.tracker_next() {
            at(d);
        }
        if let Some(th) = &self.thread {
            match th.wait {
                Some((_, Wait::Wt(until))) => at(until),
                Some((_, Wait::Mc(mask))) => {
                    for (k, ax) in self.axes.iter().enumerate() {
                        if mask & (1 << k) != 0 && !ax.profiling() && ax.params.tw_ms >= 0 {
                            at(ax.profile_done_ms + ax.params.tw_ms as f64);
                        }
                    }
                }
                Some(_) => {}
                None => at(th.ready_at),
            }
        }
        t.is_finite().then_some(t)
    }

    /// Run the controller to simulated time `t` (ms): every event before it in order, the
    /// program's statements at their pace.
    pub fn advance_to(&mut self, t: f64) {
        let mut guard = 0usize;
        loop {
            self.process_events();
            self.run_thread(100_000);
            guard += 1;
            match self.next_event() {
                Some(e) if e <= t && guard < 10_000_000 => self.now = e,
                _ => break,
            }
        }
        if t > self.now {
            self.now = t;
            self.process_events();
            self.run_thread(100_000);
        }
    }

    /// Move the clock to `t` and handle what is due there, without running thread 0 (the
    /// instant harness steps it itself).
    pub fn jump_to(&mut self, t: f64) {
        if t > self.now {
            self.now = t;
        }
        self.process_events();
    }

    /// Everything due at or before now: faults halfway through a move, profiles ending,
    /// servos settling, the tracker, off-on-error, automatic subroutines.
    pub(super) fn process_events(&mut self) {
        let now = self.now;
        for k in 0..self.axes.len() {
            let due = match (&self.axes[k].profile, self.axes[k].armed) {
                (Some(p), Some(a)) if !matches!(a, Armed::Stall(_)) && halfway(p) <= now => Some(a),
                _ => None,
            };
            if let Some(a) = due {
                self.axes[k].armed = None;
                self.fire_halfway(k, a);
            }
        }
        for ax in &mut self.axes {
            if ax.profile.as_ref().is_some_and(|p| p.end() <= now) {
                ax.end_profile(now);
            }
        }
        self.settle();
        self.plant.tracker_advance(now);
        // OE 1 or 3: "Motor shut off by position error" (OE entry), stop code 8.
        for ax in &mut self.axes {
            if !ax.motor_off && ax.params.oe & 1 == 1 && ax.over_error_limit(now) {
                ax.abort(now, 8);
                ax.end_profile(now);
                ax.motor_off = true;
            }
        }
        self.settle();
        self.check_auto();
    }

    /// Servos settle: an axis whose profile ended reads where the plant puts it; the chain
    /// axes settle together once none of them is profiling (the stage moves once per move).
    pub(super) fn settle(&mut self) {
        let chain = &self.cfg.chain_axes;
        let chain_moving = chain.iter().any(|&k| self.axes[k].profiling());
        let settling: Vec<bool> = (0..self.axes.len())
            .map(|k| {
                let ax = &self.axes[k];
                let held = chain.contains(&k) && chain_moving;
                !(ax.profiling() || ax.settled || held)
            })
            .collect();
        if !settling.iter().any(|s| *s) {
            return;
        }
        let now = self.now;
        let axes: Vec<AxisNow> = self
            .axes
            .iter()
            .zip(&settling)
            .map(|(ax, &s)| {
                let commanded = ax.rp.round() as i64;
                let short = match ax.armed {
                    Some(Armed::Stall(n)) if s => n * if ax.dir < 0.0 { -1 } else { 1 },
                    _ => 0,
                };
                AxisNow {
                    settling: s,
                    commanded,
                    proposed: if s { commanded - ax.lag - short } else { ax.tp_at(now) },
                    before: ax.before,
                    zero: ax.zero,
                }
            })
            .collect();
        let move_no = self.axes.iter().zip(&settling).filter(|(_, s)| **s).map(|(a, _)| a.move_no).max().unwrap_or(0);
        let reading = self.plant.settle(move_no, &axes);
        for (k, ax) in self.axes.iter_mut().enumerate() {
            if settling[k] {
                ax.tp = reading.get(k).copied().unwrap_or(axes[k].proposed);
                // On its way to rest the encoder follows the profile to its end less what
                // holds it back (a lag, the stall's shortfall), then the servo rings about
                // where it got to and rests. It reached or passed the target when it rests at
                // or past it, or when nothing held it back and it rests within the servo's
                // few counts short (it crossed the target first).
                let path_short = (axes[k].commanded - axes[k].proposed) as f64 * ax.dir;
                let rest_short = (axes[k].commanded - ax.tp) as f64 * ax.dir;
                let band = self.cfg.in_position_counts as f64;
                ax.reached = ax.dir == 0.0 || rest_short <= 0.0 || (path_short <= 0.0 && rest_short <= band);
                ax.settled = true;
                if matches!(ax.armed, Some(Armed::Stall(_))) {
                    ax.armed = None;
                }
            }
        }
        // The tracker measures a stage that settled in position and stays still.
        let chain_settled = chain.iter().any(|&k| settling[k]);
        let in_position = chain.iter().all(|&k| self.axes[k].te_at(now).abs() <= self.cfg.in_position_counts);
        if chain_settled && in_position {
            self.plant.still(now);
        }
    }

    pub(super) fn fire_halfway(&mut self, k: usize, a: Armed) {
        let now = self.now;
        let ax = &mut self.axes[k];
        let dir = ax.profile.as_ref().map_or(0.0, |p| p.direction());
        match a {
            Armed::Limit => {
                // A limit switch tripped during motion toward it: "the controller will issue
                // ST on the axis" (#LIMSWI entry); OE 2 or 3 turns the motor off instead.
                let forward = dir >= 0.0;
                if forward {
                    ax.forward_limit = true;
                } else {
                    ax.reverse_limit = true;
                }
                let code = if forward { 2 } else { 3 };
                if ax.params.oe & 2 == 2 {
                    ax.abort(now, code);
                    ax.end_profile(now);
                    ax.motor_off = true;
                } else {
                    ax.stop(now, code);
                }
                if dir != 0.0 {
                    self.limswi_pending = true;
                }
            }
            Armed::PosErr(beyond) => {
                let sign = if dir < 0.0 { -1 } else { 1 };
                ax.lag = sign * (ax.params.er.max(0) + beyond);
            }
            Armed::Stall(_) => {}
        }
    }

    /// Start an automatic subroutine that is due: #POSERR while a servoed axis' error is
    /// beyond ER (level: it runs again after RE if the error is still there, as the RE
    /// entry warns), #LIMSWI after a limit tripped during motion toward it. One at a time;
    /// "Code does not need to be running in thread 0" for either.
    pub(super) fn check_auto(&mut self) {
        if self.thread.as_ref().is_some_and(|t| t.stack.iter().any(|f| matches!(f, Frame::Auto { .. }))) {
            return;
        }
        let now = self.now;
        let poserr = self.axes.iter().any(|a| !a.motor_off && a.over_error_limit(now));
        let sub = if self.limswi_pending && self.program.label("LIMSWI").is_some() {
            self.limswi_pending = false;
            Some(AutoSub::LimSwi)
        } else if poserr && self.program.label("POSERR").is_some() {
            Some(AutoSub::PosErr)
        } else {
            None
        };
        if let Some(sub) = sub {
            self.interrupt(sub, None);
        }
        if self.program.label("LIMSWI").is_none() {
            self.limswi_pending = false;
        }
    }

    /// Thread 0 jumps to an automatic subroutine (started if it was not running).
    pub(super) fn interrupt(&mut self, sub: AutoSub, ret_override: Option<Pc>) {
        let Some(line) = self.program.label(sub.label()) else { return };
        let now = self.now;
        let to = Pc { line, stmt: 0 };
        match &mut self.thread {
            Some(th) => {
                let trip = th.wait.take();
                let ret = ret_override.unwrap_or(th.pc);
                th.stack.push(Frame::Auto { sub, ret: Some(ret), trip });
                th.pc = to;
                th.ready_at = now;
            }
            None => {
                self.thread = Some(Thread {
                    pc: to,
                    stack: vec![Frame::Auto { sub, ret: None, trip: None }],
                    wait: None,
                    ready_at: now,
                    handle: None,
                });
            }
        }
    }
}

/// The middle of a move's profile in time (where the injected faults strike).
fn halfway(p: &Profile) -> f64 {
    p.start() + (p.end() - p.start()) / 2.0
}
