//! Program thread 0: its steps, its flow (jumps, calls, returns), its trippoints' states, its
//! errors and the unsolicited output it sends.

use super::super::expr::Route;
use super::super::plant::Plant;
use super::{AutoSub, Ctx, Dmc, Flow, Frame, Pc, Port, ProgramError, Step, Thread, Unsolicited, Wait, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    /// Run thread 0 until it blocks, waits for its statement time, ends, or `max` steps.
    pub(super) fn run_thread(&mut self, max: usize) {
        for _ in 0..max {
            match self.step_thread() {
                Step::Ran => {}
                _ => return,
            }
        }
    }

    /// Start thread 0 at a label (`XQ #label` without the host's checks), for the harness.
    pub fn start(&mut self, label: &str, handle: Option<usize>) -> Result<(), DmcError> {
        if self.thread.is_some() {
            return Err(err(codes::ALREADY_EXECUTING, "thread 0 is running"));
        }
        let line =
            self.program.label(label).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{label}")))?;
        self.thread =
            Some(Thread { pc: Pc { line, stmt: 0 }, stack: Vec::new(), wait: None, ready_at: self.now, handle });
        Ok(())
    }

    /// One step of thread 0.
    pub fn step_thread(&mut self) -> Step {
        let now = self.now;
        let Some(th) = &self.thread else { return Step::Idle };
        if let Some((_, w)) = th.wait {
            match self.wait_state(w) {
                WaitState::Waiting => return Step::Blocked,
                WaitState::Done => {
                    if let Some(th) = &mut self.thread {
                        th.wait = None;
                    }
                }
                WaitState::TimedOut(mask) => {
                    // MC entry: "When a timeout occurs, the trippoint will clear and the stop
                    // code will be set to 99. Thread 0 of the DMC program will also jump to
                    // the special label #MCTIME, if present."
                    for (k, ax) in self.axes.iter_mut().enumerate() {
                        if mask & (1 << k) != 0 {
                            ax.stop_code = 99;
                        }
                    }
                    if let Some(th) = &mut self.thread {
                        th.wait = None;
                    }
                    if self.program.label("MCTIME").is_some() {
                        self.interrupt(AutoSub::McTime, None);
                    }
                    return Step::Ran;
                }
            }
        }
        let Some(th) = &self.thread else { return Step::Idle };
        if th.ready_at > now {
            return Step::Busy;
        }
        let pc = th.pc;
        let Some(line) = self.program.line(pc.line) else {
            // Past the last line: the program ends.
            self.thread = None;
            return Step::Ran;
        };
        if pc.stmt >= line.stmts.len() {
            if let Some(th) = &mut self.thread {
                th.pc = Pc { line: pc.line + 1, stmt: 0 };
            }
            return Step::Ran;
        }
        let stmt = line.stmts[pc.stmt].clone();
        let next = Pc { line: pc.line, stmt: pc.stmt + 1 };
        if let Some(th) = &mut self.thread {
            th.pc = next;
            th.ready_at = now + self.cfg.statement_ms;
        }
        match self.exec(&stmt, Ctx::Program) {
            Ok(done) => {
                if let Some(d) = done.data {
                    self.unsolicited(done.route, d, done.newline);
                }
                self.flow(pc, done.flow);
            }
            Err(e) => self.program_error(pc, e),
        }
        Step::Ran
    }

    pub(super) fn thread_mut(&mut self) -> &mut Thread {
        self.thread.as_mut().expect("called while thread 0 runs")
    }

    pub(super) fn flow(&mut self, pc: Pc, flow: Flow) {
        if self.thread.is_none() {
            return;
        }
        match flow {
            Flow::Next => {}
            Flow::Jump(to) => self.thread_mut().pc = to,
            Flow::Call(to) => {
                if self.thread_mut().stack.len() >= 16 {
                    // JS entry: "JS can be nested, called up to 16 deep".
                    self.program_error(pc, err(codes::SUB_TOO_DEEP, "JS more than 16 deep"));
                    return;
                }
                let th = self.thread_mut();
                th.stack.push(Frame::Call { ret: th.pc });
                th.pc = to;
            }
            Flow::Wait(w) => self.thread_mut().wait = Some((pc, w)),
            Flow::Halt => self.thread = None,
            Flow::En(n0) => match self.thread_mut().stack.pop() {
                None => self.thread = None,
                Some(Frame::Call { ret }) => self.thread_mut().pc = ret,
                Some(Frame::Auto { sub, ret, trip }) => {
                    if sub.ends_with_re() {
                        self.notes.push(format!("#{} ended with EN; the reference says RE", sub.label()));
                    }
                    self.return_from(ret, trip, n0 == 1);
                }
            },
            Flow::Re(n) => match self.thread_mut().stack.pop() {
                Some(Frame::Auto { sub, ret, trip }) => {
                    if !sub.ends_with_re() {
                        self.notes.push(format!("#{} ended with RE; the reference says EN", sub.label()));
                    }
                    self.return_from(ret, trip, n == 1);
                }
                other => {
                    if let Some(f) = other {
                        self.thread_mut().stack.push(f);
                    }
                    self.program_error(pc, err(codes::OPERAND, "RE outside an automatic subroutine"));
                }
            },
        }
    }

    /// Back from an automatic subroutine: where thread 0 left off, the interrupted
    /// trippoint restored (RE 1, EN 1) or cleared (RE, RE 0, EN).
    pub(super) fn return_from(&mut self, ret: Option<Pc>, trip: Option<(Pc, Wait)>, restore: bool) {
        let Some(ret) = ret else {
            self.thread = None;
            return;
        };
        if let Some(th) = &mut self.thread {
            th.pc = ret;
            th.wait = if restore { trip } else { None };
        }
    }

    pub(super) fn program_error(&mut self, pc: Pc, e: DmcError) {
        let text = self.program.line(pc.line).map_or(String::new(), |l| l.text.clone());
        self.tc = e.code;
        self.ed_line = pc.line as i64;
        let in_cmderr = self
            .thread
            .as_ref()
            .is_some_and(|t| t.stack.iter().any(|f| matches!(f, Frame::Auto { sub: AutoSub::CmdErr, .. })));
        let handled = self.program.label("CMDERR").is_some() && !in_cmderr && self.thread.is_some();
        self.last_error = Some(ProgramError { line: pc.line, text: text.clone(), error: e, handled });
        if handled {
            // #CMDERR entry: "the EN command in the #CMDERR routine will restart thread 0
            // where it left off" (here: at the statement after the one that failed).
            let ret = self.thread.as_ref().map(|t| t.pc);
            self.interrupt(AutoSub::CmdErr, ret);
        } else {
            // "Without #CMDERR defined, if an error ... occurs in an application program ...
            // the program (and all threads) will stop." The error goes out as unsolicited
            // text, as gclib's GMessage page shows one ("?55 i=var": the line and its code).
            self.thread = None;
            self.unsolicited(Route::Default, format!("?{} {}", pc.line, text), true);
        }
    }

    pub(super) fn unsolicited(&mut self, route: Route, text: String, newline: bool) {
        let port = match route {
            Route::Default => self.cf,
            Route::Handle(h) => Port::Handle(h),
            Route::Serial => Port::Serial,
        };
        let delivered = matches!(port, Port::Handle(h) if self.handles[h].is_some());
        if !delivered {
            self.lost += 1;
        }
        let text = if newline { text + "\r\n" } else { text };
        self.outbox.push(Unsolicited { port, text, top_bit: self.cw == 1 });
    }

    fn wait_state(&self, w: Wait) -> WaitState {
        let now = self.now;
        match w {
            Wait::Wt(until) => {
                if now >= until {
                    WaitState::Done
                } else {
                    WaitState::Waiting
                }
            }
            Wait::Am(mask) => {
                if self.in_mask(mask).any(|k| self.axes[k].profiling()) {
                    WaitState::Waiting
                } else {
                    WaitState::Done
                }
            }
            Wait::Mc(mask) => {
                // MC entry: "both the motion profiler has completed motion AND that the motor
                // encoder has reached the specified position"; #MCTIME entry: "does not reach
                // or pass the target": passed counts, however far (no band).
                let open: Vec<usize> = self
                    .in_mask(mask)
                    .filter(|&k| {
                        let a = &self.axes[k];
                        a.profiling() || !a.settled || !a.reached
                    })
                    .collect();
                if open.is_empty() {
                    return WaitState::Done;
                }
                // The chain's axes settle together once none profiles (the stage moves once
                // per move): an axis held so has not had its TW yet.
                let chain_moving = self.cfg.chain_axes.iter().any(|&k| self.axes[k].profiling());
                if chain_moving {
                    return WaitState::Waiting;
                }
                let timed_out: u8 = open
                    .iter()
                    .filter(|&&k| {
                        let a = &self.axes[k];
                        !a.profiling() && a.params.tw_ms >= 0 && now >= a.profile_done_ms + a.params.tw_ms as f64
                    })
                    .fold(0, |m, &k| m | (1 << k));
                if timed_out != 0 { WaitState::TimedOut(timed_out) } else { WaitState::Waiting }
            }
            Wait::Ai { input, high } => {
                if self.inputs[input] == high {
                    WaitState::Done
                } else {
                    WaitState::Waiting
                }
            }
        }
    }
}

/// How a trippoint stands.
enum WaitState {
    Waiting,
    Done,
    TimedOut(u8),
}
