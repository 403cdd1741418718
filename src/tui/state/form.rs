//! A small form: labelled fields that are choices, text, or numbers validated inline.
//! Used by the session step, the grid plan and manual entry.

use prrcal::files::parse_finite;

/// What a field holds.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldKind {
    /// One of a few options, cycled with Left/Right.
    Choice { options: Vec<String>, index: usize },
    /// Free text (Enter edits).
    Text,
    /// A finite number within [min, max] in `unit` (Enter edits).
    Number { unit: &'static str, min: f64, max: f64 },
    /// Comma-separated finite numbers within [min, max] (Enter edits).
    NumberList { unit: &'static str, min: f64, max: f64 },
}

/// One field: its label, kind and committed text.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub label: &'static str,
    pub kind: FieldKind,
    /// The committed value as text (choices: the option).
    pub text: String,
    /// Not shown and skipped by Up/Down (a setting another choice makes moot).
    pub hidden: bool,
}

impl Field {
    pub fn choice(label: &'static str, options: &[&str], index: usize) -> Field {
        let options: Vec<String> = options.iter().map(|s| s.to_string()).collect();
        let text = options[index].clone();
        Field { label, kind: FieldKind::Choice { options, index }, text, hidden: false }
    }

    pub fn text(label: &'static str, value: &str) -> Field {
        Field { label, kind: FieldKind::Text, text: value.to_string(), hidden: false }
    }

    pub fn number(label: &'static str, value: f64, unit: &'static str, min: f64, max: f64) -> Field {
        Field { label, kind: FieldKind::Number { unit, min, max }, text: format!("{value}"), hidden: false }
    }

    pub fn number_list(label: &'static str, value: &str, unit: &'static str, min: f64, max: f64) -> Field {
        Field { label, kind: FieldKind::NumberList { unit, min, max }, text: value.to_string(), hidden: false }
    }

    /// The unit shown after the value.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            FieldKind::Number { unit, .. } | FieldKind::NumberList { unit, .. } => unit,
            _ => "",
        }
    }

    /// Check a candidate text for this field: Ok(normalised text) or a message saying what
    /// was expected.
    pub fn validate(&self, candidate: &str) -> Result<String, String> {
        let t = candidate.trim();
        match &self.kind {
            FieldKind::Choice { options, .. } => {
                options.iter().find(|o| o.as_str() == t).cloned().ok_or_else(|| format!("expected one of {options:?}"))
            }
            FieldKind::Text => Ok(t.to_string()),
            FieldKind::Number { min, max, unit } => number_in(t, *min, *max, unit).map(|v| format!("{v}")),
            FieldKind::NumberList { min, max, unit } => {
                let vs: Result<Vec<f64>, String> =
                    t.split(',').map(|p| number_in(p.trim(), *min, *max, unit)).collect();
                let vs = vs?;
                if vs.is_empty() {
                    return Err("expected at least one number".into());
                }
                Ok(vs.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(","))
            }
        }
    }

    /// Check a number for this field (a value from a file, not typed): Ok(it) when the field
    /// would accept it typed, or what was expected.
    pub fn check_number(&self, v: f64) -> Result<f64, String> {
        match self.kind {
            FieldKind::Number { min, max, unit } | FieldKind::NumberList { min, max, unit } => {
                number_in(&format!("{v}"), min, max, unit)
            }
            _ => Err(format!("`{}` is not a number field", self.label)),
        }
    }

    /// The committed number (numbers only).
    pub fn value(&self) -> Option<f64> {
        parse_finite(&self.text).ok()
    }

    /// The committed numbers (number lists).
    pub fn values(&self) -> Vec<f64> {
        self.text.split(',').filter_map(|p| parse_finite(p.trim()).ok()).collect()
    }

    /// Index of the chosen option (choices only).
    pub fn choice_index(&self) -> usize {
        match self.kind {
            FieldKind::Choice { index, .. } => index,
            _ => 0,
        }
    }

    fn cycle(&mut self, delta: isize) -> bool {
        if let FieldKind::Choice { options, index } = &mut self.kind {
            let n = options.len() as isize;
            *index = ((*index as isize + delta).rem_euclid(n)) as usize;
            self.text = options[*index].clone();
            true
        } else {
            false
        }
    }
}

fn number_in(t: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    let v = parse_finite(t)?;
    if v < min || v > max {
        return Err(format!("{v} is outside {min} .. {max} {unit}"));
    }
    Ok(v)
}

/// A list of fields with a cursor and at most one field being edited.
#[derive(Debug, Clone, PartialEq)]
pub struct Form {
    pub fields: Vec<Field>,
    pub cursor: usize,
    /// The text being typed into the field under the cursor.
    pub editing: Option<String>,
    /// The last validation failure: (field index, message). Shown in place.
    pub error: Option<(usize, String)>,
    /// The edit buffer still holds the old value (or placeholder) untouched: the first
    /// character typed replaces it, Backspace edits it.
    pub fresh: bool,
}

/// What a key did to a form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormEvent {
    /// Nothing the caller needs to act on.
    Unchanged,
    /// A value was committed (edited or cycled).
    Changed(usize),
    /// Enter on a field that cannot be edited (a choice): the caller may treat it as "go".
    Activated,
}

impl Form {
    pub fn new(fields: Vec<Field>) -> Form {
        Form { fields, cursor: 0, editing: None, error: None, fresh: false }
    }

    pub fn is_editing(&self) -> bool {
        self.editing.is_some()
    }

    pub fn up(&mut self) {
        if !self.is_editing()
            && let Some(i) = (0..self.cursor).rev().find(|&i| !self.fields[i].hidden)
        {
            self.cursor = i;
        }
    }

    pub fn down(&mut self) {
        if !self.is_editing()
            && let Some(i) = (self.cursor + 1..self.fields.len()).find(|&i| !self.fields[i].hidden)
        {
            self.cursor = i;
        }
    }

    /// Show only the fields `shown` says yes to; the cursor moves off a field that hides.
    pub fn show_only(&mut self, shown: impl Fn(&str) -> bool) {
        for f in &mut self.fields {
            f.hidden = !shown(f.label);
        }
        if self.fields.get(self.cursor).is_some_and(|f| f.hidden) {
            self.down();
            if self.fields[self.cursor].hidden {
                self.up();
            }
        }
    }

    /// The fields shown, in order.
    pub fn visible(&self) -> impl Iterator<Item = (usize, &Field)> {
        self.fields.iter().enumerate().filter(|(_, f)| !f.hidden)
    }

    /// Left/Right on a choice.
    pub fn cycle(&mut self, delta: isize) -> FormEvent {
        if self.is_editing() {
            return FormEvent::Unchanged;
        }
        if self.fields[self.cursor].cycle(delta) { FormEvent::Changed(self.cursor) } else { FormEvent::Unchanged }
    }

    /// Enter: start editing, or commit the edit (validated inline).
    pub fn confirm(&mut self) -> FormEvent {
        let i = self.cursor;
        match self.editing.take() {
            Some(buf) => match self.fields[i].validate(&buf) {
                Ok(v) => {
                    self.fields[i].text = v;
                    self.error = None;
                    FormEvent::Changed(i)
                }
                Err(msg) => {
                    self.error = Some((i, msg));
                    self.editing = Some(buf);
                    FormEvent::Unchanged
                }
            },
            None => match self.fields[i].kind {
                FieldKind::Choice { .. } => FormEvent::Activated,
                _ => {
                    self.editing = Some(self.fields[i].text.clone());
                    self.fresh = true;
                    FormEvent::Unchanged
                }
            },
        }
    }

    pub fn cancel(&mut self) {
        self.editing = None;
        self.error = None;
    }

    pub fn input(&mut self, ch: char) {
        if let Some(b) = &mut self.editing {
            if std::mem::take(&mut self.fresh) {
                b.clear();
            }
            b.push(ch);
        }
    }

    pub fn delete_char(&mut self) {
        self.fresh = false;
        if let Some(b) = &mut self.editing {
            b.pop();
        }
    }

    /// The accepted range of a number field, in words (for beside the field).
    pub fn range_hint(&self, i: usize) -> Option<String> {
        match self.fields.get(i)?.kind {
            FieldKind::Number { min, max, unit } | FieldKind::NumberList { min, max, unit } => {
                Some(format!("{min} .. {max} {unit}"))
            }
            _ => None,
        }
    }

    /// The field labelled `label`; a label the form does not have is an empty text field
    /// (no value, no choice), never another field's.
    pub fn get(&self, label: &str) -> &Field {
        static UNKNOWN: Field = Field { label: "", kind: FieldKind::Text, text: String::new(), hidden: true };
        self.fields.iter().find(|f| f.label == label).unwrap_or(&UNKNOWN)
    }

    /// Choose `value` in the choice field `label` (nothing when it is not one of its options).
    pub fn set_choice(&mut self, label: &str, value: &str) {
        if let Some(f) = self.fields.iter_mut().find(|f| f.label == label)
            && let FieldKind::Choice { options, index } = &mut f.kind
            && let Some(i) = options.iter().position(|o| o == value)
        {
            *index = i;
            f.text = value.to_string();
        }
    }

    /// Set the text of field `label`.
    pub fn set_text(&mut self, label: &str, value: String) {
        if let Some(f) = self.fields.iter_mut().find(|f| f.label == label) {
            f.text = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_label_is_no_field_not_the_first() {
        let f = Form::new(vec![Field::number("radius", 10.0, "mm", 0.5, 18.0), Field::text("operator", "ann")]);
        assert_eq!(f.get("operator").text, "ann");
        let none = f.get("radious");
        assert_eq!((none.text.as_str(), none.value(), none.choice_index()), ("", None, 0));
    }

    #[test]
    fn numbers_are_validated_inline_and_kept_on_error() {
        let mut f = Form::new(vec![Field::number("radius", 10.0, "mm", 0.5, 18.0)]);
        assert_eq!(f.confirm(), FormEvent::Unchanged);
        f.editing = Some(String::new());
        "abc".chars().for_each(|c| f.input(c));
        assert_eq!(f.confirm(), FormEvent::Unchanged);
        let (_, msg) = f.error.clone().unwrap();
        assert!(msg.contains("not a number"), "{msg}");
        assert_eq!(f.editing.as_deref(), Some("abc"), "the typed text stays for correction");
        f.editing = Some("25".into());
        f.confirm();
        assert!(f.error.as_ref().unwrap().1.contains("outside 0.5 .. 18 mm"));
        f.editing = Some("12.5".into());
        assert_eq!(f.confirm(), FormEvent::Changed(0));
        assert_eq!(f.fields[0].value(), Some(12.5));
        assert!(f.error.is_none());
        // Enter on a value, then typing: the typed number replaces it (no "12.57").
        f.confirm();
        f.input('7');
        assert_eq!(f.editing.as_deref(), Some("7"));
        // Backspace first edits the old value instead.
        f.cancel();
        f.confirm();
        f.delete_char();
        f.input('5');
        assert_eq!(f.editing.as_deref(), Some("12.5"));
        assert_eq!(f.range_hint(0).as_deref(), Some("0.5 .. 18 mm"));
    }

    #[test]
    fn lists_and_choices() {
        let mut f = Form::new(vec![
            Field::number_list("theta", "60", "deg", 0.0, 120.0),
            Field::choice("bench", &["simulated", "manual"], 0),
        ]);
        f.confirm();
        f.editing = Some("57, 60,63".into());
        assert_eq!(f.confirm(), FormEvent::Changed(0));
        assert_eq!(f.fields[0].values(), vec![57.0, 60.0, 63.0]);
        f.editing = Some("57,nan".into());
        f.confirm();
        assert!(f.error.is_some());
        f.cancel();
        f.down();
        assert_eq!(f.cycle(1), FormEvent::Changed(1));
        assert_eq!(f.fields[1].text, "manual");
        assert_eq!(f.cycle(1), FormEvent::Changed(1));
        assert_eq!(f.fields[1].choice_index(), 0);
        assert_eq!(f.confirm(), FormEvent::Activated);
    }
}
