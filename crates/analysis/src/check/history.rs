//! The stage's history: every calibration (session) and check of one stage in a folder, in
//! time order, with the parameters' changes between consecutive calibrations in units of
//! their combined uncertainty (as `prrcal diff` for two), the drift rate of each parameter
//! over the calibrations and of the shift over the checks (a weighted straight line, with its
//! uncertainty, where three or more points exist), and when the next check is due: when the
//! shift's trend would reach the band's outer edge.

use super::schema::{CheckFile, Verdict, is_check_text, parse_check};
use crate::diff::{ParamDiff, compare};
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, param_label};
use crate::provenance::bench_words;
use crate::session::schema::{ParamTable, Session};
use crate::session::timestamp::Timestamp;
use std::path::{Path, PathBuf};

/// One calibration of the stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub path: PathBuf,
    pub at: Timestamp,
    pub bench: String,
    pub method: String,
    /// The measured after (RMS |dp| um, RMS dtheta arcsec), when validated with its set.
    pub after: Option<(f64, f64)>,
    /// The chosen parameters and their standard uncertainty (internal units; non-finite:
    /// not determined).
    pub params: Option<(Params, ParamVector)>,
}

/// One check of the stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub path: PathBuf,
    pub file: CheckFile,
}

impl Check {
    pub fn at(&self) -> Timestamp {
        self.file.created
    }
}

impl Calibration {
    /// Its measured after in words.
    pub fn after_words(&self) -> String {
        self.after.map_or("no measured after".to_string(), |(p, t)| format!("measured after {p:.1} um, {t:.1} arcsec"))
    }

    /// Its file's name.
    pub fn file_name(&self) -> String {
        file_name(&self.path)
    }
}

/// A file's name, without its folder.
pub fn file_name(p: &std::path::Path) -> String {
    p.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned())
}

/// One entry of a stage's history, in time order ([`History::events`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event<'a> {
    Calibration(&'a Calibration),
    Check(&'a Check),
}

impl History {
    /// Every calibration and check, oldest first (a calibration before a check made at the
    /// same millisecond).
    pub fn events(&self) -> Vec<Event<'_>> {
        let mut v: Vec<(i64, Event<'_>)> =
            self.calibrations.iter().map(|c| (c.at.unix_ms, Event::Calibration(c))).collect();
        v.extend(self.checks.iter().map(|c| (c.at().unix_ms, Event::Check(c))));
        v.sort_by_key(|e| e.0);
        v.into_iter().map(|e| e.1).collect()
    }
}

/// A straight line through (t, value +- u): the value at `t0` and the rate per hour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trend {
    pub points: usize,
    /// Hours from the first point.
    pub span_h: f64,
    pub at_t0: f64,
    pub rate_per_h: f64,
    pub rate_u_per_h: f64,
}

/// A parameter's drift over the calibrations (display units: deg or mm per hour).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDrift {
    pub index: usize,
    pub trend: Trend,
}

impl ParamDrift {
    pub fn label(&self) -> String {
        param_label(self.index)
    }
    /// The rate and its uncertainty per day in um or arcsec.
    pub fn per_day(&self) -> (f64, f64, &'static str) {
        let k = ParamKind::ALL[self.index % PER_CHAIN];
        let (scale, unit) = if k.is_angle() { (3600.0, "arcsec/day") } else { (1e3, "um/day") };
        (self.trend.rate_per_h * 24.0 * scale, self.trend.rate_u_per_h * 24.0 * scale, unit)
    }
}

/// What the history holds of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    pub stage_id: String,
    pub calibrations: Vec<Calibration>,
    pub checks: Vec<Check>,
    /// Per pair of consecutive calibrations (with parameters): the differences.
    pub changes: Vec<(usize, usize, Vec<ParamDiff>)>,
    /// Each parameter's drift over the calibrations (three or more with parameters).
    pub drifts: Vec<ParamDrift>,
    /// The position shift (um) over the latest calibration and its checks (three or more
    /// points), and the orientation shift (arcsec).
    pub shift_trend: Option<Trend>,
    pub shift_trend_arcsec: Option<Trend>,
    /// When the next check is due, and why.
    pub next_check: Option<(Timestamp, String)>,
}

/// What a folder holds: the histories of every stage in it, and the files that could not
/// be read (each with why).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Folder {
    pub histories: Vec<History>,
    pub unread: Vec<(PathBuf, String)>,
}

/// The least time the calibrations must span for a drift rate of their parameters (h).
pub const MIN_SPAN_H: f64 = 1.0;

fn hours(a: Timestamp, b: Timestamp) -> f64 {
    (b.unix_ms - a.unix_ms) as f64 / 3_600_000.0
}

/// A weighted straight line through `(hours, value, u)`; `None` with fewer than three
/// points, no time span, or an unknown weight.
pub fn trend(points: &[(f64, f64, f64)]) -> Option<Trend> {
    if points.len() < 3 || points.iter().any(|p| !(p.2 > 0.0 && p.2.is_finite() && p.1.is_finite())) {
        return None;
    }
    let t0 = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let span = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) - t0;
    if span.is_nan() || span <= 1e-6 {
        return None;
    }
    let (mut sw, mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(t, v, u) in points {
        let (w, t) = (1.0 / (u * u), t - t0);
        sw += w;
        st += w * t;
        sv += w * v;
        stt += w * t * t;
        stv += w * t * v;
    }
    let det = sw * stt - st * st;
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let rate = (sw * stv - st * sv) / det;
    let at_t0 = (stt * sv - st * stv) / det;
    Some(Trend { points: points.len(), span_h: span, at_t0, rate_per_h: rate, rate_u_per_h: (sw / det).sqrt() })
}

fn sigma_vector(t: &ParamTable) -> ParamVector {
    let mut v = ParamVector::from_element(f64::INFINITY);
    for (c, s) in t.sigma.iter().enumerate() {
        for (k, x) in s.values().iter().enumerate() {
            if let Some(x) = x {
                v[c * PER_CHAIN + k] = ParamKind::ALL[k].from_display(*x);
            }
        }
    }
    v
}

fn calibration(path: &Path, s: &Session) -> Calibration {
    let r = &s.results;
    Calibration {
        path: path.to_path_buf(),
        at: s.created,
        bench: bench_words(&s.bench),
        method: r.identification.as_ref().map_or("none yet".to_string(), |i| i.method.name().to_string()),
        after: r
            .validation
            .as_ref()
            .and_then(|v| v.measured_after.as_ref())
            .map(|a| (a.rms_dp_um, a.rms_dtheta_arcsec)),
        params: r.chosen.as_ref().map(|t| (t.params(), sigma_vector(t))),
    }
}

/// Read every session and check file in `dir` (other files are passed over; a `.ron` that
/// is neither is named in `unread`) and group them by stage.
pub fn read_folder(dir: &Path) -> std::io::Result<Folder> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron") && p.is_file())
        .collect();
    names.sort();
    let mut folder = Folder::default();
    let mut sessions: Vec<(String, Calibration)> = Vec::new();
    let mut checks: Vec<Check> = Vec::new();
    for p in names {
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) => {
                folder.unread.push((p, e.to_string()));
                continue;
            }
        };
        if is_check_text(&text) {
            match parse_check(&p, &text) {
                Ok(file) => checks.push(Check { path: p, file }),
                Err(e) => folder.unread.push((p, e.to_string())),
            }
            continue;
        }
        match crate::session::parse_session(&p, &text) {
            Ok(s) => sessions.push((super::prepare::stage_id(&s), calibration(&p, &s))),
            Err(e) => folder.unread.push((p, e.to_string())),
        }
    }
    let mut ids: Vec<String> =
        sessions.iter().map(|s| s.0.clone()).chain(checks.iter().map(|c| c.file.stage_id.clone())).collect();
    ids.sort();
    ids.dedup();
    for id in ids {
        let mut cals: Vec<Calibration> = sessions.iter().filter(|s| s.0 == id).map(|s| s.1.clone()).collect();
        cals.sort_by_key(|c| c.at);
        let mut chk: Vec<Check> = checks.iter().filter(|c| c.file.stage_id == id).cloned().collect();
        chk.sort_by_key(|c| c.at());
        folder.histories.push(history(id, cals, chk));
    }
    Ok(folder)
}

/// The history of one stage from its calibrations and checks (each in time order).
pub fn history(stage_id: String, calibrations: Vec<Calibration>, checks: Vec<Check>) -> History {
    let with: Vec<usize> = (0..calibrations.len()).filter(|&i| calibrations[i].params.is_some()).collect();
    let changes = with
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (calibrations[w[0]].params.as_ref()?, calibrations[w[1]].params.as_ref()?);
            Some((w[0], w[1], compare(&a.0, &a.1, &b.0, &b.1)))
        })
        .collect();
    let drifts = drifts(&calibrations, &with);
    let ([shift_trend, shift_trend_arcsec], next_check) = shift_since_calibration(&checks);
    History { stage_id, calibrations, checks, changes, drifts, shift_trend, shift_trend_arcsec, next_check }
}

/// Each parameter's drift over the calibrations `with` parameters (indices, in time order):
/// none with fewer than three or a span below [`MIN_SPAN_H`].
fn drifts(calibrations: &[Calibration], with: &[usize]) -> Vec<ParamDrift> {
    let span_h = match (with.first(), with.last()) {
        (Some(&a), Some(&b)) => hours(calibrations[a].at, calibrations[b].at),
        _ => 0.0,
    };
    if !(with.len() >= 3 && span_h >= MIN_SPAN_H) {
        return Vec::new();
    }
    let t0 = calibrations[with[0]].at;
    (0..N_PARAMS)
        .filter_map(|j| {
            let pts: Vec<(f64, f64, f64)> = with
                .iter()
                .filter_map(|&i| {
                    let (p, s) = calibrations[i].params.as_ref()?;
                    let k = ParamKind::ALL[j % PER_CHAIN];
                    let g = crate::model::gauge::guide_gauge(p).to_vector();
                    Some((hours(t0, calibrations[i].at), k.to_display(g[j]), k.to_display(s[j])))
                })
                .collect();
            trend(&pts).map(|trend| ParamDrift { index: j, trend })
        })
        .collect()
}

/// The shift since the latest calibration that has checks: the calibration itself (no
/// shift, within its predicted after) and each of its checks; the trends of position and
/// orientation, and the earlier of the two figures' next checks due.
fn shift_since_calibration(checks: &[Check]) -> ([Option<Trend>; 2], Option<(Timestamp, String)>) {
    let latest = checks.last().map(|c| c.file.session.clone());
    let of_latest: Vec<&Check> = checks.iter().filter(|c| Some(&c.file.session) == latest.as_ref()).collect();
    let mut shift_trends = [None, None];
    let mut next_check: Option<(Timestamp, String)> = None;
    if let (Some(first), Some(last)) = (of_latest.first(), of_latest.last()) {
        let t_cal = first.file.session_created;
        for (f, figure) in [Figure::Position, Figure::Orientation].into_iter().enumerate() {
            let mut pts = vec![(0.0, 0.0, figure.inner(&first.file).max(1e-3))];
            pts.extend(of_latest.iter().filter_map(|c| {
                let (v, u) = figure.shift(c.file.result.as_ref()?);
                Some((hours(t_cal, c.at()), v, u.max(1e-3)))
            }));
            shift_trends[f] = trend(&pts);
            if let Some(d) = due(figure, shift_trends[f], last, t_cal)
                && next_check.as_ref().is_none_or(|n| d.0 < n.0)
            {
                next_check = Some(d);
            }
        }
    }
    (shift_trends, next_check)
}

/// When `figure` calls for the next check, and why: now after a recalibrate, when its trend
/// (from the calibration at `t_cal`) may reach the band's outer edge, or, with no trend yet,
/// again after as long as the `last` check was; `None`: a trend that does not grow.
fn due(figure: Figure, trend: Option<Trend>, last: &Check, t_cal: Timestamp) -> Option<(Timestamp, String)> {
    let edge = figure.outer(&last.file);
    match (trend, last.file.result.as_ref()) {
        (_, Some(r)) if r.verdict == Verdict::Recalibrate => {
            Some((last.at(), "now: the last check says recalibrate".to_string()))
        }
        (Some(t), _) if t.rate_per_h + 2.0 * t.rate_u_per_h > 0.0 => {
            // The earliest the trend may reach the edge: its rate plus twice its
            // uncertainty.
            let fast = t.rate_per_h + 2.0 * t.rate_u_per_h;
            let h = ((edge - t.at_t0) / fast).max(hours(t_cal, last.at()));
            Some((
                t_cal.plus_ms((h * 3_600_000.0).round() as i64),
                format!(
                    "when the {} shift's trend ({:+.3} {unit}/h +- {:.3}, at its fastest {fast:+.3}) would \
                     reach the band's outer edge {edge:.1} {unit}: {h:.0} h after the calibration",
                    figure.name(),
                    t.rate_per_h,
                    t.rate_u_per_h,
                    unit = figure.unit()
                ),
            ))
        }
        (Some(_), _) => None,
        (None, _) => {
            // No trend yet: again after as long as the last check was after its calibration.
            let h = hours(t_cal, last.at()).max(1.0);
            Some((
                last.at().plus_ms((h * 3_600_000.0).round() as i64),
                format!("no trend yet (fewer than three points): again after {h:.0} h, as the last check was"),
            ))
        }
    }
}

/// The two figures of a check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Figure {
    Position,
    Orientation,
}

impl Figure {
    pub fn name(self) -> &'static str {
        match self {
            Figure::Position => "position",
            Figure::Orientation => "orientation",
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Figure::Position => "um",
            Figure::Orientation => "arcsec",
        }
    }
    /// The check's shift and its uncertainty.
    pub fn shift(self, r: &super::schema::CheckResult) -> (f64, f64) {
        match self {
            Figure::Position => (r.shift_um, r.shift_u_um),
            Figure::Orientation => (r.shift_arcsec, r.shift_u_arcsec),
        }
    }
    /// The band's inner edge (the predicted after) and outer edge.
    pub fn inner(self, c: &CheckFile) -> f64 {
        match self {
            Figure::Position => c.band.predicted_um,
            Figure::Orientation => c.band.predicted_arcsec,
        }
    }
    pub fn outer(self, c: &CheckFile) -> f64 {
        match self {
            Figure::Position => c.band.band_um,
            Figure::Orientation => c.band.band_arcsec,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_line_and_its_uncertainty() {
        let t = trend(&[(0.0, 1.0, 0.5), (10.0, 3.0, 0.5), (20.0, 5.0, 0.5)]).unwrap();
        assert!((t.rate_per_h - 0.2).abs() < 1e-12 && (t.at_t0 - 1.0).abs() < 1e-12);
        // sigma of the slope: u / sqrt(sum (t - tbar)^2) = 0.5 / sqrt(200)
        assert!((t.rate_u_per_h - 0.5 / 200.0f64.sqrt()).abs() < 1e-12);
        assert!(trend(&[(0.0, 1.0, 0.5), (1.0, 2.0, 0.5)]).is_none());
        assert!(trend(&[(0.0, 1.0, 0.5), (0.0, 2.0, 0.5), (0.0, 3.0, 0.5)]).is_none());
        assert!(trend(&[(0.0, 1.0, 0.0), (1.0, 2.0, 0.5), (2.0, 3.0, 0.5)]).is_none());
    }
}
