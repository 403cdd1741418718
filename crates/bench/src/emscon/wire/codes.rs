//! The protocol's numbers: data types, commands, statuses, values and sizes.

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

    /// Every value of the header's `enum ES_ResultStatus` (`ES_C_API_Def.h`) with its name
    /// (the first name of a value given two), in the header's order.
    pub(super) const HEADER_NAMES: [(u32, &str); 121] = [
        (0, "ES_RS_AllOK"),
        (1, "ES_RS_ServerBusy"),
        (2, "ES_RS_NotImplemented"),
        (3, "ES_RS_WrongParameter"),
        (4, "ES_RS_WrongParameter1"),
        (5, "ES_RS_WrongParameter2"),
        (6, "ES_RS_WrongParameter3"),
        (7, "ES_RS_WrongParameter4"),
        (8, "ES_RS_WrongParameter5"),
        (9, "ES_RS_WrongParameter6"),
        (10, "ES_RS_WrongParameter7"),
        (11, "ES_RS_Parameter1OutOfRangeOK"),
        (12, "ES_RS_Parameter1OutOfRangeNOK"),
        (13, "ES_RS_Parameter2OutOfRangeOK"),
        (14, "ES_RS_Parameter2OutOfRangeNOK"),
        (15, "ES_RS_Parameter3OutOfRangeOK"),
        (16, "ES_RS_Parameter3OutOfRangeNOK"),
        (17, "ES_RS_Parameter4OutOfRangeOK"),
        (18, "ES_RS_Parameter4OutOfRangeNOK"),
        (19, "ES_RS_Parameter5OutOfRangeOK"),
        (20, "ES_RS_Parameter5OutOfRangeNOK"),
        (21, "ES_RS_Parameter6OutOfRangeOK"),
        (22, "ES_RS_Parameter6OutOfRangeNOK"),
        (23, "ES_RS_WrongCurrentReflector"),
        (24, "ES_RS_NoCircleCenterFound"),
        (25, "ES_RS_NoSphereCenterFound"),
        (26, "ES_RS_NoTPFound"),
        (27, "ES_RS_NoWeathermonitorFound"),
        (28, "ES_RS_NoLastMeasuredPoint"),
        (29, "ES_RS_NoVideoCamera"),
        (30, "ES_RS_NoAdm"),
        (31, "ES_RS_NoNivel"),
        (32, "ES_RS_WrongTPFirmware"),
        (33, "ES_RS_DataBaseNotFound"),
        (34, "ES_RS_LicenseExpired"),
        (35, "ES_RS_UsageConflict"),
        (36, "ES_RS_Unknown"),
        (37, "ES_RS_NoDistanceSet"),
        (38, "ES_RS_NoTrackerConnected"),
        (39, "ES_RS_TrackerNotInitialized"),
        (40, "ES_RS_ModuleNotStarted"),
        (41, "ES_RS_ModuleTimedOut"),
        (42, "ES_RS_ErrorReadingModuleDb"),
        (43, "ES_RS_ErrorWritingModuleDb"),
        (44, "ES_RS_NotInCameraPosition"),
        (45, "ES_RS_TPHasServiceFirmware"),
        (46, "ES_RS_TPExternalControl"),
        (47, "ES_RS_WrongParameter8"),
        (48, "ES_RS_WrongParameter9"),
        (49, "ES_RS_WrongParameter10"),
        (50, "ES_RS_WrongParameter11"),
        (51, "ES_RS_WrongParameter12"),
        (52, "ES_RS_WrongParameter13"),
        (53, "ES_RS_WrongParameter14"),
        (54, "ES_RS_WrongParameter15"),
        (55, "ES_RS_WrongParameter16"),
        (56, "ES_RS_NoSuchCompensation"),
        (57, "ES_RS_MeteoDataOutOfRange"),
        (58, "ES_RS_InCompensationMode"),
        (59, "ES_RS_InternalProcessActive"),
        (60, "ES_RS_NoCopyProtectionDongleFound"),
        (61, "ES_RS_ModuleNotActivated"),
        (62, "ES_RS_ModuleWrongVersion"),
        (63, "ES_RS_DemoDongleExpired"),
        (64, "ES_RS_ParameterImportFromProbeFailed"),
        (65, "ES_RS_ParameterExportToProbeFailed"),
        (66, "ES_RS_TrkCompMeasCameraMismatch"),
        (67, "ES_RS_NoMeasurementCamera"),
        (68, "ES_RS_NoActiveMeasurementCamera"),
        (69, "ES_RS_NoMeasurementCamerasInDb"),
        (70, "ES_RS_NoCameraToTrackerCompSet"),
        (71, "ES_RS_NoCameraToTrackerCompInDb"),
        (72, "ES_RS_ProblemStoringCameraToTrackerFactorySet"),
        (73, "ES_RS_ProblemWithCameraInternalCalibration"),
        (74, "ES_RS_CommunicationWithMeasurementCameraFailed"),
        (75, "ES_RS_NoMeasurementProbe"),
        (76, "ES_RS_NoActiveMeasurementProbe"),
        (77, "ES_RS_NoMeasurementProbesInDb"),
        (78, "ES_RS_NoMeasurementProbeCompSet"),
        (79, "ES_RS_NoMeasurementProbeCompInDb"),
        (80, "ES_RS_ProblemStoringProbeFactorySet"),
        (81, "ES_RS_WrongActiveMeasurementProbeCompInDb"),
        (82, "ES_RS_CommunicationWithMeasurementProbeFailed"),
        (83, "ES_RS_NoMeasurementTip"),
        (84, "ES_RS_NoActiveMeasurementTip"),
        (85, "ES_RS_NoMeasurementTipsInDb"),
        (86, "ES_RS_NoMeasurementTipCompInDb"),
        (87, "ES_RS_NoMeasurementTipCompSet"),
        (88, "ES_RS_ProblemStoringTipAssembly"),
        (89, "ES_RS_ProblemReadingCompensationDb"),
        (90, "ES_RS_NoDataToImport"),
        (91, "ES_RS_ProblemSettingTriggerSource"),
        (92, "ES_RS_6DModeNotAllowed"),
        (93, "ES_RS_Bad6DResult"),
        (94, "ES_RS_NoTemperatureFromWM"),
        (95, "ES_RS_NoPressureFromWM"),
        (96, "ES_RS_NoHumidityFromWM"),
        (97, "ES_RS_6DMeasurementFace2NotAllowed"),
        (98, "ES_RS_InvalidInputData"),
        (99, "ES_RS_NoTriggerBoard"),
        (10001, "ES_RS_NoMeasurementShankCompSet"),
        (10002, "ES_RS_NoValidADMCompensation"),
        (10003, "ES_RS_PressureSensorProblem"),
        (10004, "ES_RS_MeasurementStatusNotReady"),
        (10005, "ES_RS_AIFMStartUpBusy"),
        (10006, "ES_RS_InvalidTipAdapter"),
        (10007, "ES_RS_NoAtr"),
        (10008, "ES_RS_NoOVC"),
        (10009, "ES_RS_NoStationaryResult"),
        (10010, "ES_RS_SensorNotLeveled"),
        (10011, "ES_RS_MultiConnectionsNotAllowed"),
        (10012, "ES_RS_SensorNotWarmedUp"),
        (10013, "ES_RS_SensorNotStable"),
        (10014, "ES_RS_SystemNotReadyForMeasurement"),
        (10015, "ES_RS_CommunicationWithSensorFailed"),
        (10016, "ES_RS_No_Sensor_Battery"),
        (10017, "ES_RS_CompensatorNotAllowed"),
        (10018, "ES_RS_WarmedUpStateReached"),
        (10019, "ES_RS_NotLeveledForInitialization"),
        (10020, "ES_RS_ADMHardwareProblem"),
        (10021, "ES_RS_ATRHardwareProblem"),
    ];

    /// The header's name of a status value.
    pub(super) fn header_name(code: u32) -> Option<&'static str> {
        HEADER_NAMES.iter().find(|(c, _)| *c == code).map(|(_, name)| *name)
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

#[cfg(test)]
mod tests {
    use super::status::{HEADER_NAMES, header_name, name};

    #[test]
    fn every_header_value_has_one_name() {
        // In the header's order, each value once: no entry hides another.
        assert!(HEADER_NAMES.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(header_name(4), Some("ES_RS_WrongParameter1"));
        assert_eq!(header_name(10021), Some("ES_RS_ATRHardwareProblem"));
        assert_eq!(header_name(100), None);
        assert_eq!(name(10_010), "ES_RS_SensorNotLeveled");
        assert_eq!(name(10_022), "ES_ResultStatus 10022");
    }
}
