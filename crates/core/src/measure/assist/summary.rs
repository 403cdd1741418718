//! What the assistant measurement says: the derived values per chain, each label's readings,
//! and the report with its uncertainties, warnings and notes.

use crate::measure::AssistParams;
use crate::measure::labels::PLATFORM_LABELS;
use crate::measure::platform_fit::{FitError, PlatformTemplate};
use crate::measure::world_frame::WorldFrame;
use crate::model::{N_CHAINS, PER_CHAIN, ParamKind};

/// Values derived for one chain (rad, mm); `None` where the points were not there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DerivedChain {
    pub alpha: Option<f64>,
    pub d0: Option<f64>,
    /// Model sense: angle(P - C_i) - angle(C2 - C1).
    pub beta: Option<f64>,
    pub l3: Option<f64>,
    pub xa: Option<f64>,
    pub ya: Option<f64>,
    pub l2: Option<f64>,
    /// The paper's Table 7 angle: at C_i between C_i -> P and C_i -> C_(i+1).
    pub internal_beta: Option<f64>,
    /// Slider coordinate (B_i - A_i) . u(alpha_i) (mm), with or without joint readings.
    pub slider_mm: Option<f64>,
}

/// Values per chain in a flat layout: the seven parameters, internal beta, slider.
pub const PER_DERIVED: usize = PER_CHAIN + 2;
pub(super) const N_DERIVED: usize = N_CHAINS * PER_DERIVED;

impl DerivedChain {
    /// A value by its offset in the flat layout.
    fn get(&self, offset: usize) -> Option<f64> {
        match offset {
            0 => self.alpha,
            1 => self.d0,
            2 => self.beta,
            3 => self.l3,
            4 => self.xa,
            5 => self.ya,
            6 => self.l2,
            7 => self.internal_beta,
            _ => self.slider_mm,
        }
    }

    /// A parameter by kind.
    pub fn param(&self, kind: ParamKind) -> Option<f64> {
        self.get(kind.offset())
    }
}

/// All derived values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derived {
    pub chains: [DerivedChain; N_CHAINS],
}

impl Derived {
    pub(super) fn flat(&self) -> [Option<f64>; N_DERIVED] {
        std::array::from_fn(|j| self.chains[j / PER_DERIVED].get(j % PER_DERIVED))
    }
}

/// One label's readings.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelSummary {
    pub label: String,
    /// Readings given.
    pub readings: usize,
    /// Excluded outliers: (line in the file if known, else reading number 1.., distance
    /// from the label's median in mm).
    pub excluded: Vec<(usize, f64)>,
    /// Mean of the kept readings, tracker frame.
    pub mean_tracker: [f64; 3],
    /// The same in the world frame.
    pub world: [f64; 3],
    /// Rms distance of the kept readings from their mean (mm); 0 for one reading.
    pub spread_mm: f64,
}

/// A label the derivation reads that the points do not have, and the parameters not derived
/// for want of it (`d0_2`, `l2_2` for B2).
#[derive(Debug, Clone, PartialEq)]
pub struct MissingLabel {
    pub label: String,
    pub params: Vec<String>,
}

impl std::fmt::Display for MissingLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} is not among the assistant points: {} not derived (nominal, no weight as a prior); measure {} to derive {}",
            self.label,
            self.params.join(", "),
            self.label,
            if self.params.len() > 1 { "them" } else { "it" }
        )
    }
}

/// Everything the assistant measurement says, for the operator and the identification.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistReport {
    /// Derived parameters (nominal where not measured) and their standard uncertainty in
    /// the measured world frame (the propagated one, or the rounds' where they disagree;
    /// infinite where not measured). The frame's own uncertainty is `sigma_world_frame`.
    pub assist: AssistParams,
    /// The derived values (mean points).
    pub derived: Derived,
    /// Propagated from the noise of every point but the W points (rad, mm), in the
    /// measured world frame; index as [`Derived`]'s flat layout (9 per chain: the seven
    /// parameters, internal beta, slider coordinate).
    pub sigma_propagated: Vec<f64>,
    /// The W points' share: how far the measured world frame itself is uncertain (common to
    /// every derived value and every pose measured in that frame; not in `assist.sigma`).
    pub sigma_world_frame: Vec<f64>,
    /// Standard error of the mean over rounds, when the rounds allow it.
    pub sigma_rounds: Option<Vec<f64>>,
    /// The derivation of each round on its own (for a Table 7 view).
    pub per_round: Vec<Derived>,
    /// Point noise used for the propagation (um per coordinate) and where it came from.
    pub point_sd_um: f64,
    pub point_sd_from_rounds: bool,
    pub labels: Vec<LabelSummary>,
    pub world: WorldFrame,
    /// False when the file had no W points (taken as already in the world frame).
    pub world_from_w_points: bool,
    /// Rms and largest |z| of the points in the world frame (mm), and the label of the largest.
    pub z_rms_mm: f64,
    pub z_max_mm: f64,
    pub z_max_label: String,
    /// Consistency warnings; each names labels and numbers.
    pub warnings: Vec<String>,
    /// The consistency checks (also among the warnings) that fail by more than
    /// [`super::GROSS_SIGMAS`] of their own noise beyond their tolerance: no tracker noise
    /// explains them. The commands refuse such points unless the operator accepts them.
    pub failures: Vec<String>,
    /// Things worth knowing that are not problems.
    pub notes: Vec<String>,
    /// Assistant labels the points lack, each with the parameters not derived for want of
    /// it (those keep their nominal value and carry no weight as a prior).
    pub missing: Vec<MissingLabel>,
}

/// The rounds' standard error of a derived value over its propagated sigma beyond which the
/// rounds' figure is taken (and said in a note): the ratio that n rounds (n - 1 degrees of
/// freedom) exceed by chance in 0.1 % of the values, sqrt(chi2_0.999(n - 1) / (n - 1)).
pub fn rounds_disagree(rounds: usize) -> f64 {
    const CHI2_999: [f64; 9] = [10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12, 27.88];
    let dof = rounds.saturating_sub(1).max(1);
    match CHI2_999.get(dof - 1) {
        Some(c) => (c / dof as f64).sqrt(),
        None => (1.0 + 3.1 * (2.0 / dof as f64).sqrt()).sqrt(), // normal approximation, many rounds
    }
}

impl AssistReport {
    /// Sigma of one flat derived value: the propagated one (from the point noise pooled
    /// over every repeated reading: many degrees of freedom), unless the rounds' own spread
    /// (a few degrees of freedom) is larger than chance allows ([`rounds_disagree`]), which
    /// says the rounds differ by more than tracker noise. Taking the larger of the two always
    /// overstated the sigma by 15-25 % and made the fused prediction pessimistic.
    pub(super) fn combined(&self, j: usize) -> f64 {
        let r = self.sigma_rounds.as_ref().map(|v| v[j]).unwrap_or(0.0);
        let p = self.sigma_propagated[j];
        if r > rounds_disagree(self.per_round.len()) * p { r } else { p }
    }

    /// A note for each parameter whose rounds scatter more than the point noise explains.
    pub(super) fn rounds_disagreements(&self) -> Vec<String> {
        let Some(rounds) = &self.sigma_rounds else { return Vec::new() };
        let limit = rounds_disagree(self.per_round.len());
        let mut out = Vec::new();
        for (j, (&r, &p)) in rounds.iter().zip(&self.sigma_propagated).enumerate() {
            let (chain, k) = (j / PER_DERIVED, j % PER_DERIVED);
            if k < PER_CHAIN && r.is_finite() && p.is_finite() && r > limit * p {
                let kind = ParamKind::ALL[k];
                out.push(format!(
                    "{}_{}: its rounds scatter more than the tracker noise explains (standard error {:.4} {u} over the rounds, {:.4} {u} from the point noise): the rounds' figure is used; check the points of that chain round by round",
                    kind.name(),
                    chain + 1,
                    kind.to_display(r),
                    kind.to_display(p),
                    u = kind.display_unit()
                ));
            }
        }
        out
    }

    /// The as-built platform template (P, C1..C3 in the world frame at the assistant pose),
    /// for measuring grid poses by the rigid fit.
    pub fn template(&self) -> Result<PlatformTemplate, FitError> {
        PlatformTemplate::from_world(
            PLATFORM_LABELS.map(|l| self.labels.iter().find(|s| s.label == l).map(|s| [s.world[0], s.world[1]])),
        )
    }

    /// The world frame's share of one parameter's uncertainty (rad, mm).
    pub fn world_frame_sigma(&self, chain: usize, kind: ParamKind) -> f64 {
        self.sigma_world_frame[chain * PER_DERIVED + kind.offset()]
    }

    /// Combined sigma of the internal beta of chain i (rad).
    pub fn internal_beta_sigma(&self, i: usize) -> f64 {
        self.combined(i * PER_DERIVED + PER_CHAIN)
    }

    /// Combined sigma of the slider coordinate of chain i (mm).
    pub fn slider_sigma(&self, i: usize) -> f64 {
        self.combined(i * PER_DERIVED + PER_CHAIN + 1)
    }
}
