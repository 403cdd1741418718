//! Benchmark and report of the simulated stage: how long `evaluate` takes on the standard
//! 0.5 mm lattices, the uncalibrated (nominal) true error per scenario, and the floor the
//! measured world frame and platform template leave (`Campaign::floor_params`).
//! Run: `cargo bench --bench evaluate` (plain harness: prints a table).

use prrcal::model::Params;
use prrcal::sim::{CampaignConfig, EvalSet, Scenario, evaluate, simulate};
use std::time::Instant;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn main() {
    let set = EvalSet::standard();
    let truth = Scenario::Fig3.truth(1);
    let n_runs = 20;
    let t0 = Instant::now();
    for _ in 0..n_runs {
        std::hint::black_box(evaluate(&truth, &Params::nominal(), &set));
    }
    let dt = t0.elapsed().as_secs_f64() / n_runs as f64;
    println!("evaluate: {} targets in {:.2} ms ({} threads)", set.n_targets(), dt * 1e3, rayon::current_num_threads());

    let t0 = Instant::now();
    let n_c = 20;
    for s in 0..n_c {
        std::hint::black_box(simulate(&CampaignConfig::paper(Scenario::Fig4, s)).unwrap());
    }
    println!("simulate (paper campaign): {:.2} ms", t0.elapsed().as_secs_f64() / n_c as f64 * 1e3);

    let seeds = 30u64;
    println!("\nmean over {seeds} seeds; per region: rms um / max um / rms arcsec / max arcsec");
    for sc in Scenario::ALL {
        for (what, floor) in [("nominal", 0), ("floor", 3), ("frame", 1), ("template", 2)] {
            let mut rows: Vec<Vec<[f64; 4]>> = vec![Vec::new(); set.regions.len()];
            for seed in 0..seeds {
                let c = simulate(&CampaignConfig::paper(sc, seed)).unwrap();
                let p = match floor {
                    0 => Params::nominal(),
                    k => c.floor_params_with(k & 1 == 1, k & 2 == 2),
                };
                let e = evaluate(&c.truth, &p, &set);
                for (k, r) in e.regions.iter().enumerate() {
                    if let (Some(a), Some(b), Some(c2), Some(d)) = (r.rms_um, r.max_um, r.rms_arcsec, r.max_arcsec) {
                        rows[k].push([a, b, c2, d]);
                    }
                }
            }
            for (k, r) in set.regions.iter().enumerate() {
                let col = |i: usize| mean(&rows[k].iter().map(|v| v[i]).collect::<Vec<_>>());
                println!(
                    "{:5} {:8} {:14} {:8.2} {:8.2} {:8.2} {:8.2}",
                    sc.name(),
                    what,
                    r.name,
                    col(0),
                    col(1),
                    col(2),
                    col(3)
                );
            }
        }
    }
}
