//! The 21 kinematic parameters, seven per chain, in the paper's order (Eq. 7):
//! `[alpha, d0, beta, l3, xa, ya, l2]`. Radians and millimetres inside; files a
//! person reads carry degrees and millimetres in their field names.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Number of kinematic chains (the paper's joints X, Y, Z).
pub const N_CHAINS: usize = 3;
/// Parameters per chain.
pub const PER_CHAIN: usize = 7;
/// All parameters.
pub const N_PARAMS: usize = N_CHAINS * PER_CHAIN;

/// A vector of all 21 parameters (or of their errors), chain-major.
pub type ParamVector = SVector<f64, N_PARAMS>;

/// A 21 x 21 matrix over the parameters (a covariance, an information matrix, a correlation,
/// a gauge map's derivative).
pub type ParamMatrix = SMatrix<f64, N_PARAMS, N_PARAMS>;

/// One of the seven per-chain parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamKind {
    /// Direction of guideway i in the world frame.
    Alpha,
    /// Encoder zero offset: slider coordinate = reading + d0.
    D0,
    /// Direction of C_i -> P in the platform frame.
    Beta,
    /// Distance P to C_i.
    L3,
    /// x of guideway origin A_i.
    Xa,
    /// y of guideway origin A_i.
    Ya,
    /// Linkage length B_i C_i.
    L2,
}

impl ParamKind {
    /// The paper's order (Eq. 7).
    pub const ALL: [ParamKind; PER_CHAIN] =
        [ParamKind::Alpha, ParamKind::D0, ParamKind::Beta, ParamKind::L3, ParamKind::Xa, ParamKind::Ya, ParamKind::L2];

    /// Position inside a chain's block of seven.
    pub fn offset(self) -> usize {
        self as usize
    }

    /// The name used in files and on screen.
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Alpha => "alpha",
            ParamKind::D0 => "d0",
            ParamKind::Beta => "beta",
            ParamKind::L3 => "l3",
            ParamKind::Xa => "xa",
            ParamKind::Ya => "ya",
            ParamKind::L2 => "l2",
        }
    }

    /// Parse a file name (`alpha`, `d0`, ...).
    pub fn from_name(s: &str) -> Option<ParamKind> {
        ParamKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// True for the two angles (alpha, beta).
    pub fn is_angle(self) -> bool {
        matches!(self, ParamKind::Alpha | ParamKind::Beta)
    }

    /// Unit a person reads: `deg` or `mm`.
    pub fn display_unit(self) -> &'static str {
        if self.is_angle() { "deg" } else { "mm" }
    }

    /// Internal value (rad or mm) to display value (deg or mm).
    pub fn to_display(self, v: f64) -> f64 {
        if self.is_angle() { v.to_degrees() } else { v }
    }

    /// Display value (deg or mm) to internal value (rad or mm).
    pub fn from_display(self, v: f64) -> f64 {
        if self.is_angle() { v.to_radians() } else { v }
    }
}

/// Index of parameter `kind` of chain `chain` (0-based) in a [`ParamVector`].
pub fn param_index(chain: usize, kind: ParamKind) -> usize {
    chain * PER_CHAIN + kind.offset()
}

/// Human label of parameter index `j`, e.g. `alpha_1`.
pub fn param_label(j: usize) -> String {
    format!("{}_{}", ParamKind::ALL[j % PER_CHAIN].name(), j / PER_CHAIN + 1)
}

/// Which root of the inverse kinematics a chain works in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum SliderMode {
    /// The slider trails its vertex along the guide: `(C_i - B_i) . u(alpha_i) > 0`,
    /// the minus root. This stage's working mode (docs/model.md#inverse-kinematics).
    #[default]
    Trailing,
    /// The slider leads its vertex: the plus root.
    Leading,
}

impl SliderMode {
    /// Sign of the square root in `s = c -/+ sqrt(disc)`.
    pub fn root_sign(self) -> f64 {
        match self {
            SliderMode::Trailing => -1.0,
            SliderMode::Leading => 1.0,
        }
    }
}

/// The seven parameters of one chain (radians, millimetres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    pub alpha: f64,
    pub d0: f64,
    pub beta: f64,
    pub l3: f64,
    pub xa: f64,
    pub ya: f64,
    pub l2: f64,
    /// Working mode of this chain (not a parameter: it is never identified).
    pub mode: SliderMode,
}

impl Chain {
    /// Value of one parameter.
    pub fn get(&self, kind: ParamKind) -> f64 {
        match kind {
            ParamKind::Alpha => self.alpha,
            ParamKind::D0 => self.d0,
            ParamKind::Beta => self.beta,
            ParamKind::L3 => self.l3,
            ParamKind::Xa => self.xa,
            ParamKind::Ya => self.ya,
            ParamKind::L2 => self.l2,
        }
    }

    /// Mutable access to one parameter.
    pub fn get_mut(&mut self, kind: ParamKind) -> &mut f64 {
        match kind {
            ParamKind::Alpha => &mut self.alpha,
            ParamKind::D0 => &mut self.d0,
            ParamKind::Beta => &mut self.beta,
            ParamKind::L3 => &mut self.l3,
            ParamKind::Xa => &mut self.xa,
            ParamKind::Ya => &mut self.ya,
            ParamKind::L2 => &mut self.l2,
        }
    }

    /// Guideway origin A_i.
    pub fn a(&self) -> [f64; 2] {
        [self.xa, self.ya]
    }
}

/// The whole stage's kinematic description: three chains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub chains: [Chain; N_CHAINS],
}

/// The paper's design dimensions (section 2.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// Static-platform circumradius.
    pub l1_mm: f64,
    /// Linkage length.
    pub l2_mm: f64,
    /// Moving-platform circumradius.
    pub l3_mm: f64,
}

impl Design {
    /// The paper's stage: L1 210, L2 95, L3 28 mm.
    pub const PAPER: Design = Design { l1_mm: 210.0, l2_mm: 95.0, l3_mm: 28.0 };
}

impl Params {
    /// The nominal (designed) parameters of a symmetric stage, per docs/model.md#parameters:
    /// alpha_i = 2 pi (i-1)/3, beta_i = pi/6 + alpha_i, A_i = L1 u(210 deg + 120 deg (i-1)).
    pub fn from_design(d: Design) -> Params {
        let chain = |i: usize| {
            let alpha = 2.0 * PI * i as f64 / 3.0;
            let a_dir = (210.0f64 + 120.0 * i as f64).to_radians();
            Chain {
                alpha,
                d0: 0.0,
                beta: PI / 6.0 + alpha,
                l3: d.l3_mm,
                xa: d.l1_mm * a_dir.cos(),
                ya: d.l1_mm * a_dir.sin(),
                l2: d.l2_mm,
                mode: SliderMode::Trailing,
            }
        };
        Params { chains: [chain(0), chain(1), chain(2)] }
    }

    /// The paper's stage.
    pub fn nominal() -> Params {
        Params::from_design(Design::PAPER)
    }

    /// All 21 values, chain-major, in the paper's order.
    pub fn to_vector(&self) -> ParamVector {
        ParamVector::from_fn(|j, _| self.chains[j / PER_CHAIN].get(ParamKind::ALL[j % PER_CHAIN]))
    }

    /// An identifier of this parameter set (`p` and 16 hex digits): a digest of the 21 values
    /// to 10 significant digits, so that a set recomputed from the same captures (another
    /// build, a replay) has the same identifier and any other set another one. Moves record
    /// it beside the joints they were commanded with.
    pub fn set_id(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in self.to_vector().iter() {
            for b in format!("{v:.9e};").bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
        format!("p{h:016x}")
    }

    /// The same stage (modes kept) with the 21 values replaced.
    pub fn with_vector(&self, v: &ParamVector) -> Params {
        let mut p = *self;
        for j in 0..N_PARAMS {
            *p.chains[j / PER_CHAIN].get_mut(ParamKind::ALL[j % PER_CHAIN]) = v[j];
        }
        p
    }

    /// These parameters plus an error vector `dq`.
    pub fn perturbed(&self, dq: &ParamVector) -> Params {
        self.with_vector(&(self.to_vector() + dq))
    }

    /// Value of parameter `kind` of chain `chain` (0-based).
    pub fn get(&self, chain: usize, kind: ParamKind) -> f64 {
        self.chains[chain].get(kind)
    }

    /// First non-finite parameter, if any, by label.
    pub fn first_non_finite(&self) -> Option<String> {
        let v = self.to_vector();
        (0..N_PARAMS).find(|&j| !v[j].is_finite()).map(param_label)
    }
}

/// Wrap an angle to (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    let r = a.rem_euclid(2.0 * PI);
    if r > PI { r - 2.0 * PI } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_matches_model_md_table() {
        let p = Params::nominal();
        let a: Vec<[f64; 2]> = p.chains.iter().map(|c| c.a()).collect();
        let expect = [[-181.8653, -105.0], [181.8653, -105.0], [0.0, 210.0]];
        for (got, want) in a.iter().zip(expect) {
            assert!((got[0] - want[0]).abs() < 1e-4, "{got:?} vs {want:?}");
            assert!((got[1] - want[1]).abs() < 1e-9, "{got:?} vs {want:?}");
        }
        let alpha_deg: Vec<f64> = p.chains.iter().map(|c| c.alpha.to_degrees()).collect();
        let beta_deg: Vec<f64> = p.chains.iter().map(|c| c.beta.to_degrees()).collect();
        for (g, w) in alpha_deg.iter().zip([0.0, 120.0, 240.0]) {
            assert!((g - w).abs() < 1e-12);
        }
        for (g, w) in beta_deg.iter().zip([30.0, 150.0, 270.0]) {
            assert!((g - w).abs() < 1e-12);
        }
    }

    #[test]
    fn vector_round_trip_keeps_order() {
        let p = Params::nominal();
        let v = p.to_vector();
        assert_eq!(v[param_index(1, ParamKind::Xa)], p.chains[1].xa);
        assert_eq!(v[param_index(2, ParamKind::L2)], 95.0);
        assert_eq!(p.with_vector(&v), p);
        assert_eq!(param_label(param_index(2, ParamKind::Beta)), "beta_3");
    }

    #[test]
    fn names_parse_back() {
        for k in ParamKind::ALL {
            assert_eq!(ParamKind::from_name(k.name()), Some(k));
        }
        assert_eq!(ParamKind::from_name("gamma"), None);
    }

    #[test]
    fn wrap_pi_range() {
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_pi(2.0 * PI - 0.1) + 0.1).abs() < 1e-12);
    }
}
