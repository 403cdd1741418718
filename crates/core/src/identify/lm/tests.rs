//! Levenberg-Marquardt against the published minima of the Moré-Garbow-Hillstrom test set
//! (Moré, Garbow, Hillstrom, "Testing unconstrained optimization software", ACM TOMS 7,
//! 1981), from their standard start points; `f` there is the sum of squares, our `cost`.
//! The Jacobians are central differences: the minima depend on the residuals only.

use super::{LmOutcome, LmSettings, solve};
use nalgebra::{DMatrix, DVector};

type Residuals = fn(&[f64]) -> Vec<f64>;

fn run(f: Residuals, x0: &[f64], max_iterations: usize) -> LmOutcome {
    let settings = LmSettings { max_iterations, ..LmSettings::default() };
    solve(DVector::from_column_slice(x0), &settings, |x| {
        let fx = f(x.as_slice());
        let h = DMatrix::from_fn(fx.len(), x.len(), |i, j| {
            let step = f64::EPSILON.cbrt() * x[j].abs().max(1.0);
            let (mut up, mut down) = (x.clone(), x.clone());
            up[j] += step;
            down[j] -= step;
            (f(up.as_slice())[i] - f(down.as_slice())[i]) / (2.0 * step)
        });
        // r = data - model with data 0 and model f.
        Ok::<_, ()>((-DVector::from_vec(fx), h))
    })
    .unwrap()
}

/// Reaches the published `cost` to `tol` and, if given, the published minimiser `at` to
/// `at_tol` (relative to 1 or larger entries).
fn check(name: &str, out: &LmOutcome, cost: f64, tol: f64, at: Option<&[f64]>, at_tol: f64) {
    println!(
        "{name}: cost {:e} after {} iterations ({}), x {:?}",
        out.cost,
        out.iterations,
        out.stop,
        out.x.as_slice()
    );
    assert!(out.converged(), "{name}: {}", out.stop);
    assert!((out.cost - cost).abs() <= tol, "{name}: cost {:e} vs {cost:e} ({})", out.cost, out.stop);
    if let Some(at) = at {
        for (j, (x, want)) in out.x.iter().zip(at).enumerate() {
            assert!((x - want).abs() <= at_tol * want.abs().max(1.0), "{name}: x[{j}] = {x:e}, published {want:e}");
        }
    }
}

#[test]
fn rosenbrock_zero_at_1_1() {
    let f: Residuals = |x| vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
    check("Rosenbrock", &run(f, &[-1.2, 1.0], 100), 0.0, 1e-20, Some(&[1.0, 1.0]), 1e-9);
}

#[test]
fn freudenstein_roth_local_minimum_48_98_from_the_standard_start() {
    let f: Residuals =
        |x| vec![-13.0 + x[0] + ((5.0 - x[1]) * x[1] - 2.0) * x[1], -29.0 + x[0] + ((x[1] + 1.0) * x[1] - 14.0) * x[1]];
    check("Freudenstein-Roth", &run(f, &[0.5, -2.0], 100), 48.9842536792, 1e-8, Some(&[11.4128, -0.896805]), 1e-5);
    // The global minimum 0 at (5, 4), from a start in its basin.
    check("Freudenstein-Roth near (5, 4)", &run(f, &[6.0, 3.5], 100), 0.0, 1e-20, Some(&[5.0, 4.0]), 1e-9);
}

#[test]
fn powell_badly_scaled_zero() {
    let f: Residuals = |x| vec![1e4 * x[0] * x[1] - 1.0, (-x[0]).exp() + (-x[1]).exp() - 1.0001];
    check("Powell badly scaled", &run(f, &[0.0, 1.0], 200), 0.0, 1e-20, Some(&[1.098e-5, 9.106]), 1e-3);
}

#[test]
fn brown_badly_scaled_zero_at_1e6_2e_6() {
    let f: Residuals = |x| vec![x[0] - 1e6, x[1] - 2e-6, x[0] * x[1] - 2.0];
    let out = run(f, &[1.0, 1.0], 100);
    // f1 = x1 - 1e6 is known to an ulp of 1e6 (1.2e-10) at best: its square is the floor.
    check("Brown badly scaled", &out, 0.0, 1e-18, None, 0.0);
    assert!((out.x[0] / 1e6 - 1.0).abs() < 1e-12 && (out.x[1] / 2e-6 - 1.0).abs() < 1e-9, "{:?}", out.x);
}

#[test]
fn beale_zero_at_3_half() {
    let f: Residuals =
        |x| [1.5, 2.25, 2.625].iter().enumerate().map(|(i, y)| y - x[0] * (1.0 - x[1].powi(i as i32 + 1))).collect();
    check("Beale", &run(f, &[1.0, 1.0], 100), 0.0, 1e-20, Some(&[3.0, 0.5]), 1e-9);
}

#[test]
fn jennrich_sampson_124_362() {
    let f: Residuals = |x| {
        (1..=10)
            .map(|i| {
                let i = f64::from(i);
                2.0 + 2.0 * i - ((i * x[0]).exp() + (i * x[1]).exp())
            })
            .collect()
    };
    check("Jennrich-Sampson", &run(f, &[0.3, 0.4], 100), 124.362, 1e-3, Some(&[0.2578, 0.2578]), 1e-4);
}

#[test]
fn helical_valley_zero_at_1_0_0() {
    let f: Residuals = |x| {
        let turn = (x[1] / x[0]).atan() / std::f64::consts::TAU + if x[0] < 0.0 { 0.5 } else { 0.0 };
        vec![10.0 * (x[2] - 10.0 * turn), 10.0 * (x[0].hypot(x[1]) - 1.0), x[2]]
    };
    check("Helical valley", &run(f, &[-1.0, 0.0, 0.0], 100), 0.0, 1e-20, Some(&[1.0, 0.0, 0.0]), 1e-9);
}

#[test]
fn bard_8_21487e_3() {
    const Y: [f64; 15] = [0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39];
    let f: Residuals = |x| {
        (1..=15)
            .map(|i| {
                let (u, v) = (f64::from(i), f64::from(16 - i));
                Y[i as usize - 1] - (x[0] + u / (v * x[1] + u.min(v) * x[2]))
            })
            .collect()
    };
    check("Bard", &run(f, &[1.0, 1.0, 1.0], 100), 8.21487e-3, 1e-8, Some(&[0.0824106, 1.13304, 2.34370]), 1e-5);
}

#[test]
fn gaussian_1_12793e_8() {
    const Y: [f64; 15] = [
        0.0009, 0.0044, 0.0175, 0.0540, 0.1295, 0.2420, 0.3521, 0.3989, 0.3521, 0.2420, 0.1295, 0.0540, 0.0175, 0.0044,
        0.0009,
    ];
    let f: Residuals = |x| {
        (1..=15)
            .map(|i| {
                let t = (8.0 - f64::from(i)) / 2.0;
                x[0] * (-x[1] * (t - x[2]).powi(2) / 2.0).exp() - Y[i as usize - 1]
            })
            .collect()
    };
    check("Gaussian", &run(f, &[0.4, 1.0, 0.0], 100), 1.12793e-8, 1e-13, None, 0.0);
}

#[test]
fn meyer_87_9458() {
    const Y: [f64; 16] = [
        34780.0, 28610.0, 23650.0, 19630.0, 16370.0, 13720.0, 11540.0, 9744.0, 8261.0, 7030.0, 6005.0, 5147.0, 4427.0,
        3820.0, 3307.0, 2872.0,
    ];
    let f: Residuals =
        |x| (1..=16).map(|i| x[0] * (x[1] / (45.0 + 5.0 * f64::from(i) + x[2])).exp() - Y[i as usize - 1]).collect();
    check("Meyer", &run(f, &[0.02, 4000.0, 250.0], 1000), 87.9458, 1e-4, Some(&[0.00560964, 6181.35, 345.224]), 1e-5);
}

#[test]
fn box_3d_zero() {
    let f: Residuals = |x| {
        (1..=10)
            .map(|i| {
                let t = 0.1 * f64::from(i);
                (-t * x[0]).exp() - (-t * x[1]).exp() - x[2] * ((-t).exp() - (-10.0 * t).exp())
            })
            .collect()
    };
    check("Box 3D", &run(f, &[0.0, 10.0, 20.0], 100), 0.0, 1e-20, None, 0.0);
}

#[test]
fn powell_singular_zero_at_the_origin() {
    // The Jacobian is singular at the solution: convergence is linear, not quadratic.
    let f: Residuals = |x| {
        vec![
            x[0] + 10.0 * x[1],
            5f64.sqrt() * (x[2] - x[3]),
            (x[1] - 2.0 * x[2]).powi(2),
            10f64.sqrt() * (x[0] - x[3]).powi(2),
        ]
    };
    let out = run(f, &[3.0, -1.0, 0.0, 1.0], 200);
    check("Powell singular", &out, 0.0, 1e-20, Some(&[0.0; 4]), 1e-4);
}

#[test]
fn wood_zero_at_ones() {
    let f: Residuals = |x| {
        vec![
            10.0 * (x[1] - x[0] * x[0]),
            1.0 - x[0],
            90f64.sqrt() * (x[3] - x[2] * x[2]),
            1.0 - x[2],
            10f64.sqrt() * (x[1] + x[3] - 2.0),
            (x[1] - x[3]) / 10f64.sqrt(),
        ]
    };
    check("Wood", &run(f, &[-3.0, -1.0, -3.0, -1.0], 200), 0.0, 1e-20, Some(&[1.0; 4]), 1e-9);
}

#[test]
fn kowalik_osborne_3_07505e_4() {
    const Y: [f64; 11] = [0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246];
    const U: [f64; 11] = [4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625];
    let f: Residuals =
        |x| (0..11).map(|i| Y[i] - x[0] * (U[i] * U[i] + U[i] * x[1]) / (U[i] * U[i] + U[i] * x[2] + x[3])).collect();
    check(
        "Kowalik-Osborne",
        &run(f, &[0.25, 0.39, 0.415, 0.39], 100),
        3.07505e-4,
        1e-9,
        Some(&[0.192807, 0.191282, 0.123056, 0.136062]),
        1e-5,
    );
}

#[test]
fn brown_dennis_85822_2() {
    let f: Residuals = |x| {
        (1..=20)
            .map(|i| {
                let t = f64::from(i) / 5.0;
                (x[0] + t * x[1] - t.exp()).powi(2) + (x[2] + x[3] * t.sin() - t.cos()).powi(2)
            })
            .collect()
    };
    check(
        "Brown-Dennis",
        &run(f, &[25.0, 5.0, -5.0, -1.0], 200),
        85822.2,
        0.1,
        Some(&[-11.5944, 13.2036, -0.403439, 0.236779]),
        1e-5,
    );
}

#[test]
fn osborne_1_5_46489e_5() {
    const Y: [f64; 33] = [
        0.844, 0.908, 0.932, 0.936, 0.925, 0.908, 0.881, 0.850, 0.818, 0.784, 0.751, 0.718, 0.685, 0.658, 0.628, 0.603,
        0.580, 0.558, 0.538, 0.522, 0.506, 0.490, 0.478, 0.467, 0.457, 0.448, 0.438, 0.431, 0.424, 0.420, 0.414, 0.411,
        0.406,
    ];
    let f: Residuals = |x| {
        (0..33)
            .map(|i| {
                let t = 10.0 * i as f64;
                Y[i] - (x[0] + x[1] * (-t * x[3]).exp() + x[2] * (-t * x[4]).exp())
            })
            .collect()
    };
    check(
        "Osborne 1",
        &run(f, &[0.5, 1.5, -1.0, 0.01, 0.02], 200),
        5.46489e-5,
        1e-10,
        Some(&[0.37541, 1.93585, -1.46469, 0.0128675, 0.0221227]),
        1e-5,
    );
}

#[test]
fn fits_an_exponential_exactly() {
    // y = a exp(b t), a = 2, b = -0.7, with the analytic Jacobian.
    let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.25).collect();
    let data: Vec<f64> = t.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
    let out = solve(DVector::from_vec(vec![0.5, 0.3]), &LmSettings::default(), |x| {
        let r = DVector::from_fn(t.len(), |i, _| data[i] - x[0] * (x[1] * t[i]).exp());
        let h = DMatrix::from_fn(t.len(), 2, |i, j| {
            let e = (x[1] * t[i]).exp();
            if j == 0 { e } else { x[0] * t[i] * e }
        });
        Ok::<_, ()>((r, h))
    })
    .unwrap();
    assert!(out.converged(), "{}", out.stop);
    assert!((out.x[0] - 2.0).abs() < 1e-9 && (out.x[1] + 0.7).abs() < 1e-9, "{:?}", out.x);
    assert!(out.cost < 1e-20);
}

#[test]
fn rejects_failed_evaluations_and_shortens_the_step() {
    // The model fails for x > 1.5 and the first step (from a slope of 1e-3) lands far
    // beyond: LM must still reach x = 1, even from no damping at all.
    let out = solve(DVector::from_vec(vec![0.0]), &LmSettings { lambda0: 0.0, ..LmSettings::default() }, |x| {
        if x[0] > 1.5 {
            return Err("out of range");
        }
        Ok((DVector::from_vec(vec![1.0 - x[0] * x[0]]), DMatrix::from_vec(1, 1, vec![2.0 * x[0] + 1e-3])))
    })
    .unwrap();
    assert!((out.x[0] - 1.0).abs() < 1e-6, "{:?} {}", out.x, out.stop);
}

#[test]
fn nothing_to_fit_and_a_wide_system() {
    let out = solve(DVector::zeros(0), &LmSettings::default(), |_| {
        Ok::<_, ()>((DVector::from_element(2, 1.0), DMatrix::zeros(2, 0)))
    })
    .unwrap();
    assert!(out.converged() && out.iterations == 0 && out.cost == 2.0, "{}", out.stop);
    // One equation, two unknowns: a zero residual on the line x0 + 2 x1 = 3.
    let out = solve(DVector::zeros(2), &LmSettings::default(), |x| {
        Ok::<_, ()>((DVector::from_element(1, 3.0 - x[0] - 2.0 * x[1]), DMatrix::from_row_slice(1, 2, &[1.0, 2.0])))
    })
    .unwrap();
    assert!(out.converged() && out.cost < 1e-24, "{} {}", out.stop, out.cost);
}
