//! Answers and packets: measurements, system status, packets made and decoded.

use super::codes::{MAX_PACKET, data_type, size, status};
use super::commands::Command;
use super::fields::{WireError, Writer, f64_at, i32_at, u32_at};

/// `SingleMeasResultT`, in the units and coordinate system set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleMeas {
    /// `packetInfo.status`.
    pub status: u32,
    pub meas_mode: u32,
    pub is_try_mode: bool,
    pub val: [f64; 3],
    pub std: [f64; 3],
    pub std_total: f64,
    pub pointing_error: [f64; 3],
    pub apriori_std: [f64; 3],
    pub apriori_std_total: f64,
    pub temperature: f64,
    pub pressure: f64,
    pub humidity: f64,
}

impl SingleMeas {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::header(size::SINGLE_MEAS_RESULT, data_type::SINGLE_MEAS_RESULT);
        w.u32(self.status).u32(self.meas_mode).u32(self.is_try_mode as u32);
        let doubles = [
            self.val[0],
            self.val[1],
            self.val[2],
            self.std[0],
            self.std[1],
            self.std[2],
            self.std_total,
            self.pointing_error[0],
            self.pointing_error[1],
            self.pointing_error[2],
            self.apriori_std[0],
            self.apriori_std[1],
            self.apriori_std[2],
            self.apriori_std_total,
            self.temperature,
            self.pressure,
            self.humidity,
        ];
        for d in doubles {
            w.f64(d);
        }
        debug_assert_eq!(w.0.len(), size::SINGLE_MEAS_RESULT);
        w.0
    }

    pub(super) fn decode(b: &[u8]) -> SingleMeas {
        let d = |k: usize| f64_at(b, 20 + 8 * k);
        SingleMeas {
            status: u32_at(b, 8),
            meas_mode: u32_at(b, 12),
            is_try_mode: u32_at(b, 16) != 0,
            val: [d(0), d(1), d(2)],
            std: [d(3), d(4), d(5)],
            std_total: d(6),
            pointing_error: [d(7), d(8), d(9)],
            apriori_std: [d(10), d(11), d(12)],
            apriori_std_total: d(13),
            temperature: d(14),
            pressure: d(15),
            humidity: d(16),
        }
    }
}

/// `GetSystemStatusRT` after its `BasicCommandRT`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SystemStatus {
    pub last_result_status: u32,
    pub tracker_processor_status: u32,
    pub laser_status: u32,
    pub adm_status: u32,
    /// `ESVersionNumberT`: major, minor, build.
    pub es_version: [i32; 3],
    pub weather_monitor_status: u32,
    pub flags: i32,
    pub tracker_serial_number: i32,
}

impl SystemStatus {
    /// The members after `BasicCommandRT`, in order.
    pub fn encode_body(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.u32(self.last_result_status).u32(self.tracker_processor_status).u32(self.laser_status).u32(self.adm_status);
        for v in self.es_version {
            w.u32(v as u32);
        }
        w.u32(self.weather_monitor_status).u32(self.flags as u32).u32(self.tracker_serial_number as u32);
        w.0
    }

    pub fn decode_body(b: &[u8]) -> SystemStatus {
        SystemStatus {
            last_result_status: u32_at(b, 0),
            tracker_processor_status: u32_at(b, 4),
            laser_status: u32_at(b, 8),
            adm_status: u32_at(b, 12),
            es_version: [i32_at(b, 16), i32_at(b, 20), i32_at(b, 24)],
            weather_monitor_status: u32_at(b, 28),
            flags: i32_at(b, 32),
            tracker_serial_number: i32_at(b, 36),
        }
    }
}

/// An answer packet (`BasicCommandRT` and the RT's members after it).
pub fn answer(command: u32, status: u32, body: &[u8]) -> Vec<u8> {
    let mut w = Writer::header(size::BASIC_COMMAND_RT + body.len(), data_type::COMMAND);
    w.u32(command).u32(status);
    w.0.extend_from_slice(body);
    w.0
}

/// An `ErrorResponseT`.
pub fn error_packet(command: u32, status: u32) -> Vec<u8> {
    let mut w = Writer::header(size::ERROR_RESPONSE, data_type::ERROR);
    w.u32(command).u32(status);
    w.0
}

/// A `SystemStatusChangeT`.
pub fn status_change_packet(change: u32) -> Vec<u8> {
    let mut w = Writer::header(size::SYSTEM_STATUS_CHANGE, data_type::SYSTEM_STATUS_CHANGE);
    w.u32(change);
    w.0
}

/// One packet received, told apart by its `type`.
#[derive(Debug, Clone, PartialEq)]
pub enum Packet {
    /// An `ES_DT_Command` answer: its command and status, and the RT's members after the
    /// `BasicCommandRT` (`size`: the whole packet).
    Answer {
        command: u32,
        status: u32,
        body: Vec<u8>,
        size: usize,
    },
    /// `ErrorResponseT`.
    Error {
        command: u32,
        status: u32,
    },
    SingleMeas(SingleMeas),
    /// `SystemStatusChangeT`.
    StatusChange(u32),
    /// Any other type (a reflector position, a probe result...): its type and size.
    Other {
        kind: u32,
        size: usize,
    },
}

/// The packet's length from its first 4 bytes, checked.
pub fn packet_size(first4: [u8; 4]) -> Result<usize, WireError> {
    let n = i32::from_le_bytes(first4) as i64;
    if n < size::PACKET_HEADER as i64 || n > MAX_PACKET as i64 {
        return Err(WireError::BadSize { size: n });
    }
    Ok(n as usize)
}

/// A whole packet (`b.len()` its `lPacketSize`) told apart by type, every fixed-size
/// struct's length checked.
pub fn decode(b: &[u8]) -> Result<Packet, WireError> {
    let kind = u32_at(b, 4);
    let exact = |what: &'static str, want: usize| -> Result<(), WireError> {
        if b.len() == want { Ok(()) } else { Err(WireError::PacketSize { what, got: b.len(), want }) }
    };
    Ok(match kind {
        data_type::COMMAND => {
            if b.len() < size::BASIC_COMMAND_RT {
                return Err(WireError::PacketSize {
                    what: "BasicCommandRT",
                    got: b.len(),
                    want: size::BASIC_COMMAND_RT,
                });
            }
            Packet::Answer {
                command: u32_at(b, 8),
                status: u32_at(b, 12),
                body: b[size::BASIC_COMMAND_RT..].to_vec(),
                size: b.len(),
            }
        }
        data_type::ERROR => {
            exact("ErrorResponseT", size::ERROR_RESPONSE)?;
            Packet::Error { command: u32_at(b, 8), status: u32_at(b, 12) }
        }
        data_type::SINGLE_MEAS_RESULT => {
            exact("SingleMeasResultT", size::SINGLE_MEAS_RESULT)?;
            Packet::SingleMeas(SingleMeas::decode(b))
        }
        data_type::SYSTEM_STATUS_CHANGE => {
            exact("SystemStatusChangeT", size::SYSTEM_STATUS_CHANGE)?;
            Packet::StatusChange(u32_at(b, 8))
        }
        other => Packet::Other { kind: other, size: b.len() },
    })
}

/// An answer's length checked against its command's RT: whole when the status is OK, at
/// least a `BasicCommandRT` when it is not.
pub fn check_answer(cmd: &Command, status: u32, got: usize) -> Result<(), WireError> {
    let (want, rt) = cmd.answer();
    if (status == status::ALL_OK && got != want) || got < size::BASIC_COMMAND_RT || got > want {
        return Err(WireError::AnswerSize { command: cmd.name(), rt, got, want });
    }
    Ok(())
}
