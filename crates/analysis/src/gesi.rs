//! GESI, the Global Errors Sensitive Index (paper Eq. 8): which error source moves which
//! output over the workspace.
//!
//! The paper divides each term `J_ij dq_j` by the output error `dX_i`, which is unbounded
//! where `dX_i` crosses zero. docs/model.md#gesi fixes the robust share
//! `GESI_ij = mean over the region of |J_ij dq_j| / sum_k |J_ik dq_k|` (each row sums to 1);
//! the paper's signed ratio `mean of J_ij dq_j / dX_i` is offered as well, labelled as such,
//! over the points where `|dX_i|` is not tiny (the skipped points are counted).

use super::error::AnalysisError;
use super::region::MapArea;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, PoseModel};

/// One of the three outputs (rows of J).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Output {
    Dx,
    Dy,
    Dtheta,
}

impl Output {
    pub const ALL: [Output; 3] = [Output::Dx, Output::Dy, Output::Dtheta];

    /// Row of J.
    pub fn row(self) -> usize {
        self as usize
    }

    /// Name in tables and titles.
    pub fn name(self) -> &'static str {
        match self {
            Output::Dx => "dx",
            Output::Dy => "dy",
            Output::Dtheta => "dtheta",
        }
    }
}

/// Points where `|dX_i|` is below this fraction of `sum_k |J_ik dq_k|` (more than 99 %
/// cancellation) are left out of the signed ratio: there a single term's ratio exceeds 100.
pub const DEFAULT_SIGNED_MIN_FRACTION: f64 = 0.01;

/// GESI of every parameter on every output over a region.
#[derive(Debug, Clone, PartialEq)]
pub struct Gesi {
    /// Robust share (docs/model.md#gesi), `share[output][param]`; each row sums to 1.
    pub share: [[f64; N_PARAMS]; 3],
    /// The paper's signed ratio (Eq. 8) over the points kept for that output; each row
    /// sums to 1 as well. Its entries may exceed 1 or be negative.
    pub signed: [[f64; N_PARAMS]; 3],
    /// Points kept for the signed ratio, per output.
    pub signed_points: [usize; 3],
    /// Points skipped from the signed ratio because `|dX_i|` was tiny, per output.
    pub signed_skipped: [usize; 3],
    /// Points of the region (where the error model was evaluated).
    pub n_points: usize,
    /// The fraction that decided "tiny" for the signed ratio.
    pub signed_min_fraction: f64,
}

/// GESI over a region for parameters `p` and errors `dq`, with the default guard.
pub fn gesi(p: &Params, region: &MapArea, dq: &ParamVector) -> Result<Gesi, AnalysisError> {
    gesi_with(p, region, dq, DEFAULT_SIGNED_MIN_FRACTION)
}

/// GESI with a chosen guard for the signed ratio.
pub fn gesi_with(p: &Params, region: &MapArea, dq: &ParamVector, min_fraction: f64) -> Result<Gesi, AnalysisError> {
    if let Some(j) = (0..N_PARAMS).find(|&j| !dq[j].is_finite()) {
        return Err(AnalysisError::NonFiniteScenario { what: crate::model::param_label(j) });
    }
    if dq.iter().all(|v| *v == 0.0) {
        return Err(AnalysisError::NonFiniteScenario {
            what: "vector (it is all zeros, so no source has a share)".into(),
        });
    }
    let mut share = [[0.0; N_PARAMS]; 3];
    let mut signed = [[0.0; N_PARAMS]; 3];
    let mut signed_points = [0usize; 3];
    let mut signed_skipped = [0usize; 3];
    let mut n_points = 0usize;
    let mut share_points = [0usize; 3];
    for (_, _, pose) in region.nodes(p) {
        let Some(j) = PoseModel::at(p, &pose)?.error_jacobian() else { continue };
        n_points += 1;
        for out in Output::ALL {
            let r = out.row();
            let terms: [f64; N_PARAMS] = std::array::from_fn(|k| j[(r, k)] * dq[k]);
            let abs_sum: f64 = terms.iter().map(|t| t.abs()).sum();
            if abs_sum == 0.0 {
                // This output does not move at all here: no share to attribute.
                signed_skipped[r] += 1;
                continue;
            }
            share_points[r] += 1;
            for k in 0..N_PARAMS {
                share[r][k] += terms[k].abs() / abs_sum;
            }
            let dx: f64 = terms.iter().sum();
            if dx.abs() < min_fraction * abs_sum {
                signed_skipped[r] += 1;
                continue;
            }
            signed_points[r] += 1;
            for k in 0..N_PARAMS {
                signed[r][k] += terms[k] / dx;
            }
        }
    }
    if n_points == 0 {
        return Err(AnalysisError::EmptyRegion { what: region.describe() });
    }
    for r in 0..3 {
        for k in 0..N_PARAMS {
            if share_points[r] > 0 {
                share[r][k] /= share_points[r] as f64;
            }
            if signed_points[r] > 0 {
                signed[r][k] /= signed_points[r] as f64;
            }
        }
    }
    Ok(Gesi { share, signed, signed_points, signed_skipped, n_points, signed_min_fraction: min_fraction })
}

impl Gesi {
    /// Robust share of one kind of parameter (summed over the three chains) on an output.
    pub fn kind_share(&self, out: Output, kind: ParamKind) -> f64 {
        (0..3).map(|i| self.share[out.row()][i * PER_CHAIN + kind.offset()]).sum()
    }

    /// Robust share of a kind averaged over the three outputs.
    pub fn kind_share_mean(&self, kind: ParamKind) -> f64 {
        Output::ALL.iter().map(|&o| self.kind_share(o, kind)).sum::<f64>() / 3.0
    }

    /// The kinds ranked by [`Gesi::kind_share_mean`], largest first.
    pub fn kind_ranking(&self) -> Vec<(ParamKind, f64)> {
        let mut v: Vec<(ParamKind, f64)> = ParamKind::ALL.iter().map(|&k| (k, self.kind_share_mean(k))).collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v
    }

    /// The main error source: the kind of parameter with the largest mean robust share
    /// (the paper's Table 2 names kinds: "guide way angle error (delta alpha_i)").
    pub fn main_kind(&self) -> ParamKind {
        self.kind_ranking()[0].0
    }

    /// The main error source of one output.
    pub fn main_kind_of(&self, out: Output) -> ParamKind {
        *ParamKind::ALL.iter().max_by(|a, b| self.kind_share(out, **a).total_cmp(&self.kind_share(out, **b))).unwrap()
    }

    /// Share of the angle errors (alpha, beta) on an output; the rest is the lengths'.
    pub fn angle_share(&self, out: Output) -> f64 {
        ParamKind::ALL.iter().filter(|k| k.is_angle()).map(|&k| self.kind_share(out, k)).sum()
    }

    /// The parameters ranked by robust share on an output, largest first: `(index, share)`.
    pub fn ranking(&self, out: Output) -> Vec<(usize, f64)> {
        let mut v: Vec<(usize, f64)> = (0..N_PARAMS).map(|k| (k, self.share[out.row()][k])).collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::THETA0_DEG;
    use crate::param_errors::UniformErrors;

    fn workspace() -> MapArea {
        // A 2 mm lattice keeps the test fast; the shares change in the third decimal only.
        MapArea::workspace_with_step(THETA0_DEG.to_radians(), 2.0).unwrap()
    }

    fn of(s: UniformErrors, region: &MapArea) -> Gesi {
        gesi(&Params::nominal(), region, &s.errors().dq).unwrap()
    }

    #[test]
    fn shares_sum_to_one() {
        let g = of(UniformErrors::Small, &MapArea::paper_grid());
        assert_eq!(g.n_points, 49);
        for r in 0..3 {
            let s: f64 = g.share[r].iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "{s}");
            if g.signed_points[r] > 0 {
                let s: f64 = g.signed[r].iter().sum();
                assert!((s - 1.0).abs() < 1e-9, "{s}");
            }
            assert_eq!(g.signed_points[r] + g.signed_skipped[r], 49);
        }
    }

    /// Paper Table 2: Figs. 3 and 4 -> guideway angle error alpha; Fig. 5 -> the length
    /// errors, the linkage length l2 first. Computed over the reachable workspace at theta0
    /// and over the Fig. 7 grid.
    #[test]
    fn main_error_sources_are_table_2s() {
        for region in [workspace(), MapArea::paper_grid()] {
            let g3 = of(UniformErrors::LargeAngles, &region);
            let g4 = of(UniformErrors::Small, &region);
            let g5 = of(UniformErrors::LargeLengths, &region);
            assert_eq!(g3.main_kind(), ParamKind::Alpha, "{:?}", g3.kind_ranking());
            assert_eq!(g4.main_kind(), ParamKind::Alpha, "{:?}", g4.kind_ranking());
            let main5 = g5.main_kind();
            assert!(
                [ParamKind::L2, ParamKind::L3, ParamKind::Xa, ParamKind::Ya].contains(&main5),
                "{:?}",
                g5.kind_ranking()
            );
            assert_eq!(main5, ParamKind::L2, "{:?}", g5.kind_ranking());
            for out in Output::ALL {
                assert_eq!(g3.main_kind_of(out), ParamKind::Alpha);
                // Fig. 5: lengths dominate every output.
                assert!(g5.angle_share(out) < 0.5, "{out:?} {}", g5.angle_share(out));
            }
            // Fig. 3 vs 4: ten times larger angle errors weaken the other sources.
            assert!(g3.kind_share_mean(ParamKind::Alpha) > g4.kind_share_mean(ParamKind::Alpha));
        }
    }

    #[test]
    fn signed_ratio_skips_cancelling_points() {
        let g = of(UniformErrors::Small, &workspace());
        let strict = gesi_with(&Params::nominal(), &workspace(), &UniformErrors::Small.errors().dq, 0.5).unwrap();
        for r in 0..3 {
            assert!(strict.signed_skipped[r] >= g.signed_skipped[r]);
        }
        assert!(strict.signed_skipped.iter().sum::<usize>() > 0);
    }

    #[test]
    fn zero_or_non_finite_errors_are_refused() {
        let p = Params::nominal();
        assert!(gesi(&p, &MapArea::paper_grid(), &ParamVector::zeros()).is_err());
        let mut dq = ParamVector::zeros();
        dq[3] = f64::NAN;
        assert!(gesi(&p, &MapArea::paper_grid(), &dq).is_err());
    }
}
