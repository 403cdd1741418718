//! The status line and the tones that colour it (and the views' notes).

/// A status line message.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    pub text: String,
    pub tone: Tone,
}

/// The meaning of a message or value (mapped to colours by the Theme).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    Info,
    Good,
    Warn,
    Bad,
}
