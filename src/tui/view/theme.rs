//! Semantic colour roles. With `NO_COLOR` set every role is the terminal's default
//! colour and meaning is carried by text and modifiers (bold, reversed) alone.

use crate::tui::state::{StepState, Tone};
use ratatui::style::{Color, Modifier, Style};

/// The colours of the workbench, by what they mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theme {
    /// Whether colours are used at all (false under NO_COLOR).
    pub colour: bool,
    pub text: Style,
    /// Secondary text: units, hints, empty cells.
    pub dim: Style,
    pub title: Style,
    pub border: Style,
    /// The selected row or field.
    pub selected: Style,
    /// The field being edited.
    pub editing: Style,
    pub good: Style,
    pub warn: Style,
    pub bad: Style,
    /// Key names in the footer and help.
    pub key: Style,
}

impl Theme {
    /// Colours for a dark or light terminal (ANSI colours: the terminal's palette decides).
    pub fn colour() -> Theme {
        Theme {
            colour: true,
            text: Style::default(),
            dim: Style::default().fg(Color::DarkGray),
            title: Style::default().fg(Color::Cyan).add_modifier(Modifier::BOLD),
            border: Style::default().fg(Color::DarkGray),
            selected: Style::default().add_modifier(Modifier::REVERSED),
            editing: Style::default().fg(Color::Yellow).add_modifier(Modifier::BOLD),
            good: Style::default().fg(Color::Green),
            warn: Style::default().fg(Color::Yellow),
            bad: Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
            key: Style::default().fg(Color::Cyan).add_modifier(Modifier::BOLD),
        }
    }

    /// No colours: modifiers only.
    pub fn plain() -> Theme {
        let s = Style::default();
        Theme {
            colour: false,
            text: s,
            dim: s,
            title: s.add_modifier(Modifier::BOLD),
            border: s,
            selected: s.add_modifier(Modifier::REVERSED),
            editing: s.add_modifier(Modifier::BOLD | Modifier::UNDERLINED),
            good: s,
            warn: s.add_modifier(Modifier::BOLD),
            bad: s.add_modifier(Modifier::BOLD),
            key: s.add_modifier(Modifier::BOLD),
        }
    }

    /// `NO_COLOR` (any non-empty value, no-color.org) selects [`Theme::plain`].
    pub fn from_env() -> Theme {
        Theme::for_no_color(std::env::var_os("NO_COLOR").as_deref())
    }

    /// The theme for a value of `NO_COLOR` (unset or empty: colours).
    pub fn for_no_color(v: Option<&std::ffi::OsStr>) -> Theme {
        match v {
            Some(v) if !v.is_empty() => Theme::plain(),
            _ => Theme::colour(),
        }
    }

    pub fn tone(&self, t: Tone) -> Style {
        match t {
            Tone::Info => self.text,
            Tone::Good => self.good,
            Tone::Warn => self.warn,
            Tone::Bad => self.bad,
        }
    }

    pub fn state(&self, s: StepState) -> Style {
        match s {
            StepState::ToDo => self.dim,
            StepState::InProgress => self.title,
            StepState::Done => self.good,
            StepState::NeedsAttention => self.warn,
        }
    }

    /// A heat-map cell's colour (or none under NO_COLOR: the glyph carries the level).
    pub fn heat(&self, rgb: (u8, u8, u8)) -> Style {
        if self.colour { Style::default().fg(Color::Rgb(rgb.0, rgb.1, rgb.2)) } else { Style::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::OsStr;

    #[test]
    fn no_color_means_no_colour_anywhere() {
        assert!(Theme::for_no_color(None).colour);
        assert!(Theme::for_no_color(Some(OsStr::new(""))).colour, "an empty NO_COLOR does not count");
        let t = Theme::for_no_color(Some(OsStr::new("1")));
        assert!(!t.colour);
        for s in [t.text, t.dim, t.title, t.border, t.selected, t.editing, t.good, t.warn, t.bad, t.key] {
            assert_eq!((s.fg, s.bg), (None, None), "{s:?}");
        }
        assert_eq!(t.heat((10, 20, 30)), Style::default());
        assert_eq!(Theme::colour().heat((10, 20, 30)).fg, Some(Color::Rgb(10, 20, 30)));
    }
}
