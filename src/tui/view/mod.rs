//! Rendering: one file per screen region or step. Views lay out what `App` and its view
//! models hold; they compute nothing.

mod assist;
mod chrome;
mod export;
mod identify;
mod moves;
mod plan;
mod session;
pub mod theme;
mod validate;
mod verdict;
mod widgets;
mod world;

use crate::tui::state::{App, Step};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
pub use theme::Theme;

pub use chrome::{MIN_HEIGHT, MIN_WIDTH};

/// Draw the whole screen.
pub fn render(frame: &mut Frame, app: &App, theme: &Theme) {
    let area = frame.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        return chrome::too_small(frame, area, theme);
    }
    let [header, body, status, footer] =
        Layout::vertical([Constraint::Length(1), Constraint::Fill(1), Constraint::Length(1), Constraint::Length(1)])
            .areas(area);
    chrome::header(frame, header, app, theme);
    let sidebar_w = if area.width >= 120 { 26 } else { 22 };
    let [side, main] = Layout::horizontal([Constraint::Length(sidebar_w), Constraint::Fill(1)]).areas(body);
    chrome::sidebar(frame, side, app, theme);
    render_step(frame, main, app, theme);
    chrome::status(frame, status, app, theme);
    chrome::footer(frame, footer, app, theme);
    chrome::save_failed(frame, body, app, theme);
    if app.help {
        chrome::help(frame, area, theme);
    }
}

fn render_step(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    match app.step {
        Step::Session => session::render(frame, area, app, theme),
        Step::WorldFrame => world::render(frame, area, app, theme),
        Step::Assist => assist::render(frame, area, app, theme),
        Step::Plan => plan::render(frame, area, app, theme),
        Step::Moves => moves::render(frame, area, &app.moves, theme),
        Step::Identify => identify::render(frame, area, app, theme),
        Step::Validate => validate::render(frame, area, app, theme),
        Step::Export => export::render(frame, area, app, theme),
    }
}
