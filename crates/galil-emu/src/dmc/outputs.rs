//! Digital outputs: SB, CB, OB.

use super::super::expr::{eval, split_top};
use super::super::plant::Plant;
use super::env::Env;
use super::{Ctx, Dmc, Done};
use crate::bench::galil::codes::DmcError;

impl<P: Plant> Dmc<P> {
    pub(super) fn set_clear_bit(&mut self, cmd: &str, args: &str, _ctx: Ctx) -> Result<Done, DmcError> {
        let n = self.int_arg(args)?;
        let n = self.output_index(n)?;
        self.outputs[n] = cmd == "SB";
        self.stats.outputs_set += 1;
        Ok(Done::ok())
    }

    pub(super) fn output_bit(&mut self, _cmd: &str, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let f = split_top(args, ',');
        let n = self.int_arg(&f[0])?;
        let n = self.output_index(n)?;
        let v = eval(f.get(1).map_or("", |s| s.as_str()), &Env { dmc: self, handle: ctx.handle() })?;
        self.outputs[n] = v != 0;
        self.stats.outputs_set += 1;
        Ok(Done::ok())
    }
}
