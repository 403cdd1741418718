//! The simulated tracker as tracker software behaves, not as prrcal would like it to: it
//! takes every stop it sees still for its stability time (pre-positions too, when they last
//! that long; every stop with a stability time of 0), measures the points one after the
//! other (each of whatever stop the stage stands at when that point is measured), and writes
//! each row a delay after measuring it, whatever the stage does meanwhile. A reading can be
//! dropped or written twice, on request. Its log says, for every row written, which stop's
//! platform the row is (the stop's number and encoders), so that a test can prove each
//! capture is the reading of its own stop.

use super::tracker_out::TrackerOut;
use crate::measure::TrackerPoint;
use crate::measure::labels::PLATFORM_LABELS;
use std::io::Write;
use std::path::PathBuf;

/// How the tracker reads the stage (simulated ms).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackerBehaviour {
    /// How long the stage must stay still before the tracker takes the stop (0: at once).
    pub stable_ms: f64,
    /// From measuring a point to its row in the file.
    pub delay_ms: f64,
    /// Between two points of one reading.
    pub spacing_ms: f64,
    /// Readings (1-based, in the order the tracker takes stops) never written.
    pub drop: Vec<usize>,
    /// Readings written twice.
    pub twice: Vec<usize>,
    /// Where to log which stop each row is.
    pub log: Option<PathBuf>,
}

impl TrackerBehaviour {
    /// The stable-point tracker of the earlier emulator: 300 ms still, written at once.
    pub fn stable_point(stable_ms: f64) -> TrackerBehaviour {
        TrackerBehaviour { stable_ms, ..TrackerBehaviour::default() }
    }
}

/// A stop the stage made: its number (1-based, every settle), encoders, and how many stops at
/// these encoders the tracker had read before (1 the first; a reading dropped does not count,
/// so that a stop made again after a dropped reading reads what the first would have).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StopMark {
    pub n: usize,
    pub counts: [i64; 3],
    pub visit: usize,
}

#[derive(Debug, Clone)]
struct Pending {
    label: usize,
    reading: usize,
    measure_at: f64,
    write_at: f64,
    copies: usize,
    value: Option<(TrackerPoint, StopMark)>,
}

/// The tracker's schedule.
#[derive(Debug)]
pub struct TrackerSim {
    pub behaviour: TrackerBehaviour,
    stable_due: Option<f64>,
    pending: Vec<Pending>,
    readings: usize,
    stop: StopMark,
    visits: std::collections::HashMap<[i64; 3], usize>,
    log: Option<std::fs::File>,
    pub log_error: Option<String>,
}

impl TrackerSim {
    pub fn new(behaviour: TrackerBehaviour) -> std::io::Result<TrackerSim> {
        let log = match &behaviour.log {
            Some(p) => {
                let mut f = std::fs::File::create(p)?;
                writeln!(f, "line,label,reading,stop,a,b,c")?;
                Some(f)
            }
            None => None,
        };
        Ok(TrackerSim {
            behaviour,
            stable_due: None,
            pending: Vec::new(),
            readings: 0,
            stop: StopMark::default(),
            visits: std::collections::HashMap::new(),
            log,
            log_error: None,
        })
    }

    /// Readings the tracker has taken (dropped ones too).
    pub fn readings(&self) -> usize {
        self.readings
    }

    /// The stage settled in position at `now` with encoders `counts`: a stop.
    pub fn still(&mut self, now: f64, counts: [i64; 3]) {
        let visit = self.visits.get(&counts).copied().unwrap_or(0) + 1;
        self.stop = StopMark { n: self.stop.n + 1, counts, visit };
        self.stable_due = Some(now + self.behaviour.stable_ms);
    }

    /// The stage began to move: a stop not yet taken is not taken.
    pub fn moving(&mut self) {
        self.stable_due = None;
    }

    /// The next time something is due.
    pub fn next_event(&self) -> Option<f64> {
        let p = self.pending.iter().map(|p| if p.value.is_none() { p.measure_at } else { p.write_at });
        self.stable_due.into_iter().chain(p).reduce(f64::min)
    }

    /// Handle what is due at `now`: take a stop, measure points (`measure` reads a label
    /// where the platform is now), write rows.
    pub fn advance(
        &mut self,
        now: f64,
        out: &mut Option<TrackerOut>,
        measure: &mut dyn FnMut(&str, StopMark) -> Option<TrackerPoint>,
    ) {
        if let Some(t0) = self.stable_due.filter(|t| *t <= now) {
            self.stable_due = None;
            self.readings += 1;
            let n = self.readings;
            if !self.behaviour.drop.contains(&n) {
                self.visits.insert(self.stop.counts, self.stop.visit);
                let copies = if self.behaviour.twice.contains(&n) { 2 } else { 1 };
                for k in 0..PLATFORM_LABELS.len() {
                    let at = t0 + k as f64 * self.behaviour.spacing_ms;
                    self.pending.push(Pending {
                        label: k,
                        reading: n,
                        measure_at: at,
                        write_at: at + self.behaviour.delay_ms,
                        copies,
                        value: None,
                    });
                }
            }
        }
        let stop = self.stop;
        self.pending.retain_mut(|p| {
            if p.value.is_none() && p.measure_at <= now {
                // A point the stage cannot show is not written.
                p.value = measure(PLATFORM_LABELS[p.label], stop).map(|v| (v, stop));
                return p.value.is_some();
            }
            true
        });
        // Rows in the order they are due (ties: the earlier reading first).
        let mut due: Vec<Pending> = Vec::new();
        self.pending.retain(|p| {
            let d = p.value.is_some() && p.write_at <= now;
            if d {
                due.push(p.clone());
            }
            !d
        });
        due.sort_by(|a, b| a.write_at.total_cmp(&b.write_at).then(a.reading.cmp(&b.reading)));
        for p in due {
            let Some((point, stop)) = p.value else { continue };
            for _ in 0..p.copies {
                self.write(out, &point, stop, p.reading);
            }
        }
    }

    fn write(&mut self, out: &mut Option<TrackerOut>, point: &TrackerPoint, stop: StopMark, reading: usize) {
        let Some(out) = out.as_mut() else { return };
        if let Err(e) = out.append(std::slice::from_ref(point)) {
            self.log_error = Some(e.to_string());
            return;
        }
        if let Some(f) = self.log.as_mut() {
            let c = stop.counts;
            let r = writeln!(f, "{},{},{reading},{},{},{},{}", out.lines(), point.label, stop.n, c[0], c[1], c[2]);
            if let Err(e) = r.and_then(|_| f.flush()) {
                self.log_error = Some(e.to_string());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(l: &str, x: f64) -> TrackerPoint {
        TrackerPoint { label: l.into(), x_mm: x, y_mm: 0.0, z_mm: 0.0 }
    }

    /// Drive the schedule through `events` (time, still with counts or moving) and return
    /// the rows written (label, x) with their log lines.
    fn run(b: TrackerBehaviour, events: &[(f64, Option<i64>)], until: f64) -> (Vec<String>, Vec<String>) {
        let dir = tempfile::tempdir().unwrap();
        let (path, log) = (dir.path().join("t.csv"), dir.path().join("log.csv"));
        let mut out = Some(TrackerOut::open(&path).unwrap());
        let mut t = TrackerSim::new(TrackerBehaviour { log: Some(log.clone()), ..b }).unwrap();
        let mut x = 0.0;
        let mut ev = events.iter().peekable();
        let mut now = 0.0;
        while now <= until {
            while let Some((at, e)) = ev.peek().copied().copied().filter(|(at, _)| *at <= now) {
                let _ = at;
                match e {
                    Some(c) => {
                        x = c as f64;
                        t.still(now, [c, c, c]);
                    }
                    None => t.moving(),
                }
                ev.next();
            }
            t.advance(now, &mut out, &mut |l, _| Some(point(l, x)));
            now += 10.0;
        }
        let rows = std::fs::read_to_string(&path).unwrap().lines().skip(1).map(str::to_string).collect();
        let log = std::fs::read_to_string(&log).unwrap().lines().skip(1).map(str::to_string).collect();
        (rows, log)
    }

    #[test]
    fn a_stable_point_tracker_skips_short_stops_and_a_quick_one_reads_every_stop() {
        // A stop of 50 ms (a pre-position), moving, then a stop that lasts.
        let events = [(0.0, Some(1)), (50.0, None), (100.0, Some(2))];
        let (rows, _) = run(TrackerBehaviour::stable_point(300.0), &events, 1000.0);
        assert_eq!(rows.len(), 4);
        assert!(rows.iter().all(|r| r.ends_with(",2.0,0.0,0.0")), "{rows:?}");
        let (rows, log) = run(TrackerBehaviour::stable_point(0.0), &events, 1000.0);
        assert_eq!(rows.len(), 8, "{rows:?}");
        assert!(log[0].starts_with("2,P,1,1,1,1,1"), "{log:?}");
    }

    #[test]
    fn a_late_tracker_measures_point_by_point_and_writes_after_its_delay() {
        // At once, 500 ms between points, written 2 s later: the pre-position's P, then its
        // C1.. measured at the target (the stage moved at 50 ms, still again at 100 ms).
        let b = TrackerBehaviour { stable_ms: 0.0, delay_ms: 2000.0, spacing_ms: 500.0, ..TrackerBehaviour::default() };
        let (rows, log) = run(b, &[(0.0, Some(1)), (50.0, None), (100.0, Some(2))], 5000.0);
        assert_eq!(rows.len(), 8);
        let stops: Vec<&str> = log.iter().map(|l| l.split(',').nth(3).unwrap()).collect();
        // Reading 1: P of stop 1, C1..C3 of stop 2; reading 2: all of stop 2.
        assert_eq!(rows[0], "P,1.0,0.0,0.0");
        assert_eq!(stops.iter().filter(|s| **s == "1").count(), 1, "{log:?}");
        // Dropped and twice.
        let b = TrackerBehaviour { stable_ms: 0.0, drop: vec![1], twice: vec![2], ..TrackerBehaviour::default() };
        let (rows, _) = run(b, &[(0.0, Some(1)), (50.0, None), (100.0, Some(2))], 1000.0);
        assert_eq!(rows.len(), 8);
        assert!(rows.iter().all(|r| r.ends_with(",2.0,0.0,0.0")));
        assert_eq!(rows[0], rows[1], "written twice");
    }
}
