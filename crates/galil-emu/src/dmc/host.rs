//! Host commands: one line from a handle, program and array downloads (DL, QD).

use super::super::expr::{ONE, Route, checked, eval, split_top};
use super::super::plant::Plant;
use super::super::program::Program;
use super::env::Env;
use super::{Ctx, Dmc, Done, Flow, Reply, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    /// One host command from handle `handle` (0 = A); a `;`-separated line is split by the
    /// server, each command answered.
    pub fn host_command(&mut self, handle: usize, cmd: &str) -> Reply {
        let cmd = cmd.trim();
        let result = if cmd.is_empty() {
            Ok(Done::ok())
        } else if cmd == "\u{12}\u{16}" {
            // ^R^V: "The Revision Information command causes the controller to return the
            // firmware revision information."
            Ok(Done::data(self.cfg.revision.clone()))
        } else {
            self.exec(cmd, Ctx::Host(handle))
        };
        match result {
            Ok(done) => {
                if done.flow == Flow::Halt {
                    self.thread = None;
                }
                match (done.data, done.route) {
                    (Some(d), Route::Handle(h)) => {
                        self.unsolicited(Route::Handle(h), d, done.newline);
                        Reply::Ok
                    }
                    (Some(d), _) if done.newline => Reply::Data(d),
                    (Some(d), _) => Reply::Text(d),
                    (None, _) => Reply::Ok,
                }
            }
            Err(e) => {
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    /// `DL` from the host: may a download start? (`DL` or `DL #`: append.)
    pub fn begin_download(&mut self, cmd: &str) -> Result<bool, DmcError> {
        let r = (|| {
            let args = cmd.trim().strip_prefix("DL").ok_or_else(|| err(codes::UNRECOGNIZED, "not DL"))?.trim();
            if self.thread.is_some() {
                // TC 17: "ED, BN and DL not valid while program running".
                return Err(err(codes::DL_WHILE_RUNNING, "a program is running"));
            }
            match args {
                "" => Ok(false),
                "#" => Ok(true),
                _ => Err(err(codes::OPERAND, format!("DL {args}: only DL and DL # are emulated"))),
            }
        })();
        if let Err(e) = &r {
            self.tc = e.code;
        }
        r
    }

    /// The downloaded text (up to the terminator): stored, or refused whole (code 60 for a
    /// line too long or too many lines) leaving program memory empty.
    pub fn download(&mut self, text: &str, append: bool) -> Reply {
        let r = if append {
            self.program.append(text, self.cfg.limits)
        } else {
            Program::load(text, self.cfg.limits).map(|p| self.program = p)
        };
        match r {
            Ok(()) => Reply::Ok,
            Err(e) => {
                self.program = Program::default();
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    /// `QD name[],first,last` and its data (up to the `\`): QD entry, "The array elements
    /// may be separated by a comma ( , ), a carriage return (\r), or a carriage return and
    /// line feed (\r\n). Do not use spaces." A bad value is code 83, more values than the
    /// range 84 (the data is consumed to its `\` either way, one reply for the whole).
    pub fn array_download(&mut self, cmd: &str, data: &str) -> Reply {
        let r = self.qd(cmd, data);
        match r {
            Ok(()) => Reply::Ok,
            Err(e) => {
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    pub(super) fn qd(&mut self, cmd: &str, data: &str) -> Result<(), DmcError> {
        let args = cmd.trim().strip_prefix("QD").ok_or_else(|| err(codes::UNRECOGNIZED, "not QD"))?.trim();
        let parts = split_top(args, ',');
        let name = parts[0].trim();
        let name = name
            .strip_suffix("[]")
            .ok_or_else(|| err(codes::MISSING_BRACKET, format!("QD {name}: expected name[]")))?;
        let len = self
            .arrays
            .get(name)
            .map(Vec::len)
            .ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {name}")))?;
        let env = Env { dmc: self, handle: None };
        let num = |s: Option<&String>, default: i64| -> Result<i64, DmcError> {
            match s.map(|s| s.trim()).filter(|s| !s.is_empty()) {
                None => Ok(default),
                Some(s) => Ok(eval(s, &env)? >> 16),
            }
        };
        let first = num(parts.get(1), 0)?;
        let last = num(parts.get(2), len as i64 - 1)?;
        if first < 0 || last >= len as i64 || first > last {
            return Err(err(codes::INDEX, format!("QD {name}[] {first} to {last}: the array has {len} elements")));
        }
        let mut values = Vec::new();
        for v in data.split([',', '\r', '\n']).filter(|v| !v.is_empty()) {
            let bad = || err(codes::NOT_A_NUMBER, format!("QD value `{v}`"));
            if v.contains(' ') || v.contains('\t') {
                return Err(bad());
            }
            let x: f64 = v.parse().map_err(|_| bad())?;
            if !x.is_finite() {
                return Err(bad());
            }
            values.push(checked((x * ONE as f64).round() as i128)?);
        }
        if values.len() as i64 > last - first + 1 {
            return Err(err(
                codes::TOO_MANY_ELEMENTS,
                format!("{} values for {} elements", values.len(), last - first + 1),
            ));
        }
        let a = self.arrays.get_mut(name).expect("checked above");
        for (i, v) in values.into_iter().enumerate() {
            a[first as usize + i] = v;
        }
        Ok(())
    }
}
