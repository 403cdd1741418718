//! First-order error model (paper Eqs. 6 and 7, as docs/model.md#error-model states them):
//! `J1 dX = J2 dq`, so `dX = J dq` with the error transfer matrix `J = J1^-1 J2`.

use super::kinematics::{ChainState, KinError, Prepared, Trig, cond3, inv3};
use super::params::{N_CHAINS, N_PARAMS, PER_CHAIN, Params};
use super::pose::Pose;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// One chain's row `A_ii` of J2 (Eq. 7): its seven coefficients.
pub type ChainRow = SVector<f64, PER_CHAIN>;
/// J2 (3 x 21, block diagonal).
pub type J2 = SMatrix<f64, 3, N_PARAMS>;
/// The error transfer matrix J = J1^-1 J2 (3 x 21).
pub type ErrorJacobian = SMatrix<f64, 3, N_PARAMS>;

/// Everything the error model needs at one pose.
#[derive(Debug, Clone, Copy)]
pub struct PoseModel {
    pub pose: Pose,
    pub states: [ChainState; N_CHAINS],
    pub j1: Matrix3<f64>,
    /// The three `A_ii` rows of J2.
    pub rows: [ChainRow; N_CHAINS],
}

/// [`chain_row`] from unit vectors: e = u(theta_i), ua = u(alpha_i), ug = u(gamma_i);
/// `sin(a - b) = u(b) x u(a)`, `cos(a - b) = u(a) . u(b)`. No trigonometry.
#[inline]
pub fn chain_row_from_units(s: f64, l3: f64, e: [f64; 2], ua: [f64; 2], ug: [f64; 2]) -> ChainRow {
    let sin_a = e[0] * ua[1] - e[1] * ua[0];
    let cos_a = e[0] * ua[0] + e[1] * ua[1];
    let sin_g = e[0] * ug[1] - e[1] * ug[0];
    let cos_g = e[0] * ug[0] + e[1] * ug[1];
    ChainRow::from([-s * sin_a, cos_a, -l3 * sin_g, cos_g, e[0], e[1], 1.0])
}

/// `A_ii = [-s sin(alpha - theta_i), cos(alpha - theta_i), -l3 sin(gamma - theta_i),
///          cos(gamma - theta_i), cos theta_i, sin theta_i, 1]` (Eq. 7).
pub fn chain_row(alpha: f64, l3: f64, st: &ChainState) -> ChainRow {
    let (sa, ca) = (alpha - st.theta_i).sin_cos();
    let (sg, cg) = (st.gamma - st.theta_i).sin_cos();
    let (st_, ct) = st.theta_i.sin_cos();
    ChainRow::from([-st.s * sa, ca, -l3 * sg, cg, ct, st_, 1.0])
}

/// J1 (Eq. 7: rows [u(theta_i), l3_i sin(gamma_i - theta_i)]) and the rows A_ii from the
/// loop's unit vectors (slider coordinates s, e = u(theta_i), ug = u(gamma_i), as
/// [`Prepared::units_at`] gives them).
pub fn j1_and_rows(
    k: &Prepared,
    s: &[f64; N_CHAINS],
    e: &[[f64; 2]; N_CHAINS],
    ug: &[[f64; 2]; N_CHAINS],
) -> (Matrix3<f64>, [ChainRow; N_CHAINS]) {
    let j1 = Matrix3::from_fn(|i, c| match c {
        0 => e[i][0],
        1 => e[i][1],
        // l3 sin(gamma - theta_i)
        _ => k.l3(i) * (e[i][0] * ug[i][1] - e[i][1] * ug[i][0]),
    });
    let rows = std::array::from_fn(|i| chain_row_from_units(s[i], k.l3(i), e[i], k.guide_dir(i), ug[i]));
    (j1, rows)
}

/// J1^-1 J2. J2 is block diagonal, so each entry is one product `(J1^-1)_(c,i) A_ii[e]`
/// (the zero blocks add nothing).
fn error_jacobian_of(j1: &Matrix3<f64>, rows: &[ChainRow; N_CHAINS]) -> Option<ErrorJacobian> {
    let inv = j1.try_inverse()?;
    Some(ErrorJacobian::from_fn(|c, col| inv[(c, col / PER_CHAIN)] * rows[col / PER_CHAIN][col % PER_CHAIN]))
}

impl PoseModel {
    /// The error model at a pose commanded with parameters `p` (joints by IK with `p`).
    pub fn at(p: &Params, pose: &Pose) -> Result<PoseModel, KinError> {
        PoseModel::at_prepared(&Prepared::new(p), pose)
    }

    /// [`PoseModel::at`] with the stage's fixed trigonometry done once (loops over poses).
    pub fn at_prepared(k: &Prepared, pose: &Pose) -> Result<PoseModel, KinError> {
        let q = k.inverse(pose)?;
        let (states, e, ug) = k.states(pose, &q);
        let (j1, rows) = j1_and_rows(k, &states.map(|st| st.s), &e, &ug);
        Ok(PoseModel { pose: *pose, states, j1, rows })
    }

    /// J = J1^-1 J2 at a pose commanded with `k` ([`PoseModel::at_prepared`] then
    /// [`PoseModel::error_jacobian`], the same bits): without the chain states, whose
    /// angles theta_i cost three atan2 that J does not need. `None` at a singular pose.
    pub fn error_jacobian_at(k: &Prepared, pose: &Pose) -> Result<Option<ErrorJacobian>, KinError> {
        let trig = Trig::of(pose);
        let q = k.inverse_at(pose, trig)?;
        let (s, e, ug) = k.units_at(pose, &q, trig);
        let (j1, rows) = j1_and_rows(k, &s, &e, &ug);
        Ok(error_jacobian_of(&j1, &rows))
    }

    /// J2, 3 x 21 block diagonal.
    pub fn j2(&self) -> J2 {
        let mut m = J2::zeros();
        for i in 0..N_CHAINS {
            for k in 0..PER_CHAIN {
                m[(i, i * PER_CHAIN + k)] = self.rows[i][k];
            }
        }
        m
    }

    /// J = J1^-1 J2. `None` at a singular pose. J2 is block diagonal, so each entry is one
    /// product `(J1^-1)_(c,i) A_ii[e]` (the zero blocks add nothing).
    pub fn error_jacobian(&self) -> Option<ErrorJacobian> {
        error_jacobian_of(&self.j1, &self.rows)
    }

    /// Condition number of J1.
    pub fn cond(&self) -> f64 {
        cond3(&self.j1)
    }

    /// det J1 (its sign names the assembly mode).
    pub fn det_j1(&self) -> f64 {
        self.j1.determinant()
    }

    /// First-order pose error `dX = J dq` (dx mm, dy mm, dtheta rad), as `J1^-1 (J2 dq)`:
    /// three dot products and one 3x3 solve instead of forming J.
    pub fn predict(&self, dq: &SVector<f64, N_PARAMS>) -> Option<[f64; 3]> {
        let rhs = Vector3::from_fn(|i, _| self.rows[i].dot(&dq.fixed_rows::<PER_CHAIN>(i * PER_CHAIN)));
        let (_, inv) = inv3(&self.j1)?;
        let d = inv * rhs;
        Some([d[0], d[1], d[2]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::{forward, inverse};
    use crate::model::params::{ParamKind, param_index};
    use crate::model::pose::home;
    use crate::rng::{seeded, uniform};
    use std::f64::consts::PI;

    /// Central finite differences of the exact kinematics: joints by IK with `p`,
    /// pose by FK with `p + h e_j`.
    fn numeric_jacobian(p: &Params, pose: &Pose) -> ErrorJacobian {
        let q = inverse(p, pose).unwrap();
        let v = p.to_vector();
        let mut j = ErrorJacobian::zeros();
        for k in 0..N_PARAMS {
            let h = 1e-6;
            let mut vp = v;
            vp[k] += h;
            let mut vm = v;
            vm[k] -= h;
            let xp = forward(&p.with_vector(&vp), &q, pose).unwrap();
            let xm = forward(&p.with_vector(&vm), &q, pose).unwrap();
            let d = xp.minus(&xm);
            for r in 0..3 {
                j[(r, k)] = d[r] / (2.0 * h);
            }
        }
        j
    }

    fn assert_close(a: &ErrorJacobian, b: &ErrorJacobian, what: &str) {
        let scale = b.amax();
        for r in 0..3 {
            for c in 0..N_PARAMS {
                let err = (a[(r, c)] - b[(r, c)]).abs();
                assert!(
                    err <= 1e-6 * scale.max(1e-12) + 1e-6 * b[(r, c)].abs(),
                    "{what}: J[{r},{c}] {} vs {}",
                    a[(r, c)],
                    b[(r, c)]
                );
            }
        }
    }

    #[test]
    fn error_jacobian_matches_finite_differences_at_nominal() {
        let p = Params::nominal();
        for pose in [home(), Pose::from_deg(6.0, -4.0, 62.0), Pose::from_deg(-8.0, 7.0, 57.0)] {
            let m = PoseModel::at(&p, &pose).unwrap();
            assert_close(&m.error_jacobian().unwrap(), &numeric_jacobian(&p, &pose), &format!("{pose}"));
        }
    }

    #[test]
    fn error_jacobian_matches_finite_differences_perturbed() {
        let mut rng = seeded(7);
        let nominal = Params::nominal();
        for _ in 0..5 {
            let dq = SVector::<f64, N_PARAMS>::from_fn(|j, _| {
                let scale = if ParamKind::ALL[j % PER_CHAIN].is_angle() { 0.1f64.to_radians() } else { 0.1 };
                scale * uniform(&mut rng, -1.0, 1.0)
            });
            let p = nominal.perturbed(&dq);
            let pose = Pose::from_deg(
                uniform(&mut rng, -8.0, 8.0),
                uniform(&mut rng, -8.0, 8.0),
                uniform(&mut rng, 57.0, 63.0),
            );
            let m = PoseModel::at(&p, &pose).unwrap();
            assert_close(&m.error_jacobian().unwrap(), &numeric_jacobian(&p, &pose), &format!("{pose}"));
        }
    }

    #[test]
    fn fast_model_matches_the_trigonometric_one() {
        use crate::model::kinematics::{chain_states, j1_from_states};
        let p = Params::nominal().perturbed(&SVector::from_fn(|j, _| ((j as f64) * 1.37).sin() * 1e-3));
        let pose = Pose::from_deg(4.0, -7.0, 62.5);
        let m = PoseModel::at(&p, &pose).unwrap();
        let q = inverse(&p, &pose).unwrap();
        let st = chain_states(&p, &pose, &q);
        assert!((m.j1 - j1_from_states(&p, &st)).amax() < 1e-12);
        for (i, (ch, s)) in p.chains.iter().zip(&st).enumerate() {
            let slow = chain_row(ch.alpha, ch.l3, s);
            assert!((m.rows[i] - slow).amax() < 1e-10, "chain {i}");
        }
        let dq = SVector::from_fn(|j, _| ((j as f64) * 0.77).cos() * 1e-3);
        let fast = m.predict(&dq).unwrap();
        let full = m.error_jacobian().unwrap() * dq;
        for r in 0..3 {
            assert!((fast[r] - full[r]).abs() < 1e-12, "{fast:?} vs {full}");
        }
    }

    #[test]
    fn error_jacobian_at_is_the_pose_models_bit_for_bit() {
        let mut dq = SVector::<f64, N_PARAMS>::zeros();
        for (j, v) in dq.iter_mut().enumerate() {
            *v = 2e-3 * ((j as f64) * 1.3).cos();
        }
        let k = Prepared::new(&Params::nominal().perturbed(&dq));
        for pose in [home(), Pose::from_deg(4.0, -7.0, 62.5), Pose::from_deg(-10.0, 3.0, 57.0)] {
            let full = PoseModel::at_prepared(&k, &pose).unwrap().error_jacobian().unwrap();
            assert_eq!(PoseModel::error_jacobian_at(&k, &pose).unwrap().unwrap(), full, "{pose}");
        }
        assert!(PoseModel::error_jacobian_at(&k, &Pose::from_deg(0.0, 60.0, 60.0)).is_err());
    }

    #[test]
    fn d0_column_is_alpha_projection_of_a_columns() {
        // docs/model.md#structural-facts: column dd0_i = cos(alpha_i) column dxa_i
        // + sin(alpha_i) column dya_i, exactly.
        let p = Params::nominal();
        let m = PoseModel::at(&p, &Pose::from_deg(3.0, 5.0, 61.0)).unwrap();
        let j = m.error_jacobian().unwrap();
        for i in 0..N_CHAINS {
            let a = p.chains[i].alpha;
            for r in 0..3 {
                let d0 = j[(r, param_index(i, ParamKind::D0))];
                let comb =
                    a.cos() * j[(r, param_index(i, ParamKind::Xa))] + a.sin() * j[(r, param_index(i, ParamKind::Ya))];
                assert!((d0 - comb).abs() < 1e-12 * (1.0 + d0.abs()), "chain {i} row {r}: {d0} vs {comb}");
            }
        }
    }

    #[test]
    fn eq11_velocity_jacobian_is_j1_and_cos_theta_minus_alpha_not_the_printed_form() {
        // Paper Eq. 11 as printed: A's third column `L3 sin(pi/6 - theta_i + theta_p)` for every
        // chain, B's diagonal garbled (`cos(theta_2 1/0 2pi/3)`). The velocity relation of the
        // exact kinematics, dX/dq by central differences of FK, must be `J1^-1 B` with J1 of
        // Eq. 7 (`l3 sin(gamma_i - theta_i)`, gamma_i = beta_i + theta) and
        // `B = diag(cos(theta_i - alpha_i))`, which is J2's d0 column; the printed A is not.
        let p = Params::nominal();
        let h = 1e-6;
        for pose in [home(), Pose::from_deg(5.0, -3.0, 62.0), Pose::from_deg(-7.0, 6.0, 57.5)] {
            let m = PoseModel::at(&p, &pose).unwrap();
            let q = inverse(&p, &pose).unwrap();
            let mut numeric = Matrix3::zeros();
            for k in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp.0[k] += h;
                qm.0[k] -= h;
                let d = forward(&p, &qp, &pose).unwrap().minus(&forward(&p, &qm, &pose).unwrap());
                for r in 0..3 {
                    numeric[(r, k)] = d[r] / (2.0 * h);
                }
            }
            let b = Matrix3::from_diagonal(&Vector3::from_fn(|i, _| (m.states[i].theta_i - p.chains[i].alpha).cos()));
            for i in 0..3 {
                assert!((b[(i, i)] - m.rows[i][1]).abs() < 1e-12, "B_ii is J2's d0 entry");
            }
            let corrected = m.j1.try_inverse().unwrap() * b;
            assert!((corrected - numeric).amax() < 1e-6, "{pose}: {corrected} vs {numeric}");
            // The printed A: pi/6 in place of beta_i for every chain.
            let printed_a = Matrix3::from_fn(|i, c| {
                let t = m.states[i].theta_i;
                match c {
                    0 => t.cos(),
                    1 => t.sin(),
                    _ => p.chains[i].l3 * (PI / 6.0 - t + pose.theta).sin(),
                }
            });
            assert!((printed_a.row(0) - m.j1.row(0)).amax() < 1e-12, "chain 1 is right as printed");
            let printed = printed_a.try_inverse().unwrap() * b;
            assert!((printed - numeric).amax() > 1e-2, "{pose}: the printed A fits the kinematics");
        }
    }

    #[test]
    fn det_j1_changes_sign_near_28_6_deg_at_origin() {
        let p = Params::nominal();
        let det = |t: f64| PoseModel::at(&p, &Pose::from_deg(0.0, 0.0, t)).unwrap().det_j1();
        let (mut lo, mut hi) = (20.0, 40.0);
        assert!(det(lo).signum() != det(hi).signum());
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if det(mid).signum() == det(lo).signum() { lo = mid } else { hi = mid }
        }
        assert!((lo - 28.6).abs() < 0.05, "det J1 = 0 at theta = {lo} deg");
    }
}
