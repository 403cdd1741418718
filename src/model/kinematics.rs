//! Inverse kinematics in closed form and forward kinematics by damped Newton
//! (model.md, "Geometry"). The loop of chain i: `|C_i - B_i| = l2_i` with
//! `B_i = A_i + (q_i + d0_i) u(alpha_i)` and `C_i = P - l3_i u(beta_i + theta)` (Eq. 2).

use super::params::{Chain, N_CHAINS, Params, SliderMode};
use super::pose::{Joints, Pose, home};
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// `u(phi) = (cos phi, sin phi)`.
#[inline]
pub fn u(phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c, s]
}

#[inline]
fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline]
fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Largest J1 condition number FK accepts; beyond it the pose is treated as singular.
pub const SINGULAR_COND: f64 = 1e7;

/// Kinematic failures. Every variant names the pose or joints involved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinError {
    #[error(
        "pose {pose} is out of reach of chain {chain}: the linkage (l2 = {l2:.4} mm) is {short_mm:.4} mm too short"
    )]
    Unreachable { chain: usize, pose: Pose, l2: f64, short_mm: f64 },
    #[error(
        "forward kinematics did not converge for joints {joints} from seed {seed} ({iterations} iterations, residual {residual:.3e} mm)"
    )]
    NoConvergence { joints: Joints, seed: Pose, iterations: usize, residual: f64 },
    #[error("forward kinematics for joints {joints} left the seed's assembly mode: it reached {pose} ({why})")]
    ModeChange { joints: Joints, pose: Pose, why: String },
    #[error("pose {pose} is near a parallel singularity (J1 condition number {cond:.3e})")]
    NearSingular { pose: Pose, cond: f64 },
    #[error("non-finite input: {what}")]
    NonFinite { what: String },
}

/// Per-chain geometry at a pose: the points and angles of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainState {
    /// Slider point B_i.
    pub b: [f64; 2],
    /// Platform vertex C_i.
    pub c: [f64; 2],
    /// Slider coordinate s_i = q_i + d0_i.
    pub s: f64,
    /// Linkage angle theta_i = atan2(C_i - B_i).
    pub theta_i: f64,
    /// gamma_i = beta_i + theta.
    pub gamma: f64,
}

/// Platform vertex C_i of a chain at a pose.
#[inline]
pub fn vertex(ch: &Chain, pose: &Pose) -> [f64; 2] {
    let g = u(ch.beta + pose.theta);
    [pose.x - ch.l3 * g[0], pose.y - ch.l3 * g[1]]
}

/// Slider coordinate of one chain at a pose, closed form (model.md).
/// `Err(short_mm)` when the linkage cannot reach.
#[inline]
pub fn slider_coordinate(ch: &Chain, pose: &Pose) -> Result<f64, f64> {
    let c = vertex(ch, pose);
    let w = sub(c, ch.a());
    let along = dot(w, u(ch.alpha));
    let disc = along * along - dot(w, w) + ch.l2 * ch.l2;
    if disc.is_nan() || disc < 0.0 {
        // |w x u| - l2: how much longer the linkage would have to be.
        let perp = (dot(w, w) - along * along).max(0.0).sqrt();
        return Err(perp - ch.l2);
    }
    Ok(along + ch.mode.root_sign() * disc.sqrt())
}

/// Inverse kinematics: joint readings that put the platform at `pose`.
pub fn inverse(p: &Params, pose: &Pose) -> Result<Joints, KinError> {
    if !pose.is_finite() {
        return Err(KinError::NonFinite { what: format!("pose {pose}") });
    }
    let mut q = [0.0; 3];
    for (i, ch) in p.chains.iter().enumerate() {
        let s = slider_coordinate(ch, pose).map_err(|short_mm| KinError::Unreachable {
            chain: i + 1,
            pose: *pose,
            l2: ch.l2,
            short_mm,
        })?;
        q[i] = s - ch.d0;
    }
    Ok(Joints(q))
}

/// Loop geometry of every chain with the platform at `pose` and sliders at `q`.
pub fn chain_states(p: &Params, pose: &Pose, q: &Joints) -> [ChainState; N_CHAINS] {
    std::array::from_fn(|i| {
        let ch = &p.chains[i];
        let s = q.0[i] + ch.d0;
        let ua = u(ch.alpha);
        let b = [ch.xa + s * ua[0], ch.ya + s * ua[1]];
        let c = vertex(ch, pose);
        let d = sub(c, b);
        ChainState { b, c, s, theta_i: d[1].atan2(d[0]), gamma: ch.beta + pose.theta }
    })
}

/// J1 (paper Eq. 7): rows `[cos theta_i, sin theta_i, l3_i sin(gamma_i - theta_i)]`.
pub fn j1_from_states(p: &Params, st: &[ChainState; N_CHAINS]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, k| {
        let s = &st[i];
        match k {
            0 => s.theta_i.cos(),
            1 => s.theta_i.sin(),
            _ => p.chains[i].l3 * (s.gamma - s.theta_i).sin(),
        }
    })
}

/// Residuals of the three loop equations, `|C_i - B_i| - l2_i` (mm), at pose X with joints q.
fn loop_residuals(p: &Params, pose: &Pose, q: &Joints) -> (Vector3<f64>, [ChainState; N_CHAINS]) {
    let st = chain_states(p, pose, q);
    let r = Vector3::from_fn(|i, _| {
        let d = sub(st[i].c, st[i].b);
        dot(d, d).sqrt() - p.chains[i].l2
    });
    (r, st)
}

/// Condition number (2-norm) of a 3x3 matrix.
pub fn cond3(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    let (mx, mn) = (sv.max(), sv.min());
    if mn <= 0.0 { f64::INFINITY } else { mx / mn }
}

/// Does the configuration satisfy each chain's working mode?
/// Trailing: `(C_i - B_i) . u(alpha_i) > 0`.
fn mode_violation(p: &Params, st: &[ChainState; N_CHAINS]) -> Option<String> {
    for (i, (ch, s)) in p.chains.iter().zip(st).enumerate() {
        let along = dot(sub(s.c, s.b), u(ch.alpha));
        let ok = match ch.mode {
            SliderMode::Trailing => along > 0.0,
            SliderMode::Leading => along < 0.0,
        };
        if !ok {
            return Some(format!("chain {} left its {:?} working mode", i + 1, ch.mode));
        }
    }
    None
}

/// Tolerance of FK on the loop residual and on the last Newton step (mm; rad times l3).
pub const FK_TOL_MM: f64 = 1e-12;
const FK_MAX_ITER: usize = 60;

/// Forward kinematics: the pose reached with joints `q`, by damped Newton from `seed`
/// (model.md). The result must keep the working modes and the sign of det J1 of the seed.
pub fn forward(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    if !q.is_finite() || !seed.is_finite() {
        return Err(KinError::NonFinite { what: format!("joints {q} / seed {seed}") });
    }
    let (mut r, st0) = loop_residuals(p, seed, q);
    let seed_det = j1_from_states(p, &st0).determinant();
    let mut x = *seed;
    let mut st = st0;
    let mut norm = r.amax();
    for it in 0..FK_MAX_ITER {
        let j1 = j1_from_states(p, &st);
        // d|C-B|/dX = J1 row (unit vector along the linkage, and the lever for theta).
        let Some(step) = j1.lu().solve(&(-r)) else {
            return Err(KinError::NearSingular { pose: x, cond: f64::INFINITY });
        };
        // Damping: halve the step until the residual decreases (or the step is tiny).
        let mut lambda = 1.0;
        let (mut xn, mut rn, mut stn);
        loop {
            xn = Pose::new(x.x + lambda * step[0], x.y + lambda * step[1], x.theta + lambda * step[2]);
            (rn, stn) = loop_residuals(p, &xn, q);
            if rn.amax() < norm || lambda < 1e-4 || !rn.amax().is_finite() {
                break;
            }
            lambda *= 0.5;
        }
        let step_mm = lambda * step[0].abs().max(step[1].abs()).max(step[2].abs() * 30.0);
        x = xn;
        r = rn;
        st = stn;
        norm = r.amax();
        if !norm.is_finite() {
            break;
        }
        if norm <= FK_TOL_MM && step_mm <= 1e-9 || norm == 0.0 {
            let j1 = j1_from_states(p, &st);
            let det = j1.determinant();
            if det.signum() != seed_det.signum() {
                return Err(KinError::ModeChange {
                    joints: *q,
                    pose: x,
                    why: format!("det J1 changed sign ({seed_det:.3e} at the seed, {det:.3e} here)"),
                });
            }
            if let Some(why) = mode_violation(p, &st) {
                return Err(KinError::ModeChange { joints: *q, pose: x, why });
            }
            let cond = cond3(&j1);
            if cond > SINGULAR_COND {
                return Err(KinError::NearSingular { pose: x, cond });
            }
            return Ok(x);
        }
        if it + 1 == FK_MAX_ITER {
            break;
        }
    }
    Err(KinError::NoConvergence { joints: *q, seed: *seed, iterations: FK_MAX_ITER, residual: norm })
}

/// Forward kinematics by continuation: walk the joints from `start_q` (where the platform
/// is at `start`) to `q` in steps, solving each from the previous pose. Reaches far targets
/// without jumping assembly modes.
pub fn forward_continuation(p: &Params, q: &Joints, start: &Pose, start_q: &Joints) -> Result<Pose, KinError> {
    let dist = (0..3).map(|i| (q.0[i] - start_q.0[i]).abs()).fold(0.0, f64::max);
    let steps = ((dist / 2.0).ceil() as usize).clamp(1, 10_000);
    let mut x = *start;
    for k in 1..=steps {
        let t = k as f64 / steps as f64;
        let qk = Joints(std::array::from_fn(|i| start_q.0[i] + t * (q.0[i] - start_q.0[i])));
        x = forward(p, &qk, &x)?;
    }
    Ok(x)
}

/// Sign of det J1 at home: the working assembly mode of these parameters.
pub fn working_mode_sign(p: &Params) -> Option<f64> {
    let h = home();
    let q = inverse(p, &h).ok()?;
    Some(j1_from_states(p, &chain_states(p, &h, &q)).determinant().signum())
}

/// Forward kinematics in the working assembly mode (home's sign of det J1), from `seed`,
/// falling back to continuation from home when Newton from the seed fails or lands in
/// another assembly mode (a seed on the far side of the singularity, say).
pub fn forward_robust(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    let mode = working_mode_sign(p);
    let in_mode = |x: &Pose| {
        let st = chain_states(p, x, q);
        Some(j1_from_states(p, &st).determinant().signum()) == mode
    };
    match forward(p, q, seed) {
        Ok(x) if in_mode(&x) => Ok(x),
        Err(KinError::NonFinite { what }) => Err(KinError::NonFinite { what }),
        first => {
            let h = home();
            let hq = inverse(p, &h).map_err(|e| first.clone().err().unwrap_or(e))?;
            forward_continuation(p, q, &h, &hq).map_err(|e| first.err().unwrap_or(e))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pose::THETA0_DEG;

    fn nominal() -> Params {
        Params::nominal()
    }

    #[test]
    fn home_slider_coordinates_are_126_22() {
        let q = inverse(&nominal(), &home()).unwrap();
        for qi in q.0 {
            assert!((qi - 126.22).abs() < 0.005, "{qi}");
        }
        // All three equal by symmetry to rounding.
        assert!((q.0[0] - q.0[1]).abs() < 1e-9 && (q.0[1] - q.0[2]).abs() < 1e-9);
    }

    #[test]
    fn paper_table5_pose_gives_the_slider_coordinates_of_model_md() {
        // Table 5 (C3 x corrected to -27.29): P = (-0.94, 6.53), theta = angle of C1C2.
        let theta = (24.61f64 + 21.02).atan2(20.43 - 4.03);
        assert!((theta.to_degrees() - 70.23).abs() < 0.005, "{}", theta.to_degrees());
        let pose = Pose::new(-0.94, 6.53, theta);
        let p = nominal();
        let q = inverse(&p, &pose).unwrap();
        for (got, want) in q.0.iter().zip([141.47, 134.64, 121.30]) {
            assert!((got - want).abs() < 0.01, "s = {got}, paper {want}");
        }
        // and the model's vertices are the table's points to its rounding
        for (ch, want) in p.chains.iter().zip([[4.03, -21.02], [20.43, 24.61], [-27.29, 16.00]]) {
            let c = vertex(ch, &pose);
            assert!((c[0] - want[0]).abs() < 0.011 && (c[1] - want[1]).abs() < 0.011, "{c:?} vs {want:?}");
        }
        // Working mode: every chain trails its vertex.
        let st = chain_states(&p, &pose, &q);
        assert!(mode_violation(&p, &st).is_none());
    }

    #[test]
    fn home_c1_points_straight_down_at_guide_x() {
        let c1 = vertex(&nominal().chains[0], &home());
        assert!(c1[0].abs() < 1e-12 && (c1[1] + 28.0).abs() < 1e-12, "{c1:?}");
    }

    #[test]
    fn ik_fk_round_trip_at_home_neighbourhood() {
        let p = nominal();
        for (x, y, t) in [(0.0, 0.0, 60.0), (5.0, -3.0, 58.0), (-9.0, 4.0, 63.0), (12.0, 10.0, 60.0)] {
            let pose = Pose::from_deg(x, y, t);
            let q = inverse(&p, &pose).unwrap();
            let back = forward(&p, &q, &home()).unwrap();
            assert!((back.x - pose.x).abs() < 1e-9 && (back.y - pose.y).abs() < 1e-9);
            assert!((back.theta - pose.theta).abs() < 1e-9);
        }
    }

    #[test]
    fn unreachable_is_an_error_not_nan() {
        let err = inverse(&nominal(), &Pose::from_deg(0.0, 10.0, 0.0)).unwrap_err();
        assert!(matches!(err, KinError::Unreachable { .. }), "{err}");
        assert!(err.to_string().contains("out of reach"));
    }

    #[test]
    fn seed_on_the_far_side_is_caught() {
        // model.md: Newton from (0,0,0) for a target at 62 deg lands on a genuine solution
        // at 3 deg, in the seed's assembly mode (det J1 = 0 at 28.6 deg lies between).
        let p = nominal();
        let target = Pose::from_deg(0.0, 0.0, 62.0);
        let q = inverse(&p, &target).unwrap();
        let x = forward(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta_deg() - 3.0).abs() < 0.1, "{x}");
        let back = inverse(&p, &x).unwrap();
        assert!((0..3).all(|k| (back.0[k] - q.0[k]).abs() < 1e-9), "a genuine solution");
        // The robust solver insists on the working mode and reaches the target.
        let x = forward_robust(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta - target.theta).abs() < 1e-9, "{x}");
    }

    #[test]
    fn newton_never_silently_changes_assembly_mode() {
        // Joints of a pose beyond the singularity, solved from home: either an error
        // or a solution in home's mode, never the far-side pose.
        let p = nominal();
        let far = Pose::from_deg(0.0, 0.0, 10.0);
        let q = inverse(&p, &far).unwrap();
        match forward(&p, &q, &home()) {
            Ok(x) => {
                let st = chain_states(&p, &x, &q);
                assert_eq!(Some(j1_from_states(&p, &st).determinant().signum()), working_mode_sign(&p), "{x}");
                assert!((x.theta - far.theta).abs() > 0.1);
            }
            Err(e) => assert!(
                matches!(
                    e,
                    KinError::ModeChange { .. } | KinError::NoConvergence { .. } | KinError::NearSingular { .. }
                ),
                "{e}"
            ),
        }
    }

    #[test]
    fn continuation_reaches_far_targets() {
        let p = nominal();
        let target = Pose::from_deg(14.0, -8.0, THETA0_DEG + 3.0);
        let q = inverse(&p, &target).unwrap();
        let h = home();
        let x = forward_continuation(&p, &q, &h, &inverse(&p, &h).unwrap()).unwrap();
        assert!((x.x - target.x).abs() < 1e-9 && (x.theta - target.theta).abs() < 1e-9);
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let p = nominal();
        assert!(matches!(inverse(&p, &Pose::new(f64::NAN, 0.0, 1.0)), Err(KinError::NonFinite { .. })));
        assert!(matches!(forward(&p, &Joints([f64::INFINITY, 0.0, 0.0]), &home()), Err(KinError::NonFinite { .. })));
    }
}
