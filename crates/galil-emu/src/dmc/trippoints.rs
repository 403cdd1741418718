//! Trippoints and flow: WT, AM, MC, AI, JP, JS, EN, RE, ZS and IF, ELSE, ENDIF.

use super::super::expr::{eval, split_top};
use super::super::plant::Plant;
use super::env::Env;
use super::{Ctx, Dmc, Done, Flow, Pc, Wait, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    pub(super) fn wait_time(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let ms = self.int_arg(args)?;
        if ms < 0 {
            return Err(err(codes::OUT_OF_RANGE, "WT below 0"));
        }
        self.stats.waits_ms += ms;
        Ok(Done::flow(Flow::Wait(Wait::Wt(self.now + ms as f64))))
    }

    pub(super) fn after_move(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        Ok(Done::flow(Flow::Wait(Wait::Am(mask))))
    }

    pub(super) fn motion_complete(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        // MC entry: "If the MC command is issued for an axis which is not profiling
        // motion, the trippoint will immediately clear."
        let mask = self.mask(args)?;
        let profiling = self.in_mask(mask).filter(|&k| self.axes[k].profiling()).fold(0u8, |m, k| m | (1 << k));
        Ok(Done::flow(if profiling == 0 { Flow::Next } else { Flow::Wait(Wait::Mc(profiling)) }))
    }

    pub(super) fn after_input(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        // AI entry: "+n = High trigger. -n = low trigger"; "halts execution until
        // specified input is at desired logic level" (a level, not an edge).
        let n = self.int_arg(args)?;
        let input = self.input_index(n.abs())?;
        self.stats.inputs_waited += 1;
        Ok(Done::flow(Flow::Wait(Wait::Ai { input, high: n > 0 })))
    }

    /// JP (a jump) and JS (a call), each with an optional condition.
    pub(super) fn jump(&mut self, cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let (target, cond) = match args.split_once(',') {
            Some((t, c)) => (t.trim(), Some(c)),
            None => (args, None),
        };
        let go = match cond {
            Some(c) => eval(c, &Env { dmc: self, handle: None })? != 0,
            None => true,
        };
        if !go {
            return Ok(Done::ok());
        }
        let name = target.trim_start_matches('#');
        let line = self.program.label(name).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{name}")))?;
        let to = Pc { line, stmt: 0 };
        Ok(Done::flow(if cmd == "JP" { Flow::Jump(to) } else { Flow::Call(to) }))
    }

    pub(super) fn end(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n0 = split_top(args, ',')[0].trim().to_string();
        let n0 = if n0.is_empty() { 0 } else { self.int_arg(&n0)? };
        Ok(Done::flow(Flow::En(n0)))
    }

    pub(super) fn return_from_sub(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
        Ok(Done::flow(Flow::Re(n)))
    }

    /// ZS: zero the subroutine stack (ZS, ZS0), or one level (ZS1).
    pub(super) fn zero_stack(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
        if let Some(th) = &mut self.thread {
            if n == 0 {
                th.stack.clear();
            } else {
                th.stack.pop();
            }
        }
        Ok(Done::ok())
    }

    pub(super) fn if_(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let v = eval(args, &Env { dmc: self, handle: None })?;
        if v != 0 { Ok(Done::ok()) } else { self.skip_to_endif(false) }
    }

    /// Skip forward from an untrue IF (to its ELSE or ENDIF) or from an ELSE reached after
    /// the true branch (to its ENDIF).
    pub(super) fn skip_to_endif(&mut self, from_else: bool) -> Result<Done, DmcError> {
        let start = self.thread.as_ref().map(|t| t.pc).ok_or_else(|| err(codes::ONLY_IN_PROGRAM, "IF"))?;
        let mut depth = 0;
        let mut pc = start;
        while let Some(line) = self.program.line(pc.line) {
            while pc.stmt < line.stmts.len() {
                let s = line.stmts[pc.stmt].trim();
                pc.stmt += 1;
                if s.starts_with("IF") && !s.starts_with("IF=") {
                    depth += 1;
                } else if s == "ENDIF" {
                    if depth == 0 {
                        return Ok(Done::flow(Flow::Jump(pc)));
                    }
                    depth -= 1;
                } else if s == "ELSE" && depth == 0 && !from_else {
                    return Ok(Done::flow(Flow::Jump(pc)));
                }
            }
            pc = Pc { line: pc.line + 1, stmt: 0 };
        }
        Err(err(codes::IF_WITHOUT_ENDIF, "IF without ENDIF"))
    }
}
