//! Session text: RON in, RON out. Loading reads the `version` first, refuses a newer one,
//! migrates an older one, and checks every value (finite numbers, unique sequence numbers),
//! so that a session that loads is one replay can use.

use super::error::SessionError;
use super::migrate::SessionV1;
use super::schema::{Measured, PoseCapture, Session, VERSION};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::collections::HashSet;
use std::path::Path;

pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Deserialize `T`, naming line, column and field path on failure.
pub fn from_ron<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T, SessionError> {
    let spanned = |e: ron::error::SpannedError, field: Option<String>| SessionError::Malformed {
        path: path.to_path_buf(),
        line: e.span.start.line,
        col: e.span.start.col,
        field,
        msg: e.code.to_string(),
    };
    let opts = ron_options();
    let mut de = ron::Deserializer::from_str_with_options(text, &opts).map_err(|e| spanned(e, None))?;
    let value = serde_path_to_error::deserialize::<_, T>(&mut de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        spanned(de.span_error(inner), Some(field))
    });
    let value = value?;
    de.end().map_err(|e| spanned(de.span_error(e), None))?;
    Ok(value)
}

/// Just the version, whatever the rest holds.
#[derive(Deserialize)]
struct VersionProbe {
    version: Option<u32>,
}

/// Parse session text (any supported version) into the current schema.
pub fn parse_session(path: &Path, text: &str) -> Result<Session, SessionError> {
    use crate::file_kind::{FileKind, sniff_at};
    // A file of another kind is named for what it is, with the line that shows it, not
    // answered in RON's words; RON that may be a damaged session goes to the parser, which
    // names line, column and field.
    if let (kind, Some(line)) = sniff_at(path, text)
        && matches!(
            kind,
            FileKind::StageFile | FileKind::ParamsCsv | FileKind::JointsTable | FileKind::Markdown | FileKind::Table
        )
    {
        let (path, what, hint) = (path.to_path_buf(), kind.describe(), kind.instead_of_session(path));
        return Err(SessionError::NotASession { path, line, what, hint });
    }
    let probe: VersionProbe = from_ron(path, text)?;
    let session = match probe.version {
        None => {
            return Err(SessionError::Invalid {
                path: path.to_path_buf(),
                field: "version".into(),
                msg: format!("missing; expected the session schema version (this build writes {VERSION})"),
            });
        }
        Some(v) if v > VERSION => {
            return Err(SessionError::TooNew { path: path.to_path_buf(), found: v, supported: VERSION });
        }
        Some(1) => from_ron::<SessionV1>(path, text)?.migrate(),
        Some(VERSION) => from_ron::<Session>(path, text)?,
        Some(v) => {
            return Err(SessionError::Invalid {
                path: path.to_path_buf(),
                field: "version".into(),
                msg: format!("{v} is not a session schema version; expected 1 to {VERSION}"),
            });
        }
    };
    validate(&session).map_err(|(field, msg)| SessionError::Invalid { path: path.to_path_buf(), field, msg })?;
    Ok(session)
}

/// Read and parse a session file.
pub fn read_session(path: &Path) -> Result<Session, SessionError> {
    let text = crate::files::read_text_as(path, "a session file (RON)")?;
    parse_session(path, &text)
}

/// The file's text for a session: a header comment and pretty RON, one capture per line.
pub fn session_ron(s: &Session) -> String {
    let pretty = ron::ser::PrettyConfig::new().depth_limit(3).struct_names(false).separate_tuple_members(false);
    // Every field type serialises (no maps with non-string keys, no non-finite floats after
    // `validate`), so this cannot fail for a `Session`.
    let body = ron_options().to_string_pretty(s, pretty).expect("a Session always serialises");
    format!("// prrcal calibration session, schema version {VERSION}: see docs/session.md.\n{body}\n")
}

/// A field that is wrong: its path in the file and what is wrong with it.
type Bad = (String, String);

/// Values the schema's types cannot rule out: non-finite numbers, repeated or unnumbered
/// captures. Returns the field path and what is wrong.
pub fn validate(s: &Session) -> Result<(), Bad> {
    if !(s.tracker_sigma_um.is_finite() && s.tracker_sigma_um > 0.0) {
        return Err(("tracker_sigma_um".into(), format!("{}; expected a positive number of um", s.tracker_sigma_um)));
    }
    s.stage.params(Path::new("")).map_err(|e| ("stage".to_string(), e.to_string()))?;
    let c = &s.captures;
    let mut seqs = Seqs { next_seq: c.next_seq, seen: HashSet::new() };
    for (i, a) in c.assist_points.iter().enumerate() {
        let f = format!("captures.assist_points[{i}]");
        seqs.take(&f, a.seq)?;
        if a.round == 0 {
            return Err((format!("{f}.round"), "0; rounds are numbered from 1".into()));
        }
        point(&format!("{f}.point"), &a.point)?;
    }
    for (i, a) in c.assist_joints.iter().enumerate() {
        let f = format!("captures.assist_joints[{i}]");
        seqs.take(&f, a.seq)?;
        for (k, v) in a.q_mm.iter().enumerate() {
            finite(format!("{f}.q_mm[{k}]"), *v)?;
        }
    }
    for (i, a) in c.assist_angles.iter().enumerate() {
        let f = format!("captures.assist_angles[{i}]");
        seqs.take(&f, a.seq)?;
        for (k, (name, v)) in a.values_deg.iter().enumerate() {
            if name.trim().is_empty() {
                return Err((format!("{f}.values_deg[{k}]"), "empty name; expected e.g. alpha_1_deg".into()));
            }
            finite(format!("{f}.values_deg[{k}] ({name})"), *v)?;
        }
    }
    for (name, list) in [("grid", &c.grid), ("validation", &c.validation)] {
        for (i, m) in list.iter().enumerate() {
            let f = format!("captures.{name}[{i}]");
            seqs.take(&f, m.seq)?;
            pose_capture(&f, m)?;
        }
    }
    for (i, w) in c.withdrawn.iter().enumerate() {
        seqs.take(&format!("captures.withdrawn[{i}]"), w.capture.seq())?;
    }
    Ok(())
}

/// The capture numbers seen so far: each is 1 to `next_seq - 1` and used once.
struct Seqs {
    next_seq: u64,
    seen: HashSet<u64>,
}

impl Seqs {
    fn take(&mut self, field: &str, n: u64) -> Result<(), Bad> {
        if n == 0 || n >= self.next_seq {
            return Err((format!("{field}.seq"), format!("{n}; expected 1 to {} (below next_seq)", self.next_seq - 1)));
        }
        if !self.seen.insert(n) {
            return Err((format!("{field}.seq"), format!("{n} is used by another capture")));
        }
        Ok(())
    }
}

fn finite(field: String, v: f64) -> Result<(), Bad> {
    if v.is_finite() { Ok(()) } else { Err((field, format!("{v} is not a finite number"))) }
}

/// A tracker reading: a label and three finite coordinates.
fn point(field: &str, p: &crate::measure::TrackerPoint) -> Result<(), Bad> {
    if p.label.trim().is_empty() {
        return Err((format!("{field}.label"), "empty; expected a point label".into()));
    }
    finite(format!("{field}.x_mm"), p.x_mm)?;
    finite(format!("{field}.y_mm"), p.y_mm)?;
    finite(format!("{field}.z_mm"), p.z_mm)
}

/// A grid or validation move: its target, joints, what was measured and what commanded it,
/// every number finite.
fn pose_capture(field: &str, m: &PoseCapture) -> Result<(), Bad> {
    for (k, v) in [("x_mm", m.target.x_mm), ("y_mm", m.target.y_mm), ("theta_deg", m.target.theta_deg)] {
        finite(format!("{field}.target.{k}"), v)?;
    }
    for (k, v) in m.q_mm.iter().enumerate() {
        finite(format!("{field}.q_mm[{k}]"), *v)?;
    }
    match &m.measured {
        Measured::Pose(p) => {
            for (k, v) in [("x_mm", p.x_mm), ("y_mm", p.y_mm), ("theta_deg", p.theta_deg)] {
                finite(format!("{field}.measured.{k}"), v)?;
            }
        }
        Measured::Points(pts) => {
            for (k, p) in pts.iter().enumerate() {
                point(&format!("{field}.measured[{k}]"), p)?;
            }
        }
        Measured::Pending => {}
    }
    if let Some(c) = &m.commanded_mm {
        for (k, v) in c.iter().enumerate() {
            finite(format!("{field}.commanded_mm[{k}]"), *v)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::params_file::StageFile;
    use crate::measure::TrackerPoint;
    use crate::model::{Joints, Pose, home};
    use crate::schema::Bench;
    use crate::timestamp::Timestamp;

    fn sample() -> Session {
        let t = Timestamp::from_unix_ms(1_797_210_123_456);
        let mut s = Session::new(
            StageFile::paper(),
            Bench::Simulated { scenario: "fig4".into(), seed: 7, stage: None },
            10.0,
            "ann",
            t,
        );
        s.record_assist_point(1, TrackerPoint { label: "W_cso".into(), x_mm: 0.1, y_mm: 1.0 / 3.0, z_mm: -2e-7 }, t);
        s.record_assist_joints(1, Joints([126.22, 126.3, 1e-300]), t);
        let pts = vec![TrackerPoint { label: "P".into(), x_mm: 1.0, y_mm: 2.0, z_mm: 0.0 }];
        s.record_grid(Pose::from_deg(2.5, -5.0, 60.0), Joints([1.0, 2.0, 3.0]), Measured::Points(pts), t.plus_ms(9));
        s.record_validation(home(), Joints([4.0, 5.0, 6.0]), Measured::Pose(home().into()), t.plus_ms(10));
        s.withdraw_last(t.plus_ms(11));
        s.choices.method = Some(crate::identify::Method::Fused);
        s
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let text = session_ron(&s);
        let back = parse_session(Path::new("s.ron"), &text).unwrap();
        assert_eq!(back, s);
        assert_eq!(session_ron(&back), text, "saving a loaded session reproduces the file");
    }

    #[test]
    fn malformed_ron_names_line_and_column() {
        let text = session_ron(&sample()).replacen("operator: \"ann\"", "operator: \"ann\" oops", 1);
        let line = text.lines().position(|l| l.contains("oops")).unwrap() + 1;
        let e = parse_session(Path::new("s.ron"), &text).unwrap_err().to_string();
        assert!(e.contains(&format!("s.ron, line {line}, column")), "{e}");
    }

    #[test]
    fn missing_and_mistyped_fields_are_named() {
        let text = session_ron(&sample());
        let no_sigma: String =
            text.lines().filter(|l| !l.contains("tracker_sigma_um")).map(|l| format!("{l}\n")).collect();
        let e = parse_session(Path::new("s.ron"), &no_sigma).unwrap_err().to_string();
        assert!(e.contains("tracker_sigma_um"), "{e}");
        let bad = text.replacen("round: 1", "round: \"one\"", 1);
        let e = parse_session(Path::new("s.ron"), &bad).unwrap_err().to_string();
        assert!(e.contains("field `captures.assist_points[0].round`") && e.contains("line"), "{e}");
    }

    #[test]
    fn newer_version_is_refused_with_both_versions() {
        let text = session_ron(&sample()).replacen(&format!("version: {VERSION}"), "version: 9", 1);
        let e = parse_session(Path::new("s.ron"), &text).unwrap_err();
        assert!(matches!(e, SessionError::TooNew { found: 9, supported: VERSION, .. }), "{e}");
        assert!(e.to_string().contains(&format!("reads versions up to {VERSION}")), "{e}");
    }

    #[test]
    fn non_finite_and_repeated_numbers_are_refused() {
        let text = session_ron(&sample());
        let e = parse_session(Path::new("s.ron"), &text.replacen("126.3", "NaN", 1)).unwrap_err().to_string();
        assert!(e.contains("captures.assist_joints[0].q_mm[1]") && e.contains("finite"), "{e}");
        let e = parse_session(Path::new("s.ron"), &text.replacen("seq: 2", "seq: 1", 1)).unwrap_err().to_string();
        assert!(e.contains("used by another capture"), "{e}");
    }

    #[test]
    fn unknown_fields_are_errors_not_dropped() {
        let text = session_ron(&sample()).replacen("operator:", "operater: \"x\",\n    operator:", 1);
        let e = parse_session(Path::new("s.ron"), &text).unwrap_err().to_string();
        assert!(e.contains("operater"), "{e}");
    }

    #[test]
    fn version_1_fixture_migrates_without_loss() {
        let text = include_str!("fixtures/v1.ron");
        let s = parse_session(Path::new("v1.ron"), text).unwrap();
        assert_eq!(s.version, VERSION);
        assert_eq!(s.tracker_sigma_um, 10.0);
        assert_eq!(s.created.to_string(), "2026-11-02T09:30:00.000Z");
        assert_eq!(s.captures.assist_points.len(), 16);
        assert_eq!(s.captures.assist_joints.len(), 1);
        assert_eq!(s.captures.grid.len(), 3);
        assert_eq!(s.captures.validation.len(), 1);
        assert_eq!(s.captures.next_seq, 22);
        assert_eq!(s.choices.method, Some(crate::identify::Method::Combined));
        assert!(s.notes.contains("version 1") && s.notes.starts_with("Table 5 points"), "{}", s.notes);
        let g = &s.captures.grid[2];
        assert_eq!((g.seq, g.q_mm[2], g.target.theta_deg), (20, 126.9, 60.0));
        assert!(matches!(g.measured, Measured::Pose(p) if p.x_mm == 2.5021 && p.theta_deg == 60.0011));
        // The migrated session saves and loads as the current version.
        let again = parse_session(Path::new("v2.ron"), &session_ron(&s)).unwrap();
        assert_eq!(again, s);
    }
}
