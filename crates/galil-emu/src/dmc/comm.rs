//! Messages and communication: MG, TC, TB, TI, WH, TH, CF, CW, EO.

use super::super::expr::{self, split_top};
use super::super::plant::Plant;
use super::env::Env;
use super::{AXIS_LETTERS, Ctx, Dmc, Done, Flow, Port, err};
use crate::bench::galil::codes::{self, DmcError};
use std::net::SocketAddr;

impl<P: Plant> Dmc<P> {
    pub(super) fn message(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let m = expr::message(args, &Env { dmc: self, handle: ctx.handle() })?;
        Ok(Done { data: Some(m.text), newline: m.newline, flow: Flow::Next, route: m.route })
    }

    pub(super) fn tell_code(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        // TC entry: "n=0 returns the numerical code only (Default); n=1 returns the
        // numerical code and human-readable message"; "After TC has been read, the
        // error code is set to zero."
        let n = if args.is_empty() || args == "?" { 0 } else { self.int_arg(args)? };
        let code = self.tc;
        self.tc = 0;
        Ok(Done::data(match n {
            1 if code != 0 => format!("{code} {}", codes::tc_text(code)),
            0 | 1 => code.to_string(),
            _ => return Err(err(codes::OUT_OF_RANGE, "TC 0 or 1")),
        }))
    }

    pub(super) fn tell_status(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::data(self.tb().to_string()))
    }

    pub(super) fn tell_inputs(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
        if n != 0 {
            return Err(err(codes::OUT_OF_RANGE, "TI 0 only on a 4-axis controller"));
        }
        Ok(Done::data(self.ti().to_string()))
    }

    pub(super) fn which_handle(&mut self, _cmd: &str, _args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        // WH entry: handles A-H answer "IHA".."IHH".
        match ctx {
            Ctx::Host(h) => Ok(Done::data(format!("IH{}", AXIS_LETTERS[h] as char))),
            Ctx::Program => Err(err(codes::NOT_IN_PROGRAM, "WH from a program")),
        }
    }

    pub(super) fn tell_handles(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::data(self.th()))
    }

    pub(super) fn configure_port(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        // CF entry: m = A-H, S (main serial), T (aux serial), I ("Set the port that
        // sent the command as the unsolicited message port", "Not valid in program").
        self.cf = match (args, ctx) {
            ("I", Ctx::Host(h)) => Port::Handle(h),
            ("I", Ctx::Program) => return Err(err(codes::NOT_IN_PROGRAM, "CF I in a program")),
            ("S" | "T", _) => Port::Serial,
            (a, _) if a.len() == 1 && (b'A'..=b'H').contains(&a.as_bytes()[0]) => {
                Port::Handle((a.as_bytes()[0] - b'A') as usize)
            }
            _ => return Err(err(codes::OPERAND, format!("CF {args}: expected A-H, S, T or I"))),
        };
        Ok(Done::ok())
    }

    pub(super) fn data_adjustment(&mut self, _cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let f = split_top(args, ',');
        let n0 = f[0].trim();
        if n0.is_empty() || n0 == "?" || n0 == "0" {
            return Ok(Done::data("prrcal simulated controller (not Galil firmware)".into()));
        }
        match self.int_arg(n0)? {
            n @ (1 | 2) => self.cw = n as u8,
            _ => return Err(err(codes::OUT_OF_RANGE, "CW 1 or 2")),
        }
        Ok(Done::ok())
    }

    /// EO entry: "The EO command is accepted over the serial port only. The ethernet port
    /// will not echo commands": accepted, no effect.
    pub(super) fn echo(&mut self, _cmd: &str, _args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        Ok(Done::ok())
    }

    pub(super) fn tb(&self) -> i64 {
        if self.thread.is_some() { 128 } else { 0 }
    }

    pub(super) fn ti(&self) -> i64 {
        (1..=8).filter(|&n| self.inputs[n]).fold(0, |b, n| b | (1 << (n - 1)))
    }

    /// TH entry's form: the controller, then one line per handle.
    pub(super) fn th(&self) -> String {
        let ip = |a: &SocketAddr| match a.ip() {
            std::net::IpAddr::V4(v) => v.octets().iter().map(|o| o.to_string()).collect::<Vec<_>>().join(","),
            std::net::IpAddr::V6(v) => v.to_string(),
        };
        let own = self.handles.iter().flatten().next().map_or("127,0,0,1".to_string(), |h| ip(&h.local));
        let mut lines = vec![format!("CONTROLLER IP ADDRESS {own} ETHERNET ADDRESS 00-00-00-00-00-00 (simulated)")];
        for (k, h) in self.handles.iter().enumerate() {
            let l = AXIS_LETTERS[k] as char;
            lines.push(match h {
                Some(h) => {
                    format!("IH{l} TCP PORT {} TO IP ADDRESS {} PORT {}", h.local.port(), ip(&h.peer), h.peer.port())
                }
                None => format!("IH{l} AVAILABLE"),
            });
        }
        lines.join("\r\n")
    }
}
