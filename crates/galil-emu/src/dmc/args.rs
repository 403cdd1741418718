//! A command's operands: axis masks, integers, input and output numbers.

use super::super::expr::eval;
use super::super::plant::Plant;
use super::env::Env;
use super::{Dmc, err};
use crate::bench::galil::codes::{self, DmcError};

impl<P: Plant> Dmc<P> {
    /// Axes named in `args` (`ABC`, `A`, blank = every axis) as a bit mask.
    pub(super) fn mask(&self, args: &str) -> Result<u8, DmcError> {
        let letters: String = args.chars().filter(|c| !c.is_whitespace()).collect();
        if letters.is_empty() {
            return Ok(((1u16 << self.axes.len()) - 1) as u8);
        }
        let mut m = 0u8;
        for c in letters.bytes() {
            if !(b'A'..=b'H').contains(&c) {
                return Err(err(codes::OPERAND, format!("`{args}`: expected axis letters")));
            }
            let k = (c - b'A') as usize;
            if k >= self.axes.len() {
                return Err(err(codes::ONLY_ABCD, format!("axis {}", c as char)));
            }
            m |= 1 << k;
        }
        Ok(m)
    }

    pub(super) fn in_mask(&self, mask: u8) -> impl Iterator<Item = usize> + '_ {
        (0..self.axes.len()).filter(move |k| mask & (1 << k) != 0)
    }

    pub(super) fn int_arg(&self, s: &str) -> Result<i64, DmcError> {
        let v = eval(s, &Env { dmc: self, handle: None })?;
        Ok(v >> 16)
    }

    /// Inputs of a controller with this many axes: 1-8 (9-16 on 5-8 axes) and the auxiliary
    /// encoder inputs from 81, two per axis (AI and TI entries).
    pub(super) fn input_index(&self, n: i64) -> Result<usize, DmcError> {
        let general = if self.axes.len() > 4 { 16 } else { 8 };
        let aux = 80 + 2 * self.axes.len() as i64;
        if (1..=general).contains(&n) || (81..=aux).contains(&n) {
            Ok(n as usize)
        } else {
            Err(err(codes::OUT_OF_RANGE, format!("input {n}: 1-{general} or 81-{aux} on this controller")))
        }
    }

    /// Outputs: SB/CB "Max value is 8 for 1-4 axis controllers", else 16.
    pub(super) fn output_index(&self, n: i64) -> Result<usize, DmcError> {
        let max = if self.axes.len() > 4 { 16 } else { 8 };
        if (1..=max).contains(&n) {
            Ok(n as usize)
        } else {
            Err(err(codes::OUT_OF_RANGE, format!("output {n}: 1-{max}")))
        }
    }
}
