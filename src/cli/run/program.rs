//! The program mode: the moves commanded as one program on the controller.

use super::super::error::BadInput;
use super::args::{BenchStopped, RunArgs};
use super::record::{CommandSets, evidence_words, finished, record};
use anyhow::Result;
use prrcal::bench::Bench as _;
use prrcal::bench::program_mode::ProgramEvent;
use prrcal::bench::{GalilBench, Pairer, StopCapture, StopMade};
use prrcal::export::galil::{ArrayDownload, GalilOptions, TrackerWait, array_downloads, galil_program};
use prrcal::measure::approach::Approach;
use prrcal::measure::grid_plan::PlannedMove;
use prrcal::model::{Joints, Params, Pose};
use prrcal::session::{Session, Store};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Program mode: the remaining targets as a grid program the controller runs; each
/// `PRR T` line is a move made, each `PRR WAIT` the moment to pair the tracker's reading
/// (the same pairing as host moves; the pre-position's joints are the program's command).
pub(super) fn run_program(
    a: &RunArgs,
    bench: &mut GalilBench,
    todo: &[(usize, Pose, Joints)],
    total: usize,
    store: &mut Store,
    session: &mut Session,
    validation: bool,
) -> Result<()> {
    use prrcal::bench::program_mode::run_program as follow;
    let sets = &CommandSets::of_session(validation, session, &a.session);
    let (program, arrays) = grid_program(a, session, todo, total)?;
    let first_k = todo[0].0;
    let joints: Vec<Joints> = todo.iter().map(|t| t.2).collect();
    bench.prepare(&joints).map_err(|e| stopped(&a.session, session, validation, first_k, total, &e.to_string()))?;
    let mut f = Follower {
        a,
        todo,
        total,
        store,
        session,
        sets,
        cancel: bench.cancel_flag(),
        pairer: bench.pairer.take(),
        made: None,
        failed_at: first_k,
    };
    let silence = Duration::from_secs_f64(a.tracker_timeout_s)
        + Duration::from_millis(a.settle_timeout_ms)
        + Duration::from_secs(30);
    let moves = bench.moves().ok_or_else(|| anyhow::anyhow!("the controller's link was lost before the program"))?;
    let r = follow(moves, &program, &arrays, silence, &mut |ev: ProgramEvent| f.on_event(ev));
    let Follower { pairer, failed_at, .. } = f;
    bench.pairer = pairer;
    match r {
        Ok(n) => {
            let made = format!(
                "the program ran its {n} targets; the plan's {total} {} moves are captured in {}",
                if validation { "validation" } else { "grid" },
                a.session.display()
            );
            finished(session, &a.session, &made);
            Ok(())
        }
        Err(e) => {
            let k = failed_at.min(total.saturating_sub(1));
            Err(stopped(&a.session, session, validation, k, total, &e.to_string()).into())
        }
    }
}

/// The grid program of the remaining targets and its joint arrays, each target checked
/// against the nominal stage's workspace.
fn grid_program(
    a: &RunArgs,
    session: &Session,
    todo: &[(usize, Pose, Joints)],
    total: usize,
) -> Result<(String, [ArrayDownload; 3])> {
    let nominal = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    let moves: Vec<PlannedMove> = todo
        .iter()
        .map(|(k, t, q)| {
            let check = prrcal::model::workspace::check_pose(&nominal, t)
                .map_err(|e| BadInput(format!("{}, row {}: {e}", a.plan.display(), k + 1)))?;
            Ok(PlannedMove { index: *k, target: *t, q: *q, check })
        })
        .collect::<Result<_>>()?;
    let opt = GalilOptions {
        counts_per_mm: a.counts_per_mm,
        axes: a.axes.clone(),
        speed_mm_s: a.speed_mm_s,
        accel_mm_s2: a.accel_mm_s2,
        settle_ms: a.settle_ms,
        wait: TrackerWait::Host,
        mc_timeout_ms: a.settle_timeout_ms.min(32_767) as u32,
        about: vec![format!("prrcal run --program, {} of {total} targets of {}", todo.len(), a.plan.display())],
        ..GalilOptions::default()
    };
    let program = galil_program(&moves, &opt).map_err(|e| BadInput(e.to_string()))?;
    let arrays = array_downloads(&moves, &opt).map_err(|e| BadInput(e.to_string()))?;
    Ok((program, arrays))
}

/// What the program's events do. Each move: the log line first (the joints read), then the
/// wait for the host, when the tracker's reading is paired.
struct Follower<'a> {
    a: &'a RunArgs,
    todo: &'a [(usize, Pose, Joints)],
    total: usize,
    store: &'a mut Store,
    session: &'a mut Session,
    sets: &'a CommandSets,
    cancel: Arc<AtomicBool>,
    /// Taken from the bench for the run, given back after it.
    pairer: Option<Pairer>,
    /// The target logged last (1-based) and its joints read, until its wait.
    made: Option<(usize, Joints)>,
    /// The move (0-based) a stop is reported at: the first not yet recorded.
    failed_at: usize,
}

impl Follower<'_> {
    fn on_event(&mut self, ev: ProgramEvent) -> std::result::Result<(), String> {
        if self.cancel.load(Ordering::Relaxed) {
            return Err("interrupted (Ctrl-C or a signal)".into());
        }
        match ev {
            ProgramEvent::Moved { n, counts } => self.moved(n, counts),
            ProgramEvent::Waiting { n } => self.waiting(n),
        }
    }

    /// Target `n` reached: recorded at once when there is no tracker to wait for.
    fn moved(&mut self, n: usize, counts: [i64; 3]) -> std::result::Result<(), String> {
        let Some((k, target, q)) = self.todo.get(n.wrapping_sub(1)).copied() else {
            return Err(format!("the program logged target {n}; it was given {}", self.todo.len()));
        };
        self.failed_at = k;
        let read = Joints(counts.map(|c| c as f64 / self.a.counts_per_mm));
        if self.pairer.is_none() {
            let cap =
                StopCapture { q_read: read, pre_read: read, points: Vec::new(), evidence: None, stats: Vec::new() };
            record(self.store, self.session, self.sets, target, q, &cap, &self.a.session)
                .map_err(|e| format!("{e:#}"))?;
            println!("move {}/{} {target}: joints read {read} (no tracker)", k + 1, self.total);
            self.failed_at = k + 1;
        } else {
            self.made = Some((n, read));
        }
        Ok(())
    }

    /// The program waits at target `n`: its reading paired and recorded.
    fn waiting(&mut self, n: usize) -> std::result::Result<(), String> {
        let Some((k, target, q)) = self.todo.get(n.wrapping_sub(1)).copied() else {
            return Err(format!("the program waits at target {n}; it was given {}", self.todo.len()));
        };
        let Some(p) = self.pairer.as_mut() else { return Ok(()) };
        let read = match self.made.take() {
            Some((m, read)) if m == n => read,
            _ => return Err(format!("the program waits at target {n} before logging it")),
        };
        // The program's pre-position: its command, each joint short of the target.
        let pre = Approach::FromBelow.pre_position(&q);
        let cancel = &self.cancel;
        let cancelled = || cancel.load(Ordering::Relaxed);
        let got = p
            .pair(&StopMade { q: pre, near: target }, &StopMade { q: read, near: target }, None, &cancelled)
            .map_err(|e| format!("tracker: {e}"))?;
        let cap = StopCapture {
            q_read: read,
            pre_read: pre,
            points: got.points,
            evidence: Some(got.evidence),
            stats: Vec::new(),
        };
        record(self.store, self.session, self.sets, target, q, &cap, &self.a.session).map_err(|e| format!("{e:#}"))?;
        println!(
            "move {}/{} {target}: joints read {read}{}",
            k + 1,
            self.total,
            cap.evidence.as_ref().map_or(String::new(), evidence_words)
        );
        self.failed_at = k + 1;
        Ok(())
    }
}

/// The message of a run that stopped at move `k` (0-based) of `total`.
pub(super) fn stopped(
    path: &std::path::Path,
    s: &Session,
    validation: bool,
    k: usize,
    total: usize,
    why: &str,
) -> BenchStopped {
    let kept = if validation { s.captures.validation.len() } else { s.captures.grid.len() };
    BenchStopped(format!(
        "move {} of {total}: {why}. The session {} keeps its {kept} {} captures; run the same command again to resume at move {}",
        k + 1,
        path.display(),
        if validation { "validation" } else { "grid" },
        k + 1
    ))
}
