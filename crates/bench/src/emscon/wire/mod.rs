//! The emScon TPI's bytes on the wire, from Leica's C header `ES_C_API_Def.h` with `Enum.h`
//! ("EmScon TPI/SDK Version V3.6"): little-endian, `#pragma pack (push, 4)` (no member is
//! aligned past 4 bytes, so a `double` after an odd number of 4-byte members is not padded),
//! the header's `long`, `int`, `ES_BOOL` and every `enum` 4 bytes. Every packet begins with a
//! `PacketHeaderT { long lPacketSize; enum ES_DataType type; }`, `lPacketSize` the whole
//! packet's length. A command is an `ES_DT_Command` packet (`BasicCommandCT` and the
//! command's parameters); its answer an `ES_DT_Command` packet beginning with a
//! `BasicCommandRT { header, command, status }`, whole (the command's `...RT` struct) when the
//! status is `ES_RS_AllOK`, and possibly only the `BasicCommandRT` when it is not (the
//! header's `CESAPIReceive::ProcessData` reads only that much of a failed answer). Results,
//! errors and status changes arrive between answers, told apart by `type`.
//!
//! The files: the protocol's numbers (`codes`), fields read and written (`fields`), the commands
//! (`commands`), answers and packets decoded (`answers`).

mod answers;
mod codes;
mod commands;
mod fields;

pub use answers::{
    Packet, SingleMeas, SystemStatus, answer, check_answer, decode, error_packet, packet_size, status_change_packet,
};
pub use codes::{MAX_PACKET, command, data_type, size, status, value};
pub use commands::Command;
pub use fields::{WireError, utf16_field, utf16_text};

#[cfg(test)]
mod tests;
