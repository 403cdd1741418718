//! Gauges: conventions that make the 21 numbers unique (docs/model.md#gauges).
//! Some parameter changes leave the joints-to-pose map unchanged; fixing them lets two
//! calibrations of one stage be compared number by number.

use super::kinematics::u;
use super::params::{N_CHAINS, Params, wrap_pi};

/// Intersection of the lines through `a1` along `d1` and through `a2` along `d2`:
/// the parameter `t` with `a1 + t d1` on the second line. `None` for parallel lines.
pub fn line_intersection_t(a1: [f64; 2], d1: [f64; 2], a2: [f64; 2], d2: [f64; 2]) -> Option<f64> {
    let cross = d1[0] * d2[1] - d1[1] * d2[0];
    if cross.abs() < 1e-12 {
        return None;
    }
    let w = [a2[0] - a1[0], a2[1] - a1[1]];
    Some((w[0] * d2[1] - w[1] * d2[0]) / cross)
}

/// Move each A_i along its own guide onto the intersection of the lines of guides i-1
/// and i (A1 = Z x X, A2 = X x Y, A3 = Y x Z) and change d0_i by the same distance.
/// The joints-to-pose map is unchanged.
pub fn guide_gauge(p: &Params) -> Params {
    let mut out = *p;
    for i in 0..N_CHAINS {
        let prev = &p.chains[(i + N_CHAINS - 1) % N_CHAINS];
        let ch = &p.chains[i];
        let d = u(ch.alpha);
        if let Some(t) = line_intersection_t(ch.a(), d, prev.a(), u(prev.alpha)) {
            out.chains[i].xa = ch.xa + t * d[0];
            out.chains[i].ya = ch.ya + t * d[1];
            // B = A + (q + d0) u(alpha): A moved by +t along u keeps B with d0 - t.
            out.chains[i].d0 = ch.d0 - t;
        }
    }
    out
}

/// Angle of the platform's C1 -> C2 axis in the platform frame:
/// `angle(l3_1 u(beta_1) - l3_2 u(beta_2))`. Zero for a stage whose theta is the angle of C1C2.
pub fn platform_axis_angle(p: &Params) -> f64 {
    let (c1, c2) = (&p.chains[0], &p.chains[1]);
    let (u1, u2) = (u(c1.beta), u(c2.beta));
    let v = [c1.l3 * u1[0] - c2.l3 * u2[0], c1.l3 * u1[1] - c2.l3 * u2[1]];
    wrap_pi(v[1].atan2(v[0]))
}

/// Rotate the platform frame so that its x axis is C1 -> C2 (subtract the axis angle from
/// every beta). This CHANGES the joints-to-pose map (theta reads the axis angle more for the
/// same joints), so it only puts a stage's truth into the convention (the simulator's hidden
/// stage, a prior over true stages). Never apply it to a fit: the measured theta already is
/// the angle of C1C2 (docs/model.md#gauges); see [`align_platform_axis`] for displays.
pub fn platform_gauge(p: &Params) -> Params {
    let phi = platform_axis_angle(p);
    let mut out = *p;
    for ch in &mut out.chains {
        ch.beta -= phi;
    }
    out
}

/// The convention a true stage is written in: platform x axis C1 -> C2, then A_i on the
/// guide intersections. For the simulator's truth and priors over true stages only.
pub fn truth_gauge(p: &Params) -> Params {
    guide_gauge(&platform_gauge(p))
}

/// Bring the axis angle to zero along the directions a one-orientation plan cannot see:
/// each beta_i turns by -phi and A_i moves with its vertex C_i, so every pose at
/// `theta_rad` keeps its joints exactly (docs/model.md#structural-facts, null directions: beta_i against A_i
/// shifted by l3 (sin gamma, -cos gamma)). Poses at other orientations do change. For
/// displays of fits whose beta the data do not determine; the guide gauge is re-applied.
pub fn align_platform_axis(p: &Params, theta_rad: f64) -> Params {
    let phi = platform_axis_angle(p);
    let mut out = *p;
    for ch in &mut out.chains {
        let (before, after) = (u(ch.beta + theta_rad), u(ch.beta - phi + theta_rad));
        // C = P - l3 u(beta + theta): C moves by l3 (before - after); A follows it.
        ch.xa += ch.l3 * (before[0] - after[0]);
        ch.ya += ch.l3 * (before[1] - after[1]);
        ch.beta -= phi;
    }
    guide_gauge(&out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::{forward, inverse};
    use crate::model::params::{PER_CHAIN, ParamVector};
    use crate::model::pose::{Pose, home};

    #[test]
    fn nominal_is_already_in_gauge() {
        let p = Params::nominal();
        let g = truth_gauge(&p);
        assert!((g.to_vector() - p.to_vector()).amax() < 1e-9);
        assert!(platform_axis_angle(&p).abs() < 1e-12);
    }

    #[test]
    fn guide_gauge_keeps_the_joints_to_pose_map() {
        let nominal = Params::nominal();
        let mut dq = ParamVector::zeros();
        for i in 0..3 {
            dq[i * PER_CHAIN] = 0.002 * (i as f64 + 1.0); // alpha
            dq[i * PER_CHAIN + 4] = 0.3; // xa
            dq[i * PER_CHAIN + 5] = -0.2 * i as f64; // ya
            dq[i * PER_CHAIN + 1] = 0.05; // d0
        }
        let p = nominal.perturbed(&dq);
        let g = guide_gauge(&p);
        for pose in [home(), Pose::from_deg(5.0, -6.0, 62.0)] {
            let q1 = inverse(&p, &pose).unwrap();
            let q2 = inverse(&g, &pose).unwrap();
            for k in 0..3 {
                assert!((q1.0[k] - q2.0[k]).abs() < 1e-9, "{q1} vs {q2}");
            }
            let x = forward(&g, &q1, &pose).unwrap();
            assert!((x.x - pose.x).abs() < 1e-9);
        }
        // A_i now lies on guide i-1's line too.
        for i in 0..3 {
            let prev = &g.chains[(i + 2) % 3];
            let a = g.chains[i].a();
            let d = u(prev.alpha);
            let w = [a[0] - prev.xa, a[1] - prev.ya];
            assert!((w[0] * d[1] - w[1] * d[0]).abs() < 1e-9);
        }
    }

    #[test]
    fn platform_gauge_zeroes_axis_angle_and_changes_theta_by_it() {
        let mut p = Params::nominal();
        p.chains[0].beta += 0.01;
        p.chains[1].l3 += 0.2;
        let phi = platform_axis_angle(&p);
        assert!(phi.abs() > 1e-3, "{phi}");
        let g = platform_gauge(&p);
        assert!(platform_axis_angle(&g).abs() < 1e-12);
        // The same joints reach a pose whose theta differs by phi: why a fit is never put
        // into this gauge (the measured theta is the angle of C1C2 already).
        let target = Pose::from_deg(3.0, -2.0, 60.0);
        let q = inverse(&p, &target).unwrap();
        let x = forward(&g, &q, &target).unwrap();
        assert!((x.theta - (target.theta + phi)).abs() < 1e-9, "{} vs {}", x.theta - target.theta, phi);
        assert!((x.x - target.x).hypot(x.y - target.y) < 1e-9);
    }

    #[test]
    fn align_platform_axis_keeps_every_pose_at_its_orientation() {
        let mut p = Params::nominal();
        p.chains[0].beta += 0.004;
        p.chains[1].beta += 0.002;
        p.chains[2].l3 += 0.05;
        p.chains[0].xa += 0.03;
        let theta0 = 60f64.to_radians();
        let g = align_platform_axis(&p, theta0);
        assert!(platform_axis_angle(&p).abs() > 1e-3);
        assert!(platform_axis_angle(&g).abs() < 1e-12);
        for (x, y) in [(0.0, 0.0), (7.0, -3.0), (-5.0, 8.0)] {
            let pose = Pose::new(x, y, theta0);
            let (q1, q2) = (inverse(&p, &pose).unwrap(), inverse(&g, &pose).unwrap());
            for k in 0..3 {
                assert!((q1.0[k] - q2.0[k]).abs() < 1e-10, "{q1} vs {q2}");
            }
        }
        // ... but not at another orientation: the direction is null only for one orientation.
        let tilted = Pose::new(2.0, 1.0, theta0 + 3f64.to_radians());
        let (q1, q2) = (inverse(&p, &tilted).unwrap(), inverse(&g, &tilted).unwrap());
        assert!((0..3).any(|k| (q1.0[k] - q2.0[k]).abs() > 1e-5), "{q1} vs {q2}");
    }
}
