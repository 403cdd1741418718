//! The one key table. It feeds the dispatch, the footer's key hints and the `?` help
//! overlay, so that help can never drift from behaviour.

use super::action::Action;
pub use super::state::Mode;
use super::state::{App, Phase, Step};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// Where a binding applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Everywhere except while a field is being edited.
    Global,
    /// Only on these steps (not while editing).
    Steps(&'static [Step]),
    /// While a field is being edited (typed characters go into it).
    Editing,
    /// After a failed save, until a save succeeds (captures are stopped).
    SaveFailed,
}

/// One key (code + modifiers) of a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub mods: KeyModifiers,
}

const fn key(code: KeyCode) -> Key {
    Key { code, mods: KeyModifiers::NONE }
}

const fn typed(ch: char) -> Key {
    key(KeyCode::Char(ch))
}

const fn ctrl(ch: char) -> Key {
    Key { code: KeyCode::Char(ch), mods: KeyModifiers::CONTROL }
}

/// One row of the key table.
#[derive(Debug, Clone)]
pub struct Binding {
    /// The keys (any of them triggers the action).
    pub keys: &'static [Key],
    /// How the footer and help name the keys.
    pub label: &'static str,
    pub action: Action,
    /// What it does, in a few words.
    pub what: &'static str,
    pub scope: Scope,
    /// Shown in the footer (the help lists every binding).
    pub in_footer: bool,
    /// When the footer shows it on a step: only where it does something as the App stands.
    pub shown: Shown,
    /// What the footer says it does.
    pub says: Says,
}

/// When a footer hint is shown on a step (beyond its scope): the key does something in the
/// App as it stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shown {
    Always,
    /// With a run going or paused.
    WithRun,
    /// With a capture on the step to undo.
    WithCapture,
    /// With targets on the step.
    WithTargets,
    /// With an identification result.
    WithResult,
    /// With an identification result, on a bench that moves the stage (the simulated stage or
    /// a Galil controller: it runs the ISO 9283 test).
    WithResultMoving,
    /// On the plan step with a plan (on other steps always).
    WithPlan,
    /// With rows of the tracker file offered (there before the step started).
    WithOffered,
}

/// What the footer says a binding does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Says {
    /// Its `what`.
    What,
    /// On a step, what confirming does there as the App stands ([`enter_what`], or moving on,
    /// measuring again, accepting the plan); elsewhere its `what`.
    StepEnter,
}

const MOVE_STEPS: &[Step] = &[Step::Moves, Step::Validate];
const CAPTURE_STEPS: &[Step] = &[Step::WorldFrame, Step::Assist, Step::Moves, Step::Validate];
const EXPORT_STEPS: &[Step] = &[Step::Plan, Step::Export];
const CHOICE_STEPS: &[Step] = &[Step::Session, Step::Plan, Step::Identify];

/// The key table. Order matters: the first binding that applies wins, and the footer
/// and help list bindings in this order.
pub static BINDINGS: &[Binding] = &[
    // While editing a field.
    Binding {
        keys: &[key(KeyCode::Enter)],
        label: "Enter",
        action: Action::Confirm,
        what: "accept value",
        scope: Scope::Editing,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Esc)],
        label: "Esc",
        action: Action::Cancel,
        what: "cancel edit",
        scope: Scope::Editing,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Backspace)],
        label: "Bksp",
        action: Action::DeleteChar,
        what: "delete character",
        scope: Scope::Editing,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    // Steps.
    Binding {
        keys: &[key(KeyCode::Enter)],
        label: "Enter",
        action: Action::Confirm,
        what: "capture / ok",
        scope: Scope::Global,
        in_footer: true,
        shown: Shown::Always,
        says: Says::StepEnter,
    },
    Binding {
        keys: &[key(KeyCode::Backspace), typed('u')],
        label: "u",
        action: Action::Undo,
        what: "undo capture",
        scope: Scope::Steps(CAPTURE_STEPS),
        in_footer: true,
        shown: Shown::WithCapture,
        says: Says::What,
    },
    Binding {
        keys: &[typed('t')],
        label: "t",
        action: Action::TakeOffered,
        what: "take earlier rows",
        scope: Scope::Steps(CAPTURE_STEPS),
        in_footer: true,
        shown: Shown::WithOffered,
        says: Says::What,
    },
    Binding {
        keys: &[typed('p')],
        label: "p",
        action: Action::Pause,
        what: "pause / resume",
        scope: Scope::Steps(CAPTURE_STEPS),
        in_footer: true,
        shown: Shown::WithRun,
        says: Says::What,
    },
    Binding {
        keys: &[typed('s')],
        label: "s",
        action: Action::Skip,
        what: "skip target",
        scope: Scope::Steps(MOVE_STEPS),
        in_footer: true,
        shown: Shown::WithTargets,
        says: Says::What,
    },
    Binding {
        keys: &[typed('r')],
        label: "r",
        action: Action::Redo,
        what: "redo target",
        scope: Scope::Steps(MOVE_STEPS),
        in_footer: true,
        shown: Shown::WithTargets,
        says: Says::What,
    },
    Binding {
        keys: &[typed('e')],
        label: "e",
        action: Action::Export,
        what: "export",
        scope: Scope::Steps(EXPORT_STEPS),
        in_footer: true,
        shown: Shown::WithPlan,
        says: Says::What,
    },
    Binding {
        keys: &[typed('v')],
        label: "v",
        action: Action::Advise,
        what: "advise",
        scope: Scope::Steps(&[Step::Plan]),
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('i')],
        label: "i",
        action: Action::Iso9283,
        what: "ISO 9283 test",
        scope: Scope::Steps(&[Step::Validate]),
        in_footer: true,
        shown: Shown::WithResultMoving,
        says: Says::What,
    },
    Binding {
        keys: &[typed('c')],
        label: "c",
        action: Action::IsoCycles,
        what: "ISO cycles 10/30",
        scope: Scope::Steps(&[Step::Validate]),
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('a')],
        label: "a",
        action: Action::Assist,
        what: "use assistant value",
        scope: Scope::Steps(&[Step::Identify]),
        in_footer: true,
        shown: Shown::WithResult,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Up), key(KeyCode::Down)],
        label: "Up/Dn",
        action: Action::Down,
        what: "select",
        scope: Scope::Global,
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Left), key(KeyCode::Right)],
        label: "Lt/Rt",
        action: Action::Right,
        what: "change choice",
        scope: Scope::Steps(CHOICE_STEPS),
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::PageDown), key(KeyCode::PageUp)],
        label: "PgDn/Up",
        action: Action::PageDown,
        what: "more of a long panel",
        scope: Scope::Global,
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Tab)],
        label: "Tab",
        action: Action::NextStep,
        what: "next step",
        scope: Scope::Global,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::BackTab)],
        label: "S-Tab",
        action: Action::PrevStep,
        what: "previous step",
        scope: Scope::Global,
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('1'), typed('2'), typed('3'), typed('4'), typed('5'), typed('6'), typed('7'), typed('8')],
        label: "1-8",
        action: Action::GoTo(Step::Session),
        what: "go to step",
        scope: Scope::Global,
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('?')],
        label: "?",
        action: Action::Help,
        what: "help",
        scope: Scope::Global,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[ctrl('s')],
        label: "C-s",
        action: Action::Save,
        what: "save",
        scope: Scope::Global,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[key(KeyCode::Esc)],
        label: "Esc",
        action: Action::Cancel,
        what: "close / stop",
        scope: Scope::Global,
        in_footer: false,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('q'), ctrl('c')],
        label: "q",
        action: Action::Quit,
        what: "save & quit",
        scope: Scope::Global,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    // After a failed save (no other binding of these modes takes r or w; last, so that
    // the help overlay lists the everyday keys first).
    Binding {
        keys: &[typed('r')],
        label: "r",
        action: Action::RetrySave,
        what: "retry the save",
        scope: Scope::SaveFailed,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
    Binding {
        keys: &[typed('w')],
        label: "w",
        action: Action::SaveElsewhere,
        what: "save elsewhere",
        scope: Scope::SaveFailed,
        in_footer: true,
        shown: Shown::Always,
        says: Says::What,
    },
];

impl Binding {
    /// Does this binding apply in `mode`?
    pub fn applies(&self, mode: Mode) -> bool {
        match (self.scope, mode) {
            (Scope::Editing, Mode::Editing) => true,
            (Scope::Editing, _) | (_, Mode::Editing) => false,
            (Scope::Global, _) => true,
            (Scope::Steps(steps), Mode::Normal(s)) => steps.contains(&s),
            (Scope::Steps(_), Mode::Help) | (Scope::SaveFailed, Mode::SaveFailed) => true,
            (Scope::Steps(_), Mode::SaveFailed) | (Scope::SaveFailed, Mode::Normal(_) | Mode::Help) => false,
        }
    }

    /// The action for one of this binding's keys (the table stores one action per row;
    /// the paired keys of a row map to their own direction or step here).
    fn action_for(&self, key: Key) -> Action {
        match (&self.action, key.code) {
            (Action::Down, KeyCode::Up) => Action::Up,
            (Action::PageDown, KeyCode::PageUp) => Action::PageUp,
            (Action::Right, KeyCode::Left) => Action::Left,
            (Action::GoTo(_), KeyCode::Char(d)) => {
                let i = d.to_digit(10).map_or(0, |d| d as usize).saturating_sub(1);
                Action::GoTo(Step::ALL[i.min(Step::ALL.len() - 1)])
            }
            (a, _) => a.clone(),
        }
    }
}

fn normalize(ev: &KeyEvent) -> Key {
    // Terminals report Shift with upper-case letters and symbols like `?`; the table
    // names the character itself.
    let mods = ev.modifiers & !KeyModifiers::SHIFT;
    Key { code: ev.code, mods }
}

/// The action a key press means in `mode`, if any.
pub fn dispatch(mode: Mode, ev: &KeyEvent) -> Option<Action> {
    let key = normalize(ev);
    if let Some(b) = BINDINGS.iter().find(|b| b.applies(mode) && b.keys.contains(&key)) {
        return Some(b.action_for(key));
    }
    match (mode, key.code) {
        (Mode::Editing, KeyCode::Char(ch)) if key.mods.is_empty() => Some(Action::Input(ch)),
        _ => None,
    }
}

/// The key hints for the footer in `mode`: (label, what), in table order; Enter says
/// what it does on the step.
pub fn footer_hints(mode: Mode) -> Vec<(&'static str, &'static str)> {
    BINDINGS
        .iter()
        .filter(|b| b.in_footer && b.applies(mode))
        .map(|b| match (b.says, mode) {
            (Says::StepEnter, Mode::Normal(s)) => (b.label, enter_what(s)),
            _ => (b.label, b.what),
        })
        .collect()
}

/// The footer's hints that do something in the App as it stands (each binding's `shown`),
/// Enter saying what it does now.
pub fn working_hints(app: &App) -> Vec<(&'static str, &'static str)> {
    let mode = app.mode();
    let Mode::Normal(step) = mode else { return footer_hints(mode) };
    BINDINGS
        .iter()
        .filter(|b| b.in_footer && b.applies(mode) && b.shown.holds(app, step))
        .map(|b| match b.says {
            Says::StepEnter => (b.label, enter_now(app, step)),
            Says::What => (b.label, b.what),
        })
        .collect()
}

impl Shown {
    /// Does the key do something on `step` of `app`?
    pub fn holds(self, app: &App, step: Step) -> bool {
        match self {
            Shown::Always => true,
            Shown::WithRun => app.running.is_some() || app.paused,
            Shown::WithCapture => {
                let captured = match step {
                    Step::WorldFrame => app.world.captured(),
                    Step::Assist => app.assist.captured(),
                    Step::Moves => app.moves.measured(),
                    Step::Validate => app.validate.measured(),
                    _ => 0,
                };
                captured > 0
            }
            Shown::WithTargets => !app.move_step(Phase::of_step(step)).targets.is_empty(),
            Shown::WithResult => app.identify.view.is_some(),
            Shown::WithResultMoving => app.identify.view.is_some() && app.bench_runs_iso(),
            Shown::WithPlan => step != Step::Plan || app.plan.view.is_some(),
            Shown::WithOffered => !app.watch_offered.is_empty(),
        }
    }
}

/// What Enter does on `step` as the App stands: move on when the step is done, measure again
/// a stale validation, accept the plan on its last field; else [`enter_what`].
fn enter_now(app: &App, step: Step) -> &'static str {
    if app.enter_moves_on() {
        "next step"
    } else if step == Step::Validate && app.stale.validate.is_some() {
        "measure again"
    } else if step == Step::Plan && app.plan.form.cursor + 1 == app.plan.form.fields.len() {
        "accept the plan"
    } else {
        enter_what(step)
    }
}

/// How the table names the key of `action` (its first binding), for the screens that
/// mention a key in their text: a key moved in the table moves there too.
pub fn key_name(action: &Action) -> &'static str {
    BINDINGS.iter().find(|b| b.action == *action).map_or("", |b| b.label)
}

/// The action a key may take while the screen is `small` (behind "terminal too small"
/// only quitting works: nothing happens that the operator cannot see).
pub fn gate(small: bool, a: Action) -> Option<Action> {
    (!small || a == Action::Quit).then_some(a)
}

/// What Enter does on a step (outside editing).
pub fn enter_what(step: Step) -> &'static str {
    match step {
        Step::Session => "start",
        Step::WorldFrame | Step::Assist => "measure",
        Step::Plan => "edit",
        Step::Moves => "run the moves",
        Step::Identify => "identify",
        Step::Validate => "measure",
        Step::Export => "save & export",
    }
}

/// Every binding for the help overlay: (scope in words, label, what).
pub fn help_rows() -> Vec<(String, &'static str, &'static str)> {
    BINDINGS
        .iter()
        .map(|b| {
            let scope = match b.scope {
                Scope::Global => "any step".to_string(),
                Scope::Editing => "editing".to_string(),
                Scope::SaveFailed => "save failed".to_string(),
                Scope::Steps(s) => {
                    format!("step {}", s.iter().map(|s| (s.index() + 1).to_string()).collect::<Vec<_>>().join(", "))
                }
            };
            (scope, b.label, b.what)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn press(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn every_binding_dispatches_to_its_own_action() {
        for b in BINDINGS {
            let mode = match b.scope {
                Scope::Global => Mode::Normal(Step::Session),
                Scope::Steps(s) => Mode::Normal(s[0]),
                Scope::Editing => Mode::Editing,
                Scope::SaveFailed => Mode::SaveFailed,
            };
            for key in b.keys {
                let got = dispatch(mode, &KeyEvent::new(key.code, key.mods)).expect("bound key dispatches");
                assert_eq!(got, b.action_for(*key), "{} in {mode:?}", b.label);
            }
        }
    }

    #[test]
    fn editing_takes_letters_and_normal_mode_takes_commands() {
        assert_eq!(dispatch(Mode::Editing, &press(KeyCode::Char('q'))), Some(Action::Input('q')));
        assert_eq!(dispatch(Mode::Normal(Step::Assist), &press(KeyCode::Char('q'))), Some(Action::Quit));
        assert_eq!(dispatch(Mode::Editing, &press(KeyCode::Backspace)), Some(Action::DeleteChar));
        assert_eq!(dispatch(Mode::Normal(Step::Moves), &press(KeyCode::Backspace)), Some(Action::Undo));
        // Step-scoped keys stay where they belong.
        assert_eq!(dispatch(Mode::Normal(Step::Session), &press(KeyCode::Char('s'))), None);
        assert_eq!(dispatch(Mode::Normal(Step::Moves), &press(KeyCode::Char('s'))), Some(Action::Skip));
        let shifted = KeyEvent::new(KeyCode::Char('?'), KeyModifiers::SHIFT);
        assert_eq!(dispatch(Mode::Normal(Step::Plan), &shifted), Some(Action::Help));
        assert_eq!(dispatch(Mode::Normal(Step::Plan), &press(KeyCode::Char('7'))), Some(Action::GoTo(Step::Validate)));
        assert_eq!(dispatch(Mode::Normal(Step::Plan), &press(KeyCode::Up)), Some(Action::Up));
    }

    #[test]
    fn the_keys_the_screens_name_are_in_the_table() {
        let named = [Action::Confirm, Action::Cancel, Action::NextStep, Action::Assist, Action::Redo];
        for a in named.iter().chain(&[Action::RetrySave, Action::SaveElsewhere, Action::Save, Action::Quit]) {
            assert!(!key_name(a).is_empty(), "{a:?}");
        }
        assert_eq!(key_name(&Action::Redo), "r");
        assert_eq!(key_name(&Action::Save), "C-s");
        assert_eq!(key_name(&Action::Confirm), "Enter");
    }

    #[test]
    fn behind_too_small_only_quit_acts() {
        assert_eq!(gate(true, Action::Confirm), None);
        assert_eq!(gate(true, Action::Quit), Some(Action::Quit));
        assert_eq!(gate(false, Action::Confirm), Some(Action::Confirm));
    }

    #[test]
    fn footer_and_help_come_from_the_table() {
        let hints = footer_hints(Mode::Normal(Step::Moves));
        assert!(hints.contains(&("s", "skip target")));
        assert!(!footer_hints(Mode::Normal(Step::Session)).contains(&("s", "skip target")));
        assert_eq!(help_rows().len(), BINDINGS.len());
        assert!(footer_hints(Mode::Editing).iter().all(|(l, _)| ["Enter", "Esc", "Bksp"].contains(l)));
    }
}
