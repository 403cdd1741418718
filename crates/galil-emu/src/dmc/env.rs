//! What expressions read of the controller: variables, arrays, operands, inputs.

use super::super::expr::Operands;
use super::super::plant::Plant;
use super::{Dmc, err};
use crate::bench::galil::codes::{self, DmcError};

/// What expressions read: the controller at its current time.
pub(super) struct Env<'a, P: Plant> {
    pub(super) dmc: &'a Dmc<P>,
    pub(super) handle: Option<usize>,
}

impl<P: Plant> Operands for Env<'_, P> {
    fn variable(&self, name: &str) -> Option<i64> {
        self.dmc.vars.get(name).copied()
    }

    fn array(&self, name: &str, index: i64) -> Result<i64, DmcError> {
        let a = self.dmc.arrays.get(name).ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {name}")))?;
        if index == -1 {
            return Ok((a.len() as i64) << 16);
        }
        usize::try_from(index)
            .ok()
            .and_then(|i| a.get(i).copied())
            .ok_or_else(|| err(codes::INDEX, format!("{name}[{index}] beyond {}", a.len())))
    }

    fn operand(&self, name: &str) -> Result<i64, DmcError> {
        let d = self.dmc;
        let now = d.now;
        let unknown = || err(codes::UNRECOGNIZED, format!("operand _{name} not emulated"));
        let int = |v: i64| Ok(v << 16);
        if name == "TIME" {
            // TIME entry: servo updates, about one per ms at TM 1000.
            return int(now as i64);
        }
        let b = name.as_bytes();
        let axis = if b.len() == 3 && (b'A'..=b'H').contains(&b[2]) { Some((b[2] - b'A') as usize) } else { None };
        if let Some(k) = axis {
            let a = d.axes.get(k).ok_or_else(|| err(codes::ONLY_ABCD, format!("axis {}", b[2] as char)))?;
            return match &name[..2] {
                "TP" => int(a.tp_at(now)),
                "TE" => int(a.te_at(now)),
                "TS" => int(a.status(now)),
                "SC" => int(a.stop_code as i64),
                "RP" => int(a.rp_at(now).round() as i64),
                // BG entry: "_BGm contains a '0' if motion complete on the specified axis
                // ... otherwise contains a '1'".
                "BG" => int(a.profiling() as i64),
                // MO entry: "_MOm contains 1.000 if the axis is in the motor off state".
                "MO" => int(a.motor_off as i64),
                // "_LFm = 0 when the limit switch state will not allow motion in the
                // positive direction."
                "LF" => int(!a.forward_limit as i64),
                "LR" => int(!a.reverse_limit as i64),
                "ER" => int(a.params.er),
                "PA" => int(a.target),
                "SP" => int(a.params.sp as i64),
                "AC" => int(a.params.ac as i64),
                "DC" => int(a.params.dc as i64),
                "TW" => int(a.params.tw_ms),
                "OE" => int(a.params.oe as i64),
                _ => Err(unknown()),
            };
        }
        match name {
            "TC" => int(d.tc as i64),
            // _ED entry: "_ED0 contains the line number of the last line to have an error";
            // "_ED1 returns -1 if no error has occurred".
            "ED" | "ED0" => int(d.ed_line),
            "ED1" => int(if d.last_error.is_some() { 0 } else { -1 }),
            // XQ entry: "_XQn contains the current line number of execution for thread n, and
            // -1 if thread t is not running."
            "XQ" | "XQ0" => int(d.thread.as_ref().map_or(-1, |t| t.pc.line as i64)),
            // HX entry: "0 Thread not running 1 Thread is running 2 Thread has stopped at
            // trippoint".
            "HX" | "HX0" => int(match &d.thread {
                None => 0,
                Some(t) if t.wait.is_some() => 2,
                Some(_) => 1,
            }),
            "NO" => int(d.thread.is_some() as i64),
            // CF entry: "_CF contains the decimal value of the ASCII letter".
            "CF" => int(d.cf.letter() as i64),
            "CW" => int(d.cw as i64),
            "WH" => int(self.handle.map_or(-1, |h| h as i64)),
            "BV" => int(d.axes.len() as i64),
            "DM" => int((d.cfg.array_elements - d.arrays.values().map(Vec::len).sum::<usize>()) as i64),
            "DA" => int((d.cfg.arrays - d.arrays.len()) as i64),
            "UL" => int((d.cfg.variables - d.vars.len()) as i64),
            "DL" => int((d.cfg.limits.labels - d.program.label_count()) as i64),
            "TB" => int(d.tb()),
            "TI" | "TI0" => int(d.ti()),
            _ => Err(unknown()),
        }
    }

    fn io(&self, function: &str, n: i64) -> Result<i64, DmcError> {
        if function == "IN" {
            let i = self.dmc.input_index(n)?;
            Ok((self.dmc.inputs[i] as i64) << 16)
        } else {
            let i = self.dmc.output_index(n)?;
            Ok((self.dmc.outputs[i] as i64) << 16)
        }
    }
}
