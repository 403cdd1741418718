//! The joint-command table a controller can run: one row per target, in visiting order,
//! `target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm` at full precision, headed by
//! `#` comment lines that say what it is (every reader of the table skips them).

use crate::files::exact;
use crate::measure::grid_csv::deg_exact;
use crate::measure::grid_plan::PlannedMove;

/// Header of the joint-command table.
pub const JOINTS_TABLE_HEADER: &str = "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm";

/// What a joint-command table says of itself: which parameter set its joints come from, for
/// which session and bench, when, and in which units. A nominal and a calibrated table of one
/// plan have the same columns; these lines tell them apart.
#[derive(Debug, Clone, PartialEq)]
pub struct JointsAbout {
    /// The parameter set the joints were computed with (inverse kinematics), in words.
    pub parameter_set: String,
    /// The session file it belongs to, if any.
    pub session: Option<String>,
    /// The bench of that session (a simulated stage names its scenario and seed).
    pub bench: Option<String>,
    /// When it was written (ISO 8601).
    pub date: String,
    /// The prrcal version that wrote it.
    pub version: String,
}

impl JointsAbout {
    /// The comment lines (`# ...`).
    pub fn lines(&self) -> String {
        let mut s =
            String::from("# prrcal joint-command table: the joints to command at each target, in visiting order\n");
        s += &format!("# parameter set: {}\n", self.parameter_set);
        for (k, v) in [("session", &self.session), ("bench", &self.bench)] {
            if let Some(v) = v {
                s += &format!("# {k}: {v}\n");
            }
        }
        s += &format!("# date: {}\n", self.date);
        s += "# units: target_x_mm, target_y_mm and q1_mm, q2_mm, q3_mm in mm (joint readings); target_theta_deg in degrees\n";
        s += &format!("# prrcal version: {}\n", self.version);
        s
    }
}

/// CSV text of the accepted moves of a plan, saying what it is when `about` is given.
pub fn joints_table_csv(moves: &[PlannedMove], about: Option<&JointsAbout>) -> String {
    let mut s = about.map_or(String::new(), JointsAbout::lines) + &format!("{JOINTS_TABLE_HEADER}\n");
    for m in moves {
        let t = &m.target;
        s += &format!(
            "{},{},{},{},{},{}\n",
            exact(t.x),
            exact(t.y),
            deg_exact(t.theta),
            exact(m.q.0[0]),
            exact(m.q.0[1]),
            exact(m.q.0[2])
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::CsvTable;
    use crate::measure::grid_plan::GridPlan;
    use crate::model::{Params, Pose, inverse};
    use std::path::Path;

    #[test]
    fn table_reads_back_to_the_same_commands() {
        let r = GridPlan::paper().commands(&Params::nominal());
        let text = joints_table_csv(&r.accepted, None);
        let cols: Vec<&str> = JOINTS_TABLE_HEADER.split(',').collect();
        let t = CsvTable::parse(Path::new("j.csv"), &text, &cols).unwrap();
        assert_eq!(t.len(), 49);
        for (row, m) in t.rows().zip(&r.accepted) {
            let pose = Pose::from_deg(
                row.number("target_x_mm").unwrap(),
                row.number("target_y_mm").unwrap(),
                row.number("target_theta_deg").unwrap(),
            );
            assert_eq!(pose, m.target);
            let q = inverse(&Params::nominal(), &pose).unwrap();
            for k in 0..3 {
                assert_eq!(row.number(cols[3 + k]).unwrap(), m.q.0[k]);
                assert_eq!(q.0[k], m.q.0[k]);
            }
        }
    }

    #[test]
    fn a_table_saying_what_it_is_reads_back_as_the_plan() {
        let r = GridPlan::paper().commands(&Params::nominal());
        let about = JointsAbout {
            parameter_set: "calibrated (fused identification)".into(),
            session: Some("bench/s.ron".into()),
            bench: Some("simulated stage, scenario fig3, seed 1".into()),
            date: "2026-12-17T18:00:00Z".into(),
            version: "9.9.9".into(),
        };
        let text = joints_table_csv(&r.accepted, Some(&about));
        for needle in [
            "# parameter set: calibrated (fused identification)",
            "# session: bench/s.ron",
            "# bench: simulated stage, scenario fig3, seed 1",
            "# date: 2026-12-17T18:00:00Z",
            "# units: target_x_mm",
        ] {
            assert!(text.lines().any(|l| l.starts_with(needle)), "{needle} missing:\n{text}");
        }
        // The plan reader `import --grid-plan` uses skips the lines: the same 49 commands.
        let back = crate::measure::grid_csv::points::parse_plan(Path::new("j.csv"), &text).unwrap();
        let plain =
            crate::measure::grid_csv::points::parse_plan(Path::new("j.csv"), &joints_table_csv(&r.accepted, None))
                .unwrap();
        assert_eq!(back, plain);
        assert_eq!(back.len(), 49);
    }
}
