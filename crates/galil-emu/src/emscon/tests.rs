use super::*;
use crate::bench::emscon::{EmsconError, EmsconLink, EmsconSettings};

/// Two nests, a fixed one and one that a test moves.
struct Field {
    moving: Mutex<[f64; 3]>,
    reads: AtomicUsize,
}

impl Reflectors for Field {
    fn nests(&self) -> Vec<(String, [f64; 3])> {
        vec![("W_cso".into(), [1000.0, 200.0, -50.0]), ("P".into(), *self.moving.lock().unwrap())]
    }
    fn read(&self, label: &str) -> Option<([f64; 3], f64)> {
        let p = self.nests().into_iter().find(|(l, _)| l == label)?.1;
        let n = self.reads.fetch_add(1, Ordering::Relaxed) + 1;
        Some((p.map(|v| v + 1e-4 * n as f64), 0.01))
    }
    fn now_ms(&self) -> f64 {
        0.0
    }
    fn time_scale(&self) -> f64 {
        1000.0
    }
}

fn server(faults: Vec<EmsconFault>) -> (EmsconServer, Arc<Field>) {
    let field = Arc::new(Field { moving: Mutex::new([1100.0, 250.0, -50.0]), reads: AtomicUsize::new(0) });
    let cfg = EmsconConfig { faults, ..EmsconConfig::new("127.0.0.1:0".parse().unwrap()) };
    (EmsconServer::start(cfg, field.clone()).unwrap(), field)
}

fn quick() -> EmsconSettings {
    EmsconSettings { measure_timeout: Duration::from_millis(800), ..EmsconSettings::default() }
}

#[test]
fn a_client_sets_the_server_up_and_measures_the_nest_it_points_at_in_mm() {
    let (srv, field) = server(vec![]);
    let mut link = EmsconLink::connect(srv.local_addr(), quick()).unwrap();
    assert!(link.info.initialized_here, "the server starts uninitialised");
    assert!(link.info.text().contains("prrcal simulated AT901"), "{}", link.info.text());
    assert!(link.info.text().contains("emScon 3.6.0"), "{}", link.info.text());
    // Aimed 1 mm off the nest: found and measured there, in mm (the server began in metres).
    let m = link.measure_at([1001.0, 200.0, -50.0]).unwrap();
    assert!((m.xyz_mm[0] - 1000.0001).abs() < 1e-9, "{m:?}");
    assert!((m.std_mm[0] - 0.01).abs() < 1e-12 && m.temperature_c > 0.0, "{m:?}");
    *field.moving.lock().unwrap() = [1100.0, 260.0, -50.0];
    let m = link.measure_at([1100.0, 259.0, -50.0]).unwrap();
    assert!((m.xyz_mm[1] - 260.0002).abs() < 1e-9, "{m:?}");
    // Nothing within the search radius: a named failure.
    let e = link.measure_at([0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, EmsconError::Refused { .. }), "{e}");
    assert!(e.to_string().contains("ES_C_FindReflector"), "{e}");
    // Status changes arrived between answers and were told apart.
    assert!(link.status_changes.contains(&27));
    // A second client is refused, plainly.
    let e = EmsconLink::connect(srv.local_addr(), quick()).unwrap_err();
    assert!(matches!(e, EmsconError::Held { .. }), "{e}");
    assert!(e.to_string().contains("another program holds the tracker"), "{e}");
}

#[test]
fn each_fault_is_named_for_its_measurement() {
    let at = |k: EmsconFaultKind| vec![EmsconFault { kind: k, at: 2 }];
    let cases = [
        (EmsconFaultKind::Beam, "ES_RS_NoStationaryResult"),
        (EmsconFaultKind::BeamErrorFirst, "ES_RS_NoStationaryResult"),
        (EmsconFaultKind::Busy, "ES_RS_ServerBusy"),
        (EmsconFaultKind::Slow, "no answer to ES_C_StartMeasurement"),
        (EmsconFaultKind::Drop, "connection was lost"),
        (EmsconFaultKind::Malformed, "SingleMeasResultT is 156"),
    ];
    for (kind, words) in cases {
        let (srv, _) = server(at(kind));
        let mut link = EmsconLink::connect(srv.local_addr(), quick()).unwrap();
        link.measure_at([1000.0, 200.0, -50.0]).unwrap();
        let e = link.measure_at([1000.0, 200.0, -50.0]).unwrap_err();
        assert!(e.to_string().contains(words), "{kind:?}: {e}");
        assert_eq!(
            e.link_gone(),
            matches!(kind, EmsconFaultKind::Slow | EmsconFaultKind::Drop | EmsconFaultKind::Malformed),
            "{kind:?}"
        );
        assert_eq!(srv.measurements(), 2);
        // Measured again (on a new connection when the old one is gone): the late answer
        // of the failed measurement is not taken for another command's.
        if !e.link_gone() {
            link.measure_at([1000.0, 200.0, -50.0]).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        }
    }
    assert_eq!("beam@40".parse::<EmsconFault>(), Ok(EmsconFault { kind: EmsconFaultKind::Beam, at: 40 }));
    assert!("beam@0".parse::<EmsconFault>().is_err());
    assert!("laser@3".parse::<EmsconFault>().unwrap_err().contains("expected beam"));
}
