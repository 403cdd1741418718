//! Everything that can change the App: key actions (from the key table) and messages
//! (ticks, worker results, rows from a watched tracker file).

use super::state::Step;
use super::worker::WorkerMsg;
use prrcal::measure::TrackerPoint;

/// One input to `update`.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Tab: the next step.
    NextStep,
    /// Shift-Tab: the previous step.
    PrevStep,
    /// A digit: jump to a step.
    GoTo(Step),
    Up,
    Down,
    Left,
    Right,
    /// PgDn / PgUp: the next (previous) page of the step's details panel, or of the help.
    PageDown,
    PageUp,
    /// Enter: capture, confirm, start, or edit the selected field.
    Confirm,
    /// Backspace or `u`: undo the last capture of this step.
    Undo,
    /// `s`: skip the current target (grid moves, validation).
    Skip,
    /// `r`: redo the selected target.
    Redo,
    /// `e`: export the joint-command table (grid plan) or everything (save & export).
    Export,
    /// `a`: the selected parameter takes the assistant value (or the identified one again).
    Assist,
    /// `v`: the plan advisor (predicted accuracy per method).
    Advise,
    /// `i` on step 7: run the ISO 9283 test (repeated cycles to a few poses).
    Iso9283,
    /// `c` on step 7: the ISO 9283 test's cycles, 10 or 30.
    IsoCycles,
    /// `t` on a step that reads the tracker file: take the rows that were in the file before
    /// the step started (offered, never taken by themselves).
    TakeOffered,
    /// `p`: pause or resume an automatic capture run.
    Pause,
    /// `?`: show or hide the help overlay.
    Help,
    /// Ctrl-S.
    Save,
    /// `r` after a failed save: try the save again.
    RetrySave,
    /// `w` after a failed save: type another path and save the session there.
    SaveElsewhere,
    /// `q`: save, then quit.
    Quit,
    /// Esc: close the overlay, cancel an edit.
    Cancel,
    /// A character typed into the field being edited.
    Input(char),
    /// Backspace while editing.
    DeleteChar,
    /// The clock: the simulated stage's delay, the watched file, the status line.
    Tick,
    /// A worker reports (progress, a capture, a result, a failure).
    Worker(WorkerMsg),
    /// New rows appended to the watched tracker file.
    Watched(Vec<TrackerPoint>),
    /// A problem reading the watched tracker file (named in the message).
    WatchError(String),
}
