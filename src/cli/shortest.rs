//! `prrcal advise --shortest --target-um U [--target-arcsec A] [--region r15]`: the shortest
//! plan (grid, validation set, ISO 9283 cycles) whose predicted after reaches the target with
//! its 95 % upper bound, what it costs at the bench, and on request its truth on simulated
//! campaigns beside the default plan's (`analysis::shortest`).

use super::error::BadInput;
use anyhow::Result;
use clap::Args;
use prrcal::analysis::shortest::VALIDATION_FALSE_ALARM;
use prrcal::analysis::shortest::{
    Assessed, BenchTime, Candidate, Family, Search, Setting, Target, TruthCheck, assess, default_plan, region_by_name,
    search, truth_check, validation_poses_needed,
};
use prrcal::analysis::verdict::{FLOOR_FACTOR, ISO_AP_FACTOR, noise_floor};
use prrcal::measure::iso9283::duration_words;
use prrcal::model::Params;
use prrcal::sim::Scenario;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct ShortestArgs {
    /// Search for the shortest plan reaching --target-um (and --target-arcsec) over --region
    #[arg(long, requires = "target_um")]
    pub shortest: bool,
    /// The 95 % upper bound on the predicted RMS |dp| to reach (um)
    #[arg(long)]
    pub target_um: Option<f64>,
    /// ... and on the predicted RMS dtheta (arcsec)
    #[arg(long)]
    pub target_arcsec: Option<f64>,
    /// Where: r15 (at theta0 -3, 0, +3 deg), r10 (at theta0), rN, or rNt0 (theta0 alone)
    #[arg(long, default_value = "r15")]
    pub region: String,
    /// The bench's seconds a commanded move (the simulated stage's 5 s; a Galil program's)
    #[arg(long, default_value_t = prrcal::model::nongeometric::DEFAULT_SECONDS_PER_MOVE)]
    pub seconds_per_move: f64,
    /// The tracker's seconds a stop beyond the move (emScon: 4 points x go, find, measure)
    #[arg(long, default_value_t = 0.0)]
    pub tracker_seconds_per_stop: f64,
    /// Tracker readings a stop of the ISO 9283 test (more readings, fewer cycles; each reading
    /// costs --tracker-seconds-per-stop again)
    #[arg(long, default_value_t = 1)]
    pub iso_readings: usize,
    /// Simulated campaigns to calibrate with the chosen plan and the default one, judged
    /// against the simulator's truth (0: none)
    #[arg(long, default_value_t = 0)]
    pub truth_campaigns: usize,
}

/// What `advise` passes on: the stage and tracker its other figures use.
pub struct Context {
    pub scenario: Scenario,
    pub seed: u64,
    pub tracker_um: f64,
    pub tolerance: prrcal::model::ParamVector,
}

pub fn run(a: &ShortestArgs, ctx: &Context) -> Result<()> {
    let region = region_by_name(&a.region).ok_or_else(|| {
        BadInput(format!("--region `{}`; expected r15, r10, rN (theta0 +- 3 deg) or rNt0 (theta0 alone)", a.region))
    })?;
    let um = a.target_um.ok_or_else(|| BadInput("--shortest needs --target-um".into()))?;
    if a.iso_readings == 0 {
        return Err(BadInput("--iso-readings is 0; expected at least 1".into()).into());
    }
    let target = Target { region, um, arcsec: a.target_arcsec };
    let s = Setting {
        scenario: ctx.scenario,
        seed: ctx.seed,
        tracker_um: ctx.tracker_um,
        tolerance: ctx.tolerance,
        bench: BenchTime { seconds_per_move: a.seconds_per_move, tracker_seconds_per_stop: a.tracker_seconds_per_stop },
        iso_readings: a.iso_readings,
        ..Setting::default()
    };
    let family = Family::default();
    let t0 = Instant::now();
    let found = search(&target, &family, &s).map_err(|e| BadInput(e.to_string()))?;
    let wall = t0.elapsed().as_secs_f64();
    say_method(&target, &family, &found, &s, wall);
    let default = assess(&default_plan(&s.bench), &target, &s);
    match found.chosen() {
        Some(c) => print_plan("chosen", c, &s.bench),
        None => println!("chosen: none of the family reaches the target (the best is listed below)"),
    }
    if let Some(c) = found.chosen() {
        let c = &c.candidate;
        let l = &c.grid.layers[0];
        let t: Vec<String> = c.grid.layers.iter().map(|l| format!("{}", l.theta_deg)).collect();
        println!(
            "  run it: prrcal simulate --scenario {} --seed N --radius {} --step {} --orientations {} \
             --validation-stride {} --session S.ron --iso9283 {}",
            s.scenario.name(),
            l.radius_mm,
            l.step_mm,
            t.join(","),
            c.validation_stride,
            c.iso.label()
        );
    }
    print_plan("default", &default, &s.bench);
    print_misses(&found);
    if a.truth_campaigns > 0 {
        let mut rows = Vec::new();
        if let Some(c) = found.chosen() {
            rows.push(("chosen", truth_check(&c.candidate.grid, &target, &s, a.truth_campaigns, s.seed)));
        }
        rows.push(("default", truth_check(&default.candidate.grid, &target, &s, a.truth_campaigns, s.seed)));
        print_truth(&target, a.truth_campaigns, &rows);
    }
    Ok(())
}

/// How the search was made (the family, the method, the simulated stage), and the two
/// floors it sizes the ISO 9283 cycles and the validation set by.
fn say_method(target: &Target, family: &Family, found: &Search, s: &Setting, wall: f64) {
    println!("shortest plan: {}", target.words());
    println!(
        "searched {} of {} plans in order of bench time (radii {:?} mm, steps {:?} mm, orientation offsets {:?} deg; validation the grid \
         interleaved, as sparse as keeps {} poses) in {wall:.2} s, each identified ({}) on a simulated {} stage (seed {}, default imperfections, \
         tracker {} um)",
        found.assessed.len(),
        family.plans().len(),
        family.radii_mm,
        family.steps_mm,
        family.offsets_deg,
        validation_poses_needed(),
        s.method.name(),
        s.scenario,
        s.seed,
        s.tracker_um
    );
    let floor = noise_floor(s.tracker_um, Params::nominal().chains[0].l3);
    let iso = s.iso();
    let readings = iso.cycles * iso.readings;
    println!(
        "ISO 9283 {}: the fewest cycles whose AP ({ISO_AP_FACTOR} x the tracker's share, {:.1} um / sqrt({readings}) \
         = {:.1} um, {:.1} arcsec) sees below one reading's tracker floor ({:.1} um, {:.1} arcsec), from both sides",
        iso.label(),
        floor.rms_um,
        ISO_AP_FACTOR * floor.rms_um / (readings as f64).sqrt(),
        ISO_AP_FACTOR * floor.rms_arcsec / (readings as f64).sqrt(),
        floor.rms_um,
        floor.rms_arcsec
    );
    println!(
        "validation: at least {} poses, so that a calibrated stage at the floor passes the verdict's {FLOOR_FACTOR} x \
         floor test in {:.0} % of sessions (chi-square of one dof a pose in orientation)",
        validation_poses_needed(),
        100.0 * (1.0 - VALIDATION_FALSE_ALARM)
    );
}

fn cost_words(c: &Candidate, bench: &BenchTime) -> String {
    let extra = if bench.tracker_seconds_per_stop > 0.0 {
        format!(" + {} s of tracker a stop", bench.tracker_seconds_per_stop)
    } else {
        String::new()
    };
    format!("{} moves, {} at {} s a move{extra}", c.moves, duration_words(c.seconds), bench.seconds_per_move)
}

fn print_plan(what: &str, a: &Assessed, bench: &BenchTime) {
    let c = &a.candidate;
    println!("{what}: {}", cost_words(c, bench));
    println!("  grid        {} ({} targets, {} moves)", c.grid_words(), c.grid_targets, 2 * c.grid_targets);
    let every = match c.validation_stride {
        1 => "every point".to_string(),
        2 => "every second point in x and y".to_string(),
        3 => "every third point in x and y".to_string(),
        k => format!("every {k}th point in x and y"),
    };
    println!(
        "  validation  the grid interleaved, {every} ({} targets, {} moves)",
        c.validation_targets,
        2 * c.validation_targets
    );
    println!(
        "  ISO 9283    {} ({} stops, {} moves, {})",
        c.iso.label(),
        c.iso.poses * c.iso.cycles,
        c.iso.moves(),
        duration_words(bench.seconds_with_readings(c.iso.poses * c.iso.cycles, c.iso.readings))
    );
    match &a.predicted {
        Some(p) => println!(
            "  predicted after over {}: RMS {:.2} um (95 % upper bound {:.2} um), {:.1} arcsec (95 % upper bound {:.1} \
             arcsec){}",
            p.region,
            p.figure.rms_um,
            p.rms_upper95_um,
            p.figure.rms_arcsec,
            p.theta_rms_upper95_arcsec,
            if a.meets { "" } else { ": misses the target" }
        ),
        None => println!("  no prediction: the grid could not be identified"),
    }
}

/// The plans just cheaper than the chosen one (or the best ones when none reaches the target).
fn print_misses(found: &Search) {
    let upto = found.chosen.unwrap_or(found.assessed.len());
    let shown: Vec<&Assessed> = found.assessed[..upto].iter().rev().take(4).collect();
    if shown.is_empty() {
        return;
    }
    println!("the cheaper plans miss it (the nearest {}):", shown.len());
    for a in shown {
        let p = a.predicted.as_ref().map_or("no prediction".to_string(), |p| {
            format!("upper bound {:.2} um, {:.1} arcsec", p.rms_upper95_um, p.theta_rms_upper95_arcsec)
        });
        println!(
            "  {:>4} moves {:>12}  {:<40} {p}",
            a.candidate.moves,
            duration_words(a.candidate.seconds),
            a.candidate.grid_words()
        );
    }
}

fn print_truth(target: &Target, n: usize, rows: &[(&str, TruthCheck)]) {
    println!(
        "truth on {n} simulated campaigns (seeded; the true stage in the measured frames, over {}, 0.5 mm lattice):",
        target.region.name
    );
    println!(
        "  {:<8} {:>11} {:>11} {:>14} {:>14} {:>16} {:>16}",
        "plan", "RMS um", "worst um", "RMS arcsec", "worst arcsec", "under bound um", "under bound \""
    );
    for (what, t) in rows {
        let f = t.summary();
        let (cu, ca) = t.covered();
        let n = t.rows.len();
        println!(
            "  {what:<8} {:>11.2} {:>11.2} {:>14.1} {:>14.1} {:>16} {:>16}",
            f.rms_um,
            f.max_um,
            f.rms_arcsec,
            f.max_arcsec,
            format!("{cu}/{n}"),
            format!("{ca}/{n}")
        );
        for f in &t.failed {
            println!("  {what}: failed: {f}");
        }
    }
    println!(
        "  (RMS: over campaigns of each campaign's RMS over the region; worst: the largest |dp|, |dtheta| of any \
         campaign)"
    );
}
