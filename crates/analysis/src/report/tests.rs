use super::*;
use crate::campaign_session::from_campaign;
use crate::session::{Session, Timestamp};
use crate::sim::{CampaignConfig, Scenario, simulate};

#[test]
fn report_of_a_simulated_campaign_session_has_its_maps() {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 5)).unwrap();
    let s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    let r = build(&s, "sim.ron").unwrap();
    let stems: Vec<&str> = r.figures.iter().map(|f| f.stem.as_str()).collect();
    assert_eq!(stems, ["grid", "grid_curves", "validation", "validation_curves"]);
    assert!(r.verdict.starts_with("No verdict"), "{}", r.verdict);
    assert!(r.markdown.contains(&format!("{} grid moves captured, {} usable", c.grid.len(), c.grid.len())));
}

fn shipped(name: &str) -> Session {
    crate::session::read_session(std::path::Path::new(&format!(
        "{}/sessions/{name}",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    )))
    .unwrap()
}

#[test]
fn the_summary_card_comes_first_with_position_orientation_floor_and_action() {
    let s = shipped("fig4-seed1.ron");
    let r = build(&s, "fig4-seed1.ron").unwrap();
    let md = &r.markdown;
    let card = md.find("## Summary").expect("a summary card");
    assert!(card < md.find("## Stage").unwrap(), "the card is not first");
    let card_text = &md[card..md.find("## Stage").unwrap()];
    let v = s.results.validation.as_ref().unwrap();
    let after = v.measured_after.as_ref().unwrap();
    for needle in [
        "measured after".to_string(),
        "model residual".into(),
        "noise floor".into(),
        "Action:".into(),
        format!("{:.1} um", after.rms_dp_um),
        format!("{:.1} arcsec", after.rms_dtheta_arcsec),
        r.verdict.clone(),
    ] {
        assert!(card_text.contains(&needle), "card lacks {needle}:\n{card_text}");
    }
    assert!(r.html.find("class=\"card\"").unwrap() < r.html.find("<h2>Stage</h2>").unwrap());
}

#[test]
fn figures_in_um_on_a_shared_scale_without_minus_zero_and_the_frame_stated() {
    let s = shipped("fig4-seed1.ron");
    let r = build(&s, "fig4-seed1.ron").unwrap();
    assert!(r.markdown.contains("World frame: origin at W_cso"));
    assert!(r.markdown.contains("Out-of-plane z of the"), "z spread not stated");
    let val = r.figures.iter().find(|f| f.stem == "validation").unwrap();
    assert!(val.caption.contains("calibrated stage"), "{}", val.caption);
    let grid = r.figures.iter().find(|f| f.stem == "grid").unwrap();
    // One colour scale: the legend tick labels of the two maps are the same.
    let ticks = |svg: &str| -> Vec<String> {
        svg.split(">\n").filter_map(|t| t.split_once("\n<").map(|(a, _)| a.to_string())).collect()
    };
    let (tg, tv) = (ticks(&grid.svg), ticks(&val.svg));
    let legend = |t: &[String]| -> Vec<String> {
        t.iter()
            .filter(|x| x.parse::<f64>().is_ok())
            .cloned()
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect()
    };
    let (lg, lv) = (legend(&tg), legend(&tv));
    assert_eq!(lg, lv, "grid and validation figures are not on one scale");
    for f in &r.figures {
        for t in ticks(&f.svg) {
            assert!(
                !(t.starts_with("-0") && t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.')),
                "{} has tick {t}",
                f.stem
            );
        }
        assert!(!f.svg.contains("(mm)\n<") || f.svg.contains("x (mm)"), "{}: an error in mm", f.stem);
        assert!(!ticks(&f.svg).iter().any(|t| t == "dx (mm)" || t == "dθ (deg)"), "{}: not in um/arcsec", f.stem);
    }
}
