//! The wire's fields: little-endian numbers read, a packet written, UTF-16 text.

use super::codes::MAX_PACKET;
use thiserror::Error;

/// What can be wrong with bytes received.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WireError {
    #[error(
        "a packet says it is {size} bytes long (lPacketSize); a PacketHeaderT alone is 8 and prrcal reads at most {MAX_PACKET}"
    )]
    BadSize { size: i64 },
    #[error("the answer to {command} is {got} bytes; the header's {rt} is {want}")]
    AnswerSize { command: String, rt: &'static str, got: usize, want: usize },
    #[error("a {what} packet is {got} bytes; the header's {what} is {want}")]
    PacketSize { what: &'static str, got: usize, want: usize },
    #[error("a command packet of {got} bytes for {command}; its CT struct is {want}")]
    CommandSize { command: String, got: usize, want: usize },
}

pub(super) fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

pub(super) fn i32_at(b: &[u8], at: usize) -> i32 {
    u32_at(b, at) as i32
}

pub(super) fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(a)
}

/// A packet's bytes, built member by member.
#[derive(Debug, Default)]
pub(super) struct Writer(pub(super) Vec<u8>);

impl Writer {
    pub(super) fn header(size: usize, kind: u32) -> Writer {
        let mut w = Writer(Vec::with_capacity(size));
        w.u32(size as u32).u32(kind);
        w
    }
    pub(super) fn u32(&mut self, v: u32) -> &mut Writer {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub(super) fn f64(&mut self, v: f64) -> &mut Writer {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
}

/// `cSoftwareVersion[32]`: UTF-16 code units, up to the first 0.
pub fn utf16_text(b: &[u8]) -> String {
    let units: Vec<u16> = b.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])).take_while(|u| *u != 0).collect();
    String::from_utf16_lossy(&units)
}

/// `text` as `cSoftwareVersion[32]` (cut to 31 units and a 0).
pub fn utf16_field(text: &str) -> Vec<u8> {
    let mut units: Vec<u16> = text.encode_utf16().take(31).collect();
    units.resize(32, 0);
    units.iter().flat_map(|u| u.to_le_bytes()).collect()
}
