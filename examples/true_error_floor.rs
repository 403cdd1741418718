//! A study of the simulated stage's true error on the standard 0.5 mm lattices: the
//! uncalibrated (nominal) stage per scenario, and the floor the measured world frame and
//! platform template leave (`Campaign::floor_params`), split into the world frame's and the
//! template's shares, and with W points 100 mm apart. An accuracy study, not a timing one:
//! `prrcal perf`'s Monte Carlo case times `simulate` and `evaluate` within whole calibrations.
//! Run: `cargo run --release --example true_error_floor` (prints a table).

use prrcal::model::Params;
use prrcal::sim::campaign::FloorShare;
use prrcal::sim::{Campaign, CampaignConfig, EvalSet, Scenario, evaluate, simulate};

const SEEDS: u64 = 30;

/// Per region: means over seeds of rms um, max um, rms arcsec, max arcsec.
fn study(set: &EvalSet, cfg: impl Fn(u64) -> CampaignConfig, params: impl Fn(&Campaign) -> Params) -> Vec<[f64; 4]> {
    let mut sums = vec![[0.0; 4]; set.regions().len()];
    for seed in 0..SEEDS {
        let c = simulate(&cfg(seed)).unwrap();
        let e = evaluate(&c.truth, &params(&c), set);
        for (k, r) in e.regions.iter().enumerate() {
            let v = r.figure.map_or([f64::NAN; 4], |f| [f.rms_um, f.max_um, f.rms_arcsec, f.max_arcsec]);
            for i in 0..4 {
                sums[k][i] += v[i] / SEEDS as f64;
            }
        }
    }
    sums
}

fn print_rows(sc: &str, what: &str, set: &EvalSet, rows: &[[f64; 4]]) {
    for (r, v) in set.regions().iter().zip(rows) {
        println!("{sc:5} {what:10} {:14} {:8.2} {:8.2} {:8.2} {:8.2}", r.name, v[0], v[1], v[2], v[3]);
    }
}

fn main() {
    let set = EvalSet::standard();
    println!(
        "{} targets; mean over {SEEDS} seeds; per region: rms um / max um / rms arcsec / max arcsec",
        set.n_targets()
    );
    for sc in Scenario::ALL {
        let paper = |seed| CampaignConfig::paper(sc, seed);
        print_rows(sc.name(), "nominal", &set, &study(&set, paper, |_| Params::nominal()));
        print_rows(sc.name(), "floor", &set, &study(&set, paper, |c| c.floor_params()));
    }
    let paper = |seed| CampaignConfig::paper(Scenario::Fig4, seed);
    print_rows("fig4", "frame", &set, &study(&set, paper, |c| c.floor_params_with(FloorShare::WorldFrame)));
    print_rows("fig4", "template", &set, &study(&set, paper, |c| c.floor_params_with(FloorShare::Template)));
    let w100 = |seed| CampaignConfig { w_axis_mm: 100.0, ..CampaignConfig::paper(Scenario::Fig4, seed) };
    print_rows("fig4", "floor w100", &set, &study(&set, w100, |c| c.floor_params()));
}
