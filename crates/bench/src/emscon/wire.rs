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

use thiserror::Error;

/// `enum ES_DataType`.
pub mod data_type {
    pub const COMMAND: u32 = 0; // ES_DT_Command
    pub const ERROR: u32 = 1; // ES_DT_Error
    pub const SINGLE_MEAS_RESULT: u32 = 2; // ES_DT_SingleMeasResult
    pub const REFLECTOR_POS_RESULT: u32 = 7; // ES_DT_ReflectorPosResult
    pub const SYSTEM_STATUS_CHANGE: u32 = 8; // ES_DT_SystemStatusChange
}

/// `enum ES_Command`: the commands prrcal sends.
pub mod command {
    pub const GET_SYSTEM_STATUS: u32 = 1; // ES_C_GetSystemStatus
    pub const SET_UNITS: u32 = 5; // ES_C_SetUnits
    pub const INITIALIZE: u32 = 7; // ES_C_Initialize
    pub const SET_MEASUREMENT_MODE: u32 = 24; // ES_C_SetMeasurementMode
    pub const SET_COORDINATE_SYSTEM_TYPE: u32 = 26; // ES_C_SetCoordinateSystemType
    pub const SET_STATIONARY_MODE_PARAMS: u32 = 28; // ES_C_SetStationaryModeParams
    pub const SET_SEARCH_PARAMS: u32 = 43; // ES_C_SetSearchParams
    pub const START_MEASUREMENT: u32 = 49; // ES_C_StartMeasurement
    pub const STOP_MEASUREMENT: u32 = 52; // ES_C_StopMeasurement
    pub const SET_STATISTIC_MODE: u32 = 80; // ES_C_SetStatisticMode
    pub const GO_POSITION: u32 = 55; // ES_C_GoPosition
    pub const FIND_REFLECTOR: u32 = 63; // ES_C_FindReflector
    pub const GET_SYSTEM_SOFTWARE_VERSION: u32 = 142; // ES_C_GetSystemSoftwareVersion

    /// The header's name of a command code.
    pub fn name(code: u32) -> String {
        let n = match code {
            GET_SYSTEM_STATUS => "ES_C_GetSystemStatus",
            SET_UNITS => "ES_C_SetUnits",
            INITIALIZE => "ES_C_Initialize",
            SET_MEASUREMENT_MODE => "ES_C_SetMeasurementMode",
            SET_COORDINATE_SYSTEM_TYPE => "ES_C_SetCoordinateSystemType",
            SET_STATIONARY_MODE_PARAMS => "ES_C_SetStationaryModeParams",
            SET_SEARCH_PARAMS => "ES_C_SetSearchParams",
            START_MEASUREMENT => "ES_C_StartMeasurement",
            STOP_MEASUREMENT => "ES_C_StopMeasurement",
            SET_STATISTIC_MODE => "ES_C_SetStatisticMode",
            GO_POSITION => "ES_C_GoPosition",
            FIND_REFLECTOR => "ES_C_FindReflector",
            GET_SYSTEM_SOFTWARE_VERSION => "ES_C_GetSystemSoftwareVersion",
            other => return format!("command {other}"),
        };
        n.to_string()
    }
}

/// `enum ES_ResultStatus`: the values prrcal tells apart (every other is named by number).
pub mod status {
    pub const ALL_OK: u32 = 0; // ES_RS_AllOK
    pub const SERVER_BUSY: u32 = 1; // ES_RS_ServerBusy
    pub const NOT_IMPLEMENTED: u32 = 2; // ES_RS_NotImplemented
    pub const WRONG_PARAMETER: u32 = 3; // ES_RS_WrongParameter
    pub const NO_TP_FOUND: u32 = 26; // ES_RS_NoTPFound
    pub const USAGE_CONFLICT: u32 = 35; // ES_RS_UsageConflict
    pub const UNKNOWN: u32 = 36; // ES_RS_Unknown
    pub const NO_TRACKER_CONNECTED: u32 = 38; // ES_RS_NoTrackerConnected
    pub const TRACKER_NOT_INITIALIZED: u32 = 39; // ES_RS_TrackerNotInitialized
    /// `ES_API_ERROR_OFFSET` (10000) + 9.
    pub const NO_STATIONARY_RESULT: u32 = 10_009; // ES_RS_NoStationaryResult
    pub const MULTI_CONNECTIONS_NOT_ALLOWED: u32 = 10_011; // ES_RS_MultiConnectionsNotAllowed
    pub const SENSOR_NOT_STABLE: u32 = 10_013; // ES_RS_SensorNotStable
    pub const SYSTEM_NOT_READY_FOR_MEASUREMENT: u32 = 10_014; // ES_RS_SystemNotReadyForMeasurement

    /// The header's name of a status.
    pub fn name(code: u32) -> String {
        let n = match code {
            ALL_OK => "ES_RS_AllOK",
            SERVER_BUSY => "ES_RS_ServerBusy (a command is pending)",
            NOT_IMPLEMENTED => "ES_RS_NotImplemented",
            WRONG_PARAMETER => "ES_RS_WrongParameter",
            NO_TP_FOUND => "ES_RS_NoTPFound (no tracker processor)",
            USAGE_CONFLICT => "ES_RS_UsageConflict",
            UNKNOWN => "ES_RS_Unknown",
            NO_TRACKER_CONNECTED => "ES_RS_NoTrackerConnected",
            TRACKER_NOT_INITIALIZED => "ES_RS_TrackerNotInitialized",
            NO_STATIONARY_RESULT => "ES_RS_NoStationaryResult (no reflector measured: beam broken or lost)",
            MULTI_CONNECTIONS_NOT_ALLOWED => "ES_RS_MultiConnectionsNotAllowed (another client holds the tracker)",
            SENSOR_NOT_STABLE => "ES_RS_SensorNotStable",
            other => return header_name(other).map_or(format!("ES_ResultStatus {other}"), str::to_string),
        };
        n.to_string()
    }

    /// Every value of the header's `enum ES_ResultStatus` by its name (the first name of a
    /// value given two).
    fn header_name(code: u32) -> Option<&'static str> {
        Some(match code {
            0 => "ES_RS_AllOK",
            1 => "ES_RS_ServerBusy",
            2 => "ES_RS_NotImplemented",
            3 => "ES_RS_WrongParameter",
            4 => "ES_RS_WrongParameter1",
            5 => "ES_RS_WrongParameter2",
            6 => "ES_RS_WrongParameter3",
            7 => "ES_RS_WrongParameter4",
            8 => "ES_RS_WrongParameter5",
            9 => "ES_RS_WrongParameter6",
            10 => "ES_RS_WrongParameter7",
            11 => "ES_RS_Parameter1OutOfRangeOK",
            12 => "ES_RS_Parameter1OutOfRangeNOK",
            13 => "ES_RS_Parameter2OutOfRangeOK",
            14 => "ES_RS_Parameter2OutOfRangeNOK",
            15 => "ES_RS_Parameter3OutOfRangeOK",
            16 => "ES_RS_Parameter3OutOfRangeNOK",
            17 => "ES_RS_Parameter4OutOfRangeOK",
            18 => "ES_RS_Parameter4OutOfRangeNOK",
            19 => "ES_RS_Parameter5OutOfRangeOK",
            20 => "ES_RS_Parameter5OutOfRangeNOK",
            21 => "ES_RS_Parameter6OutOfRangeOK",
            22 => "ES_RS_Parameter6OutOfRangeNOK",
            23 => "ES_RS_WrongCurrentReflector",
            24 => "ES_RS_NoCircleCenterFound",
            25 => "ES_RS_NoSphereCenterFound",
            26 => "ES_RS_NoTPFound",
            27 => "ES_RS_NoWeathermonitorFound",
            28 => "ES_RS_NoLastMeasuredPoint",
            29 => "ES_RS_NoVideoCamera",
            30 => "ES_RS_NoAdm",
            31 => "ES_RS_NoNivel",
            32 => "ES_RS_WrongTPFirmware",
            33 => "ES_RS_DataBaseNotFound",
            34 => "ES_RS_LicenseExpired",
            35 => "ES_RS_UsageConflict",
            36 => "ES_RS_Unknown",
            37 => "ES_RS_NoDistanceSet",
            38 => "ES_RS_NoTrackerConnected",
            39 => "ES_RS_TrackerNotInitialized",
            40 => "ES_RS_ModuleNotStarted",
            41 => "ES_RS_ModuleTimedOut",
            42 => "ES_RS_ErrorReadingModuleDb",
            43 => "ES_RS_ErrorWritingModuleDb",
            44 => "ES_RS_NotInCameraPosition",
            45 => "ES_RS_TPHasServiceFirmware",
            46 => "ES_RS_TPExternalControl",
            47 => "ES_RS_WrongParameter8",
            48 => "ES_RS_WrongParameter9",
            49 => "ES_RS_WrongParameter10",
            50 => "ES_RS_WrongParameter11",
            51 => "ES_RS_WrongParameter12",
            52 => "ES_RS_WrongParameter13",
            53 => "ES_RS_WrongParameter14",
            54 => "ES_RS_WrongParameter15",
            55 => "ES_RS_WrongParameter16",
            56 => "ES_RS_NoSuchCompensation",
            57 => "ES_RS_MeteoDataOutOfRange",
            58 => "ES_RS_InCompensationMode",
            59 => "ES_RS_InternalProcessActive",
            60 => "ES_RS_NoCopyProtectionDongleFound",
            61 => "ES_RS_ModuleNotActivated",
            62 => "ES_RS_ModuleWrongVersion",
            63 => "ES_RS_DemoDongleExpired",
            64 => "ES_RS_ParameterImportFromProbeFailed",
            65 => "ES_RS_ParameterExportToProbeFailed",
            66 => "ES_RS_TrkCompMeasCameraMismatch",
            67 => "ES_RS_NoMeasurementCamera",
            68 => "ES_RS_NoActiveMeasurementCamera",
            69 => "ES_RS_NoMeasurementCamerasInDb",
            70 => "ES_RS_NoCameraToTrackerCompSet",
            71 => "ES_RS_NoCameraToTrackerCompInDb",
            72 => "ES_RS_ProblemStoringCameraToTrackerFactorySet",
            73 => "ES_RS_ProblemWithCameraInternalCalibration",
            74 => "ES_RS_CommunicationWithMeasurementCameraFailed",
            75 => "ES_RS_NoMeasurementProbe",
            76 => "ES_RS_NoActiveMeasurementProbe",
            77 => "ES_RS_NoMeasurementProbesInDb",
            78 => "ES_RS_NoMeasurementProbeCompSet",
            79 => "ES_RS_NoMeasurementProbeCompInDb",
            80 => "ES_RS_ProblemStoringProbeFactorySet",
            81 => "ES_RS_WrongActiveMeasurementProbeCompInDb",
            82 => "ES_RS_CommunicationWithMeasurementProbeFailed",
            83 => "ES_RS_NoMeasurementTip",
            84 => "ES_RS_NoActiveMeasurementTip",
            85 => "ES_RS_NoMeasurementTipsInDb",
            86 => "ES_RS_NoMeasurementTipCompInDb",
            87 => "ES_RS_NoMeasurementTipCompSet",
            88 => "ES_RS_ProblemStoringTipAssembly",
            89 => "ES_RS_ProblemReadingCompensationDb",
            90 => "ES_RS_NoDataToImport",
            91 => "ES_RS_ProblemSettingTriggerSource",
            92 => "ES_RS_6DModeNotAllowed",
            93 => "ES_RS_Bad6DResult",
            94 => "ES_RS_NoTemperatureFromWM",
            95 => "ES_RS_NoPressureFromWM",
            96 => "ES_RS_NoHumidityFromWM",
            97 => "ES_RS_6DMeasurementFace2NotAllowed",
            98 => "ES_RS_InvalidInputData",
            99 => "ES_RS_NoTriggerBoard",
            10001 => "ES_RS_NoMeasurementShankCompSet",
            10002 => "ES_RS_NoValidADMCompensation",
            10003 => "ES_RS_PressureSensorProblem",
            10004 => "ES_RS_MeasurementStatusNotReady",
            10005 => "ES_RS_AIFMStartUpBusy",
            10006 => "ES_RS_InvalidTipAdapter",
            10007 => "ES_RS_NoAtr",
            10008 => "ES_RS_NoOVC",
            10009 => "ES_RS_NoStationaryResult",
            10010 => "ES_RS_SensorNotLeveled",
            10011 => "ES_RS_MultiConnectionsNotAllowed",
            10012 => "ES_RS_SensorNotWarmedUp",
            10013 => "ES_RS_SensorNotStable",
            10014 => "ES_RS_SystemNotReadyForMeasurement",
            10015 => "ES_RS_CommunicationWithSensorFailed",
            10016 => "ES_RS_No_Sensor_Battery",
            10017 => "ES_RS_CompensatorNotAllowed",
            10018 => "ES_RS_WarmedUpStateReached",
            10019 => "ES_RS_NotLeveledForInitialization",
            10020 => "ES_RS_ADMHardwareProblem",
            10021 => "ES_RS_ATRHardwareProblem",
            _ => return None,
        })
    }
}

/// Enum values of `Enum.h` and `ES_C_API_Def.h` that prrcal sets.
pub mod value {
    pub const LU_MILLIMETER: u32 = 1; // ES_LU_Millimeter
    pub const AU_DEGREE: u32 = 1; // ES_AU_Degree
    pub const TU_CELSIUS: u32 = 0; // ES_TU_Celsius
    pub const PU_MBAR: u32 = 0; // ES_PU_Mbar
    pub const HU_RH: u32 = 0; // ES_HU_RH
    pub const SM_STANDARD: u32 = 0; // ES_SM_Standard: results as SingleMeasResultT
    pub const CS_RHR: u32 = 0; // ES_CS_RHR: right-handed Cartesian
    pub const MM_STATIONARY: u32 = 0; // ES_MM_Stationary
    pub const TPS_INITIALIZED: u32 = 5; // ES_TPS_Initialized
}

/// The header's struct sizes under `#pragma pack(4)` (bytes). Each: its members in order,
/// 4 bytes for every `long`, `int`, `ES_BOOL` and `enum`, 8 for every `double`; a struct
/// member is its own size. No padding anywhere: every member's offset is a multiple of 4,
/// and pack(4) aligns a `double` to 4 only.
pub mod size {
    /// `PacketHeaderT`: lPacketSize, type.
    pub const PACKET_HEADER: usize = 8;
    /// `ReturnDataT`: header, status.
    pub const RETURN_DATA: usize = PACKET_HEADER + 4;
    /// `BasicCommandCT`: header, command.
    pub const BASIC_COMMAND_CT: usize = PACKET_HEADER + 4;
    /// `BasicCommandRT`: header, command, status. Also every `...RT` without parameters
    /// (`InitializeRT`, `SetUnitsRT`, `GoPositionRT`, `FindReflectorRT`, `StartMeasurementRT`, ...).
    pub const BASIC_COMMAND_RT: usize = PACKET_HEADER + 8;
    /// `ErrorResponseT`: header, command, status.
    pub const ERROR_RESPONSE: usize = PACKET_HEADER + 8;
    /// `SystemStatusChangeT`: header, systemStatusChange.
    pub const SYSTEM_STATUS_CHANGE: usize = PACKET_HEADER + 4;
    /// `SingleMeasResultT`: ReturnDataT, measMode, bIsTryMode, then 17 doubles (dVal1..3,
    /// dStd1..3, dStdTotal, dPointingError1..3, dAprioriStd1..3, dAprioriStdTotal,
    /// dTemperature, dPressure, dHumidity) from offset 20.
    pub const SINGLE_MEAS_RESULT: usize = RETURN_DATA + 8 + 17 * 8;
    /// `SystemUnitsDataT`: five enums.
    pub const SYSTEM_UNITS_DATA: usize = 5 * 4;
    /// `SetUnitsCT`: BasicCommandCT, SystemUnitsDataT.
    pub const SET_UNITS_CT: usize = BASIC_COMMAND_CT + SYSTEM_UNITS_DATA;
    /// `SetMeasurementModeCT`: BasicCommandCT, measMode.
    pub const SET_MEASUREMENT_MODE_CT: usize = BASIC_COMMAND_CT + 4;
    /// `SetCoordinateSystemTypeCT`: BasicCommandCT, coordSysType.
    pub const SET_COORDINATE_SYSTEM_TYPE_CT: usize = BASIC_COMMAND_CT + 4;
    /// `StationaryModeDataT`: lMeasTime, bUseADM.
    pub const STATIONARY_MODE_DATA: usize = 8;
    /// `SetStationaryModeParamsCT`: BasicCommandCT, StationaryModeDataT.
    pub const SET_STATIONARY_MODE_PARAMS_CT: usize = BASIC_COMMAND_CT + STATIONARY_MODE_DATA;
    /// `SearchParamsDataT`: dSearchRadius, lTimeOut (12: pack(4) adds no tail padding).
    pub const SEARCH_PARAMS_DATA: usize = 8 + 4;
    /// `SetStatisticModeCT`: BasicCommandCT, stationaryMeasurements, continuousMeasurements.
    pub const SET_STATISTIC_MODE_CT: usize = BASIC_COMMAND_CT + 8;
    /// `SetSearchParamsCT`: BasicCommandCT, SearchParamsDataT.
    pub const SET_SEARCH_PARAMS_CT: usize = BASIC_COMMAND_CT + SEARCH_PARAMS_DATA;
    /// `GoPositionCT`: BasicCommandCT, dVal1..3 (offset 12: a double on a 4-byte boundary), bUseADM.
    pub const GO_POSITION_CT: usize = BASIC_COMMAND_CT + 3 * 8 + 4;
    /// `FindReflectorCT`: BasicCommandCT, dAproxDistance.
    pub const FIND_REFLECTOR_CT: usize = BASIC_COMMAND_CT + 8;
    /// `ESVersionNumberT`: three ints.
    pub const ES_VERSION_NUMBER: usize = 12;
    /// `GetSystemStatusRT`: BasicCommandRT, lastResultStatus, trackerProcessorStatus,
    /// laserStatus, admStatus, ESVersionNumberT, weatherMonitorStatus, lFlagsValue,
    /// lTrackerSerialNumber.
    pub const GET_SYSTEM_STATUS_RT: usize = BASIC_COMMAND_RT + 4 * 4 + ES_VERSION_NUMBER + 3 * 4;
    /// `GetSystemSoftwareVersionRT`: BasicCommandRT, `unsigned short cSoftwareVersion[32]`
    /// (UTF-16).
    pub const GET_SYSTEM_SOFTWARE_VERSION_RT: usize = BASIC_COMMAND_RT + 32 * 2;
}

/// The largest packet prrcal accepts: larger than any struct of the header it reads, small
/// enough that a corrupted size does not make it wait for megabytes.
pub const MAX_PACKET: usize = 64 * 1024;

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

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn i32_at(b: &[u8], at: usize) -> i32 {
    u32_at(b, at) as i32
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(a)
}

/// A packet's bytes, built member by member.
#[derive(Debug, Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn header(size: usize, kind: u32) -> Writer {
        let mut w = Writer(Vec::with_capacity(size));
        w.u32(size as u32).u32(kind);
        w
    }
    fn u32(&mut self, v: u32) -> &mut Writer {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn f64(&mut self, v: f64) -> &mut Writer {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
}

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

    fn decode(b: &[u8]) -> SingleMeas {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::size_of;

    // The header's structs as the compiler lays them out under pack(4), member for member:
    // an independent count of the sizes written down in `size` (a C compiler gives the same
    // for `#pragma pack(push, 4)` with 4-byte `long` and `enum`).
    #[repr(C, packed(4))]
    struct PacketHeaderT {
        _l_packet_size: i32,
        _type: u32,
    }
    #[repr(C, packed(4))]
    struct BasicCommandCT {
        _h: PacketHeaderT,
        _command: u32,
    }
    #[repr(C, packed(4))]
    struct BasicCommandRT {
        _h: PacketHeaderT,
        _command: u32,
        _status: u32,
    }
    #[repr(C, packed(4))]
    struct ReturnDataT {
        _h: PacketHeaderT,
        _status: u32,
    }
    #[repr(C, packed(4))]
    struct SingleMeasResultT {
        _packet_info: ReturnDataT,
        _meas_mode: u32,
        _b_is_try_mode: i32,
        _d_val1: f64,
        _d_val2: f64,
        _d_val3: f64,
        _d_std1: f64,
        _d_std2: f64,
        _d_std3: f64,
        _d_std_total: f64,
        _d_pointing_error1: f64,
        _d_pointing_error2: f64,
        _d_pointing_error3: f64,
        _d_apriori_std1: f64,
        _d_apriori_std2: f64,
        _d_apriori_std3: f64,
        _d_apriori_std_total: f64,
        _d_temperature: f64,
        _d_pressure: f64,
        _d_humidity: f64,
    }
    #[repr(C, packed(4))]
    struct SystemStatusChangeT {
        _h: PacketHeaderT,
        _change: u32,
    }
    #[repr(C, packed(4))]
    struct SystemUnitsDataT {
        _u: [u32; 5],
    }
    #[repr(C, packed(4))]
    struct SetUnitsCT {
        _c: BasicCommandCT,
        _u: SystemUnitsDataT,
    }
    #[repr(C, packed(4))]
    struct StationaryModeDataT {
        _l_meas_time: i32,
        _b_use_adm: i32,
    }
    #[repr(C, packed(4))]
    struct SetStationaryModeParamsCT {
        _c: BasicCommandCT,
        _d: StationaryModeDataT,
    }
    #[repr(C, packed(4))]
    struct SearchParamsDataT {
        _radius: f64,
        _timeout: i32,
    }
    #[repr(C, packed(4))]
    struct SetSearchParamsCT {
        _c: BasicCommandCT,
        _d: SearchParamsDataT,
    }
    #[repr(C, packed(4))]
    struct GoPositionCT {
        _c: BasicCommandCT,
        _v: [f64; 3],
        _b_use_adm: i32,
    }
    #[repr(C, packed(4))]
    struct FindReflectorCT {
        _c: BasicCommandCT,
        _d: f64,
    }
    #[repr(C, packed(4))]
    struct ESVersionNumberT {
        _v: [i32; 3],
    }
    #[repr(C, packed(4))]
    struct GetSystemStatusRT {
        _r: BasicCommandRT,
        _four: [u32; 4],
        _v: ESVersionNumberT,
        _wm: u32,
        _flags: i32,
        _serial: i32,
    }
    #[repr(C, packed(4))]
    struct GetSystemSoftwareVersionRT {
        _r: BasicCommandRT,
        _s: [u16; 32],
    }
    #[repr(C, packed(4))]
    struct SetStatisticModeCT {
        _c: BasicCommandCT,
        _stationary_measurements: u32,
        _continuous_measurements: u32,
    }
    #[repr(C, packed(4))]
    struct OneEnumCT {
        _c: BasicCommandCT,
        _e: u32,
    }

    #[test]
    fn every_struct_size_is_the_headers_under_pack_4() {
        let table = [
            ("PacketHeaderT", size_of::<PacketHeaderT>(), size::PACKET_HEADER, 8),
            ("ReturnDataT", size_of::<ReturnDataT>(), size::RETURN_DATA, 12),
            ("BasicCommandCT", size_of::<BasicCommandCT>(), size::BASIC_COMMAND_CT, 12),
            ("BasicCommandRT", size_of::<BasicCommandRT>(), size::BASIC_COMMAND_RT, 16),
            ("ErrorResponseT", size_of::<BasicCommandRT>(), size::ERROR_RESPONSE, 16),
            ("SystemStatusChangeT", size_of::<SystemStatusChangeT>(), size::SYSTEM_STATUS_CHANGE, 12),
            ("SingleMeasResultT", size_of::<SingleMeasResultT>(), size::SINGLE_MEAS_RESULT, 156),
            ("SetUnitsCT", size_of::<SetUnitsCT>(), size::SET_UNITS_CT, 32),
            ("SetMeasurementModeCT", size_of::<OneEnumCT>(), size::SET_MEASUREMENT_MODE_CT, 16),
            ("SetCoordinateSystemTypeCT", size_of::<OneEnumCT>(), size::SET_COORDINATE_SYSTEM_TYPE_CT, 16),
            (
                "SetStationaryModeParamsCT",
                size_of::<SetStationaryModeParamsCT>(),
                size::SET_STATIONARY_MODE_PARAMS_CT,
                20,
            ),
            ("SearchParamsDataT", size_of::<SearchParamsDataT>(), size::SEARCH_PARAMS_DATA, 12),
            ("SetSearchParamsCT", size_of::<SetSearchParamsCT>(), size::SET_SEARCH_PARAMS_CT, 24),
            ("SetStatisticModeCT", size_of::<SetStatisticModeCT>(), size::SET_STATISTIC_MODE_CT, 20),
            ("GoPositionCT", size_of::<GoPositionCT>(), size::GO_POSITION_CT, 40),
            ("FindReflectorCT", size_of::<FindReflectorCT>(), size::FIND_REFLECTOR_CT, 20),
            ("GetSystemStatusRT", size_of::<GetSystemStatusRT>(), size::GET_SYSTEM_STATUS_RT, 56),
            (
                "GetSystemSoftwareVersionRT",
                size_of::<GetSystemSoftwareVersionRT>(),
                size::GET_SYSTEM_SOFTWARE_VERSION_RT,
                80,
            ),
        ];
        for (name, laid_out, ours, written) in table {
            assert_eq!(laid_out, ours, "{name}: the compiler's layout against ours");
            assert_eq!(ours, written, "{name}: against the sum written in the table");
        }
        // Without pack(4) a C compiler would pad SearchParamsDataT to 16 and put GoPositionCT's
        // doubles at 16: the packing is what makes these sizes.
        #[repr(C)]
        struct Natural {
            _radius: f64,
            _timeout: i32,
        }
        assert_eq!(size_of::<Natural>(), 16);
    }

    #[test]
    fn every_command_encodes_to_its_ct_size_and_decodes_back() {
        let all = [
            Command::Initialize,
            Command::GetSystemStatus,
            Command::GetSystemSoftwareVersion,
            Command::SetUnits([value::LU_MILLIMETER, value::AU_DEGREE, 0, 0, 0]),
            Command::SetMeasurementMode(value::MM_STATIONARY),
            Command::SetCoordinateSystemType(value::CS_RHR),
            Command::SetStationaryModeParams { meas_time_ms: 1500, use_adm: false },
            Command::SetSearchParams { radius: 3.0, timeout_ms: 4000 },
            Command::GoPosition { xyz: [1.5, -2.25, 3.0], use_adm: false },
            Command::FindReflector { approx_distance: 0.0 },
            Command::StartMeasurement,
            Command::StopMeasurement,
            Command::SetStatisticMode { stationary: 0, continuous: 0 },
        ];
        for c in all {
            let b = c.encode();
            assert_eq!(b.len(), c.size(), "{c:?}");
            assert_eq!(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize, b.len(), "lPacketSize");
            assert_eq!(u32_at(&b, 4), data_type::COMMAND);
            assert_eq!(Command::decode(&b), Ok(Some(c)));
        }
        // GoPosition's dVal1 at offset 12, right after BasicCommandCT (pack(4): not 16).
        let b = Command::GoPosition { xyz: [1.5, 0.0, 0.0], use_adm: true }.encode();
        assert_eq!(f64_at(&b, 12), 1.5);
        assert_eq!(u32_at(&b, 36), 1);
        // A command cut short is refused by name.
        let mut short = Command::GoPosition { xyz: [0.0; 3], use_adm: false }.encode();
        short.truncate(32);
        assert!(matches!(Command::decode(&short), Err(WireError::CommandSize { want: 40, .. })));
    }

    #[test]
    fn packets_are_told_apart_by_type_and_wrong_sizes_refused() {
        let m = SingleMeas {
            status: 0,
            meas_mode: 0,
            is_try_mode: false,
            val: [1.0, 2.0, 3.0],
            std: [0.004, 0.005, 0.006],
            std_total: 0.009,
            pointing_error: [0.0; 3],
            apriori_std: [0.005; 3],
            apriori_std_total: 0.008,
            temperature: 20.5,
            pressure: 1013.0,
            humidity: 45.0,
        };
        let b = m.encode();
        assert_eq!(b.len(), 156);
        // dVal1 at 20 (ReturnDataT 12, measMode, bIsTryMode), dHumidity the last 8 bytes.
        assert_eq!(f64_at(&b, 20), 1.0);
        assert_eq!(f64_at(&b, 148), 45.0);
        assert_eq!(decode(&b), Ok(Packet::SingleMeas(m)));
        assert_eq!(decode(&error_packet(49, 10_009)), Ok(Packet::Error { command: 49, status: 10_009 }));
        assert_eq!(decode(&status_change_packet(27)), Ok(Packet::StatusChange(27)));
        let a = answer(command::START_MEASUREMENT, 0, &[]);
        assert!(matches!(decode(&a), Ok(Packet::Answer { command: 49, status: 0, size: 16, .. })));
        // A result 4 bytes short, an answer too long for its command, sizes out of range.
        assert!(matches!(decode(&b[..152]), Err(WireError::PacketSize { want: 156, got: 152, .. })));
        let e = check_answer(&Command::StartMeasurement, 0, 20).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the answer to ES_C_StartMeasurement is 20 bytes; the header's StartMeasurementRT is 16"
        );
        assert!(
            check_answer(&Command::GetSystemStatus, status::SERVER_BUSY, 16).is_ok(),
            "a failed answer may be short"
        );
        assert!(check_answer(&Command::GetSystemStatus, 0, 16).is_err());
        assert!(packet_size(4i32.to_le_bytes()).is_err());
        assert!(packet_size((-1i32).to_le_bytes()).is_err());
        assert_eq!(packet_size(156i32.to_le_bytes()), Ok(156));
        let s = SystemStatus {
            tracker_processor_status: 5,
            es_version: [3, 6, 1234],
            tracker_serial_number: 390123,
            ..Default::default()
        };
        let body = s.encode_body();
        assert_eq!(body.len() + size::BASIC_COMMAND_RT, size::GET_SYSTEM_STATUS_RT);
        assert_eq!(SystemStatus::decode_body(&body), s);
        // Every status of the header by name.
        assert_eq!(status::name(12), "ES_RS_Parameter1OutOfRangeNOK");
        assert_eq!(status::name(10_019), "ES_RS_NotLeveledForInitialization");
        assert_eq!(status::name(4242), "ES_ResultStatus 4242");
        let v = utf16_field("emScon 3.6.1");
        assert_eq!(v.len(), 64);
        assert_eq!(utf16_text(&v), "emScon 3.6.1");
    }
}
