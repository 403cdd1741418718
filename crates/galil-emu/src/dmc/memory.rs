//! Program and memory commands: XQ, HX, DM, DA, LA, LV, LS; DL and QD refused in a program.

use super::super::expr::{self, eval, split_top};
use super::super::plant::Plant;
use super::env::Env;
use super::{Ctx, Dmc, Done, Flow, Pc, Thread, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    pub(super) fn xq(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let f = split_top(args, ',');
        let target = f[0].trim();
        if f.get(1).is_some_and(|t| !t.trim().is_empty() && t.trim() != "0") {
            return Err(err(codes::OPERAND, "only thread 0 is emulated"));
        }
        if self.thread.is_some() {
            return Err(err(codes::ALREADY_EXECUTING, "thread 0 is running"));
        }
        let line = if target.is_empty() {
            if self.program.is_empty() {
                return Err(err(codes::UNDEFINED_LABEL, "no program"));
            }
            0
        } else if let Some(name) = target.strip_prefix('#') {
            self.program.label(name).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{name}")))?
        } else {
            let n = self.int_arg(target)?;
            if n < 0 || n as usize >= self.program.len() {
                return Err(err(codes::UNDEFINED_LABEL, format!("no line {n}")));
            }
            n as usize
        };
        self.thread = Some(Thread {
            pc: Pc { line, stmt: 0 },
            stack: Vec::new(),
            wait: None,
            ready_at: self.now,
            handle: ctx.handle(),
        });
        Ok(Done::ok())
    }

    pub(super) fn halt_thread(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
        if n != 0 {
            return Err(err(codes::OPERAND, "only thread 0 is emulated"));
        }
        Ok(Done::flow(Flow::Halt))
    }

    pub(super) fn list_arrays(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::data(self.arrays.iter().map(|(n, a)| format!("{n}[{}]", a.len())).collect::<Vec<_>>().join("\r\n")))
    }

    pub(super) fn list_variables(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::data(
            self.vars.iter().map(|(n, v)| format!("{n} = {:.4}", expr::to_f(*v))).collect::<Vec<_>>().join("\r\n"),
        ))
    }

    pub(super) fn list_program(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::data(
            (0..self.program.len())
                .filter_map(|k| self.program.line(k).map(|l| format!("{k} {}", l.text)))
                .collect::<Vec<_>>()
                .join("\r\n"),
        ))
    }

    /// DL and QD are host commands with data after them; in a program they are refused.
    pub(super) fn download_in_program(&mut self, cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Err(err(codes::NOT_IN_PROGRAM, format!("{cmd} in a program")))
    }

    /// DM entry: names 1-8 characters, "The first character of str must be alphabetic";
    /// 1-24,000 elements (firmware 1.2a and later). An array that exists already keeps its
    /// size and contents (conservative: a second plan that does not `DA` first reads its old
    /// data, as a real controller was seen to do).
    pub(super) fn dm(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let used: usize = self.arrays.values().map(Vec::len).sum();
        if args.trim() == "?" {
            return Ok(Done::data(format!(" {}", self.cfg.array_elements - used)));
        }
        let mut used = used;
        for a in split_top(args, ',') {
            let a = a.trim();
            let (name, size) = a.split_once('[').ok_or_else(|| err(codes::MISSING_BRACKET, format!("DM {a}")))?;
            let size = size.strip_suffix(']').ok_or_else(|| err(codes::MISSING_BRACKET, format!("DM {a}")))?;
            let size = eval(size, &Env { dmc: self, handle: None })? >> 16;
            if name.is_empty()
                || name.len() > 8
                || !name.as_bytes()[0].is_ascii_alphabetic()
                || !name.chars().all(|c| c.is_ascii_alphanumeric())
            {
                return Err(err(codes::VARIABLE, format!("array name `{name}`")));
            }
            if !(1..=24_000).contains(&size) {
                return Err(err(codes::OUT_OF_RANGE, format!("DM {name}[{size}]: 1 to 24,000 elements")));
            }
            if self.arrays.contains_key(name) {
                self.notes.push(format!("DM {name}[{size}]: {name} exists, kept as it was"));
                continue;
            }
            if self.arrays.len() >= self.cfg.arrays {
                return Err(err(codes::TOO_MANY_NAMES, format!("more than {} arrays", self.cfg.arrays)));
            }
            if used + size as usize > self.cfg.array_elements {
                return Err(err(codes::ARRAY_SPACE, format!("{} elements free", self.cfg.array_elements - used)));
            }
            used += size as usize;
            self.arrays.insert(name.to_string(), vec![0; size as usize]);
        }
        Ok(Done::ok())
    }

    /// DA entry: `name[]` or `name[0]` an array, `name` a variable, `*` every variable,
    /// `*[]` or `*[0]` every array.
    pub(super) fn da(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        if args.trim() == "?" {
            return Ok(Done::data(format!(" {}", self.cfg.arrays - self.arrays.len())));
        }
        for a in split_top(args, ',') {
            let a = a.trim();
            match a.split_once('[') {
                Some(("*", _)) => self.arrays.clear(),
                Some((name, _)) => {
                    self.arrays.remove(name);
                }
                None if a == "*" => self.vars.clear(),
                None => {
                    self.vars.remove(a);
                }
            }
        }
        Ok(Done::ok())
    }
}
