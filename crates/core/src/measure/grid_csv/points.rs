//! Grid captures as the bench records them: the tracker's readings of P, C1, C2, C3 at every
//! move (tracker frame, any tracker dialect), numbered by move, and the plan the moves were
//! commanded from (`prrcal plan`'s joint-command table, or a grid file: its target and joint
//! columns). The measured poses are fitted later, in the world frame of the W points, to the
//! as-built platform template (the session's replay, as for the simulated bench).

use crate::files::{CsvTable, FileError};
use crate::measure::TrackerPoint;
use crate::measure::labels::PLATFORM_LABELS;
use crate::measure::tracker_csv::names::{numbered, trailing_number};
use crate::measure::tracker_csv::{Detected, RawRow, parse_rows};
use crate::model::{Joints, Pose};
use std::path::Path;

/// How the readings are numbered by move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Numbering {
    /// A `move` (or `pose`, `index`) column.
    Column,
    /// The trailing number of the group: SpatialAnalyzer's Group `T017`, or `Grid::T017::P`.
    Group,
    /// Numbered names: `P_17`, `C1_17`.
    Name,
}

impl Numbering {
    fn describe(self) -> &'static str {
        match self {
            Numbering::Column => "by the move column",
            Numbering::Group => "by the group (its trailing number)",
            Numbering::Name => "by the names' numbers (P_n, C1_n, ...)",
        }
    }
}

/// The platform readings of one move.
#[derive(Debug, Clone, PartialEq)]
pub struct MovePoints {
    /// 1-based, the plan's row order (the order `prrcal plan` visits the targets).
    pub number: u32,
    /// P, C1, C2, C3 readings (mm, tracker frame); a label read twice is averaged by the fit.
    pub points: Vec<TrackerPoint>,
    /// The file line of the move's first reading.
    pub line: usize,
}

/// A read grid points file.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoints {
    pub detected: Detected,
    pub numbering: Numbering,
    /// Moves by number, ascending.
    pub moves: Vec<MovePoints>,
    /// Readings not of P, C1..C3, each naming its lines (kept out).
    pub warnings: Vec<String>,
}

impl GridPoints {
    /// What was read, in one line.
    pub fn summary(&self) -> String {
        format!("{}; {} move(s) numbered {}", self.detected, self.moves.len(), self.numbering.describe())
    }
}

fn expected_numbering() -> &'static str {
    "expected each reading numbered by move: a `move` column, a group per move (SpatialAnalyzer Group `T001`, \
     `T002`, ... or names `Grid::T001::P`), or numbered names `P_1`, `C1_1`, ..."
}

/// The move number and platform label of a row under a numbering, if it has them.
fn number_of(r: &RawRow, by: Numbering) -> Option<(u32, String)> {
    match by {
        Numbering::Column => r.move_no.map(|n| (n, r.label.clone())),
        Numbering::Group => r.group.as_deref().and_then(trailing_number).map(|n| (n, r.label.clone())),
        Numbering::Name => numbered(&r.label).map(|(b, n)| (n, b.to_string())),
    }
}

/// Parse a grid points file (any tracker dialect).
pub fn parse_grid_points(path: &Path, text: &str) -> Result<GridPoints, FileError> {
    let (rows, detected) = parse_rows(path, text)?;
    // The first numbering every row has.
    let numbering = [Numbering::Column, Numbering::Group, Numbering::Name]
        .into_iter()
        .find(|&by| rows.iter().all(|r| number_of(r, by).is_some_and(|(n, _)| n >= 1)))
        .ok_or_else(|| {
            let r = rows
                .iter()
                .find(|r| number_of(r, Numbering::Group).is_none() && number_of(r, Numbering::Name).is_none());
            let (line, label) = r.map_or((None, String::new()), |r| (Some(r.line), r.written.clone()));
            FileError::bad(path, line, Some("label"), format!("`{label}` has no move number; {}", expected_numbering()))
        })?;
    let mut moves: Vec<MovePoints> = Vec::new();
    let mut other: Vec<(String, Vec<usize>)> = Vec::new();
    for r in &rows {
        let Some((number, label)) = number_of(r, numbering) else { continue };
        if !PLATFORM_LABELS.contains(&label.as_str()) {
            match other.iter_mut().find(|(l, _)| *l == r.written) {
                Some((_, v)) => v.push(r.line),
                None => other.push((r.written.clone(), vec![r.line])),
            }
            continue;
        }
        let p = TrackerPoint { label, x_mm: r.xyz[0], y_mm: r.xyz[1], z_mm: r.xyz[2] };
        match moves.iter_mut().find(|m| m.number == number) {
            Some(m) => m.points.push(p),
            None => moves.push(MovePoints { number, points: vec![p], line: r.line }),
        }
    }
    moves.sort_by_key(|m| m.number);
    let warnings = other
        .into_iter()
        .map(|(l, lines)| {
            let lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            format!(
                "{}: `{l}` (line {}) is not a platform point (P, C1, C2, C3); not used",
                path.display(),
                lines.join(", ")
            )
        })
        .collect();
    if moves.is_empty() {
        return Err(FileError::bad(
            path,
            None,
            Some("label"),
            "no reading of P, C1, C2 or C3; nothing to fit a pose to",
        ));
    }
    Ok(GridPoints { detected, numbering, moves, warnings })
}

/// Read a grid points file.
pub fn read_grid_points(path: &Path) -> Result<GridPoints, FileError> {
    parse_grid_points(path, &crate::files::read_text(path)?)
}

/// The columns of a plan the moves were commanded from (`prrcal plan -o`; a grid file has them too).
pub const PLAN_COLUMNS: [&str; 6] = ["target_x_mm", "target_y_mm", "target_theta_deg", "q1_mm", "q2_mm", "q3_mm"];

/// One row of a plan: its line in the file, the target, the joints commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRow {
    pub line: usize,
    pub target: Pose,
    pub q: Joints,
}

/// Parse a plan: target and joints commanded per row, row k = move k.
pub fn parse_plan(path: &Path, text: &str) -> Result<Vec<(Pose, Joints)>, FileError> {
    Ok(parse_plan_rows(path, text)?.into_iter().map(|r| (r.target, r.q)).collect())
}

/// [`parse_plan`] with each row's line.
pub fn parse_plan_rows(path: &Path, text: &str) -> Result<Vec<PlanRow>, FileError> {
    let t = CsvTable::parse(path, text, &PLAN_COLUMNS)?;
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for row in t.rows() {
        let v: Vec<Result<f64, FileError>> = PLAN_COLUMNS.iter().map(|c| row.number(c)).collect();
        if v.iter().all(Result::is_ok) {
            let v: Vec<f64> = v.into_iter().flatten().collect();
            out.push(PlanRow {
                line: row.line,
                target: Pose::from_deg(v[0], v[1], v[2]),
                q: Joints([v[3], v[4], v[5]]),
            });
        } else {
            errors.extend(v.into_iter().filter_map(Result::err));
        }
    }
    FileError::all(errors)?;
    if out.is_empty() {
        // The line where the first target was expected: after the header and anything else.
        let line = text.lines().count() + 1;
        return Err(FileError::bad(path, Some(line), None, "no targets; expected one row per move after the header"));
    }
    Ok(out)
}

/// Read a plan file.
pub fn read_plan(path: &Path) -> Result<Vec<(Pose, Joints)>, FileError> {
    parse_plan(path, &crate::files::read_text(path)?)
}

/// [`read_plan`] with each row's line.
pub fn read_plan_rows(path: &Path) -> Result<Vec<PlanRow>, FileError> {
    parse_plan_rows(path, &crate::files::read_text(path)?)
}

/// Every row of a plan checked before anything is sent: its numbers finite, its target
/// inside the reach of the stage `nominal`, its joints within the sliders' travel for the
/// target ([`crate::model::workspace::Checker::check_command`]). Every faulty row is named
/// with its line and field.
pub fn check_plan(path: &Path, rows: &[PlanRow], nominal: &crate::model::Params) -> Result<(), FileError> {
    let checker = crate::model::workspace::Checker::new(nominal);
    let errors: Vec<FileError> = rows
        .iter()
        .enumerate()
        .filter_map(|(k, r)| {
            checker
                .check_command(&r.target, &r.q)
                .err()
                .map(|f| FileError::bad(path, Some(r.line), Some(f.field), format!("row {}: {}", k + 1, f.why)))
        })
        .collect();
    FileError::all(errors)
}

/// A grid capture of raw platform points: the target, the joints, the readings.
#[derive(Debug, Clone, PartialEq)]
pub struct PointsCapture {
    pub number: u32,
    pub target: Pose,
    pub q: Joints,
    pub points: Vec<TrackerPoint>,
}

/// The moves joined with their plan rows. A move numbered beyond the plan is an error naming
/// its line; targets of the plan with no readings are listed in the returned notes.
pub fn join_plan(
    g: &GridPoints,
    points_path: &Path,
    plan: &[(Pose, Joints)],
    plan_path: &Path,
) -> Result<(Vec<PointsCapture>, Vec<String>), FileError> {
    let mut out = Vec::with_capacity(g.moves.len());
    for m in &g.moves {
        let Some((target, q)) = plan.get(m.number as usize - 1) else {
            return Err(FileError::bad(
                points_path,
                Some(m.line),
                None,
                format!(
                    "move {} is beyond the plan {} ({} targets); expected the plan the moves were commanded from",
                    m.number,
                    plan_path.display(),
                    plan.len()
                ),
            ));
        };
        out.push(PointsCapture { number: m.number, target: *target, q: *q, points: m.points.clone() });
    }
    let missing: Vec<String> =
        (1..=plan.len() as u32).filter(|n| !g.moves.iter().any(|m| m.number == *n)).map(|n| n.to_string()).collect();
    let notes = if missing.is_empty() {
        vec![]
    } else {
        vec![format!(
            "{}: {} of the plan's {} targets have no readings (targets {})",
            points_path.display(),
            missing.len(),
            plan.len(),
            missing.join(", ")
        )]
    };
    Ok((out, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_by_column_or_name_and_what_is_refused() {
        let by_col = "move;label;x;y\n1;P;0;0\n1;C1;1,5;0\n2;P;1;1\n";
        let g = parse_grid_points(Path::new("g.csv"), by_col).unwrap();
        assert_eq!((g.numbering, g.moves.len(), g.moves[0].points[1].x_mm), (Numbering::Column, 2, 1.5));
        let by_name = "name,x_in,y_in\nP_2,1,0\nC1_2,0,1\nP_1,0,0\nW_cso,0,0\n";
        let g = parse_grid_points(Path::new("g.csv"), by_name);
        // W_cso has no number: refused, naming its line.
        let e = g.unwrap_err().to_string();
        assert!(e.contains("g.csv, line 5, field `label`: `W_cso` has no move number"), "{e}");
        let g = parse_grid_points(Path::new("g.csv"), &by_name.replace("W_cso,0,0\n", "W_cso_1,0,0\n")).unwrap();
        assert_eq!(g.numbering, Numbering::Name);
        assert_eq!(g.moves.iter().map(|m| m.number).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(g.moves[1].points[0].x_mm, 25.4);
        assert!(g.warnings[0].contains("`W_cso_1` (line 5) is not a platform point"), "{:?}", g.warnings);
        let plan = parse_plan(
            Path::new("j.csv"),
            "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm\n0,0,60,1,2,3\n",
        )
        .unwrap();
        let e = join_plan(&g, Path::new("g.csv"), &plan, Path::new("j.csv")).unwrap_err().to_string();
        assert!(e.contains("g.csv, line 2: move 2 is beyond the plan j.csv (1 targets)"), "{e}");
        let plan3 = [plan[0], plan[0], plan[0]];
        let (_, notes) = join_plan(&g, Path::new("g.csv"), &plan3, Path::new("j.csv")).unwrap();
        assert!(notes[0].contains("1 of the plan's 3 targets have no readings (targets 3)"), "{notes:?}");
        let e = parse_plan(Path::new("j.csv"), "target_x_mm,target_y_mm\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("j.csv, line 1") && e.contains("missing column(s) target_theta_deg"), "{e}");
    }
}
