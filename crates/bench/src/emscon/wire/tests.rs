use super::fields::{f64_at, u32_at};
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
        ("SetStationaryModeParamsCT", size_of::<SetStationaryModeParamsCT>(), size::SET_STATIONARY_MODE_PARAMS_CT, 20),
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
    assert_eq!(e.to_string(), "the answer to ES_C_StartMeasurement is 20 bytes; the header's StartMeasurementRT is 16");
    assert!(check_answer(&Command::GetSystemStatus, status::SERVER_BUSY, 16).is_ok(), "a failed answer may be short");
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
