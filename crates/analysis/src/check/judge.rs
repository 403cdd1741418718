//! The judgement of a check: the shift of the re-measured poses' barycentres since the
//! calibration (their squared error with the check's own noise and the calibration's
//! predicted after taken out) against the band, with a guard band of twice the check's own
//! standard uncertainty (ISO 14253-1's decision rule). Provably beyond the calibration's
//! predicted after: "recalibrate" (and which parameter the shift points at, from the error
//! model); provably within its measured after and that figure's uncertainty: "still
//! calibrated"; else "cannot tell" (and how many more cycles would tell). Position and
//! orientation are judged each; either beyond is beyond. Pure: the same check file gives
//! the same result, bit for bit.

use super::attribute::points_at;
use super::schema::{Band, CheckFile, CheckResult, PointsAt, Verdict};
use crate::files::FileError;
use crate::identify::PoseSigma;
use crate::iso9283::{Iso9283Summary, IsoReading, IsoRow, summarize};
use crate::measure::GridObservation;
use crate::measure::labels::platform_xy;
use crate::measure::platform_fit::{FitError, PlatformTemplate};
use crate::model::{Joints, Pose};
use crate::session::replay::readings_per_point;
use crate::session::schema::Measured;
use crate::sim::campaign::{CampaignError, world_from_points};
use std::path::Path;
use thiserror::Error;

/// The guard band, in standard uncertainties of the check.
pub const GUARD: f64 = 2.0;

/// More cycles than this "would tell" means none would: the stage sits on the band's edge.
pub const MOST_CYCLES: usize = 10_000;

/// Why a check cannot be judged.
#[derive(Debug, Error)]
pub enum CheckError {
    #[error("stage: {0}")]
    Stage(#[from] FileError),
    #[error("frame: {0}")]
    Frame(#[from] CampaignError),
    #[error("platform template from frame's P, C1, C2, C3: {0}")]
    Template(FitError),
    #[error("captures[{index}] (pose {pose}, cycle {cycle}): {why}")]
    Capture { index: usize, pose: u32, cycle: u32, why: String },
    #[error("no captures: nothing to judge")]
    NoStops,
}

/// The captures as ISO readings, fitted in the check's frame.
pub fn readings(file: &CheckFile) -> Result<Vec<IsoReading>, CheckError> {
    let world = world_from_points(&file.frame)?;
    let template = PlatformTemplate::from_world(platform_xy(&file.frame, &world)).map_err(CheckError::Template)?;
    let mut out = Vec::with_capacity(file.captures.len());
    for (index, c) in file.captures.iter().enumerate() {
        let bad = |why: String| CheckError::Capture { index, pose: c.pose, cycle: c.cycle, why };
        if c.pose == 0 || c.cycle == 0 {
            return Err(bad("pose and cycle are 1-based; found 0".into()));
        }
        let target: Pose = c.target.into();
        let measured = match &c.measured {
            Measured::Points(pts) => {
                template.fit_near(platform_xy(pts, &world), target.theta).map_err(|e| bad(e.to_string()))?
            }
            Measured::Pose(p) => (*p).into(),
            Measured::Pending => return Err(bad("no tracker reading".into())),
        };
        out.push(IsoReading {
            pose: c.pose as usize - 1,
            approach: c.approach,
            obs: GridObservation { target, q: Joints(c.q_mm), measured },
            tracker_readings: readings_per_point(&c.measured),
        });
    }
    Ok(out)
}

/// One figure of the check (position or orientation) against the band: per pose the squared
/// barycentre error and the barycentre's variance (per axis; `dims` axes: 2 for position, 1
/// for orientation), the inner and outer edges of the band.
#[derive(Debug, Clone, PartialEq)]
struct Figure {
    /// (squared error, variance per axis) per pose.
    poses: Vec<(f64, f64)>,
    dims: f64,
    inner: f64,
    outer: f64,
}

impl Figure {
    /// The squared shift, the check's noise and the calibration's predicted after taken out:
    /// mean over poses of |b|^2 - dims u^2, minus inner^2.
    fn shift2(&self) -> f64 {
        let n = self.poses.len().max(1) as f64;
        self.poses.iter().map(|(e2, u2)| e2 - self.dims * u2).sum::<f64>() / n - self.inner * self.inner
    }

    /// Standard deviation of [`Figure::shift2`] with the variances scaled by `scale` (fewer or
    /// more cycles): var |b|^2 = 4 u^2 |mu|^2 + 2 dims u^4 for a Gaussian b, mu taken as b.
    fn sd2(&self, scale: f64) -> f64 {
        let n = self.poses.len().max(1) as f64;
        let v: f64 = self
            .poses
            .iter()
            .map(|(e2, u2)| {
                let u2 = u2 * scale;
                4.0 * u2 * e2 + 2.0 * self.dims * u2 * u2
            })
            .sum();
        v.sqrt() / n
    }

    fn verdict_at(&self, scale: f64) -> Verdict {
        let (x2, sd) = (self.shift2(), self.sd2(scale));
        if x2 - GUARD * sd > self.inner * self.inner {
            Verdict::Recalibrate
        } else if x2 + GUARD * sd <= self.outer * self.outer {
            Verdict::StillCalibrated
        } else {
            Verdict::CannotTell
        }
    }

    /// Cycles in all that would tell, with `n` now; `None`: no number up to [`MOST_CYCLES`].
    fn cycles_to_tell(&self, n: usize) -> Option<usize> {
        let n = n.max(1);
        (n + 1..=MOST_CYCLES).find(|&m| self.verdict_at(n as f64 / m as f64) != Verdict::CannotTell)
    }

    /// The shift (the root of its square, 0 when noise explains it all) and its standard
    /// uncertainty (from the square's, never below the square's root's).
    fn shift(&self) -> (f64, f64) {
        let (x2, sd) = (self.shift2(), self.sd2(1.0));
        let s = x2.max(0.0).sqrt();
        (s, (sd / (2.0 * s.max(1e-12))).min(sd.sqrt()))
    }
}

/// Judge a check file from its captures.
pub fn judge(file: &CheckFile) -> Result<CheckResult, CheckError> {
    let nominal = file.stage.params(Path::new("stage"))?;
    let readings = readings(file)?;
    if readings.is_empty() {
        return Err(CheckError::NoStops);
    }
    let sigma = PoseSigma::tracker_um(file.tracker_sigma_um, nominal.chains[0].l3);
    let iso = summarize(&file.plan.label(), "checked set", &readings, &sigma).ok_or(CheckError::NoStops)?;
    let b = &file.band;
    let (pos, ori) = figures(&iso, b);
    let cycles = iso.poses.iter().map(|r| r.readings).min().unwrap_or(0);
    let (vp, vo) = (pos.verdict_at(1.0), ori.verdict_at(1.0));
    let mut verdict = both(vp, vo);
    let (sp, up) = pos.shift();
    let (so, uo) = ori.shift();
    let poses = iso.poses.len();
    let mut reasons = vec![
        figure_line("position", (sp, up), "um", &pos, (b.stage_um, b.stage_u_um), vp, poses),
        figure_line("orientation", (so, uo), "arcsec", &ori, (b.stage_arcsec, b.stage_u_arcsec), vo, poses),
    ];
    if let Some((line, worse)) = repeatability(b, &iso, cycles) {
        reasons.push(line);
        if worse {
            verdict = Verdict::Recalibrate;
        }
    }
    let more_cycles =
        if verdict == Verdict::CannotTell { more_cycles_to_tell(&[(&pos, vp), (&ori, vo)], cycles) } else { None };
    let attributed =
        if verdict == Verdict::Recalibrate { points_at(&file.params.params(), &iso, u_xy, u_th) } else { None };
    let shape = format!("{poses} poses x {cycles} cycles");
    let words = match verdict {
        Verdict::StillCalibrated => format!(
            "still calibrated: shift {sp:.1} um, {so:.1} arcsec ({shape}), within the calibration's measured after \
             and its uncertainty ({:.1} um, {:.1} arcsec) by more than twice the check's uncertainty",
            pos.outer, ori.outer
        ),
        Verdict::Recalibrate => format!(
            "recalibrate: the stage has shifted by {sp:.1} um, {so:.1} arcsec ({shape}), beyond the \
             calibration's predicted after ({:.1} um, {:.1} arcsec) by more than twice the check's \
             uncertainty{}",
            pos.inner,
            ori.inner,
            attributed.as_ref().map_or(String::new(), attribution_words)
        ),
        Verdict::CannotTell => format!(
            "cannot tell: shift {sp:.1} um +- {up:.1}, {so:.1} arcsec +- {uo:.1} ({shape}) lies within twice the \
             check's uncertainty of the band ({:.1} to {:.1} um, {:.1} to {:.1} arcsec); {}",
            pos.inner,
            pos.outer,
            ori.inner,
            ori.outer,
            more_cycles_words(more_cycles, cycles)
        ),
    };
    Ok(CheckResult {
        verdict,
        words,
        reasons,
        iso,
        shift_um: sp,
        shift_u_um: up,
        shift_arcsec: so,
        shift_u_arcsec: uo,
        more_cycles,
        points_at: attributed,
    })
}

/// A pose's barycentre position: its standard uncertainty per axis (um) from the readings'
/// own scatter, never below the tracker's share (a few cycles' scatter can look small by
/// chance).
fn u_xy(r: &IsoRow) -> f64 {
    r.ap_se_um.max(r.ap_tracker_um) / std::f64::consts::SQRT_2
}

/// A pose's barycentre orientation: its standard uncertainty (arcsec), as [`u_xy`].
fn u_th(r: &IsoRow) -> f64 {
    r.ap_se_arcsec.max(r.ap_tracker_arcsec)
}

/// The check's two figures, position and orientation, against the band `b`.
fn figures(iso: &Iso9283Summary, b: &Band) -> (Figure, Figure) {
    let pos = Figure {
        poses: iso.poses.iter().map(|r| (r.ap_um.powi(2), u_xy(r).powi(2))).collect(),
        dims: 2.0,
        inner: b.predicted_um,
        outer: b.band_um,
    };
    let ori = Figure {
        poses: iso.poses.iter().map(|r| (r.ap_arcsec.powi(2), u_th(r).powi(2))).collect(),
        dims: 1.0,
        inner: b.predicted_arcsec,
        outer: b.band_arcsec,
    };
    (pos, ori)
}

/// The verdict of position and orientation together: either beyond is beyond, both within
/// is within, else cannot tell.
fn both(vp: Verdict, vo: Verdict) -> Verdict {
    if vp == Verdict::Recalibrate || vo == Verdict::Recalibrate {
        Verdict::Recalibrate
    } else if vp == Verdict::StillCalibrated && vo == Verdict::StillCalibrated {
        Verdict::StillCalibrated
    } else {
        Verdict::CannotTell
    }
}

/// A figure's reason line: its shift and uncertainty (`shift`), where it lies against the
/// band `f` (verdict `v`), the band's predicted after and the stage's measured after
/// (`stage`, with its uncertainty), over `poses` poses.
fn figure_line(
    what: &str,
    (shift, u): (f64, f64),
    unit: &str,
    f: &Figure,
    (stage, stage_u): (f64, f64),
    v: Verdict,
    poses: usize,
) -> String {
    let rel = match v {
        Verdict::StillCalibrated => format!("within the band's outer edge {:.1} {unit}", f.outer),
        Verdict::Recalibrate => format!("beyond the calibration's predicted after {:.1} {unit}", f.inner),
        Verdict::CannotTell => {
            format!("between the band's edges {:.1} and {:.1} {unit}, inside the guard band", f.inner, f.outer)
        }
    };
    format!(
        "{what}: shift {shift:.1} {unit} RMS over the {poses} poses, u {u:.1} {unit}: {rel} (predicted after {:.1} \
         {unit}; measured after, the readings' noise taken out, {stage:.1} {unit} +- {stage_u:.1})",
        f.inner
    )
}

/// Repeatability against the calibration's own test, when the band has one: its reason line,
/// and whether it is worse (only when proven so, beyond both uncertainties).
fn repeatability(b: &Band, iso: &Iso9283Summary, cycles: usize) -> Option<(String, bool)> {
    let n = cycles.max(2) as f64;
    let rp_u = |rp: f64| rp / (2.0 * (n - 1.0)).sqrt();
    let rp_cal = b.rp_um?;
    let rp = iso.overall.rp_um;
    let worse = rp - GUARD * rp_u(rp) > rp_cal + GUARD * rp_u(rp_cal);
    let line = format!(
        "repeatability: RP {rp:.1} um against the calibration's test {rp_cal:.1} um{}",
        if worse { ": worse beyond both uncertainties" } else { "" }
    );
    Some((line, worse))
}

/// More cycles (beyond `cycles`) that would tell every figure that cannot tell yet; `None`:
/// no number up to [`MOST_CYCLES`] would.
fn more_cycles_to_tell(figures: &[(&Figure, Verdict)], cycles: usize) -> Option<usize> {
    let tell: Vec<Option<usize>> =
        figures.iter().filter(|(_, v)| *v == Verdict::CannotTell).map(|(f, _)| f.cycles_to_tell(cycles)).collect();
    tell.iter().copied().collect::<Option<Vec<usize>>>().and_then(|v| v.into_iter().max()).map(|c| c - cycles)
}

/// What the shift points at, as the words of a recalibrate verdict go on: the chain, the
/// parameter, its change and how much it explains, and what explains it as well.
fn attribution_words(p: &PointsAt) -> String {
    let chain = if p.chain == 0 { "every chain".to_string() } else { format!("chain {}", p.chain) };
    let alike = if p.alike.is_empty() {
        String::new()
    } else {
        format!("; as well explained by {}, which these poses cannot tell from it", p.alike.join(", "))
    };
    format!(
        "; it points at {chain}'s {} ({} {:+.1} {} +- {:.1}, explaining {:.0} % of it{alike})",
        p.kind,
        p.param,
        p.change,
        p.unit,
        p.change_u,
        100.0 * p.explained
    )
}

/// How many more cycles would tell (`more`, beyond `cycles`), in the words of a cannot-tell
/// verdict.
fn more_cycles_words(more: Option<usize>, cycles: usize) -> String {
    match more {
        Some(m) => format!("about {m} more cycle{} would tell ({} in all)", if m == 1 { "" } else { "s" }, cycles + m),
        None => format!("no number of cycles up to {MOST_CYCLES} would: the stage sits on the band's edge"),
    }
}

/// The band of a calibration: its predicted after (um, arcsec) and its measured after (RMS
/// |dp| and dtheta of `moves` validation moves), one reading's noise `reading` (per axis um,
/// arcsec) taken out of the latter. The square of an RMS of n values has the relative
/// standard deviation sqrt(2 / (n dims)) (a chi-square of n dims degrees of freedom).
pub fn band_of(source: String, moves: usize, predicted: (f64, f64), after: (f64, f64), reading: (f64, f64)) -> Band {
    let n = moves.max(1) as f64;
    let stage = |after: f64, reading: f64, dims: f64| {
        let a2 = (after * after - dims * reading * reading).max(0.0);
        let sd2 = after * after * (2.0 / (n * dims)).sqrt();
        let s = a2.sqrt();
        (s, (sd2 / (2.0 * s.max(1e-12))).min(sd2.sqrt()))
    };
    let (su, suu) = stage(after.0, reading.0, 2.0);
    let (sa, sau) = stage(after.1, reading.1, 1.0);
    Band {
        source,
        moves,
        predicted_um: predicted.0,
        predicted_arcsec: predicted.1,
        after_um: after.0,
        after_arcsec: after.1,
        reading_um: reading.0,
        reading_arcsec: reading.1,
        stage_um: su,
        stage_u_um: suu,
        stage_arcsec: sa,
        stage_u_arcsec: sau,
        band_um: su.max(predicted.0) + GUARD * suu,
        band_arcsec: sa.max(predicted.1) + GUARD * sau,
        rp_um: None,
        rp_arcsec: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure(e: f64, u: f64, inner: f64, outer: f64) -> Figure {
        Figure { poses: vec![(e * e, u * u); 5], dims: 1.0, inner, outer }
    }

    #[test]
    fn the_guard_band_decides_between_the_edges_and_more_cycles_shrink_it() {
        // No shift beyond the noise: within the outer edge.
        assert_eq!(figure(2.0, 2.0, 1.0, 6.0).verdict_at(1.0), Verdict::StillCalibrated);
        // A shift far beyond the inner edge.
        assert_eq!(figure(12.0, 2.0, 1.0, 6.0).verdict_at(1.0), Verdict::Recalibrate);
        // Between the edges: more cycles tell.
        let f = figure(6.0, 2.0, 4.0, 6.0);
        assert_eq!(f.verdict_at(1.0), Verdict::CannotTell);
        let m = f.cycles_to_tell(10).unwrap();
        assert!(m > 10 && f.verdict_at(10.0 / m as f64) != Verdict::CannotTell, "{m}");
        assert!(f.verdict_at(10.0 / (m - 1) as f64) == Verdict::CannotTell);
        let (s, u) = figure(3.0, 1.0, 0.0, 6.0).shift();
        assert!((s - 8.0f64.sqrt()).abs() < 1e-12 && u > 0.0 && u.is_finite());
        let (s, u) = figure(0.5, 1.0, 0.0, 6.0).shift();
        assert!(s == 0.0 && u.is_finite() && u > 0.0);
    }

    #[test]
    fn the_band_takes_the_readings_noise_out_of_the_measured_after() {
        // 8 um RMS |dp| of which 2 x 5^2 is noise: sqrt(64 - 50) of the stage's own.
        let b = band_of("v".into(), 50, (1.0, 7.0), (8.0, 50.0), (5.0, 42.5));
        assert!((b.stage_um - 14.0f64.sqrt()).abs() < 1e-12);
        assert!(b.band_um > b.stage_um && b.band_um.is_finite());
        assert!((b.stage_arcsec - (2500.0f64 - 42.5 * 42.5).sqrt()).abs() < 1e-9);
        // All noise: the prediction is the floor, the band still finite.
        let b = band_of("v".into(), 50, (1.0, 7.0), (5.0, 30.0), (5.0, 42.5));
        assert!(b.stage_um == 0.0 && b.band_um >= 1.0 && b.band_um.is_finite());
    }
}
