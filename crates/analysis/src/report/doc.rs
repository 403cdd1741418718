//! The report's HTML document: its builder, escaping, figures embedded, the page around it.

use super::super::figures::{DEFAULT_SIZE, Figure, FigureError, render_png, render_svg};
use std::fmt::Write;

/// A figure of the report: its file stem, caption and both renderings.
#[derive(Debug, Clone)]
pub struct ReportFigure {
    pub stem: String,
    pub caption: String,
    pub svg: String,
    pub png: Vec<u8>,
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A document built twice: markdown and HTML side by side.
#[derive(Default)]
pub(super) struct Doc {
    pub(super) md: String,
    pub(super) html: String,
}

impl Doc {
    pub(super) fn h(&mut self, level: usize, t: &str) {
        let _ = writeln!(self.md, "\n{} {t}\n", "#".repeat(level));
        let _ = writeln!(self.html, "<h{level}>{}</h{level}>", esc(t));
    }

    pub(super) fn p(&mut self, t: &str) {
        let _ = writeln!(self.md, "{t}\n");
        let _ = writeln!(self.html, "<p>{}</p>", esc(t));
    }

    pub(super) fn list(&mut self, items: &[String]) {
        if items.is_empty() {
            return;
        }
        self.html.push_str("<ul>");
        for i in items {
            let _ = writeln!(self.md, "- {i}");
            let _ = write!(self.html, "<li>{}</li>", esc(i));
        }
        self.md.push('\n');
        self.html.push_str("</ul>\n");
    }

    pub(super) fn table(&mut self, head: &[&str], rows: &[Vec<String>]) {
        let _ = writeln!(self.md, "| {} |", head.join(" | "));
        let _ = writeln!(self.md, "|{}|", head.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
        self.html.push_str("<table><tr>");
        for h in head {
            let _ = write!(self.html, "<th>{}</th>", esc(h));
        }
        self.html.push_str("</tr>\n");
        // A pipe inside a markdown cell would split it (`|dp|`).
        let cell = |c: &String| c.replace('|', "\\|");
        for r in rows {
            let _ = writeln!(self.md, "| {} |", r.iter().map(cell).collect::<Vec<_>>().join(" | "));
            self.html.push_str("<tr>");
            for c in r {
                let _ = write!(self.html, "<td>{}</td>", esc(c));
            }
            self.html.push_str("</tr>\n");
        }
        self.md.push('\n');
        self.html.push_str("</table>\n");
    }

    /// A boxed summary: a table with a heading, then lines of text under it.
    pub(super) fn card(&mut self, title: &str, head: &[&str], rows: &[Vec<String>], lines: &[String]) {
        let _ = writeln!(self.md, "\n## {title}\n");
        let md_before = self.md.len();
        self.html.push_str("<div class=\"card\">");
        let _ = writeln!(self.html, "<h2>{}</h2>", esc(title));
        self.table(head, rows);
        for l in lines {
            let _ = writeln!(self.md, "{l}\n");
            let _ = writeln!(self.html, "<p>{}</p>", esc(l));
        }
        self.html.push_str("</div>\n");
        debug_assert!(self.md.len() > md_before);
    }

    pub(super) fn figure(&mut self, f: &ReportFigure) {
        let _ = writeln!(self.md, "![{}]({}.png)\n\n*{}* ([SVG]({}.svg))\n", f.caption, f.stem, f.caption, f.stem);
        // Inline SVG keeps the HTML self-contained; drop any XML prolog.
        let svg = f.svg.trim_start_matches(|c| c != '<');
        let _ = writeln!(self.html, "<figure>{svg}<figcaption>{}</figcaption></figure>", esc(&f.caption));
    }
}

pub(super) fn fig(stem: &str, caption: &str, f: &Figure) -> Result<ReportFigure, FigureError> {
    Ok(ReportFigure {
        stem: stem.into(),
        caption: caption.into(),
        svg: render_svg(f, DEFAULT_SIZE)?,
        png: render_png(f, DEFAULT_SIZE)?,
    })
}

/// The self-contained HTML page around the document's body.
pub(super) fn html_page(name: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1060px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}\
         th{{background:#eee}}.card{{border:2px solid #444;border-radius:6px;padding:0 1em 0.5em;margin:1em 0;background:#f8f8f4}}figure{{margin:1em 0}}figure svg{{max-width:100%;height:auto}}</style></head>\n<body>\n{}</body></html>\n",
        esc(&format!("Calibration report: {name}")),
        body
    )
}
