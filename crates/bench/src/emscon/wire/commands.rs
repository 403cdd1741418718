//! The commands sent to the tracker, encoded and decoded.

use super::codes::{command, data_type, size};
use super::fields::{WireError, Writer, f64_at, i32_at, u32_at};

/// A command prrcal sends (its `...CT` struct).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    Initialize,
    GetSystemStatus,
    GetSystemSoftwareVersion,
    /// `SystemUnitsDataT`: length, angle, temperature, pressure, humidity units.
    SetUnits([u32; 5]),
    SetMeasurementMode(u32),
    SetCoordinateSystemType(u32),
    /// `StationaryModeDataT`: lMeasTime (ms), bUseADM.
    SetStationaryModeParams {
        meas_time_ms: i32,
        use_adm: bool,
    },
    /// `SearchParamsDataT`: dSearchRadius (length unit), lTimeOut (ms).
    SetSearchParams {
        radius: f64,
        timeout_ms: i32,
    },
    /// Point the beam at a position of the coordinate system set.
    GoPosition {
        xyz: [f64; 3],
        use_adm: bool,
    },
    /// Search the reflector near where the beam points; `approx_distance`: 0 when unknown.
    FindReflector {
        approx_distance: f64,
    },
    StartMeasurement,
    StopMeasurement,
    /// `ES_StatisticMode` of stationary and of continuous measurements.
    SetStatisticMode {
        stationary: u32,
        continuous: u32,
    },
}

impl Command {
    /// `enum ES_Command`.
    pub fn code(&self) -> u32 {
        use command::*;
        match self {
            Command::Initialize => INITIALIZE,
            Command::GetSystemStatus => GET_SYSTEM_STATUS,
            Command::GetSystemSoftwareVersion => GET_SYSTEM_SOFTWARE_VERSION,
            Command::SetUnits(_) => SET_UNITS,
            Command::SetMeasurementMode(_) => SET_MEASUREMENT_MODE,
            Command::SetCoordinateSystemType(_) => SET_COORDINATE_SYSTEM_TYPE,
            Command::SetStationaryModeParams { .. } => SET_STATIONARY_MODE_PARAMS,
            Command::SetSearchParams { .. } => SET_SEARCH_PARAMS,
            Command::GoPosition { .. } => GO_POSITION,
            Command::FindReflector { .. } => FIND_REFLECTOR,
            Command::StartMeasurement => START_MEASUREMENT,
            Command::StopMeasurement => STOP_MEASUREMENT,
            Command::SetStatisticMode { .. } => SET_STATISTIC_MODE,
        }
    }

    /// The size of its `...CT` struct.
    pub fn size(&self) -> usize {
        match self {
            Command::Initialize
            | Command::GetSystemStatus
            | Command::GetSystemSoftwareVersion
            | Command::StartMeasurement
            | Command::StopMeasurement => size::BASIC_COMMAND_CT,
            Command::SetStatisticMode { .. } => size::SET_STATISTIC_MODE_CT,
            Command::SetUnits(_) => size::SET_UNITS_CT,
            Command::SetMeasurementMode(_) => size::SET_MEASUREMENT_MODE_CT,
            Command::SetCoordinateSystemType(_) => size::SET_COORDINATE_SYSTEM_TYPE_CT,
            Command::SetStationaryModeParams { .. } => size::SET_STATIONARY_MODE_PARAMS_CT,
            Command::SetSearchParams { .. } => size::SET_SEARCH_PARAMS_CT,
            Command::GoPosition { .. } => size::GO_POSITION_CT,
            Command::FindReflector { .. } => size::FIND_REFLECTOR_CT,
        }
    }

    /// The size and name of its whole `...RT` answer.
    pub fn answer(&self) -> (usize, &'static str) {
        match self {
            Command::GetSystemStatus => (size::GET_SYSTEM_STATUS_RT, "GetSystemStatusRT"),
            Command::GetSystemSoftwareVersion => (size::GET_SYSTEM_SOFTWARE_VERSION_RT, "GetSystemSoftwareVersionRT"),
            Command::Initialize => (size::BASIC_COMMAND_RT, "InitializeRT"),
            Command::SetUnits(_) => (size::BASIC_COMMAND_RT, "SetUnitsRT"),
            Command::SetMeasurementMode(_) => (size::BASIC_COMMAND_RT, "SetMeasurementModeRT"),
            Command::SetCoordinateSystemType(_) => (size::BASIC_COMMAND_RT, "SetCoordinateSystemTypeRT"),
            Command::SetStationaryModeParams { .. } => (size::BASIC_COMMAND_RT, "SetStationaryModeParamsRT"),
            Command::SetSearchParams { .. } => (size::BASIC_COMMAND_RT, "SetSearchParamsRT"),
            Command::GoPosition { .. } => (size::BASIC_COMMAND_RT, "GoPositionRT"),
            Command::FindReflector { .. } => (size::BASIC_COMMAND_RT, "FindReflectorRT"),
            Command::StartMeasurement => (size::BASIC_COMMAND_RT, "StartMeasurementRT"),
            Command::StopMeasurement => (size::BASIC_COMMAND_RT, "StopMeasurementRT"),
            Command::SetStatisticMode { .. } => (size::BASIC_COMMAND_RT, "SetStatisticModeRT"),
        }
    }

    pub fn name(&self) -> String {
        command::name(self.code())
    }

    /// The packet: `BasicCommandCT` and the parameters, in the header's member order.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::header(self.size(), data_type::COMMAND);
        w.u32(self.code());
        match *self {
            Command::Initialize
            | Command::GetSystemStatus
            | Command::GetSystemSoftwareVersion
            | Command::StartMeasurement
            | Command::StopMeasurement => {}
            Command::SetStatisticMode { stationary, continuous } => {
                w.u32(stationary).u32(continuous);
            }
            Command::SetUnits(u) => {
                for v in u {
                    w.u32(v);
                }
            }
            Command::SetMeasurementMode(v) | Command::SetCoordinateSystemType(v) => {
                w.u32(v);
            }
            Command::SetStationaryModeParams { meas_time_ms, use_adm } => {
                w.u32(meas_time_ms as u32).u32(use_adm as u32);
            }
            Command::SetSearchParams { radius, timeout_ms } => {
                w.f64(radius).u32(timeout_ms as u32);
            }
            Command::GoPosition { xyz, use_adm } => {
                w.f64(xyz[0]).f64(xyz[1]).f64(xyz[2]).u32(use_adm as u32);
            }
            Command::FindReflector { approx_distance } => {
                w.f64(approx_distance);
            }
        }
        debug_assert_eq!(w.0.len(), self.size());
        w.0
    }

    /// A command packet read back (the simulated tracker's side); `Ok(None)`: a command
    /// prrcal does not send, answered `ES_RS_NotImplemented` by its code.
    pub fn decode(b: &[u8]) -> Result<Option<Command>, WireError> {
        let code = u32_at(b, 8);
        let get = |n: usize| -> Result<(), WireError> {
            if b.len() == n {
                Ok(())
            } else {
                Err(WireError::CommandSize { command: command::name(code), got: b.len(), want: n })
            }
        };
        use command::*;
        let c = match code {
            INITIALIZE => Command::Initialize,
            GET_SYSTEM_STATUS => Command::GetSystemStatus,
            GET_SYSTEM_SOFTWARE_VERSION => Command::GetSystemSoftwareVersion,
            START_MEASUREMENT => Command::StartMeasurement,
            STOP_MEASUREMENT => Command::StopMeasurement,
            SET_STATISTIC_MODE => {
                get(size::SET_STATISTIC_MODE_CT)?;
                Command::SetStatisticMode { stationary: u32_at(b, 12), continuous: u32_at(b, 16) }
            }
            SET_UNITS => {
                get(size::SET_UNITS_CT)?;
                Command::SetUnits([0, 1, 2, 3, 4].map(|k| u32_at(b, 12 + 4 * k)))
            }
            SET_MEASUREMENT_MODE => {
                get(size::SET_MEASUREMENT_MODE_CT)?;
                Command::SetMeasurementMode(u32_at(b, 12))
            }
            SET_COORDINATE_SYSTEM_TYPE => {
                get(size::SET_COORDINATE_SYSTEM_TYPE_CT)?;
                Command::SetCoordinateSystemType(u32_at(b, 12))
            }
            SET_STATIONARY_MODE_PARAMS => {
                get(size::SET_STATIONARY_MODE_PARAMS_CT)?;
                Command::SetStationaryModeParams { meas_time_ms: i32_at(b, 12), use_adm: u32_at(b, 16) != 0 }
            }
            SET_SEARCH_PARAMS => {
                get(size::SET_SEARCH_PARAMS_CT)?;
                Command::SetSearchParams { radius: f64_at(b, 12), timeout_ms: i32_at(b, 20) }
            }
            GO_POSITION => {
                get(size::GO_POSITION_CT)?;
                Command::GoPosition { xyz: [f64_at(b, 12), f64_at(b, 20), f64_at(b, 28)], use_adm: u32_at(b, 36) != 0 }
            }
            FIND_REFLECTOR => {
                get(size::FIND_REFLECTOR_CT)?;
                Command::FindReflector { approx_distance: f64_at(b, 12) }
            }
            _ => return Ok(None),
        };
        if matches!(
            c,
            Command::Initialize
                | Command::GetSystemStatus
                | Command::GetSystemSoftwareVersion
                | Command::StartMeasurement
                | Command::StopMeasurement
        ) {
            get(size::BASIC_COMMAND_CT)?;
        }
        Ok(Some(c))
    }
}
