//! How a Galil controller frames what it sends over Ethernet, read from its documents:
//!
//! - DMC-40x0 user manual, "Controller Response to DATA" / command responses: "The DMC-40x0
//!   returns a : for valid commands and a ? for invalid commands", and "For instructions that
//!   return data, such as Tell Position (TP), the DMC-40x0 will return the data followed by a
//!   carriage return, line feed and : ." (gclib's Python wrapper trims exactly "\r\n:" and a
//!   leading space from every reply.)
//! - DMC-41x3 command reference, `CW`: `CW 1` "will set the MSB of unsolicited message
//!   characters", `CW 2` will not; solicited characters are never changed. The link sets
//!   `CW 1` itself, so that a byte with its top bit set is known unsolicited (skipped on the
//!   command handle), and the message reader clears the top bit whatever the setting.
//! - DMC-41x3 command reference, `TH`: the controller's address, then one line per handle,
//!   `IHA TCP PORT 1050 TO IP ADDRESS 10,51,0,89 PORT 1000` or `IHG AVAILABLE`.
//! - gclib `GMessage()`: unsolicited messages "are unframed byte streams", separated by
//!   newline characters.

/// A command's reply, once complete.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// `:` after nothing (a command without data) or after its data lines.
    Done(String),
    /// `?`: the controller refused the command (`TC1` says why).
    Refused,
}

/// The reply in `buf` if it is complete: `:` or `?` alone, or data ending in CR LF `:`.
/// Returns the reply and how many bytes it took.
pub fn complete_reply(buf: &[u8]) -> Option<(Reply, usize)> {
    match buf.first()? {
        b':' => return Some((Reply::Done(String::new()), 1)),
        b'?' => return Some((Reply::Refused, 1)),
        _ => {}
    }
    let end = buf.windows(3).position(|w| w == b"\r\n:")?;
    let data = String::from_utf8_lossy(&buf[..end]).into_owned();
    Some((Reply::Done(data), end + 3))
}

/// Unsolicited bytes to lines: the top bit cleared (`CW 1`), split at LF, CR dropped. The
/// part after the last LF stays in `pending` until its line is complete.
pub fn message_lines(pending: &mut Vec<u8>, bytes: &[u8]) -> Vec<String> {
    pending.extend(bytes.iter().map(|b| b & 0x7f));
    let mut out = Vec::new();
    while let Some(i) = pending.iter().position(|&b| b == b'\n') {
        let line: Vec<u8> = pending.drain(..=i).collect();
        let text = String::from_utf8_lossy(&line).replace(['\r', '\n'], "");
        if !text.trim().is_empty() {
            out.push(text);
        }
    }
    out
}

/// A handle another client holds, as `TH` lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OtherHandle {
    /// `IHC`.
    pub handle: String,
    /// The rest of its `TH` line (`TCP PORT 1012 TO IP ADDRESS 10,51,0,93 PORT 1002`).
    pub connection: String,
}

impl std::fmt::Display for OtherHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.handle, self.connection)
    }
}

/// The handles of a `TH` reply that are in use and are not `ours` (`IHA`, `IHB`).
pub fn other_handles(th: &str, ours: &[&str]) -> Vec<OtherHandle> {
    th.lines()
        .map(str::trim)
        .filter_map(|l| {
            let (h, rest) = l.split_once(char::is_whitespace)?;
            let rest = rest.trim();
            let is_handle = h.len() == 3 && h.starts_with("IH") && h.as_bytes()[2].is_ascii_uppercase();
            (is_handle && !rest.starts_with("AVAILABLE") && !ours.contains(&h))
                .then(|| OtherHandle { handle: h.to_string(), connection: rest.to_string() })
        })
        .collect()
}

/// The numbers of a list reply (`TP`, `TE`, `TS`, `SC`: ` 200, -10, 0, -110`) or of one
/// value (`MG _BGA`: ` 1.0000`). Hexadecimal (`$0000C8`, a negative `PF`) is read too.
/// Fractions of hexadecimal values are ignored (positions are whole counts).
pub fn numbers(data: &str) -> Option<Vec<f64>> {
    data.split([',', '\n'])
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| match t.strip_prefix('$') {
            Some(h) => {
                let (int, frac) = h.split_once('.').unwrap_or((h, ""));
                // Two's complement in as many bits as digits were printed (`PF -6.0`: 24 bits,
                // the command reference's example prints -10 as $FFFFF6).
                let bits = 4 * int.len() as u32;
                let u = i64::from_str_radix(int, 16).ok().filter(|_| (1..=8).contains(&int.len()))?;
                let i = if u >= 1i64 << (bits - 1) { u - (1i64 << bits) } else { u } as f64;
                let _ = frac;
                Some(i)
            }
            None => t.parse::<f64>().ok().filter(|v| v.is_finite()),
        })
        .collect()
}

/// `TC1`'s answer, `N text` (command reference, `TC`: "the numerical code and
/// human-readable message"), as the code and the text.
pub fn error_code(data: &str) -> (Option<u32>, String) {
    let t = data.trim();
    let digits: String = t.chars().take_while(|c| c.is_ascii_digit()).collect();
    (digits.parse().ok(), t[digits.len()..].trim().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replies_are_framed_as_the_manual_says() {
        // "returns a : for valid commands and a ? for invalid commands"
        assert_eq!(complete_reply(b":"), Some((Reply::Done(String::new()), 1)));
        assert_eq!(complete_reply(b"?"), Some((Reply::Refused, 1)));
        // "the data followed by a carriage return, line feed and :"
        assert_eq!(complete_reply(b" 200, -10, 0, -110\r\n:"), Some((Reply::Done(" 200, -10, 0, -110".into()), 21)));
        // Incomplete data waits for more bytes; a colon inside data does not end it.
        assert_eq!(complete_reply(b" 200, -10"), None);
        assert_eq!(complete_reply(b"a:b\r\n"), None);
        // Several lines of data (ID, TH) end at the one terminator.
        let id = b"FW, DMC4143 Rev 1.3a\r\nDMC, 4103, Rev 11\r\n:";
        assert_eq!(complete_reply(id).unwrap().0, Reply::Done("FW, DMC4143 Rev 1.3a\r\nDMC, 4103, Rev 11".into()));
    }

    #[test]
    fn messages_lose_the_top_bit_and_wait_for_their_newline() {
        let mut pending = Vec::new();
        let cw1: Vec<u8> = b"PRR T 1 2 3 4\r\nPRR T".iter().map(|b| b | 0x80).collect();
        assert_eq!(message_lines(&mut pending, &cw1), vec!["PRR T 1 2 3 4".to_string()]);
        assert_eq!(message_lines(&mut pending, b" 2 5 6 7\r\n"), vec!["PRR T 2 5 6 7".to_string()]);
        assert!(pending.is_empty());
    }

    #[test]
    fn th_names_the_handles_of_other_clients() {
        // The command reference's TH example, with this link on IHA and IHB.
        let th = "CONTROLLER IP ADDRESS 10,51,0,87 ETHERNET ADDRESS 00-50-4C-08-01-1F\r\n\
                  IHA TCP PORT 1050 TO IP ADDRESS 10,51,0,89 PORT 1000 \r\n\
                  IHB TCP PORT 1061 TO IP ADDRESS 10,51,0,89 PORT 1001 \r\n\
                  IHC TCP PORT 1012 TO IP ADDRESS 10,51,0,93 PORT 1002 \r\n\
                  IHG AVAILABLE\r\nIHH AVAILABLE ";
        let o = other_handles(th, &["IHA", "IHB"]);
        assert_eq!(o.len(), 1, "{o:?}");
        assert_eq!(o[0].to_string(), "IHC TCP PORT 1012 TO IP ADDRESS 10,51,0,93 PORT 1002");
        assert!(other_handles(th, &["IHA", "IHB", "IHC"]).is_empty());
    }

    #[test]
    fn lists_values_and_hex_are_read() {
        assert_eq!(numbers(" 200, -10, 0, -110"), Some(vec![200.0, -10.0, 0.0, -110.0]));
        assert_eq!(numbers(" 1.0000"), Some(vec![1.0]));
        assert_eq!(numbers("$0000C8,$FFFFF6"), Some(vec![200.0, -10.0]));
        assert_eq!(numbers(" 12, x"), None);
        assert_eq!(
            error_code("20 Begin not valid with motor off"),
            (
                Some(u32::from(crate::galil::codes::BEGIN_MOTOR_OFF)),
                crate::galil::codes::tc_text(crate::galil::codes::BEGIN_MOTOR_OFF).into()
            )
        );
        assert_eq!(error_code("1 Unrecognized command"), (Some(1), "Unrecognized command".into()));
    }
}
