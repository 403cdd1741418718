//! The core's readers and derivations judged on readings of the simulated stage, whose truth
//! is known: here, as tests of the core that use the simulator (a layer above it).

use prrcal_core::measure::assist::AssistInput;
use prrcal_core::measure::tracker_csv::read_tracker_csv;

/// A file of the paper's tables (fixtures/paper).
fn fixture(name: &str) -> AssistInput {
    let p = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/paper")).join(name);
    AssistInput::from_file(&read_tracker_csv(&p).unwrap(), vec![])
}

/// The assistant checks on simulated readings moved on purpose.
mod assist_checks {
    use super::fixture;
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, GROSS_SIGMAS, assist};
    use prrcal_core::measure::labels::mean_point;
    use prrcal_sim::campaign::world_from_points;
    use prrcal_sim::{CampaignConfig, Scenario, simulate};

    #[test]
    fn failures_are_the_checks_far_beyond_their_sigma() {
        let r = assist(&fixture("table5_printed_c3.csv"), &AssistOptions::default()).unwrap();
        assert!(r.failures.iter().any(|f| f.contains("linkage B3-C3 = 125.0")), "{:?}", r.failures);
        assert!(r.failures.iter().all(|f| r.warnings.contains(f)));
        assert!(assist(&fixture("table5.csv"), &AssistOptions::default()).unwrap().failures.is_empty());
        // W_csx moved along its axis: just beyond the 0.5 mm tolerance is a warning (within
        // GROSS_SIGMAS of the point noise of it), far beyond is a failure.
        let pts = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap().assistant_points;
        let mean = |l: &str| mean_point(&pts, l).unwrap();
        let (o, x) = (mean("W_cso"), mean("W_csx"));
        let len = ((x[0] - o[0]).powi(2) + (x[1] - o[1]).powi(2) + (x[2] - o[2]).powi(2)).sqrt();
        let moved = |by: f64| {
            let mut p = pts.clone();
            for q in p.iter_mut().filter(|p| p.label == "W_csx") {
                q.x_mm += by * (x[0] - o[0]) / len;
                q.y_mm += by * (x[1] - o[1]) / len;
                q.z_mm += by * (x[2] - o[2]) / len;
            }
            assist(&AssistInput::from_points(&p, vec![]), &AssistOptions::default()).unwrap()
        };
        let sd_mm = moved(0.0).point_sd_um * 1e-3;
        let near = moved(0.5 + 0.5 * GROSS_SIGMAS * std::f64::consts::SQRT_2 * sd_mm);
        assert!(near.warnings.iter().any(|w| w.starts_with("W_cso-W_csx = ")), "{:?}", near.warnings);
        assert!(near.failures.is_empty(), "{:?}", near.failures);
        let far = moved(1.0);
        assert!(far.failures.iter().any(|w| w.starts_with("W_cso-W_csx = ")), "{:?}", far.failures);
    }

    #[test]
    fn w_points_out_of_tolerance_are_flagged() {
        let mut pts = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap().assistant_points;
        for p in pts.iter_mut().filter(|p| p.label == "W_csx") {
            p.x_mm += 1.0;
            p.y_mm += 1.0;
        }
        let r = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let w = r.warnings.join("\n");
        assert!(w.contains("W_cso-W_csx = "), "{w}");
    }

    #[test]
    fn a_bent_guide_names_the_point_that_was_moved() {
        // X_2 moved 0.3 mm across guide X (along y), Y_3 0.3 mm along x (0.26 mm across guide
        // Y at 120 deg): each guide's warning names the moved point, and guide Z none.
        let c = simulate(&CampaignConfig::paper(Scenario::Fig3, 3)).unwrap();
        // The tracker frame is turned against the world: move the points in the world frame.
        let world = world_from_points(&c.assistant_points).unwrap();
        let mut pts = c.assistant_points.clone();
        for p in pts.iter_mut() {
            let shift = match p.label.as_str() {
                "X_2" => [0.0, 0.3],
                "Y_3" => [0.3, 0.0],
                _ => continue,
            };
            let w = world.to_world([p.x_mm, p.y_mm, p.z_mm]);
            let t = world.to_tracker([w[0] + shift[0], w[1] + shift[1], w[2]]);
            (p.x_mm, p.y_mm, p.z_mm) = (t[0], t[1], t[2]);
        }
        let r = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let named: Vec<&str> = r.warnings.iter().filter(|w| w.starts_with("guide ")).map(String::as_str).collect();
        assert_eq!(named.len(), 2, "{named:?}");
        assert!(named[0].starts_with("guide X: X_2 is "), "{named:?}");
        assert!(named[1].starts_with("guide Y: Y_3 is "), "{named:?}");
    }
}

/// The assistant derivation against the simulated truth.
mod assist_geometry {
    use prrcal_core::measure::TrackerPoint;
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, assist};
    use prrcal_core::model::ParamKind;
    use prrcal_sim::{CampaignConfig, Scenario, simulate};

    #[test]
    fn partial_w_points_are_an_error_naming_them() {
        let mut pts = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap().assistant_points;
        pts.retain(|p| p.label != "W_csy");
        let e = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap_err();
        assert!(e.to_string().contains("W_cso, W_csx given but W_csy missing"), "{e}");
    }

    #[test]
    fn noiseless_points_give_the_truth_in_any_file_order() {
        // Without tracker noise the measured world frame is the true one: every derived
        // parameter, and every round's, is the simulated truth. Labels the derivation does not
        // read, some sorting among the ones it does, and the file order change nothing.
        let mut config = CampaignConfig::paper(Scenario::Fig4, 8);
        config.tracker_sd_um = 0.0;
        let c = simulate(&config).unwrap();
        let mut pts = c.assistant_points.clone();
        for (from, to) in [("C3", "Cz"), ("W_csx", "W_csq"), ("P", "Pa")] {
            let copies: Vec<TrackerPoint> = pts
                .iter()
                .filter(|p| p.label == from)
                .map(|p| TrackerPoint { label: to.to_string(), y_mm: p.y_mm + 1.0, ..p.clone() })
                .collect();
            pts.extend(copies);
        }
        pts.reverse();
        let n = pts.len();
        pts.rotate_left(n / 3);
        for points in [&c.assistant_points, &pts] {
            let r =
                assist(&AssistInput::from_points(points, vec![c.assistant_joints]), &AssistOptions::default()).unwrap();
            assert_eq!(r.per_round.len(), 4);
            for derived in std::iter::once(&r.derived).chain(&r.per_round) {
                for (i, (got, want)) in derived.chains.iter().zip(&c.truth.chains).enumerate() {
                    for kind in ParamKind::ALL {
                        let (got, want) = (got.param(kind).unwrap(), want.get(kind));
                        assert!((got - want).abs() < 1e-9, "{}_{}: {got} vs {want}", kind.name(), i + 1);
                    }
                }
            }
        }
    }
}

/// Outlying readings named and excluded.
mod assist_readings {
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, assist};
    use prrcal_sim::{CampaignConfig, Scenario, simulate};

    #[test]
    fn outliers_are_named_and_excluded() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap();
        let mut pts = c.assistant_points.clone();
        let k = pts.iter().position(|p| p.label == "C2").unwrap();
        pts[k].x_mm += 5.0;
        let bad = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let good = assist(&AssistInput::from_points(&c.assistant_points, vec![]), &AssistOptions::default()).unwrap();
        assert!(
            bad.warnings.iter().any(|w| w.starts_with("C2: reading 1 is ") && w.contains("excluded")),
            "{:?}",
            bad.warnings
        );
        let l = bad.labels.iter().find(|l| l.label == "C2").unwrap();
        assert_eq!(l.excluded.len(), 1);
        assert!((l.excluded[0].1 - 5.0).abs() < 0.05, "{:?}", l.excluded);
        // The excluded reading does not move the result by more than noise.
        let (a, b) = (bad.assist.params.chains[1].l3, good.assist.params.chains[1].l3);
        assert!((a - b).abs() < 0.02, "{a} vs {b}");
    }
}

/// Rounds of readings and a missing one.
mod assist_rounds {
    use prrcal_core::measure::TrackerPoint;
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, assist};
    use prrcal_sim::{CampaignConfig, Scenario, simulate};

    /// The campaign's assistant points measured round after round, `rounds` times.
    fn rounds_of(c: &prrcal_sim::Campaign, rounds: usize) -> Vec<TrackerPoint> {
        let mut one: Vec<TrackerPoint> = Vec::new();
        for p in &c.assistant_points {
            if !one.iter().any(|q| q.label == p.label) {
                one.push(p.clone());
            }
        }
        let mut out = Vec::new();
        for k in 0..rounds {
            out.extend(one.iter().map(|p| TrackerPoint { x_mm: p.x_mm + 1e-4 * k as f64, ..p.clone() }));
        }
        out
    }

    #[test]
    fn a_missing_reading_is_named_as_the_round_it_is_in_the_file() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
        let mut pts = rounds_of(&c, 4);
        let per_round = pts.len() / 4;
        // P's reading of round 2 left out.
        let k = (per_round..2 * per_round).find(|&k| pts[k].label == "P").unwrap();
        pts.remove(k);
        let r = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let note =
            r.notes.iter().find(|n| n.contains("P is read 3 time(s)")).unwrap_or_else(|| panic!("{:?}", r.notes));
        assert!(note.contains("round 2 of P missing"), "{note}");
        // Two of one label's readings in one round: which round lacks it is not guessed.
        let mut pts = rounds_of(&c, 3);
        let b2: Vec<usize> = (0..pts.len()).filter(|&k| pts[k].label == "B2").collect();
        pts.remove(b2[2]);
        let second = pts.remove(b2[1]);
        pts.insert(b2[0] + 1, second);
        let r = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let note =
            r.notes.iter().find(|n| n.contains("B2 is read 2 time(s)")).unwrap_or_else(|| panic!("{:?}", r.notes));
        assert!(note.contains("cannot be told"), "{note}");
    }
}

/// The template from the assistant report.
mod assist_summary {
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, assist};
    use prrcal_core::measure::labels::platform_xy;
    use prrcal_sim::{CampaignConfig, Scenario, simulate};

    #[test]
    fn template_from_the_report_measures_grid_poses_like_the_campaign() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig5, 4)).unwrap();
        let r = assist(&AssistInput::from_points(&c.assistant_points, vec![]), &AssistOptions::default()).unwrap();
        let tpl = r.template().unwrap();
        let o = &c.grid[10];
        let pose = tpl.fit_near(platform_xy(&c.grid_points[10], &r.world), o.target.theta).unwrap();
        assert!((pose.x - o.measured.x).abs() < 1e-9 && (pose.theta - o.measured.theta).abs() < 1e-12);
    }
}

/// The assistant uncertainty against the spread over simulated campaigns.
mod assist_propagate {
    use prrcal_core::measure::assist::{AssistInput, AssistOptions, AssistReport, PER_DERIVED, assist};
    use prrcal_core::model::{N_CHAINS, N_PARAMS, ParamKind, ParamVector, param_index};
    use prrcal_sim::campaign::FloorShare;
    use prrcal_sim::{Campaign, CampaignConfig, Scenario, simulate};
    use std::sync::OnceLock;

    const N_CAMPAIGNS: u64 = 60;

    /// Simulated campaigns (paper campaign, Fig. 4 errors) with their assistant reports and
    /// the truth in the measured world frame, in its own platform frame: beta and l3 are
    /// measured against the true C1 -> C2 axis, alpha and A in the W points' frame.
    fn campaigns() -> &'static [(Campaign, AssistReport, ParamVector)] {
        static CAMPAIGNS: OnceLock<Vec<(Campaign, AssistReport, ParamVector)>> = OnceLock::new();
        CAMPAIGNS.get_or_init(|| {
            (0..N_CAMPAIGNS)
                .map(|seed| {
                    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 1000 + seed)).unwrap();
                    let input = AssistInput::from_points(&c.assistant_points, vec![c.assistant_joints]);
                    let r = assist(&input, &AssistOptions::default()).unwrap();
                    let floor = c.floor_params_with(FloorShare::WorldFrame).to_vector();
                    (c, r, floor)
                })
                .collect()
        })
    }

    #[test]
    fn simulated_campaign_recovers_the_truth_within_sigma() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig3, 21)).unwrap();
        let input = AssistInput::from_points(&c.assistant_points, vec![c.assistant_joints]);
        let r = assist(&input, &AssistOptions::default()).unwrap();
        assert!(r.world_from_w_points && r.point_sd_from_rounds);
        assert!((r.point_sd_um - 10.0).abs() < 3.0, "{}", r.point_sd_um);
        assert_eq!(r.per_round.len(), 4);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        // The measurement happens in the measured world frame: compare with the truth
        // expressed in it (beta and l3 against the true platform axis), in sigmas.
        let floor = c.floor_params_with(FloorShare::WorldFrame);
        for i in 0..3 {
            for kind in ParamKind::ALL {
                let j = param_index(i, kind);
                let (got, want, s) =
                    (r.assist.params.chains[i].get(kind), floor.chains[i].get(kind), r.assist.sigma[j]);
                assert!(s.is_finite() && s > 0.0, "{kind:?}_{}", i + 1);
                assert!((got - want).abs() < 5.0 * s + 1e-9, "{}_{}: {got} vs {want}, sigma {s}", kind.name(), i + 1);
            }
        }
        // alpha from the 5-point line fit: about a millidegree (docs/model.md#structural-facts: about 0.0014 deg).
        let s_alpha = r.assist.sigma[param_index(0, ParamKind::Alpha)].to_degrees();
        assert!(s_alpha > 2e-4 && s_alpha < 5e-3, "{s_alpha}");
    }

    /// Over many simulated campaigns, the error of each derived parameter (against the
    /// truth in the measured world frame) divided by its stated sigma has an rms near 1: the
    /// uncertainty is neither hidden nor inflated.
    #[test]
    fn stated_sigma_matches_the_spread_over_campaigns() {
        let mut z2 = [0.0; N_PARAMS];
        let mut count = [0usize; N_PARAMS];
        for (_, r, floor) in campaigns() {
            let got = r.assist.params.to_vector();
            for j in 0..N_PARAMS {
                let s = r.assist.sigma[j];
                if s.is_finite() {
                    z2[j] += ((got[j] - floor[j]) / s).powi(2);
                    count[j] += 1;
                }
            }
        }
        for kind in ParamKind::ALL {
            // Pool the three chains of one kind.
            let (s, k): (f64, usize) =
                (0..N_CHAINS).map(|i| param_index(i, kind)).fold((0.0, 0), |(s, k), j| (s + z2[j], k + count[j]));
            assert_eq!(k, 3 * N_CAMPAIGNS as usize, "{kind:?} derived in every campaign");
            let rms = (s / k as f64).sqrt();
            assert!(rms > 0.5 && rms < 1.3, "{}: rms of error/sigma = {rms:.3}", kind.name());
        }
    }

    /// The stated correlation of strongly correlated pairs (A_i's coordinates, alpha_i with
    /// A_i: one line fit moves both) is the sample correlation of the errors over campaigns,
    /// within sampling error.
    #[test]
    fn stated_correlation_matches_the_sample_correlation_over_campaigns() {
        let error = |r: &AssistReport, floor: &ParamVector| r.assist.params.to_vector() - floor;
        let errors: Vec<ParamVector> = campaigns().iter().map(|(_, r, floor)| error(r, floor)).collect();
        let n = errors.len() as f64;
        let mut checked = 0;
        for i in 0..N_CHAINS {
            let pairs =
                [(ParamKind::Xa, ParamKind::Ya), (ParamKind::Alpha, ParamKind::Xa), (ParamKind::Alpha, ParamKind::Ya)];
            for (a, b) in pairs {
                let (ja, jb) = (param_index(i, a), param_index(i, b));
                let stated = campaigns().iter().map(|(_, r, _)| r.assist.correlation[(ja, jb)]).sum::<f64>() / n;
                if stated.abs() < 0.5 {
                    continue;
                }
                let mean = |j: usize| errors.iter().map(|e| e[j]).sum::<f64>() / n;
                let (ma, mb) = (mean(ja), mean(jb));
                let cov = |x: usize, mx: f64, y: usize, my: f64| {
                    errors.iter().map(|e| (e[x] - mx) * (e[y] - my)).sum::<f64>() / (n - 1.0)
                };
                let sample = cov(ja, ma, jb, mb) / (cov(ja, ma, ja, ma) * cov(jb, mb, jb, mb)).sqrt();
                // Standard error of a sample correlation: (1 - rho^2) / sqrt(n).
                let se = (1.0 - stated * stated) / n.sqrt();
                assert!(
                    (sample - stated).abs() < 4.0 * se + 0.02,
                    "{}_{} with {}_{}: sample {sample:.3}, stated {stated:.3} (se {se:.3})",
                    a.name(),
                    i + 1,
                    b.name(),
                    i + 1
                );
                checked += 1;
            }
        }
        assert!(checked >= 3, "only {checked} strongly correlated pairs");
        // And it is a correlation matrix: symmetric, unit diagonal, positive semi-definite.
        for (_, r, _) in campaigns() {
            let corr = &r.assist.correlation;
            assert!((corr - corr.transpose()).amax() == 0.0);
            assert!((0..N_PARAMS).all(|j| corr[(j, j)] == 1.0));
            let smallest = corr.symmetric_eigenvalues().min();
            assert!(smallest > -1e-9, "smallest eigenvalue {smallest:e}");
        }
    }

    /// The world frame's share of alpha is the spread of the measured frame's rotation
    /// against the true one (`Campaign::frame_error`), which turns every alpha alike.
    #[test]
    fn world_frame_share_matches_the_frame_rotation_over_campaigns() {
        let z2: f64 = campaigns()
            .iter()
            .map(|(c, r, _)| (c.frame_error.angle / r.world_frame_sigma(0, ParamKind::Alpha)).powi(2))
            .sum();
        let rms = (z2 / N_CAMPAIGNS as f64).sqrt();
        assert!(rms > 0.7 && rms < 1.3, "rms of frame rotation / stated sigma = {rms:.3}");
    }

    /// Each round on its own carries the noise of one reading per point: its error against
    /// the truth is the propagated sigma of the mean of four readings times two.
    #[test]
    fn each_round_scatters_like_one_reading_about_the_truth() {
        for kind in [ParamKind::Alpha, ParamKind::Xa, ParamKind::L2, ParamKind::L3, ParamKind::Beta] {
            let (mut z2, mut count) = (0.0, 0usize);
            for (_, r, floor) in campaigns() {
                assert_eq!(r.per_round.len(), 4);
                for i in 0..N_CHAINS {
                    let j = param_index(i, kind);
                    let sigma_one = 2.0 * r.sigma_propagated[i * PER_DERIVED + kind.offset()];
                    for round in &r.per_round {
                        z2 += ((round.chains[i].param(kind).unwrap() - floor[j]) / sigma_one).powi(2);
                        count += 1;
                    }
                }
            }
            let rms = (z2 / count as f64).sqrt();
            assert!(rms > 0.8 && rms < 1.2, "{}: rms of round error / sigma of one reading = {rms:.3}", kind.name());
        }
    }
}

/// grid.csv written from a simulated grid and read back.
mod grid_csv {
    use prrcal_core::measure::grid_csv::{grid_csv, parse_grid_csv};
    use prrcal_sim::{CampaignConfig, Scenario, simulate};
    use std::path::Path;

    #[test]
    fn round_trip_of_a_simulated_grid() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
        let f = parse_grid_csv(Path::new("g.csv"), &grid_csv(&c.grid), false).unwrap();
        assert_eq!(f.observations.len(), 49);
        for (a, b) in f.observations.iter().zip(&c.grid) {
            assert_eq!(a.q, b.q);
            assert_eq!(a.measured.theta, b.measured.theta);
            assert_eq!(a.target.theta, b.target.theta);
            assert_eq!(a.measured.x, b.measured.x);
        }
    }
}

/// Raw grid points as SpatialAnalyzer writes them, joined to the plan.
mod grid_points {
    use prrcal_core::files::exact;
    use prrcal_core::measure::grid_csv::grid_csv;
    use prrcal_core::measure::grid_csv::points::{Numbering, join_plan, parse_grid_points, parse_plan};
    use prrcal_core::measure::labels::platform_xy;
    use prrcal_sim::{CampaignConfig, Scenario, simulate};
    use std::path::Path;

    /// The simulated grid's raw points as SpatialAnalyzer writes them: groups T001, T002, ...
    fn sa_text(c: &prrcal_sim::Campaign) -> String {
        let mut s = String::from("// Units: Millimeters\n// Collection Group Target X Y Z\n");
        for (k, pts) in c.grid_points.iter().enumerate() {
            for p in pts {
                s += &format!("Grid T{:03} {} {} {} {}\n", k + 1, p.label, exact(p.x_mm), exact(p.y_mm), exact(p.z_mm));
            }
        }
        s
    }

    #[test]
    fn raw_points_give_the_simulated_measured_poses() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 5)).unwrap();
        let g = parse_grid_points(Path::new("g.txt"), &sa_text(&c)).unwrap();
        assert_eq!(g.numbering, Numbering::Group);
        assert!(g.summary().contains("49 move(s) numbered by the group"), "{}", g.summary());
        let plan = parse_plan(Path::new("grid.csv"), &grid_csv(&c.grid)).unwrap();
        let (caps, notes) = join_plan(&g, Path::new("g.txt"), &plan, Path::new("grid.csv")).unwrap();
        assert!(notes.is_empty());
        assert_eq!(caps.len(), c.grid.len());
        for (cap, o) in caps.iter().zip(&c.grid) {
            assert_eq!((cap.target, cap.q), (o.target, o.q));
            let pose = c.template.fit_near(platform_xy(&cap.points, &c.world), cap.target.theta).unwrap();
            assert!(
                (pose.x - o.measured.x).abs() < 1e-9 && (pose.y - o.measured.y).abs() < 1e-9,
                "{pose} vs {}",
                o.measured
            );
            assert!((pose.theta - o.measured.theta).abs() < 1e-12);
        }
    }
}
