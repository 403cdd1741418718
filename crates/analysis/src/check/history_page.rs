//! The history page of the report: the shift of the stage since its calibration over time
//! with the band and the checks, the main parameters over the calibrations, and the table of
//! every calibration and check; self-contained HTML with inline SVG.

use super::history::{Figure, History, Trend};
use super::schema::Verdict;
use crate::session::timestamp::Timestamp;
use std::fmt::Write as _;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// One series of a plot: its name, its colour and its points (x, y, u).
type Series<'a> = (&'a str, &'a str, Vec<(f64, f64, f64)>);

/// A scatter plot with error bars: series of (x, y, u) in one colour each, horizontal lines
/// (y, label, colour), vertical lines (x, label), a line (x0, y0, x1, y1).
struct Plot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: Vec<Series<'a>>,
    hlines: Vec<(f64, String, &'a str)>,
    vlines: Vec<(f64, String)>,
    line: Option<(f64, f64, f64, f64)>,
    marker: Option<(f64, String)>,
}

/// Where a plot draws: the picture's size and margins (px) and the ranges of its axes.
#[derive(Clone, Copy)]
struct Frame {
    w: f64,
    h: f64,
    l: f64,
    r: f64,
    t: f64,
    b: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        let Frame { w, l, r, x0, x1, .. } = *self;
        l + (x - x0) / (x1 - x0) * (w - l - r)
    }

    fn py(&self, y: f64) -> f64 {
        let Frame { h, t, b, y0, y1, .. } = *self;
        h - b - (y - y0) / (y1 - y0) * (h - t - b)
    }
}

impl Plot<'_> {
    fn svg(&self) -> String {
        let f = self.frame();
        let mut s = String::new();
        self.axes(&f, &mut s);
        self.guides(&f, &mut s);
        self.points(&f, &mut s);
        s.push_str("</svg>");
        s
    }

    /// The ranges that hold every point with its error bar, every line and the marker, padded.
    fn frame(&self) -> Frame {
        let (w, h, l, r, t, b) = (900.0, 360.0, 70.0, 20.0, 30.0, 50.0);
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.2.iter().map(|p| p.0))
            .chain(self.vlines.iter().map(|v| v.0))
            .chain(self.marker.iter().map(|m| m.0));
        let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.2.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2]))
            .chain(self.hlines.iter().map(|h| h.0));
        let (mut y0, mut y1) = ys.fold((0.0f64, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
        if x1.is_nan() || x0.is_nan() || x1 <= x0 {
            x0 -= 1.0;
            x1 += 1.0;
        }
        if y1.is_nan() || y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (x1 - x0);
        x0 -= pad;
        x1 += pad;
        y1 += 0.08 * (y1 - y0);
        y0 -= 0.02 * (y1 - y0);
        Frame { w, h, l, r, t, b, x0, x1, y0, y1 }
    }

    /// The picture's opening, its title, the axes with their ticks, grid lines and labels.
    fn axes(&self, f: &Frame, s: &mut String) {
        let Frame { w, h, l, r, t, b, x0, x1, y0, y1 } = *f;
        let (px, py) = (|x| f.px(x), |y| f.py(y));
        let _ = write!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12"><rect width="{w}" height="{h}" fill="white"/><text x="{l}" y="18" font-size="14" font-weight="bold">{}</text>"##,
            esc(self.title)
        );
        let _ = write!(
            s,
            r##"<line x1="{l}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{l}" y1="{t}" x2="{l}" y2="{}" stroke="black"/>"##,
            h - b,
            w - r,
            h - b,
            h - b
        );
        for k in 0..=5 {
            let (xv, yv) = (x0 + (x1 - x0) * k as f64 / 5.0, y0 + (y1 - y0) * k as f64 / 5.0);
            let _ = write!(
                s,
                r##"<text x="{:.1}" y="{}" text-anchor="middle">{xv:.0}</text><text x="{}" y="{:.1}" text-anchor="end">{yv:.1}</text><line x1="{l}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="#eee"/>"##,
                px(xv),
                h - b + 16.0,
                l - 6.0,
                py(yv) + 4.0,
                py(yv),
                w - r,
                py(yv)
            );
        }
        let _ = write!(
            s,
            r##"<text x="{}" y="{}" text-anchor="middle">{}</text><text transform="translate(16 {}) rotate(-90)" text-anchor="middle">{}</text>"##,
            (l + w - r) / 2.0,
            h - 10.0,
            esc(self.x_label),
            (t + h - b) / 2.0,
            esc(self.y_label)
        );
    }

    /// The horizontal lines (the band's edges), the vertical ones (the calibrations), the
    /// trend line and the marker (the next check).
    fn guides(&self, f: &Frame, s: &mut String) {
        let Frame { w, h, l, r, t, b, .. } = *f;
        let (px, py) = (|x| f.px(x), |y| f.py(y));
        for (y, label, colour) in &self.hlines {
            let _ = write!(
                s,
                r##"<line x1="{l}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="{colour}" stroke-dasharray="6 4"/><text x="{}" y="{:.1}" text-anchor="end" fill="{colour}">{}</text>"##,
                py(*y),
                w - r,
                py(*y),
                w - r - 4.0,
                py(*y) - 4.0,
                esc(label)
            );
        }
        for (k, (x, label)) in self.vlines.iter().enumerate() {
            let _ = write!(
                s,
                r##"<line x1="{:.1}" y1="{t}" x2="{:.1}" y2="{}" stroke="#888"/><text x="{:.1}" y="{:.1}" fill="#555">{}</text>"##,
                px(*x),
                px(*x),
                h - b,
                px(*x) + 3.0,
                h - b - 6.0 - 14.0 * k as f64,
                esc(label)
            );
        }
        if let Some((a, ya, c, yc)) = self.line {
            let _ = write!(
                s,
                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#d62728" stroke-width="1.5"/>"##,
                px(a),
                py(ya),
                px(c),
                py(yc)
            );
        }
        if let Some((x, label)) = &self.marker {
            let _ = write!(
                s,
                r##"<line x1="{:.1}" y1="{t}" x2="{:.1}" y2="{}" stroke="#2ca02c" stroke-width="2"/><text x="{:.1}" y="{}" fill="#2ca02c" text-anchor="end">{}</text>"##,
                px(*x),
                px(*x),
                h - b,
                px(*x) - 3.0,
                t + 26.0,
                esc(label)
            );
        }
    }

    /// Each series' points with their error bars, and its name in the legend.
    fn points(&self, f: &Frame, s: &mut String) {
        let Frame { l, t, .. } = *f;
        let (px, py) = (|x| f.px(x), |y| f.py(y));
        for (k, (name, colour, pts)) in self.series.iter().enumerate() {
            for (x, y, u) in pts {
                let _ = write!(
                    s,
                    r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}"/><circle cx="{:.1}" cy="{:.1}" r="4" fill="{colour}"/>"##,
                    px(*x),
                    py(y - u),
                    px(*x),
                    py(y + u),
                    px(*x),
                    py(*y)
                );
            }
            let _ = write!(
                s,
                r##"<circle cx="{}" cy="{}" r="4" fill="{colour}"/><text x="{}" y="{}">{}</text>"##,
                l + 200.0 + 150.0 * k as f64,
                t + 8.0,
                l + 208.0 + 150.0 * k as f64,
                t + 12.0,
                esc(name)
            );
        }
    }
}

/// The history page of one stage.
pub fn history_html(h: &History) -> String {
    let t0 = h.calibrations.first().map(|c| c.at).or_else(|| h.checks.first().map(|c| c.at()));
    let hours = |t: Timestamp| t0.map_or(0.0, |t0| (t.unix_ms - t0.unix_ms) as f64 / 3_600_000.0);
    let mut out = String::new();
    let _ = write!(
        out,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>History of {0}</title><style>body{{font-family:sans-serif;max-width:960px;margin:2em auto;color:#222}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:left}}.still{{color:#2a7d2a}}.recal{{color:#b00}}.cannot{{color:#b60}}</style></head><body><h1>History of {0}</h1><p>{1} calibrations and {2} checks. Hours are counted from {3}.</p>",
        esc(&h.stage_id),
        h.calibrations.len(),
        h.checks.len(),
        t0.map_or("-".into(), |t| t.to_string())
    );
    // The shift over time, with the band of the latest calibration checked.
    for (figure, trend) in [(Figure::Position, h.shift_trend), (Figure::Orientation, h.shift_trend_arcsec)] {
        shift_plot(&mut out, h, figure, trend, &hours);
    }
    if let Some((at, why)) = &h.next_check {
        let _ = write!(out, "<p><b>Next check:</b> {} ({})</p>", at, esc(why));
    }
    drift_section(&mut out, h, &hours);
    events_table(&mut out, h);
    out.push_str("</table></body></html>\n");
    out
}

/// Hours since the page's first calibration (or check).
type Hours<'a> = &'a dyn Fn(Timestamp) -> f64;

/// The shift of `figure` at every check, coloured by its verdict, with the band of the
/// latest calibration checked, the calibrations, the trend and the next check.
fn shift_plot(out: &mut String, h: &History, figure: Figure, trend: Option<Trend>, hours: Hours) {
    let unit = figure.unit();
    let mut series: Vec<Series> = Vec::new();
    for (name, colour, v) in [
        ("still calibrated", "#2a7d2a", Verdict::StillCalibrated),
        ("recalibrate", "#b00000", Verdict::Recalibrate),
        ("cannot tell", "#d08000", Verdict::CannotTell),
    ] {
        let pts: Vec<(f64, f64, f64)> = h
            .checks
            .iter()
            .filter_map(|c| {
                let r = c.file.result.as_ref()?;
                let (s, u) = figure.shift(r);
                (r.verdict == v).then_some((hours(c.at()), s, u))
            })
            .collect();
        if !pts.is_empty() {
            series.push((name, colour, pts));
        }
    }
    let mut hlines = Vec::new();
    if let Some(last) = h.checks.last() {
        let (outer, inner) = (figure.outer(&last.file), figure.inner(&last.file));
        hlines.push((outer, format!("outer edge {outer:.1} {unit} (measured after + 2u)"), "#2a7d2a"));
        hlines.push((inner, format!("inner edge {inner:.1} {unit} (predicted after)"), "#b00000"));
    }
    let vlines: Vec<(f64, String)> = h
        .calibrations
        .iter()
        .map(|c| (hours(c.at), c.path.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned())))
        .collect();
    let cal_of_latest = h.checks.last().map(|c| hours(c.file.session_created));
    let line = trend.zip(cal_of_latest).map(|(t, c0)| {
        let end = h.checks.last().map_or(c0 + t.span_h, |c| hours(c.at())).max(c0 + t.span_h);
        (c0, t.at_t0, end, t.at_t0 + t.rate_per_h * (end - c0))
    });
    let marker = h.next_check.as_ref().map(|(at, _)| (hours(*at), "next check".to_string()));
    let title =
        format!("Shift since the calibration: {} (RMS over the test poses), the band and the checks", figure.name());
    let y_label = format!("shift ({unit})");
    let plot = Plot { title: &title, x_label: "hours", y_label: &y_label, series, hlines, vlines, line, marker };
    out.push_str(&plot.svg());
    if let Some(t) = &trend {
        let _ = write!(
            out,
            "<p>{} shift trend over {} points: {:+.3} {unit}/h &plusmn; {:.3}.</p>",
            figure.name(),
            t.points,
            t.rate_per_h,
            t.rate_u_per_h
        );
    }
}

/// The main parameters over the calibrations: the three that drift most clearly.
fn drift_section(out: &mut String, h: &History, hours: Hours) {
    let mut drifts = h.drifts.clone();
    drifts.sort_by(|a, b| {
        let z = |d: &super::history::ParamDrift| (d.trend.rate_per_h / d.trend.rate_u_per_h).abs();
        z(b).total_cmp(&z(a)).then(a.index.cmp(&b.index))
    });
    if drifts.is_empty() {
        out.push_str("<p>Parameter drift: not estimated (three calibrations over at least an hour are needed).</p>");
    } else {
        let colours = ["#1f77b4", "#ff7f0e", "#9467bd"];
        let mut series = Vec::new();
        let labels: Vec<String> = drifts.iter().take(3).map(|d| d.label()).collect();
        for (k, d) in drifts.iter().take(3).enumerate() {
            let kind = crate::model::ParamKind::ALL[d.index % crate::model::PER_CHAIN];
            let scale = if kind.is_angle() { 3600.0 } else { 1e3 };
            let first = h
                .calibrations
                .iter()
                .find_map(|c| c.params.as_ref())
                .map(|p| kind.to_display(crate::model::gauge::guide_gauge(&p.0).to_vector()[d.index]));
            let pts: Vec<(f64, f64, f64)> = h
                .calibrations
                .iter()
                .filter_map(|c| {
                    let (p, s) = c.params.as_ref()?;
                    let v = kind.to_display(crate::model::gauge::guide_gauge(p).to_vector()[d.index]);
                    Some((hours(c.at), (v - first?) * scale, kind.to_display(s[d.index]) * scale))
                })
                .collect();
            series.push((labels[k].as_str(), colours[k], pts));
        }
        let plot = Plot {
            title: "The parameters that drift most clearly, from the first calibration (um or arcsec)",
            x_label: "hours",
            y_label: "change (um, arcsec)",
            series,
            hlines: Vec::new(),
            vlines: Vec::new(),
            line: None,
            marker: None,
        };
        out.push_str(&plot.svg());
        out.push_str("<table><tr><th>parameter</th><th>rate per day</th><th>u</th><th>points</th></tr>");
        for d in drifts.iter().take(8) {
            let (r, u, unit) = d.per_day();
            let _ = write!(
                out,
                "<tr><td>{}</td><td>{r:+.3} {unit}</td><td>{u:.3}</td><td>{}</td></tr>",
                d.label(),
                d.trend.points
            );
        }
        out.push_str("</table>");
    }
}

/// Every calibration and check, one row each.
fn events_table(out: &mut String, h: &History) {
    out.push_str(
        "<h2>Calibrations and checks</h2><table><tr><th>date</th><th>what</th><th>file</th><th>figures</th></tr>",
    );
    for e in h.events() {
        let row = match e {
            super::history::Event::Calibration(c) => format!(
                "<tr><td>{}</td><td>calibration ({})</td><td>{}</td><td>{}; {}</td></tr>",
                c.at,
                esc(&c.method),
                esc(&c.file_name()),
                esc(&c.bench),
                c.after_words()
            ),
            super::history::Event::Check(c) => {
                let (class, words) = c.file.result.as_ref().map_or(("cannot", "interrupted".to_string()), |r| {
                    let class = match r.verdict {
                        Verdict::StillCalibrated => "still",
                        Verdict::Recalibrate => "recal",
                        Verdict::CannotTell => "cannot",
                    };
                    (class, r.words.clone())
                });
                format!(
                    "<tr><td>{}</td><td>check of {}</td><td>{}</td><td class=\"{class}\">{}</td></tr>",
                    c.at(),
                    esc(&c.file.session),
                    esc(&super::history::file_name(&c.path)),
                    esc(&words)
                )
            }
        };
        out.push_str(&row);
    }
}
