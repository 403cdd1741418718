//! The joint-command table a controller can run: one row per target, in visiting order,
//! `target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm` at full precision.

use crate::files::exact;
use crate::measure::grid_csv::deg_exact;
use crate::measure::grid_plan::PlannedMove;

/// Header of the joint-command table.
pub const JOINTS_TABLE_HEADER: &str = "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm";

/// CSV text of the accepted moves of a plan.
pub fn joints_table_csv(moves: &[PlannedMove]) -> String {
    let mut s = format!("{JOINTS_TABLE_HEADER}\n");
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
        let text = joints_table_csv(&r.accepted);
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
}
