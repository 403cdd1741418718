//! The byte stream of one handle cut into what the controller acts on: commands (ended by
//! `;` or CR), a program download (after `DL`, up to `\` or Ctrl-Z/Q/D), an array download
//! (after `QD`, up to `\`).
//!
//! Sources: "the user will need to send a Galil command ... followed by a Carriage return
//! (0x0D)" (Galil's socket article); "The semicolon operator allows multiple Galil commands
//! to exist on a single line" (`;` entry); DL: "The file is terminated using <control> Z,
//! <control> Q, <control> D, or \"; QD: "The downloaded array is terminated by a \
//! character". Where they are silent (stated, conservative): LF is ignored outside a
//! download (so CR LF works and LF alone ends nothing); a CR or CR LF right after a
//! download's terminator is part of it; an empty command after `;` is skipped, an empty
//! line is answered (`:`); a line longer than 1,024 bytes is refused as "Input buffer full".

/// Longest command line (bytes) before it is refused.
pub const MAX_LINE: usize = 1024;
/// Largest download (bytes): 4,000 lines of 80 characters and their line ends, with room.
pub const MAX_DOWNLOAD: usize = 1 << 20;

/// One thing to act on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Item {
    /// A command; `line_end` when a CR ended it.
    Command { text: String, line_end: bool },
    /// A program download's text (the terminator removed).
    Download(String),
    /// An array download: its QD command and data.
    ArrayData { cmd: String, data: String },
    /// A line or download too long for the controller's buffer.
    TooLong,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Mode {
    Command,
    Download(Vec<u8>),
    Array(String, Vec<u8>),
}

/// The framer of one handle.
#[derive(Debug, Clone)]
pub struct Framer {
    buf: Vec<u8>,
    mode: Mode,
    at_line_start: bool,
    skip_line: bool,
    swallow_eol: bool,
}

impl Default for Framer {
    fn default() -> Self {
        Framer { buf: Vec::new(), mode: Mode::Command, at_line_start: true, skip_line: false, swallow_eol: false }
    }
}

fn is_dl_end(b: u8) -> bool {
    matches!(b, b'\\' | 0x1A | 0x11 | 0x04)
}

impl Framer {
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete item, if the bytes so far hold one.
    pub fn next_item(&mut self) -> Option<Item> {
        loop {
            if self.swallow_eol {
                match self.buf.first() {
                    Some(b'\r' | b'\n') => {
                        self.buf.remove(0);
                        continue;
                    }
                    Some(_) => self.swallow_eol = false,
                    None => return None,
                }
            }
            match &mut self.mode {
                Mode::Command => {
                    let item = self.command()?;
                    match item {
                        Item::Command { line_end, .. } if self.skip_line => {
                            if line_end {
                                self.skip_line = false;
                            }
                            continue;
                        }
                        other => return Some(other),
                    }
                }
                Mode::Download(_) | Mode::Array(..) => return self.download(),
            }
        }
    }

    /// A download's bytes up to its terminator (`\`, or for a program Ctrl-Z/Q/D too).
    fn download(&mut self) -> Option<Item> {
        let (acc, program) = match &mut self.mode {
            Mode::Download(text) => (text, true),
            Mode::Array(_, data) => (data, false),
            Mode::Command => return None,
        };
        let at = self.buf.iter().position(|b| if program { is_dl_end(*b) } else { *b == b'\\' });
        acc.extend(self.buf.drain(..at.unwrap_or(self.buf.len())));
        if acc.len() > MAX_DOWNLOAD {
            self.mode = Mode::Command;
            self.buf.clear();
            return Some(Item::TooLong);
        }
        at?;
        self.buf.remove(0);
        let text = String::from_utf8_lossy(acc).into_owned();
        let item = match std::mem::replace(&mut self.mode, Mode::Command) {
            Mode::Array(cmd, _) => Item::ArrayData { cmd, data: text },
            _ => Item::Download(text),
        };
        self.swallow_eol = true;
        self.at_line_start = true;
        Some(item)
    }

    fn command(&mut self) -> Option<Item> {
        loop {
            let mut quoted = false;
            let mut end = None;
            for (i, &b) in self.buf.iter().enumerate() {
                match b {
                    b'"' => quoted = !quoted,
                    b';' if !quoted => {
                        end = Some((i, false));
                        break;
                    }
                    b'\r' => {
                        end = Some((i, true));
                        break;
                    }
                    _ => {}
                }
            }
            let Some((i, line_end)) = end else {
                if self.buf.len() > MAX_LINE {
                    self.buf.clear();
                    self.skip_line = true;
                    return Some(Item::TooLong);
                }
                return None;
            };
            let raw: Vec<u8> = self.buf.drain(..=i).take(i).filter(|b| *b != b'\n').collect();
            let text = String::from_utf8_lossy(&raw).trim().to_string();
            let was_start = self.at_line_start;
            self.at_line_start = line_end;
            if text.is_empty() && !(line_end && was_start) {
                continue;
            }
            return Some(Item::Command { text, line_end });
        }
    }

    /// The command just given was DL and the controller took it: what follows is program.
    pub fn enter_download(&mut self) {
        self.mode = Mode::Download(Vec::new());
    }

    /// The command just given was QD: what follows is its data.
    pub fn enter_array_data(&mut self, cmd: String) {
        self.mode = Mode::Array(cmd, Vec::new());
    }

    /// A command failed: the rest of its line is not executed.
    pub fn skip_rest_of_line(&mut self, line_end: bool) {
        if !line_end {
            self.skip_line = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(t: &str, line_end: bool) -> Item {
        Item::Command { text: t.into(), line_end }
    }

    #[test]
    fn commands_end_at_semicolons_and_carriage_returns() {
        let mut f = Framer::default();
        f.push(b"PA 1,2,3;BG ABC\rMG \"a;b\"\r\nTP");
        assert_eq!(f.next_item(), Some(cmd("PA 1,2,3", false)));
        assert_eq!(f.next_item(), Some(cmd("BG ABC", true)));
        assert_eq!(f.next_item(), Some(cmd("MG \"a;b\"", true)));
        assert_eq!(f.next_item(), None, "TP has no CR yet");
        f.push(b"A\r\x12\x16\r\rTP;\r");
        assert_eq!(f.next_item(), Some(cmd("TPA", true)));
        assert_eq!(f.next_item(), Some(cmd("\u{12}\u{16}", true)));
        assert_eq!(f.next_item(), Some(cmd("", true)), "an empty line is answered");
        assert_eq!(f.next_item(), Some(cmd("TP", false)));
        assert_eq!(f.next_item(), None, "a trailing ; adds no command");
        f.push(b"TP\n");
        assert_eq!(f.next_item(), None, "LF alone ends nothing");
    }

    #[test]
    fn downloads_run_to_their_terminators() {
        let mut f = Framer::default();
        f.push(b"DL\r#A\rMG \"x;y\"\rEN\r\\\r\nTP\r");
        assert_eq!(f.next_item(), Some(cmd("DL", true)));
        f.enter_download();
        assert_eq!(f.next_item(), Some(Item::Download("#A\rMG \"x;y\"\rEN\r".into())));
        assert_eq!(f.next_item(), Some(cmd("TP", true)), "the CR LF after \\ belongs to the download");
        f.push(b"DL\r#B\rEN\r\x1A");
        assert_eq!(f.next_item(), Some(cmd("DL", true)));
        f.enter_download();
        assert_eq!(f.next_item(), Some(Item::Download("#B\rEN\r".into())));
        f.push(b"QD QA[],0,2\r1,2\r3\\");
        assert_eq!(f.next_item(), Some(cmd("QD QA[],0,2", true)));
        f.enter_array_data("QD QA[],0,2".into());
        assert_eq!(f.next_item(), Some(Item::ArrayData { cmd: "QD QA[],0,2".into(), data: "1,2\r3".into() }));
    }

    #[test]
    fn a_failed_command_skips_the_rest_of_its_line() {
        let mut f = Framer::default();
        f.push(b"XX;BG A;MO\rTP\r");
        assert_eq!(f.next_item(), Some(cmd("XX", false)));
        f.skip_rest_of_line(false);
        assert_eq!(f.next_item(), Some(cmd("TP", true)));
        f.push(&[b'A'; MAX_LINE + 1]);
        assert_eq!(f.next_item(), Some(Item::TooLong));
        f.push(b"AAA\rTP\r");
        assert_eq!(f.next_item(), Some(cmd("TP", true)), "the rest of the long line is dropped");
    }
}
