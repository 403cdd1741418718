//! The one capture driver: every step that moves and measures (grid, validation, ISO 9283)
//! on every bench goes through [`run_stops`], so that pairing, retrying, recording and
//! stopping are written once. The workbench, `prrcal run` and `prrcal simulate` drive it.

use super::seam::{Bench, BenchError, Stop, StopCapture};

/// What happened at one stop of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum StopEvent {
    /// Stop `index` (the caller's numbering) is captured.
    Captured { index: usize, capture: Box<StopCapture> },
    /// Its reading did not come the first time; the target is approached again.
    Retrying { index: usize, why: String },
    /// The stop has no capture: its fault, said in words.
    Failed { index: usize, error: BenchError },
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// Every stop was tried.
    Done,
    /// Asked to stop between two stops.
    Cancelled { next: usize },
    /// A fault stopped the run at stop `index` (the bench made safe as the error says), or
    /// the recording of a capture failed (`error` says which).
    Stopped { index: usize, error: String },
}

/// Capture one stop; a reading that does not come is asked for once more by approaching
/// the target again (the tracker measures a stop it sees still: a second stop brings a
/// second chance), never filled with another stop's reading.
pub fn capture_stop<B: Bench + ?Sized>(
    bench: &mut B,
    index: usize,
    stop: &Stop,
    events: &mut dyn FnMut(StopEvent),
) -> Result<StopCapture, BenchError> {
    match bench.capture(stop) {
        Err(BenchError::Reading { missing: true, text }) => {
            events(StopEvent::Retrying { index, why: text });
            bench.capture(stop)
        }
        other => other,
    }
}

/// Run `stops` in order. Each capture goes to `record` at once (its error stops the run:
/// nothing is captured that is not kept); each event to `events`. A fault that leaves the
/// stage stopped ends the run; on a bench that does not stop on failure, a stop without a
/// capture is reported and the run goes on.
pub fn run_stops<B: Bench + ?Sized>(
    bench: &mut B,
    stops: &[(usize, Stop)],
    record: &mut dyn FnMut(usize, &Stop, &StopCapture) -> Result<(), String>,
    events: &mut dyn FnMut(StopEvent),
    cancelled: &dyn Fn() -> bool,
) -> RunEnd {
    for (index, stop) in stops {
        if cancelled() {
            return RunEnd::Cancelled { next: *index };
        }
        match capture_stop(bench, *index, stop, events) {
            Ok(capture) => {
                if let Err(e) = record(*index, stop, &capture) {
                    return RunEnd::Stopped { index: *index, error: e };
                }
                events(StopEvent::Captured { index: *index, capture: Box::new(capture) });
            }
            Err(error) => {
                let stops = error.stops_the_run() || bench.stops_on_failure();
                let text = error.to_string();
                if stops && !matches!(error, BenchError::Stopped(_)) {
                    // The move was made but its reading cannot be had: the axes are left safe.
                    bench.make_safe();
                }
                events(StopEvent::Failed { index: *index, error });
                if stops {
                    return RunEnd::Stopped { index: *index, error: text };
                }
            }
        }
    }
    RunEnd::Done
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::host_moves::Safety;
    use crate::measure::TrackerPoint;
    use crate::measure::approach::Approach;
    use crate::model::{Joints, Pose};

    /// A bench whose tracker misses the readings of the listed captures (1-based) and whose
    /// controller faults at one.
    struct Flaky {
        captures: usize,
        miss: Vec<usize>,
        fault_at: Option<usize>,
        safe_calls: usize,
        stops: bool,
    }

    impl Bench for Flaky {
        fn move_to(&mut self, q: &Joints, _: &Pose) -> Result<Joints, BenchError> {
            Ok(*q)
        }
        fn measure(&mut self, l: &str) -> Result<TrackerPoint, BenchError> {
            Ok(TrackerPoint { label: l.into(), x_mm: 0.0, y_mm: 0.0, z_mm: 0.0 })
        }
        fn capture(&mut self, stop: &Stop) -> Result<StopCapture, BenchError> {
            self.captures += 1;
            if self.fault_at == Some(self.captures) {
                return Err(BenchError::Unsupported("a fault".into()));
            }
            if self.miss.contains(&self.captures) {
                return Err(BenchError::Reading { missing: true, text: format!("no reading {}", self.captures) });
            }
            Ok(StopCapture { q_read: stop.q, pre_read: stop.q, points: Vec::new(), evidence: None, stats: Vec::new() })
        }
        fn make_safe(&mut self) -> Option<Safety> {
            self.safe_calls += 1;
            Some(Safety::MotorsOff)
        }
        fn stops_on_failure(&self) -> bool {
            self.stops
        }
    }

    fn stops(n: usize) -> Vec<(usize, Stop)> {
        (0..n)
            .map(|k| (k, Stop::new(Pose::from_deg(k as f64, 0.0, 60.0), Joints([126.0; 3]), Approach::FromBelow)))
            .collect()
    }

    fn run(b: &mut Flaky, n: usize) -> (RunEnd, Vec<usize>, Vec<String>) {
        let mut kept = Vec::new();
        let mut said = Vec::new();
        let end = run_stops(
            b,
            &stops(n),
            &mut |i, _, _| {
                kept.push(i);
                Ok(())
            },
            &mut |e| match e {
                StopEvent::Retrying { index, why } => said.push(format!("retry {index}: {why}")),
                StopEvent::Failed { index, error } => said.push(format!("failed {index}: {error}")),
                StopEvent::Captured { .. } => {}
            },
            &|| false,
        );
        (end, kept, said)
    }

    #[test]
    fn a_reading_that_does_not_come_is_asked_for_once_more_then_the_run_stops_safe() {
        // Capture 3 (stop 2) misses once: approached again, kept.
        let mut b = Flaky { captures: 0, miss: vec![3], fault_at: None, safe_calls: 0, stops: true };
        let (end, kept, said) = run(&mut b, 5);
        assert_eq!(end, RunEnd::Done);
        assert_eq!(kept, [0, 1, 2, 3, 4]);
        assert_eq!(said, ["retry 2: no reading 3"]);
        // Misses twice: named with its stop, the axes made safe, nothing after it.
        let mut b = Flaky { captures: 0, miss: vec![3, 4], fault_at: None, safe_calls: 0, stops: true };
        let (end, kept, said) = run(&mut b, 5);
        assert!(matches!(&end, RunEnd::Stopped { index: 2, error } if error.contains("no reading 4")), "{end:?}");
        assert_eq!(kept, [0, 1]);
        assert_eq!(said.len(), 2, "{said:?}");
        assert_eq!(b.safe_calls, 1);
    }

    #[test]
    fn a_bench_that_does_not_stop_on_failure_goes_on_and_a_failed_record_stops() {
        let mut b = Flaky { captures: 0, miss: Vec::new(), fault_at: Some(2), safe_calls: 0, stops: false };
        let (end, kept, said) = run(&mut b, 4);
        assert_eq!(end, RunEnd::Done);
        assert_eq!(kept, [0, 2, 3]);
        assert_eq!(said, ["failed 1: a fault"]);
        let mut b = Flaky { captures: 0, miss: Vec::new(), fault_at: None, safe_calls: 0, stops: false };
        let end = run_stops(
            &mut b,
            &stops(3),
            &mut |i, _, _| if i == 1 { Err("disk full".into()) } else { Ok(()) },
            &mut |_| {},
            &|| false,
        );
        assert_eq!(end, RunEnd::Stopped { index: 1, error: "disk full".into() });
        let end = run_stops(&mut b, &stops(3), &mut |_, _, _| Ok(()), &mut |_| {}, &|| true);
        assert_eq!(end, RunEnd::Cancelled { next: 0 });
    }
}
