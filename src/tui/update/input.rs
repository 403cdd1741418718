//! Keys every step reads the same way: form editing, manual entry, a list's cursor.

use crate::tui::action::Action;
use crate::tui::state::{Field, Form, FormEvent};

/// Form keys common to every form. Returns what the form did.
pub fn form_key(form: &mut Form, action: &Action) -> Option<FormEvent> {
    match action {
        Action::Up => form.up(),
        Action::Down => form.down(),
        Action::Left => return Some(form.cycle(-1)),
        Action::Right => return Some(form.cycle(1)),
        Action::Confirm => return Some(form.confirm()),
        Action::Cancel => form.cancel(),
        Action::Input(c) => form.input(*c),
        Action::DeleteChar => form.delete_char(),
        _ => return None,
    }
    Some(FormEvent::Unchanged)
}

/// A key on a manual-entry form: what the form did, and every field's value once the
/// last one is committed (each committed field before it goes straight on to the next).
pub fn manual_entry(form: &mut Form, action: &Action) -> (Option<FormEvent>, Option<Vec<f64>>) {
    let event = form_key(form, action);
    if let Some(FormEvent::Changed(i)) = event {
        if i + 1 < form.fields.len() {
            form.cursor = i + 1;
            form.editing = Some(String::new());
        } else {
            form.cursor = 0;
            return (event, Some(form.fields.iter().filter_map(Field::value).collect()));
        }
    }
    (event, None)
}

/// Up or Down on a list of `len` rows.
pub fn move_cursor(cursor: usize, len: usize, action: &Action) -> usize {
    if *action == Action::Up { cursor.saturating_sub(1) } else { (cursor + 1).min(len - 1) }
}
