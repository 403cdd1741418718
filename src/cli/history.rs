//! `prrcal history [FOLDER|STAGE] [--html FILE]`: every calibration and check of one stage,
//! in time order; the parameters' changes between consecutive calibrations in units of their
//! uncertainty, drift rates where three or more points exist, and the next check.

use super::error::BadInput;
use super::output::write_atomic;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::diff::significant;
use prrcal::check::history::{Event, History, read_folder};
use prrcal::check::history_page::history_html;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct HistoryArgs {
    /// A folder of sessions and checks, or a stage's identifier in the current folder
    /// (`simulated fig4 seed 1`, a stage file's name); default the current folder
    pub place: Option<String>,
    /// Also write the history page (HTML, self-contained)
    #[arg(long)]
    pub html: Option<PathBuf>,
}

/// The history in words.
pub fn text(h: &History, folder: &Path) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "history of {} in {}: {} calibrations, {} checks",
        h.stage_id,
        folder.display(),
        h.calibrations.len(),
        h.checks.len()
    );
    events_text(&mut o, h);
    changes_text(&mut o, h);
    drift_text(&mut o, h);
    shift_text(&mut o, h);
    next_check_text(&mut o, h);
    o
}

/// Each calibration and check, a line each, in time order.
fn events_text(o: &mut String, h: &History) {
    let name = |p: &Path| prrcal::check::history::file_name(p);
    for e in h.events() {
        match e {
            Event::Calibration(c) => {
                let _ = writeln!(
                    o,
                    "  {}  calibration  {}  {}, {}; {}",
                    c.at,
                    c.file_name(),
                    c.bench,
                    c.method,
                    c.after_words()
                );
            }
            Event::Check(c) => {
                let words = c.file.result.as_ref().map_or("interrupted (no answer)".to_string(), |r| r.words.clone());
                let later = c.file.elapsed_h.map_or(String::new(), |e| format!(", {e} h after it"));
                let knock = c.file.knock.map_or(String::new(), |k| format!(", knocked {}", k.label()));
                let _ = writeln!(
                    o,
                    "  {}  check        {}  of {}{later}{knock}: {words}",
                    c.at(),
                    name(&c.path),
                    c.file.session
                );
            }
        }
    }
}

/// The parameters' changes between consecutive calibrations, in units of their uncertainty.
fn changes_text(o: &mut String, h: &History) {
    let name = |p: &Path| prrcal::check::history::file_name(p);
    for (a, b, d) in &h.changes {
        let big = significant(d, 2.0);
        let mut by_z: Vec<_> = d.iter().filter(|p| p.z().is_some()).collect();
        by_z.sort_by(|x, y| y.z().unwrap_or(0.0).abs().total_cmp(&x.z().unwrap_or(0.0).abs()));
        let show: Vec<String> = by_z
            .iter()
            .take(3)
            .map(|p| format!("{} {:+.2} sigma ({:+.4} {})", p.label(), p.z().unwrap_or(0.0), p.diff(), p.unit()))
            .collect();
        let _ = writeln!(
            o,
            "  {} -> {}: {} of 21 parameters differ by more than 2 combined sigma; the largest {}",
            name(&h.calibrations[*a].path),
            name(&h.calibrations[*b].path),
            big.len(),
            show.join(", ")
        );
    }
}

/// The parameters' drift rates, the clearest first (or why none is estimated).
fn drift_text(o: &mut String, h: &History) {
    if h.drifts.is_empty() {
        let n = h.calibrations.iter().filter(|c| c.params.is_some()).count();
        let _ = writeln!(
            o,
            "  parameter drift: not estimated ({n} calibrations with parameters; three over at least {} h are \
             needed)",
            prrcal::check::history::MIN_SPAN_H
        );
    } else {
        let mut d = h.drifts.clone();
        d.sort_by(|a, b| {
            let z = |x: &prrcal::check::history::ParamDrift| (x.trend.rate_per_h / x.trend.rate_u_per_h).abs();
            z(b).total_cmp(&z(a))
        });
        let show: Vec<String> = d
            .iter()
            .take(4)
            .map(|p| {
                let (r, u, unit) = p.per_day();
                format!("{} {r:+.3} {unit} +- {u:.3}", p.label())
            })
            .collect();
        let _ =
            writeln!(o, "  parameter drift over {} calibrations, the clearest: {}", d[0].trend.points, show.join("; "));
    }
}

/// The shift since the calibration, as a trend over the checks.
fn shift_text(o: &mut String, h: &History) {
    for (t, unit) in [(&h.shift_trend, "um"), (&h.shift_trend_arcsec, "arcsec")] {
        match t {
            Some(t) => {
                let _ = writeln!(
                    o,
                    "  shift since the calibration: {:+.3} {unit}/h +- {:.3} over {} points ({:.0} h)",
                    t.rate_per_h, t.rate_u_per_h, t.points, t.span_h
                );
            }
            None if !h.checks.is_empty() => {
                let _ = writeln!(
                    o,
                    "  shift since the calibration ({unit}): no trend yet (three points are needed: the calibration \
                     and two checks)"
                );
            }
            None => {}
        }
    }
}

/// When the next check is due, and why.
fn next_check_text(o: &mut String, h: &History) {
    match &h.next_check {
        Some((at, why)) => {
            let _ = writeln!(o, "  next check: {at} ({why})");
        }
        None if !h.checks.is_empty() => {
            let _ = writeln!(o, "  next check: no date: the shift does not grow");
        }
        None => {
            let _ = writeln!(o, "  next check: none made yet (`prrcal check SESSION.ron`)");
        }
    }
}

pub fn run(a: &HistoryArgs) -> Result<()> {
    let (folder, stage) = match &a.place {
        None => (PathBuf::from("."), None),
        Some(p) if Path::new(p).is_dir() => (PathBuf::from(p), None),
        Some(p) => (PathBuf::from("."), Some(p.clone())),
    };
    let f = read_folder(&folder).with_context(|| format!("reading the folder {}", folder.display()))?;
    let histories: Vec<&History> =
        f.histories.iter().filter(|h| stage.as_ref().is_none_or(|s| h.stage_id == *s)).collect();
    if histories.is_empty() {
        let known: Vec<&str> = f.histories.iter().map(|h| h.stage_id.as_str()).collect();
        return Err(BadInput(match &stage {
            Some(s) => format!(
                "`{s}` is neither a folder nor a stage with sessions in {}; its stages: {}",
                folder.display(),
                if known.is_empty() { "none".to_string() } else { known.join(", ") }
            ),
            None => format!("{} holds no session or check files", folder.display()),
        })
        .into());
    }
    for h in &histories {
        print!("{}", text(h, &folder));
    }
    for (p, why) in &f.unread {
        eprintln!("note: {} not read: {why}", p.display());
    }
    if let Some(out) = &a.html {
        if histories.len() > 1 {
            return Err(BadInput(format!(
                "--html: {} holds {} stages; name one (`prrcal history \"{}\" --html FILE`)",
                folder.display(),
                histories.len(),
                histories[0].stage_id
            ))
            .into());
        }
        write_atomic(out, history_html(histories[0]).as_bytes())?;
        println!("history page written to {}", out.display());
    }
    Ok(())
}
