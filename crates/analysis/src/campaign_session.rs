//! A simulated campaign recorded as a session file (`prrcal simulate --session`, the tests):
//! here, above both the simulator and the session format, so that neither knows the other.

use crate::export::params_file::StageFile;
use crate::session::record::{record_assist, record_poses};
use crate::session::schema::{Bench, Measured, Session};
use crate::session::timestamp::Timestamp;
use crate::sim::Campaign;

/// A session of a simulated campaign: the assistant readings, the grid moves with the raw
/// platform points the tracker gave (tracker frame), and the validation moves as measured
/// poses. `clock` stamps each capture.
pub fn from_campaign(
    c: &Campaign,
    operator: &str,
    created: Timestamp,
    mut clock: impl FnMut() -> Option<Timestamp>,
) -> Session {
    let knobs = c.config.stage;
    let bench = Bench::Simulated {
        scenario: c.config.scenario.name().to_string(),
        seed: c.config.seed,
        stage: (!knobs.is_ideal()).then_some(knobs),
    };
    let mut s = Session::new(StageFile::paper(), bench, c.config.tracker_sd_um, operator, created);
    record_assist(&mut s, &c.assistant_points, &[c.assistant_joints], &mut clock);
    for (o, pts) in c.grid.iter().zip(&c.grid_points) {
        s.record_grid(o.target, o.q, Measured::Points(pts.clone()), clock());
    }
    record_poses(&mut s, &c.validation, true, &mut clock);
    for r in &c.iso {
        let (pose, cycle) = (r.stop.pose as u32 + 1, r.stop.cycle as u32 + 1);
        s.record_iso(pose, cycle, r.stop.approach, r.obs.target, r.obs.q, Measured::Points(r.points.clone()), clock());
    }
    let iso = c.config.iso9283.map_or(String::new(), |p| format!(", an ISO 9283 test {}", p.label()));
    s.notes = format!(
        "Simulated campaign: scenario {}, seed {}, {} assistant rounds, {} grid and {} validation moves{iso}.",
        c.config.scenario.name(),
        c.config.seed,
        c.config.rounds,
        c.grid.len(),
        c.validation.len()
    );
    s
}
