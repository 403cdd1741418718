//! Motion commands: the per-axis reports, SH, MO, BG, ST, AB and the per-axis settings.

use super::super::axes::{Armed, accel_value};
use super::super::expr::{self, ONE, eval, integer_report, split_top};
use super::super::fault::FaultKind;
use super::super::plant::Plant;
use super::env::Env;
use super::{AXIS_LETTERS, Ctx, Dmc, Done, Event, Flow, POSERR_BEYOND_COUNTS, STALL_COUNTS, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    /// TP, TE, TS, SC, RP: one value per axis named.
    pub(super) fn axis_report(&mut self, cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        let now = self.now;
        let v: Vec<i64> = self
            .in_mask(mask)
            .map(|k| {
                let a = &self.axes[k];
                match cmd {
                    "TP" => a.tp_at(now),
                    "TE" => a.te_at(now),
                    "TS" => a.status(now),
                    "SC" => a.stop_code as i64,
                    _ => a.rp_at(now).round() as i64,
                }
            })
            .collect();
        Ok(Done::data(integer_report(&v)))
    }

    pub(super) fn servo_here(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        let now = self.now;
        for k in self.in_mask(mask).collect::<Vec<_>>() {
            self.axes[k].servo_here(now);
            self.axes[k].settled = true;
        }
        Ok(Done::ok())
    }

    pub(super) fn motor_off(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        // Conservative where the reference is silent: MO on a moving axis stops it at
        // once (an ultrasonic slider holds by friction unpowered), stop code 1.
        let mask = self.mask(args)?;
        let now = self.now;
        for k in self.in_mask(mask).collect::<Vec<_>>() {
            let ax = &mut self.axes[k];
            if ax.profiling() {
                ax.abort(now, 1);
                ax.end_profile(now);
            }
            ax.motor_off = true;
        }
        self.settle();
        Ok(Done::ok())
    }

    pub(super) fn stop_motion(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        let now = self.now;
        for k in self.in_mask(mask).collect::<Vec<_>>() {
            self.axes[k].stop(now, 4);
        }
        // ST entry: "If ST is sent from the host without an axis specification,
        // program execution will stop in addition to motion."
        let halt = args.is_empty() && matches!(ctx, Ctx::Host(_));
        Ok(Done::flow(if halt { Flow::Halt } else { Flow::Next }))
    }

    pub(super) fn abort(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        // AB entry: "AB (Abort) stops motion instantly without a controlled
        // deceleration"; n = 0 (default) aborts the program too, n = 1 motion only;
        // OE turns the motors off.
        let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
        let now = self.now;
        for ax in &mut self.axes {
            if ax.profiling() {
                ax.abort(now, 7);
                ax.end_profile(now);
            }
            if ax.params.oe & 1 == 1 {
                ax.motor_off = true;
            }
        }
        self.settle();
        Ok(Done::flow(if n == 0 { Flow::Halt } else { Flow::Next }))
    }

    /// PA, PR, SP, AC, DC, TW, ER, OE, DP: one field per axis, `?` reads it.
    pub(super) fn axis_params(&mut self, cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let fields = split_top(args, ',');
        if fields.len() > self.axes.len() {
            return Err(err(codes::ONLY_ABCD, format!("{cmd}: {} values for {} axes", fields.len(), self.axes.len())));
        }
        let mut out = Vec::new();
        for (k, f) in fields.iter().enumerate() {
            let f = f.trim();
            if f.is_empty() {
                continue;
            }
            if f == "?" {
                out.push(self.axis_param(cmd, k));
            } else {
                let v = eval(f, &Env { dmc: self, handle: ctx.handle() })?;
                self.set_axis_param(cmd, k, v)?;
            }
        }
        Ok(if out.is_empty() { Done::ok() } else { Done::data(integer_report(&out)) })
    }

    pub(super) fn axis_param(&self, cmd: &str, k: usize) -> i64 {
        let a = &self.axes[k];
        match cmd {
            "PA" | "PR" => a.target,
            "SP" => a.params.sp as i64,
            "AC" => a.params.ac as i64,
            "DC" => a.params.dc as i64,
            "TW" => a.params.tw_ms,
            "ER" => a.params.er,
            "OE" => a.params.oe as i64,
            _ => a.tp_at(self.now),
        }
    }

    pub(super) fn set_axis_param(&mut self, cmd: &str, k: usize, v: i64) -> Result<(), DmcError> {
        let x = expr::to_f(v);
        let whole = |lo: f64, hi: f64| -> Result<i64, DmcError> {
            if v % ONE != 0 || x < lo || x > hi {
                Err(err(codes::OUT_OF_RANGE, format!("{cmd} {x}: expected a whole number {lo} to {hi}")))
            } else {
                Ok(v >> 16)
            }
        };
        let now = self.now;
        match cmd {
            "PA" | "PR" => {
                // PA entry: "a new PA command may not be issued before the previous PA
                // command has finished executing".
                if self.axes[k].profiling() {
                    return Err(err(
                        codes::WHILE_RUNNING,
                        format!("{cmd} on axis {} while it moves", AXIS_LETTERS[k] as char),
                    ));
                }
                // Conservative: a fraction of a count is refused, not rounded (resolution 1).
                let n = whole(-2_147_483_648.0, 2_147_483_647.0)?;
                let ax = &mut self.axes[k];
                ax.target = if cmd == "PA" { n } else { ax.target + n };
            }
            "SP" => {
                let s = x.abs();
                if s > 15_000_000.0 {
                    return Err(err(codes::OUT_OF_RANGE, format!("SP {x}: at most 15,000,000")));
                }
                self.axes[k].params.sp = (s / 2.0).floor() * 2.0;
            }
            "AC" | "DC" => {
                let a = accel_value(x)
                    .ok_or_else(|| err(codes::OUT_OF_RANGE, format!("{cmd} {x}: 1,024 to 1,073,740,800")))?;
                if cmd == "AC" {
                    self.axes[k].params.ac = a;
                } else {
                    self.axes[k].params.dc = a;
                }
            }
            "TW" => self.axes[k].params.tw_ms = whole(-1.0, 32_767.0)?,
            "ER" => self.axes[k].params.er = whole(-1.0, 2_147_483_647.0)?,
            "OE" => self.axes[k].params.oe = whole(0.0, 3.0)? as u8,
            _ => {
                // DP entry: sets TP and RP, "The units are in quadrature counts".
                if self.axes[k].profiling() {
                    return Err(err(codes::WHILE_RUNNING, "DP while the axis moves"));
                }
                let n = whole(-2_147_483_648.0, 2_147_483_647.0)?;
                let ax = &mut self.axes[k];
                let tp = ax.tp_at(now);
                ax.zero += n - tp;
                ax.tp = n;
                ax.rp = (n + ax.lag) as f64;
                ax.target = n + ax.lag;
            }
        }
        Ok(())
    }

    /// BG: BG entry and TC 20-22.
    pub(super) fn begin(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        let now = self.now;
        let ks: Vec<usize> = self.in_mask(mask).collect();
        for &k in &ks {
            let letter = AXIS_LETTERS[k] as char;
            let ax = &self.axes[k];
            if ax.motor_off {
                return Err(err(codes::BEGIN_MOTOR_OFF, format!("axis {letter} is off (SH first)")));
            }
            if ax.profiling() {
                return Err(err(codes::BEGIN_RUNNING, format!("axis {letter} is moving")));
            }
        }
        for &k in &ks {
            let ax = &self.axes[k];
            let d = ax.direction_to_target(now);
            if (d > 0.0 && ax.forward_limit) || (d < 0.0 && ax.reverse_limit) {
                return Err(err(codes::BEGIN_LIMIT, format!("axis {} at its limit switch", AXIS_LETTERS[k] as char)));
            }
        }
        self.moves += 1;
        let m = self.moves;
        for &k in &ks {
            self.axes[k].begin(now, m);
        }
        if self.cfg.chain_axes.iter().any(|k| ks.contains(k)) {
            self.plant.moving(now);
        }
        let handle = match ctx {
            Ctx::Host(h) => Some(h),
            Ctx::Program => self.thread.as_ref().and_then(|t| t.handle),
        };
        for i in 0..self.cfg.faults.len() {
            let f = self.cfg.faults[i];
            if f.at_move != m || self.fired[i] {
                continue;
            }
            self.fired[i] = true;
            let (axis, armed) = match f.kind {
                FaultKind::Stall => (0, Some(Armed::Stall(STALL_COUNTS))),
                FaultKind::Limit => (0, Some(Armed::Limit)),
                FaultKind::PosErr => (1, Some(Armed::PosErr(POSERR_BEYOND_COUNTS))),
                FaultKind::Drop | FaultKind::Slow => (0, None),
            };
            match armed {
                Some(a) if ks.contains(&axis) => self.axes[axis].armed = Some(a),
                Some(_) => {
                    self.notes.push(format!("fault {f}: axis {} is not in move {m}", AXIS_LETTERS[axis] as char))
                }
                None => match handle {
                    Some(h) => self.events.push(if f.kind == FaultKind::Drop {
                        Event::CloseHandle(h)
                    } else {
                        Event::SlowHandle(h)
                    }),
                    None => self.notes.push(format!("fault {f}: move {m} has no handle")),
                },
            }
        }
        Ok(Done::ok())
    }
}
