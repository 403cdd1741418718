//! Parameter covariance of an estimator and the error it predicts over the workspace.
//!
//! Every method here is, at its final linearisation point, a linear map K from the
//! weighted data y (grid residuals divided by the pose sigma, assistant values divided by
//! their sigma) to the parameter estimate. With the first-order data model
//! `y = H dq + n`, n unit white noise, the estimation error is
//! `e = (K H - I) dq + K n`, so its covariance is
//! `Sigma = K K^T + (K H - I) T (K H - I)^T`, T the manufacturing tolerance (squared). The
//! second term is what a method leaves unidentified (held at nominal, cut by a rank
//! tolerance, replaced afterwards); for a full-rank fused fit K H = I and it vanishes.
//!
//! The predicted error over a region propagates Sigma through J = J1^-1 J2 on a lattice:
//! expected RMS of |dp| = sqrt(mean over the lattice of trace(J_xy Sigma J_xy^T)), and the
//! expected maximum by drawing parameter errors from N(0, Sigma) (seeded, reproducible).

use super::accuracy::AccuracyFigure;
use super::covariance::ParamCovariance;
use super::prior::AssistPrior;
use crate::model::{N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, Pose, PoseModel, THETA0_DEG};
use crate::rng::{normal, seeded};
use nalgebra::{DMatrix, SMatrix};

/// Part of the workspace where an error is predicted or evaluated: a disc at several
/// orientations, sampled on a square lattice.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub name: String,
    pub radius_mm: f64,
    /// Orientations (deg).
    pub theta_deg: Vec<f64>,
    pub step_mm: f64,
}

impl Region {
    /// A disc of `radius_mm` at theta0 - 3, theta0, theta0 + 3 deg, 1 mm lattice.
    pub fn disc(radius_mm: f64) -> Region {
        Region {
            name: format!("r{radius_mm:.0} at theta0 +- 3 deg"),
            radius_mm,
            theta_deg: vec![THETA0_DEG - 3.0, THETA0_DEG, THETA0_DEG + 3.0],
            step_mm: 1.0,
        }
    }

    /// A disc of `radius_mm` at theta0 only, 1 mm lattice.
    pub fn disc_at_theta0(radius_mm: f64) -> Region {
        Region { name: format!("r{radius_mm:.0} at theta0"), radius_mm, theta_deg: vec![THETA0_DEG], step_mm: 1.0 }
    }

    /// The two regions the accuracy targets are stated for (as `sim::evaluate` has them):
    /// inside r10 at theta0, and inside r15 at theta0 - 3, theta0, theta0 + 3 deg.
    pub fn standard() -> Vec<Region> {
        vec![Region::disc_at_theta0(10.0), Region::disc(15.0)]
    }

    /// The lattice poses.
    pub fn poses(&self) -> Vec<Pose> {
        let n = (self.radius_mm / self.step_mm).floor() as i64;
        let mut out = Vec::new();
        for &t in &self.theta_deg {
            for i in -n..=n {
                for j in -n..=n {
                    let (x, y) = (i as f64 * self.step_mm, j as f64 * self.step_mm);
                    if x * x + y * y <= self.radius_mm * self.radius_mm + 1e-9 {
                        out.push(Pose::from_deg(x, y, t));
                    }
                }
            }
        }
        out
    }
}

/// What a method expects its calibrated stage to do over one region: the predicted after.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedError {
    pub region: String,
    /// The expected figure. RMS of |dp|: the mean, over draws of the parameter error from
    /// N(0, Sigma), of the lattice RMS (what a Monte Carlo over campaigns averages); largest
    /// |dp| and |dtheta|: from the same draws; RMS of dtheta: sqrt(mean trace of the theta
    /// row's covariance).
    pub figure: AccuracyFigure,
    /// sqrt(mean trace(J_xy Sigma J_xy^T)) (um): root of the expected mean square (Jensen:
    /// at least `figure.rms_um`).
    pub rms_of_mean_square_um: f64,
    /// Lattice poses used (those the identified stage can reach).
    pub poses: usize,
    /// The 95 % upper bound on the lattice RMS of |dp| (um) and of dtheta (arcsec): for a
    /// parameter error e ~ N(0, Sigma) the lattice mean square is e^T M e (M the mean of J^T J
    /// over the lattice), a weighted sum of chi-square(1) variables with the eigenvalues of
    /// L^T M L as weights (Sigma = L L^T); its 95th percentile from seeded draws of those 21.
    /// Holds as far as Sigma is the calibration's real error (`prrcal accuracy` measures it).
    pub rms_upper95_um: f64,
    pub theta_rms_upper95_arcsec: f64,
}

/// The confidence of the stated upper bound on a predicted RMS.
pub const UPPER_CONFIDENCE: f64 = 0.95;

/// Draws of the 21 weighted chi-square(1) terms for the bound's percentile.
pub const UPPER_DRAWS: usize = 4000;

/// The seeded draws of z_k^2 (z standard normal, k < N_PARAMS), drawn once: every bound is
/// the same percentile of the same draws, and costs a weighted sum per draw.
fn chi2_draws() -> &'static [[f64; N_PARAMS]] {
    static DRAWS: std::sync::OnceLock<Vec<[f64; N_PARAMS]>> = std::sync::OnceLock::new();
    DRAWS.get_or_init(|| {
        let mut rng = seeded(0x0b0d_95e5);
        (0..UPPER_DRAWS).map(|_| std::array::from_fn(|_| normal(&mut rng).powi(2))).collect()
    })
}

/// The `q` quantile of sum_k w_k z_k^2 (z standard normal, at most N_PARAMS weights).
fn weighted_chi2_quantile(w: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = chi2_draws().iter().map(|z| w.iter().zip(z).map(|(wk, zk)| wk * zk).sum::<f64>()).collect();
    s.sort_by(f64::total_cmp);
    s[((q * UPPER_DRAWS as f64) as usize).min(UPPER_DRAWS - 1)]
}

/// The 95 % upper bound on sqrt((L z + delta)^T M (L z + delta) + scatter), z standard
/// normal. Without a shift the form is a weighted sum of chi-square(1) terms (the eigenvalues
/// of L^T M L as weights); with one, the percentile comes from seeded draws of z.
fn rms_upper(l: &ParamCovariance, m: &ParamCovariance, delta: &ParamVector, scatter: f64) -> f64 {
    let q = if delta.iter().all(|d| *d == 0.0) {
        let a = l.transpose() * m * l;
        let w: Vec<f64> = ((a + a.transpose()) * 0.5).symmetric_eigenvalues().iter().map(|v| v.max(0.0)).collect();
        weighted_chi2_quantile(&w, UPPER_CONFIDENCE)
    } else {
        let mut s: Vec<f64> = normal_draws()
            .iter()
            .map(|z| {
                let y = l * z + delta;
                (y.transpose() * m * y)[(0, 0)]
            })
            .collect();
        s.sort_by(f64::total_cmp);
        s[((UPPER_CONFIDENCE * UPPER_DRAWS as f64) as usize).min(UPPER_DRAWS - 1)]
    };
    (q + scatter).max(0.0).sqrt()
}

/// The seeded standard-normal draws of a shifted bound's percentile, drawn once.
fn normal_draws() -> &'static [ParamVector] {
    static DRAWS: std::sync::OnceLock<Vec<ParamVector>> = std::sync::OnceLock::new();
    DRAWS.get_or_init(|| {
        let mut rng = seeded(0x1a05_e95e);
        (0..UPPER_DRAWS).map(|_| ParamVector::from_fn(|_, _| normal(&mut rng))).collect()
    })
}

/// Number of parameter-error draws for the expected maximum.
pub const MAX_DRAWS: usize = 128;

/// Error transfer matrices J over a region at parameters `p` (unreachable poses skipped).
pub fn region_jacobians(p: &Params, region: &Region) -> Vec<SMatrix<f64, 3, N_PARAMS>> {
    region.poses().iter().filter_map(|x| PoseModel::at(p, x).ok()?.error_jacobian()).collect()
}

/// Predict the error over a region for a parameter-error covariance.
pub fn predict(p: &Params, cov: &ParamCovariance, region: &Region) -> PredictedError {
    let js = region_jacobians(p, region);
    predict_with(&js, cov, &region.name)
}

/// Same, with the Jacobians already computed.
pub fn predict_with(js: &[SMatrix<f64, 3, N_PARAMS>], cov: &ParamCovariance, name: &str) -> PredictedError {
    predict_shifted(js, cov, name, &ParamVector::zeros(), 0.0)
}

/// The prediction for a calibration error e ~ N(0, Sigma) shifted by a known `delta` (the
/// stage in use: `identify::in_use`), each move adding a scatter of variance `joint_var_mm2`
/// per joint through J's d0 columns. The RMS figures hold the scatter's mean square; the
/// maxima are of the calibration error and the shift (a move's own scatter has no maximum
/// worth stating). With no shift and no scatter this is the grid-time prediction, bit for bit.
pub fn predict_shifted(
    js: &[SMatrix<f64, 3, N_PARAMS>],
    cov: &ParamCovariance,
    name: &str,
    delta: &ParamVector,
    joint_var_mm2: f64,
) -> PredictedError {
    let n = js.len().max(1) as f64;
    let (mut tr_xy, mut tr_t, mut scatter_xy, mut scatter_t) = (0.0, 0.0, 0.0, 0.0);
    let (mut m_xy, mut m_t) = (ParamCovariance::zeros(), ParamCovariance::zeros());
    for j in js {
        let c = j * cov * j.transpose();
        tr_xy += c[(0, 0)] + c[(1, 1)];
        tr_t += c[(2, 2)];
        let (jx, jy, jt) = (j.row(0), j.row(1), j.row(2));
        m_xy += (jx.transpose() * jx + jy.transpose() * jy) / n;
        m_t += jt.transpose() * jt / n;
        for i in 0..N_CHAINS {
            let col = i * PER_CHAIN + ParamKind::D0.offset();
            scatter_xy += joint_var_mm2 * (j[(0, col)].powi(2) + j[(1, col)].powi(2));
            scatter_t += joint_var_mm2 * j[(2, col)].powi(2);
        }
    }
    let (scatter_xy, scatter_t) = (scatter_xy / n, scatter_t / n);
    // Draws e = L z + delta with cov = L L^T (symmetric square root: cov may be singular).
    let l = sqrt_psd(cov);
    let mut rng = seeded(0x005e_ed0f_e770);
    let (mut max_sum, mut rms_sum, mut theta_max_sum) = (0.0, 0.0, 0.0);
    for _ in 0..MAX_DRAWS {
        let z = ParamVector::from_fn(|_, _| normal(&mut rng));
        let e = l * z + delta;
        let (mut worst, mut s2, mut worst_theta) = (0.0f64, 0.0, 0.0f64);
        for j in js {
            let d = j * e;
            let dp2 = d[0] * d[0] + d[1] * d[1];
            worst = worst.max(dp2);
            s2 += dp2;
            worst_theta = worst_theta.max(d[2].abs());
        }
        max_sum += worst.sqrt();
        rms_sum += (s2 / n + scatter_xy).sqrt();
        theta_max_sum += worst_theta;
    }
    let ms_xy = tr_xy / n + (delta.transpose() * m_xy * delta)[(0, 0)] + scatter_xy;
    let ms_t = tr_t / n + (delta.transpose() * m_t * delta)[(0, 0)] + scatter_t;
    PredictedError {
        region: name.to_string(),
        figure: AccuracyFigure {
            rms_um: rms_sum / MAX_DRAWS as f64 * 1e3,
            max_um: max_sum / MAX_DRAWS as f64 * 1e3,
            rms_arcsec: ms_t.max(0.0).sqrt().to_degrees() * 3600.0,
            max_arcsec: (theta_max_sum / MAX_DRAWS as f64).to_degrees() * 3600.0,
        },
        rms_of_mean_square_um: ms_xy.max(0.0).sqrt() * 1e3,
        poses: js.len(),
        rms_upper95_um: rms_upper(&l, &m_xy, delta, scatter_xy) * 1e3,
        theta_rms_upper95_arcsec: rms_upper(&l, &m_t, delta, scatter_t).to_degrees() * 3600.0,
    }
}

/// Symmetric square root of a positive semi-definite matrix (negative rounding clipped).
pub fn sqrt_psd(c: &ParamCovariance) -> ParamCovariance {
    let sym = (c + c.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let d = eig.eigenvalues.map(|v| v.max(0.0).sqrt());
    eig.eigenvectors * ParamCovariance::from_diagonal(&d) * eig.eigenvectors.transpose()
}

/// One prior row of a [`DataModel`]: the parameter it is on and its sigma (rad, mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PriorRow {
    pub param: usize,
    pub sigma: f64,
}

/// The weighted first-order data model of a campaign: rows of H (grid rows, then the
/// assistant prior's whitened rows) over the 21 parameters.
#[derive(Debug, Clone)]
pub struct DataModel {
    /// M x 21.
    pub h: DMatrix<f64>,
    /// Number of grid rows (3 per pose), first in `h`.
    pub grid_rows: usize,
    /// The prior rows, after the grid rows. With the correlations kept a row mixes
    /// parameters; `prior_row` is then not defined.
    pub priors: Vec<PriorRow>,
    /// Are the prior rows one parameter each (whitening diagonal)?
    diagonal: bool,
}

impl DataModel {
    /// From the weighted grid sensitivity (3N x 21) and the assistant prior, if any.
    pub fn new(grid_h: &DMatrix<f64>, prior: Option<&AssistPrior>) -> DataModel {
        let g = grid_h.nrows();
        let m = prior.map_or(0, AssistPrior::len);
        let mut h = DMatrix::zeros(g + m, N_PARAMS);
        h.view_mut((0, 0), (g, N_PARAMS)).copy_from(grid_h);
        let (mut priors, mut diagonal) = (Vec::new(), true);
        if let Some(p) = prior {
            let all: Vec<usize> = (0..N_PARAMS).collect();
            h.view_mut((g, 0), (m, N_PARAMS)).copy_from(&p.rows(&all));
            priors = p.index.iter().zip(&p.sigma).map(|(&param, &sigma)| PriorRow { param, sigma }).collect();
            diagonal = p.whitening.iter().enumerate().all(|(k, v)| *v == 0.0 || k % (m + 1) == 0);
        }
        DataModel { h, grid_rows: g, priors, diagonal }
    }

    /// Row of the prior on parameter `j`, if there is one and it is that parameter's alone.
    pub fn prior_row(&self, j: usize) -> Option<usize> {
        if !self.diagonal {
            return None;
        }
        self.priors.iter().position(|row| row.param == j).map(|k| self.grid_rows + k)
    }

    /// Every prior row.
    pub fn prior_rows(&self) -> std::ops::Range<usize> {
        self.grid_rows..self.rows()
    }

    pub fn rows(&self) -> usize {
        self.h.nrows()
    }

    /// The estimator of an exact fit: parameters `z` taken from their prior rows as they
    /// are (combined's alpha, beta), parameters `free` fitted by least squares on rows
    /// `fit_rows` with z held; everything else held at its start value (zero rows).
    pub fn exact_estimator(&self, free: &[usize], fit_rows: &[usize], z: &[usize]) -> DMatrix<f64> {
        let m = self.rows();
        let mut k = DMatrix::zeros(N_PARAMS, m);
        for &j in z {
            if let Some(r) = self.prior_row(j) {
                let s = self.priors[r - self.grid_rows].sigma;
                k[(j, r)] = s;
            }
        }
        if free.is_empty() {
            return k;
        }
        let hrf = DMatrix::from_fn(fit_rows.len(), free.len(), |a, b| self.h[(fit_rows[a], free[b])]);
        let g = pinv(&hrf);
        // K_F = G (S_R - H_RZ K_Z): S_R selects the fit rows, and K_Z has one entry per held
        // parameter (its prior row), so the product is G's columns put in place, less one
        // column per held parameter.
        let kz: Vec<(usize, usize, f64)> = z
            .iter()
            .filter_map(|&j| self.prior_row(j).map(|r| (j, r, self.priors[r - self.grid_rows].sigma)))
            .collect();
        for (b, &jf) in free.iter().enumerate() {
            for (a, &r) in fit_rows.iter().enumerate() {
                k[(jf, r)] = g[(b, a)];
            }
            for &(j, r, s) in &kz {
                let ghz: f64 = fit_rows.iter().enumerate().map(|(a, &fr)| g[(b, a)] * self.h[(fr, j)]).sum();
                k[(jf, r)] -= ghz * s;
            }
        }
        k
    }

    /// Sigma = K K^T + (K H - I) T (K H - I)^T (see the module doc); `prior` is T, the
    /// covariance of the true parameters' deviation from the start point.
    pub fn error_covariance(&self, k: &DMatrix<f64>, prior: &ParamCovariance) -> ParamCovariance {
        let kk = k * k.transpose();
        let mut bias = k * &self.h;
        for j in 0..N_PARAMS {
            bias[(j, j)] -= 1.0;
        }
        let t = DMatrix::from_fn(N_PARAMS, N_PARAMS, |i, j| prior[(i, j)]);
        let b = &bias * t * bias.transpose();
        ParamCovariance::from_fn(|i, j| kk[(i, j)] + b[(i, j)])
    }
}

/// The covariance of the true parameters in the convention a true stage is written in
/// (`gauge::truth_gauge`: platform axis C1 -> C2, A_i on the guide intersections) when each
/// raw parameter deviates from `nominal` with standard deviation `tolerance`:
/// T = G diag(t^2) G^T, G the derivative of that map. Moving A_i onto the guide intersection
/// turns 0.1 deg of alpha into tenths of a millimetre of A.
pub fn gauge_prior(nominal: &Params, tolerance: &ParamVector) -> ParamCovariance {
    let t = ParamCovariance::from_diagonal(&tolerance.map(|v| v * v));
    super::covariance::carry_covariance(nominal, &t, crate::model::gauge::truth_gauge)
}

/// Moore-Penrose pseudo-inverse by SVD, relative tolerance [`super::identifiability::RANK_TOL`]
/// on column-normalised columns (the normalisation is undone on the result).
pub fn pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
    let d = super::lm::column_norms(a);
    let an = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] / d[j]);
    let svd = an.svd(true, true);
    let eps = svd.singular_values.max() * super::identifiability::RANK_TOL;
    let p = svd.pseudo_inverse(eps).unwrap_or_else(|_| DMatrix::zeros(a.ncols(), a.nrows()));
    DMatrix::from_fn(a.ncols(), a.nrows(), |i, j| p[(i, j)] / d[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_lattice_counts() {
        let r = Region { name: "t".into(), radius_mm: 10.0, theta_deg: vec![60.0], step_mm: 2.5 };
        // the paper's Fig. 7 plan: 49 points
        assert_eq!(r.poses().len(), 49);
        assert_eq!(Region::disc(10.0).poses().len(), 3 * 317);
        assert_eq!(Region::disc_at_theta0(10.0).poses().len(), 317);
    }

    #[test]
    fn prediction_of_a_known_covariance() {
        // Covariance only on xa_1 (variance s^2): J column xa_1 times s gives dp directly.
        let p = Params::nominal();
        let s = 0.002;
        let mut cov = ParamCovariance::zeros();
        cov[(4, 4)] = s * s;
        let region = Region { name: "t".into(), radius_mm: 5.0, theta_deg: vec![60.0], step_mm: 1.0 };
        let js = region_jacobians(&p, &region);
        let want: f64 =
            (js.iter().map(|j| j[(0, 4)].powi(2) + j[(1, 4)].powi(2)).sum::<f64>() / js.len() as f64).sqrt() * s * 1e3;
        let got = predict(&p, &cov, &region);
        assert!((got.rms_of_mean_square_um - want).abs() < 1e-9 * want, "{} vs {want}", got.rms_of_mean_square_um);
        // one error direction: the lattice RMS is |z| times `want`, E|z| = sqrt(2/pi)
        let e_abs = (2.0 / std::f64::consts::PI).sqrt();
        assert!((got.figure.rms_um / (want * e_abs) - 1.0).abs() < 0.15, "{} vs {}", got.figure.rms_um, want * e_abs);
        // the mean of the largest |dp| of a 1-D Gaussian error: E|z| max_j |J_j| s
        let jmax = js.iter().map(|j| j[(0, 4)].hypot(j[(1, 4)])).fold(0.0, f64::max) * s * 1e3;
        assert!((got.figure.max_um / (jmax * e_abs) - 1.0).abs() < 0.15, "{} vs {}", got.figure.max_um, jmax * e_abs);
    }

    #[test]
    fn estimator_with_held_parameters_is_the_dense_product() {
        // K_F = pinv(H_RF) (S_R - H_RZ K_Z), written as the dense product, against the
        // column-wise assembly exact_estimator does.
        let mut rng = crate::rng::seeded(8);
        let grid = DMatrix::from_fn(30, N_PARAMS, |_, _| crate::rng::normal(&mut rng));
        let sig = ParamVector::from_fn(|j, _| if j % 3 == 0 { f64::INFINITY } else { 0.01 + 0.001 * j as f64 });
        let assist = crate::measure::AssistParams::independent(Params::nominal(), sig);
        let prior = AssistPrior::measured(&assist, super::super::prior::Correlations::Dropped);
        let dm = DataModel::new(&grid, Some(&prior));
        let z = [1, 2, 8];
        let free: Vec<usize> = (0..N_PARAMS).filter(|j| !z.contains(j) && j % 5 != 4).collect();
        let fit_rows: Vec<usize> = (0..dm.grid_rows).chain(dm.prior_row(5)).collect();
        let k = dm.exact_estimator(&free, &fit_rows, &z);
        let m = dm.rows();
        let mut kz = DMatrix::zeros(N_PARAMS, m);
        for &j in &z {
            let r = dm.prior_row(j).unwrap();
            kz[(j, r)] = dm.priors[r - dm.grid_rows].sigma;
        }
        let hrf = DMatrix::from_fn(fit_rows.len(), free.len(), |a, b| dm.h[(fit_rows[a], free[b])]);
        let hrz = DMatrix::from_fn(fit_rows.len(), N_PARAMS, |a, j| dm.h[(fit_rows[a], j)]);
        let sr = DMatrix::from_fn(fit_rows.len(), m, |a, c| if fit_rows[a] == c { 1.0 } else { 0.0 });
        let kf = pinv(&hrf) * (sr - hrz * &kz);
        for j in 0..N_PARAMS {
            for c in 0..m {
                let want = match free.iter().position(|&f| f == j) {
                    Some(b) => kf[(b, c)],
                    None => kz[(j, c)],
                };
                assert!((k[(j, c)] - want).abs() < 1e-12 * (1.0 + want.abs()), "{j} {c}: {} vs {want}", k[(j, c)]);
            }
        }
    }

    #[test]
    fn full_rank_fit_has_no_bias_term() {
        // H = identity prior rows: K = pinv(H) restricted, K H = I, Sigma = sigma^2.
        let grid = DMatrix::zeros(0, N_PARAMS);
        let assist = crate::measure::AssistParams::independent(Params::nominal(), ParamVector::from_element(0.01));
        let prior = AssistPrior::measured(&assist, super::super::prior::Correlations::Dropped);
        let dm = DataModel::new(&grid, Some(&prior));
        let all: Vec<usize> = (0..N_PARAMS).collect();
        let rows: Vec<usize> = (0..N_PARAMS).collect();
        let k = dm.exact_estimator(&all, &rows, &[]);
        let c = dm.error_covariance(&k, &ParamCovariance::identity());
        for i in 0..N_PARAMS {
            for j in 0..N_PARAMS {
                let want = if i == j { 1e-4 } else { 0.0 };
                assert!((c[(i, j)] - want).abs() < 1e-15, "{i} {j} {}", c[(i, j)]);
            }
        }
        // Holding everything: the error is the tolerance.
        let k0 = dm.exact_estimator(&[], &[], &[]);
        let c0 = dm.error_covariance(&k0, &(ParamCovariance::identity() * 0.25));
        assert!((c0[(3, 3)] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn the_upper_bound_is_the_chi_square_percentile_and_holds_in_95_of_100_draws() {
        // Equal weights: chi-square(10), 95 % = 18.307 (tables).
        let q = weighted_chi2_quantile(&[1.0; 10], 0.95);
        assert!((weighted_chi2_quantile(&[1.0; 21], 0.95) / 32.671 - 1.0).abs() < 0.03);
        assert!((q / 18.307 - 1.0).abs() < 0.03, "{q}");
        // Over draws of the parameter error from its covariance, the lattice RMS lies under
        // the bound in about 95 % of them.
        let p = Params::nominal();
        let cov = ParamCovariance::from_diagonal_element(1e-6);
        let js = region_jacobians(&p, &Region::disc_at_theta0(10.0));
        let pred = predict_with(&js, &cov, "r10");
        assert!(pred.rms_upper95_um > pred.figure.rms_um && pred.theta_rms_upper95_arcsec > pred.figure.rms_arcsec);
        let l = sqrt_psd(&cov);
        let mut rng = seeded(77);
        let (mut under, mut under_t, draws) = (0, 0, 1000);
        for _ in 0..draws {
            let e = l * ParamVector::from_fn(|_, _| normal(&mut rng));
            let (mut s2, mut s2t) = (0.0, 0.0);
            for j in &js {
                let d = j * e;
                s2 += d[0] * d[0] + d[1] * d[1];
                s2t += d[2] * d[2];
            }
            let n = js.len() as f64;
            under += usize::from((s2 / n).sqrt() * 1e3 <= pred.rms_upper95_um);
            under_t += usize::from((s2t / n).sqrt().to_degrees() * 3600.0 <= pred.theta_rms_upper95_arcsec);
        }
        for u in [under, under_t] {
            assert!((930..=970).contains(&u), "{u} of {draws} under the 95 % bound");
        }
    }
}
