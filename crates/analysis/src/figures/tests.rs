use super::super::colormap::{legend_ticks, tick_labels};
use super::super::iso9283::Cloud;
use super::super::maps::{ErrorCurves, ErrorMap, MapQuantity};
use super::*;
use crate::model::Params;
use crate::param_errors::UniformErrors;
use crate::region::MapArea;

fn map() -> ErrorMap {
    ErrorMap::predicted(&Params::nominal(), &MapArea::paper_grid(), &UniformErrors::SmallMapped.errors().dq).unwrap()
}

#[test]
fn png_is_a_png_of_the_asked_size() {
    let m = map();
    let fig = Figure::Heatmap { field: m.field(MapQuantity::Dp), title: "t".into(), overlays: vec![] };
    let png = render_png(&fig, (400, 300)).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR width and height, big-endian.
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 400);
    assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 300);
}

#[test]
fn bitmap_text_is_rendered() {
    // The same figure with and without a long title differs in the title band: glyphs
    // were rasterized (no system fonts needed).
    let m = map();
    let f = |t: &str| Figure::Heatmap { field: m.field(MapQuantity::Dx), title: t.into(), overlays: vec![] };
    let a = render_rgb(&f(""), (400, 300)).unwrap();
    let b = render_rgb(&f("Distribution of dx over the workspace"), (400, 300)).unwrap();
    let band = 400 * 3 * 30;
    let dark = b[..band].iter().filter(|&&v| v < 128).count();
    assert!(dark > 100, "only {dark} dark bytes in the title band");
    assert!(a[..band] != b[..band]);
}

#[test]
fn svg_has_title_axes_and_legend_ticks() {
    let m = map();
    let fig = Figure::Heatmap { field: m.field(MapQuantity::Dx), title: "Fig. 8 a".into(), overlays: vec![] };
    let svg = render_svg(&fig, DEFAULT_SIZE).unwrap();
    for text in ["Fig. 8 a", "x (mm)", "y (mm)", "(mm)"] {
        assert!(svg.contains(&format!(">\n{text}\n<")), "{text} missing");
    }
    let (lo, hi) = m.range(MapQuantity::Dx).unwrap();
    for t in tick_labels(&legend_ticks(lo, hi, 6)) {
        assert!(svg.contains(&format!(">\n{t}\n<")), "tick {t} missing");
    }
}

#[test]
fn ticks_never_print_minus_zero() {
    assert_eq!(tick_text(-0.0001, 2), "0.00");
    assert_eq!(tick_text(-0.0, 0), "0");
    assert_eq!(tick_text(-0.5, 1), "-0.5");
    // A curve straddling zero: no `-0` label in the drawing.
    let obs: Vec<crate::measure::GridObservation> = (0..9)
        .map(|k| {
            let t = crate::model::Pose::from_deg(k as f64, 0.0, 60.0);
            let d = 1e-4 * (k as f64 - 4.0);
            let m = crate::model::Pose::new(t.x + d, t.y - d, t.theta + d * 1e-3);
            crate::measure::GridObservation { target: t, q: crate::model::Joints([0.0; 3]), measured: m }
        })
        .collect();
    let c = ErrorCurves::from_observations(&obs).unwrap();
    let svg = render_svg(&Figure::CurvesUm { curves: &c, title: "t".into() }, DEFAULT_SIZE).unwrap();
    for bad in [">\n-0\n<", ">\n-0.0\n<", ">\n-0.00\n<", ">\n-0.000\n<"] {
        assert!(!svg.contains(bad), "{bad:?} in the curves");
    }
    assert!(svg.contains(">\ndx (um)\n<") && svg.contains(">\ndθ (arcsec)\n<"));
}

#[test]
fn shared_scale_covers_both_maps_and_is_used() {
    let m = map();
    let mut small = m.clone();
    small.cells.iter_mut().flatten().for_each(|e| {
        e.dx_mm *= 0.1;
        e.dy_mm *= 0.1;
        e.dtheta *= 0.1;
    });
    let s = shared_scale(&[&m, &small]).unwrap();
    let (lo, hi) = m.range(MapQuantity::Dx).unwrap();
    assert!((s[0].1 - 1e3 * lo.abs().max(hi.abs())).abs() < 1e-9);
    assert_eq!(s[2].0, 0.0);
    // The small map drawn on the shared scale has the big map's legend ticks.
    let svg = render_svg(&Figure::PanelsUm { map: &small, title: "t".into(), scale: Some(s) }, DEFAULT_SIZE).unwrap();
    for t in tick_labels(&legend_ticks(s[0].0, s[0].1, 6)) {
        assert!(svg.contains(&format!(">\n{t}\n<")), "tick {t} of the shared scale missing");
    }
}

/// The y of the SVG text element that says exactly `text`.
fn text_y(svg: &str, text: &str) -> f64 {
    let at = svg.find(&format!(">\n{text}\n<")).unwrap_or_else(|| panic!("no text {text:?}"));
    let open = svg[..at].rfind("<text").expect("a text element");
    let y = &svg[open..at][svg[open..at].find(" y=\"").expect("its y") + 4..];
    y[..y.find('"').expect("quoted")].parse().expect("a number")
}

#[test]
fn the_clouds_legend_names_every_mark_above_the_panels() {
    use crate::measure::approach::Approach::{FromAbove, FromBelow};
    // Readings far out to the panels' upper corners, where a legend inside would lie.
    let cloud = |k: usize| Cloud {
        label: format!("P{k}"),
        points_um: vec![(9.0, 9.0, FromBelow), (-9.0, 9.0, FromAbove), (8.0, -8.0, FromBelow)],
        barycentre_um: (8.0 / 3.0, 10.0 / 3.0),
    };
    let clouds: Vec<Cloud> = (1..=5).map(cloud).collect();
    let svg = render_svg(&Figure::Clouds { clouds: &clouds, title: "t".into() }, DEFAULT_SIZE).unwrap();
    let legend: Vec<f64> = CLOUD_MARKS.iter().map(|m| text_y(&svg, m)).collect();
    let top = clouds
        .iter()
        .map(|c| text_y(&svg, &format!("{}: 3 readings, AP {:.1} um", c.label, 10.0f64.hypot(8.0) / 3.0)))
        .fold(f64::INFINITY, f64::min);
    assert!(legend.iter().all(|&y| y < top), "legend rows {legend:?} not above the first panel's caption at {top}");
    // One legend for the figure, not one per panel.
    assert_eq!(svg.matches(&format!(">\n{}\n<", CLOUD_MARKS[3])).count(), 1);
}

#[test]
fn empty_field_is_an_error_not_a_blank_picture() {
    let mut m = map();
    m.cells.iter_mut().for_each(|c| *c = None);
    let fig = Figure::MapPanels { map: &m, title: "t".into() };
    assert!(matches!(render_svg(&fig, (400, 300)), Err(FigureError::Empty(_))));
}
