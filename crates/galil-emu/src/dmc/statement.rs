//! One statement: the forms before a command (comments, labels, SIMIN, assignments, ELSE and
//! ENDIF), then the table from a command's two letters to its handler.

use super::super::expr::{Operands, default_format, eval, integer_report, split_top};
use super::super::plant::Plant;
use super::super::program::is_word;
use super::env::Env;
use super::{AXIS_PARAMS, Ctx, Dmc, Done, PROGRAM_ONLY, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    /// One statement, from the host or thread 0.
    pub(super) fn exec(&mut self, stmt: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let s = stmt.trim();
        if s.is_empty() {
            // An empty line executed (gclib's preprocessor comments blank lines out; TC 10 is
            // "Empty program line or undefined label").
            return Err(err(codes::UNDEFINED_LABEL, "empty program line"));
        }
        if s.starts_with('#') && ctx == Ctx::Program {
            return Ok(Done::ok());
        }
        if s.starts_with('\'') || is_word(s, "NO") {
            return Ok(Done::ok());
        }
        if is_word(s, "REM") {
            // REM entry: "The REM statement is NOT a controller command. Rather, it is
            // recognized by Galil PC software, which strips away the REM lines before
            // downloading".
            return Err(err(
                codes::UNRECOGNIZED,
                "REM is not a controller command (Galil's software strips REM lines)",
            ));
        }
        if let Some(rest) = s.strip_prefix("SIMIN") {
            return self.simin(rest, ctx);
        }
        // Assignments: `name=expr`, `name[i]=expr`, `PAA=expr`.
        let ident: String = s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        let after = &s[ident.len()..];
        if !ident.is_empty() && (after.trim_start().starts_with('=') || after.starts_with('[')) {
            return self.assign(&ident, after, ctx);
        }
        for kw in ["ENDIF", "ELSE"] {
            if s == kw {
                if ctx != Ctx::Program {
                    return Err(err(codes::ONLY_IN_PROGRAM, format!("{kw} from the host")));
                }
                return if kw == "ELSE" { self.skip_to_endif(true) } else { Ok(Done::ok()) };
            }
        }
        let b = s.as_bytes();
        if b.len() < 2 || !b[0].is_ascii_uppercase() || !b[1].is_ascii_uppercase() {
            return Err(err(codes::UNRECOGNIZED, format!("`{s}`")));
        }
        let (cmd, args) = (&s[..2], s[2..].trim());
        if PROGRAM_ONLY.contains(&cmd) && matches!(ctx, Ctx::Host(_)) {
            return Err(err(codes::ONLY_IN_PROGRAM, format!("{cmd} is a program command; from the host poll _BG/TS")));
        }
        match handler::<P>(cmd) {
            Some(h) => h(self, cmd, args, ctx),
            None => Err(err(codes::UNRECOGNIZED, format!("`{s}` is not an emulated command"))),
        }
    }

    /// Not a Galil command: the simulation's own input line for tests and a simulated
    /// tracker (SIMIN n,level).
    fn simin(&mut self, rest: &str, ctx: Ctx) -> Result<Done, DmcError> {
        if ctx == Ctx::Program {
            return Err(err(codes::UNRECOGNIZED, "SIMIN is the simulator's host command"));
        }
        let v = split_top(rest, ',');
        let env = Env { dmc: self, handle: None };
        let n = eval(v.first().map_or("", |s| s.as_str()), &env)? >> 16;
        let level = eval(v.get(1).map_or("", |s| s.as_str()), &env)? != 0;
        let n = self.input_index(n)?;
        self.inputs[n] = level;
        Ok(Done::ok())
    }

    pub(super) fn assign(&mut self, ident: &str, after: &str, ctx: Ctx) -> Result<Done, DmcError> {
        // `PAA=`, `SPB=?`: a per-axis setting.
        if ident.len() == 3 && AXIS_PARAMS.contains(&&ident[..2]) && (b'A'..=b'H').contains(&ident.as_bytes()[2]) {
            let k = (ident.as_bytes()[2] - b'A') as usize;
            if k >= self.axes.len() {
                return Err(err(codes::ONLY_ABCD, format!("axis {}", &ident[2..])));
            }
            let rhs = after.trim_start().strip_prefix('=').unwrap_or("").trim();
            if rhs == "?" {
                return Ok(Done::data(integer_report(&[self.axis_param(&ident[..2], k)])));
            }
            let v = eval(rhs, &Env { dmc: self, handle: ctx.handle() })?;
            self.set_axis_param(&ident[..2], k, v)?;
            return Ok(Done::ok());
        }
        if !ident.as_bytes()[0].is_ascii_alphabetic() || ident.len() > 8 || ident.contains('_') {
            return Err(err(codes::VARIABLE, format!("`{ident}`: a name is 1-8 letters and digits, a letter first")));
        }
        let (index, rhs) = if let Some(rest) = after.strip_prefix('[') {
            let close = rest.find(']').ok_or_else(|| err(codes::MISSING_BRACKET, "missing ]"))?;
            (Some(rest[..close].to_string()), rest[close + 1..].trim_start().strip_prefix('=').unwrap_or("").trim())
        } else {
            (None, after.trim_start().strip_prefix('=').unwrap_or("").trim())
        };
        let env = Env { dmc: self, handle: ctx.handle() };
        match index {
            Some(i) => {
                let i = eval(&i, &env)? >> 16;
                let len = self
                    .arrays
                    .get(ident)
                    .map(Vec::len)
                    .ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {ident}")))?;
                if rhs == "?" {
                    return Ok(Done::data(default_format(env.array(ident, i)?)));
                }
                let v = eval(rhs, &env)?;
                if i < 0 || i as usize >= len {
                    return Err(err(codes::INDEX, format!("{ident}[{i}]: the array has {len} elements")));
                }
                self.arrays.get_mut(ident).expect("checked above")[i as usize] = v;
                Ok(Done::ok())
            }
            None => {
                if rhs == "?" {
                    let v = env
                        .variable(ident)
                        .ok_or_else(|| err(codes::UNRECOGNIZED, format!("variable {ident} not defined")))?;
                    return Ok(Done::data(default_format(v)));
                }
                let v = eval(rhs, &env)?;
                if !self.vars.contains_key(ident) && self.vars.len() >= self.cfg.variables {
                    return Err(err(codes::TOO_MANY_NAMES, format!("more than {} variables", self.cfg.variables)));
                }
                self.vars.insert(ident.to_string(), v);
                Ok(Done::ok())
            }
        }
    }
}

/// A command's handler: the controller, the command's two letters (several commands share a
/// handler), its arguments, who executes it.
type Handler<P> = fn(&mut Dmc<P>, &str, &str, Ctx) -> Result<Done, DmcError>;

/// The emulated commands, by their two letters.
fn handler<P: Plant>(cmd: &str) -> Option<Handler<P>> {
    let h: Handler<P> = match cmd {
        // motion
        "TP" | "TE" | "TS" | "SC" | "RP" => Dmc::axis_report,
        "SH" => Dmc::servo_here,
        "MO" => Dmc::motor_off,
        "BG" => Dmc::begin,
        "ST" => Dmc::stop_motion,
        "AB" => Dmc::abort,
        "PA" | "PR" | "SP" | "AC" | "DC" | "TW" | "ER" | "OE" | "DP" => Dmc::axis_params,
        // messages and communication
        "MG" => Dmc::message,
        "TC" => Dmc::tell_code,
        "TB" => Dmc::tell_status,
        "TI" => Dmc::tell_inputs,
        "WH" => Dmc::which_handle,
        "TH" => Dmc::tell_handles,
        "CF" => Dmc::configure_port,
        "CW" => Dmc::data_adjustment,
        "EO" => Dmc::echo,
        // program and memory
        "XQ" => Dmc::xq,
        "HX" => Dmc::halt_thread,
        "DM" => Dmc::dm,
        "DA" => Dmc::da,
        "LA" => Dmc::list_arrays,
        "LV" => Dmc::list_variables,
        "LS" => Dmc::list_program,
        "DL" | "QD" => Dmc::download_in_program,
        // outputs
        "SB" | "CB" => Dmc::set_clear_bit,
        "OB" => Dmc::output_bit,
        // trippoints and flow
        "WT" => Dmc::wait_time,
        "AM" => Dmc::after_move,
        "MC" => Dmc::motion_complete,
        "AI" => Dmc::after_input,
        "JP" | "JS" => Dmc::jump,
        "EN" => Dmc::end,
        "RE" => Dmc::return_from_sub,
        "ZS" => Dmc::zero_stack,
        "IF" => Dmc::if_,
        _ => return None,
    };
    Some(h)
}
