//! The tracker export reader on every dialect it knows, and its refusals.

use super::*;
use crate::model::Joints;

#[test]
fn planar_file_with_extra_columns_and_unknown_label() {
    let text = "label,x_mm,y_mm,quality\nP,1.5,2,good\nQ9,0,0,x\nX_L,-181.86,-105,\nQ9,1,1,\n";
    let f = parse_tracker_csv(Path::new("t.csv"), text).unwrap();
    assert!(f.planar);
    assert_eq!(f.readings.len(), 2);
    assert_eq!(f.readings[1].line, 4);
    assert_eq!(f.set_aside.len(), 2);
    assert_eq!(f.warnings.len(), 1);
    assert!(f.warnings[0].contains("unknown label `Q9` (line 3, 5)"), "{}", f.warnings[0]);
}

#[test]
fn bad_rows_are_all_reported_with_line_and_field() {
    let text = "label,x_mm,y_mm,z_mm\nP,1,2,3\nC1,abc,2,3\nC2,1,NaN,3\nC3,1,2,inf\n";
    let e = parse_tracker_csv(Path::new("t.csv"), text).unwrap_err().to_string();
    assert!(e.contains("t.csv, line 3, field `x_mm`") && e.contains("not a number"), "{e}");
    assert!(e.contains("line 4, field `y_mm`") && e.contains("line 5, field `z_mm`"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "label,x_mm\nP,1\n").unwrap_err().to_string();
    assert!(e.contains("t.csv, line 1, field `y`: no y column"), "{e}");
}

#[test]
fn round_trip_and_joints() {
    let pts = vec![TrackerPoint { label: "W_cso".into(), x_mm: 0.1, y_mm: -1.0 / 3.0, z_mm: 2.0 }];
    let f = parse_tracker_csv(Path::new("t.csv"), &tracker_csv(&pts)).unwrap();
    assert_eq!(f.points(), pts);
    let q = vec![Joints([126.2, 126.3, 1.0 / 7.0])];
    assert_eq!(parse_joints_csv(Path::new("q.csv"), &joints_csv(&q)).unwrap(), q);
    let e = parse_joints_csv(Path::new("q.csv"), "q1_mm,q2_mm,q3_mm\n1,x,2\n").unwrap_err().to_string();
    assert!(e.contains("q.csv, line 2, field `q2_mm`"), "{e}");
    assert!(is_known_label("Z_7") && !is_known_label("Z_") && !is_known_label("B4"));
}

fn fixture(name: &str) -> (std::path::PathBuf, String) {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("tests/fixtures/tracker").join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    (p, text)
}

fn read(name: &str) -> TrackerReadings {
    let (p, text) = fixture(name);
    parse_tracker_csv(&p, &text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The readings of `name` are those of the plain reference file, label by label and in
/// order, within `tol_mm`.
fn same_as_reference(name: &str, tol_mm: f64) -> TrackerReadings {
    let want = read("reference.csv").points();
    let f = read(name);
    let got = f.points();
    assert_eq!(got.len(), want.len(), "{name}");
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.label, w.label, "{name}");
        let d = [(g.x_mm - w.x_mm).abs(), (g.y_mm - w.y_mm).abs(), (g.z_mm - w.z_mm).abs()];
        assert!(d.iter().all(|d| *d <= tol_mm), "{name}: {g:?} vs {w:?}");
    }
    f
}

#[test]
fn spatialanalyzer_ascii_export() {
    let f = same_as_reference("sa_ascii.txt", 0.0);
    let d = &f.detected;
    assert_eq!((d.delimiter, d.decimal_comma, d.comment_lines), (Delimiter::Whitespace, false, 3));
    assert_eq!(d.header, HeaderAt::Comment(3));
    assert!(d.sa_layout && !d.planar);
    assert_eq!(d.groups, ["A::Round1", "A::Round2"]);
    assert_eq!(d.units, UnitSource::Comment { unit: Unit::Mm, line: 2, text: "Units: Millimeters".into() });
    let line = d.to_string();
    assert!(line.starts_with("whitespace-separated, decimal point, 3 comment line(s); columns Collection Group Target X Y Z (named by comment line 3), SpatialAnalyzer layout"), "{line}");
    assert!(line.contains("2 group(s) (A::Round1, A::Round2)") && line.contains("millimetres (line 2"), "{line}");
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
}

#[test]
fn spatialanalyzer_csv_and_headerless() {
    let f = same_as_reference("sa_export.csv", 0.0);
    assert_eq!((f.detected.delimiter, f.detected.header.clone()), (Delimiter::Comma, HeaderAt::Line(1)));
    assert!(f.detected.sa_layout && f.detected.groups.len() == 2);
    let f = same_as_reference("sa_headerless.txt", 0.0);
    assert_eq!(f.detected.header, HeaderAt::Position);
    assert_eq!(f.detected.columns, ["Collection", "Group", "Target", "X", "Y", "Z"]);
    assert!(f.detected.to_string().contains("no header, columns by position"), "{}", f.detected);
}

#[test]
fn semicolons_with_decimal_commas_and_tabs() {
    let f = same_as_reference("semicolon_decimal_comma.csv", 0.0);
    assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Semicolon, true));
    assert!(
        f.detected.to_string().starts_with("semicolon-separated, decimal comma; columns Name X Y Z"),
        "{}",
        f.detected
    );
    let f = same_as_reference("tab_separated.txt", 0.0);
    assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Tab, false));
    // Blank-separated decimal commas, no header.
    let f = parse_tracker_csv(Path::new("w.txt"), "P 1,5 -2,25 0,5\nC1 4 5 6\n").unwrap();
    assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Whitespace, true));
    assert_eq!((f.readings[0].point.x_mm, f.readings[0].point.y_mm), (1.5, -2.25));
}

#[test]
fn qualified_names_keep_the_point_name() {
    let f = same_as_reference("sa_qualified_names.csv", 0.0);
    let d = &f.detected;
    assert_eq!(d.qualified, Some(("A::Assist1::W_cso".into(), "W_cso".into())));
    assert_eq!(d.groups, ["A::Assist1", "A::Assist2"]);
    assert_eq!(d.units, UnitSource::Header(Unit::Mm));
    assert!(d.to_string().contains("`A::Assist1::W_cso` read as W_cso"), "{d}");
}

#[test]
fn inches_are_converted_from_the_header_or_a_comment() {
    // Seven decimals of an inch: 1.3e-5 mm at most.
    let f = same_as_reference("inches_header.csv", 2e-5);
    assert_eq!(f.detected.units, UnitSource::Header(Unit::Inch));
    assert!(f.detected.to_string().contains("inches (column headers), converted to mm"), "{}", f.detected);
    let f = same_as_reference("inches_comment.txt", 2e-5);
    assert!(matches!(f.detected.units, UnitSource::Comment { unit: Unit::Inch, line: 1, .. }));
    let m = parse_tracker_csv(Path::new("m.csv"), "label,X [m],Y [m]\nP,0.0125,-0.5\n").unwrap();
    assert_eq!((m.readings[0].point.x_mm, m.readings[0].point.y_mm), (12.5, -500.0));
    assert!(m.planar);
}

#[test]
fn disagreeing_units_are_refused_naming_the_lines() {
    let e =
        parse_tracker_csv(Path::new("u.csv"), "// Units: Inches\nlabel,x_mm,y_mm\nP,1,2\n").unwrap_err().to_string();
    assert!(e.contains("u.csv, line 1") && e.contains("says inches, but the column headers say millimetres"), "{e}");
    let e = parse_tracker_csv(Path::new("u.csv"), "label,x_mm,y_in\nP,1,2\n").unwrap_err().to_string();
    assert!(e.contains("u.csv, line 1, field `y_in`") && e.contains("expected one unit"), "{e}");
    let e = parse_tracker_csv(Path::new("u.csv"), "# units: mm\n# Units: Inches\nlabel,x,y\nP,1,2\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("u.csv, line 2") && e.contains("line 1 `units: mm`"), "{e}");
}

#[test]
fn numbered_names_are_rounds_not_guide_points() {
    let f = same_as_reference("numbered_rounds.csv", 0.0);
    assert!(f.readings.iter().all(|r| !r.point.label.ends_with("_1") && !r.point.label.ends_with("_2")));
    let n = &f.detected.numbered;
    assert_eq!(n.len(), 16);
    assert_eq!(n.iter().find(|(b, _)| b == "X_L").unwrap().1, [1, 2]);
    assert!(f.detected.to_string().contains("W_cso_1..W_cso_2 as 2 round(s) of W_cso"), "{}", f.detected);
    // Numbers out of file order: the rounds follow the numbers.
    let f = parse_tracker_csv(Path::new("n.csv"), "name,x,y\nP_2,2,0\nC1_1,5,5\nP_1,1,0\nC1_2,6,6\n").unwrap();
    let p: Vec<f64> = f.readings.iter().filter(|r| r.point.label == "P").map(|r| r.point.x_mm).collect();
    assert_eq!(p, [1.0, 2.0]);
    // A guide point's own number is not a round: X_2 is guide point 2 of X.
    let f = parse_tracker_csv(Path::new("n.csv"), "name,x,y\nX_2,1,0\nX_3,2,0\n").unwrap();
    assert!(f.detected.numbered.is_empty() && f.readings[0].point.label == "X_2");
}

#[test]
fn plain_and_numbered_together_are_refused() {
    let (p, text) = fixture("numbered_mixed.csv");
    let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
    assert!(
        e.contains(
            "numbered_mixed.csv, line 2, field `label`: `W_cso` is read plain here and numbered as `W_cso_1` on line 18"
        ),
        "{e}"
    );
}

#[test]
fn errors_name_line_field_and_column() {
    let e = parse_tracker_csv(Path::new("t.txt"), "Name X Y Z\nP 1 2 3\nC1 1 zz 3\nC2 1 2\n").unwrap_err().to_string();
    assert!(e.contains("t.txt, line 3, field `Y`: column 6: `zz` is not a number; expected the y coordinate"), "{e}");
    assert!(e.contains("t.txt, line 4, field `Z`: column 7: empty; expected the z coordinate"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "Name;X;Y\nP;1,5;2.5\n").unwrap_err().to_string();
    assert!(e.contains("line 2, field `Y`: column 7: `2.5` has a decimal point"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "label,x,y\nP,1,5,2\n").unwrap_err().to_string();
    assert!(e.contains("t.csv, line 2: column 7: 4 cells where the columns are label x y (a decimal comma"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "P 1 2 3 4\n").unwrap_err().to_string();
    assert!(e.contains("t.csv, line 1: no header, and 1 name cell(s) then 4 number(s)"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "// only a comment\n").unwrap_err().to_string();
    assert!(e.contains("t.csv: no data lines"), "{e}");
    let e = parse_tracker_csv(Path::new("t.csv"), "a,b\n1,2\n").unwrap_err().to_string();
    assert!(e.contains("t.csv, line 1") && e.contains("no header"), "{e}");
}

#[test]
fn inch_numbers_under_a_plain_header_are_refused_naming_inches() {
    // The reported bug: `label,x,y,z` over inch values was taken as mm.
    let nominal = crate::model::Params::nominal();
    let (p, text) = fixture("inches_unnamed.csv");
    let f = parse_tracker_csv(&p, &text).unwrap();
    assert_eq!(f.detected.units, UnitSource::Unstated);
    let e = scale::check_scale(&f, &p, 20.0, &nominal).unwrap_err().to_string();
    assert!(e.contains("inches_unnamed.csv, field `units`: the numbers look like inches, not millimetres"), "{e}");
    assert!(e.contains("no unit is named") && e.contains("`x_in`") && e.contains("// Units: inches"), "{e}");
    // W_cso-W_csx reads 20 / 25.4 = 0.787 where the design has 20 mm.
    assert!(e.contains("W_cso-W_csx is 0.78") && e.contains("where the design has 20.000 mm"), "{e}");
    // Named: converted and then agreeing.
    for name in ["inches_header.csv", "inches_comment.txt", "reference.csv", "sa_ascii.txt"] {
        let (p, text) = fixture(name);
        let note = scale::check_scale(&parse_tracker_csv(&p, &text).unwrap(), &p, 20.0, &nominal).unwrap().unwrap();
        let unit = if name.starts_with("inches") { "inches" } else { "millimetres" };
        assert!(note.starts_with(&format!("the geometry agrees with {unit}: W_cso-W_csx 20.00")), "{name}: {note}");
    }
    // Metres with no unit named; mm under an inch header.
    let (_, mm) = fixture("reference.csv");
    let m: String = mm
        .lines()
        .skip(3)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let v = |k: usize| c[k].parse::<f64>().unwrap() / 1000.0;
            format!("{},{},{},{}\n", c[0], v(1), v(2), v(3))
        })
        .collect();
    let f = parse_tracker_csv(Path::new("m.csv"), &format!("label,x,y,z\n{m}")).unwrap();
    let e = scale::check_scale(&f, Path::new("m.csv"), 20.0, &nominal).unwrap_err().to_string();
    assert!(e.contains("look like metres"), "{e}");
    let f = parse_tracker_csv(Path::new("i.csv"), &mm.replace("x_mm,y_mm,z_mm", "x_in,y_in,z_in")).unwrap();
    let e = scale::check_scale(&f, Path::new("i.csv"), 20.0, &nominal).unwrap_err().to_string();
    assert!(
        e.contains("look like millimetres, not inches") && e.contains("the file says inches (column headers)"),
        "{e}"
    );
    // Nothing to compare: no verdict.
    let f = parse_tracker_csv(Path::new("g.csv"), "label,x,y\nX_L,1,2\nX_R,3,4\n").unwrap();
    assert_eq!(scale::check_scale(&f, Path::new("g.csv"), 20.0, &nominal).unwrap(), None);
}

#[test]
fn spatialanalyzer_unique_names_are_rounds_of_their_label() {
    // SpatialAnalyzer's user manual, ASCII import, "Ensure unique names": "If there is a
    // naming conflict, the offending point will have an asterisk appended." A second round
    // imported into the same group is W_cso*, X_L*, ...: readings of W_cso, X_L.
    let f = same_as_reference("sa_unique_names.txt", 0.0);
    assert_eq!(f.detected.starred.len(), 16);
    assert!(f.set_aside.is_empty() && f.warnings.is_empty(), "{:?}", f.warnings);
    assert!(
        f.detected.to_string().contains("SpatialAnalyzer unique names read as rounds of their label: W_cso* (1)"),
        "{}",
        f.detected
    );
    // Three readings: W_cso, W_cso*, W_cso** are rounds 1, 2, 3 in the order of their stars.
    let f = parse_tracker_csv(Path::new("s.txt"), "Name X Y Z\nP** 3 0 0\nP 1 0 0\nP* 2 0 0\nC1 5 5 0\n").unwrap();
    let xs: Vec<f64> = f.readings.iter().filter(|r| r.point.label == "P").map(|r| r.point.x_mm).collect();
    assert_eq!(xs, [1.0, 2.0, 3.0]);
}

#[test]
fn a_guide_point_is_l_r_or_a_number_and_any_other_name_is_named_and_never_used() {
    // X_L_old (0.2 mm off) and X_Lb are no guide points: set aside, named in the detection
    // line; the derivation reads exactly the reference readings.
    let f = same_as_reference("sa_unique_stray.txt", 0.0);
    let unknown: Vec<&str> = f.set_aside.iter().map(|r| r.point.label.as_str()).collect();
    assert_eq!(unknown, ["X_L_old", "X_Lb"]);
    let line = f.detected.to_string();
    assert!(line.contains("NOT USED, names prrcal does not know: `X_L_old` (line 37), `X_Lb` (line 38)"), "{line}");
    for (label, known) in [
        ("X_L", true),
        ("X_R", true),
        ("X_17", true),
        ("Z_3", true),
        ("X_L_old", false),
        ("X_Lb", false),
        ("Y_", false),
        ("Y_2a", false),
        ("X_L*", false),
    ] {
        assert_eq!(is_known_label(label), known, "{label}");
    }
    // Through the derivation: the stray reading moves nothing.
    let a = crate::measure::assist::assist(
        &crate::measure::assist::AssistInput::from_file(&f, vec![]),
        &Default::default(),
    )
    .unwrap();
    let r = crate::measure::assist::assist(
        &crate::measure::assist::AssistInput::from_file(&read("reference.csv"), vec![]),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(a.assist.params, r.assist.params);
}

#[test]
fn labels_in_another_case_are_read_as_model_md_writes_them() {
    let f = same_as_reference("case_labels.csv", 0.0);
    assert!(f.set_aside.is_empty());
    let line = f.detected.to_string();
    assert!(line.contains("labels in another case: `W_CSO` as W_cso"), "{line}");
    assert_eq!(recased_label("x_l"), Some("X_L".into()));
    assert_eq!(recased_label("z_12"), Some("Z_12".into()));
    assert_eq!(recased_label("W_cso"), None);
    assert_eq!(recased_label("Q9"), None);
    assert_eq!(normalized_label("x_l_2*"), ("X_L_2".into(), 1));
}

#[test]
fn leica_powerinspect_units_lines_and_blank_names_are_read() {
    // Leica's job export (LS10 manual: `PtID East North Height Code`).
    let f = same_as_reference("leica_ptid.txt", 0.0);
    assert_eq!(f.detected.header, HeaderAt::Line(1));
    assert!(
        f.detected.to_string().contains("columns PtID East North Height (header line 1)")
            && f.detected.ignored == ["Code"],
        "{}",
        f.detected
    );
    // PowerInspect's point export: name, X Y Z, I J K, offset, tolerances, SP.
    let f = same_as_reference("powerinspect.txt", 0.0);
    assert!(
        f.detected.to_string().contains("ignored after the coordinates: PowerInspect's normal I J K"),
        "{}",
        f.detected
    );
    // `Units: Inches` without `//`: a unit line, converted.
    let f = same_as_reference("units_line_inches.txt", 2e-5);
    assert!(
        matches!(f.detected.units, UnitSource::Comment { unit: Unit::Inch, line: 1, .. }),
        "{:?}",
        f.detected.units
    );
    // `, ` separators with names holding blanks: comma-separated; the unknown names named.
    let f = same_as_reference("comma_blank_names.csv", 0.0);
    assert_eq!(f.detected.delimiter, Delimiter::Comma);
    assert_eq!(f.set_aside.iter().map(|r| r.point.label.as_str()).collect::<Vec<_>>(), ["Point 1", "Nest 4"]);
    // A group name with a blank in a blank-separated SpatialAnalyzer export.
    let f = same_as_reference("sa_group_blanks.txt", 0.0);
    assert_eq!(f.detected.groups, ["A::Round 1", "A::Round 2"]);
    // A line that fits no layout says what it looks like.
    let e = parse_tracker_csv(Path::new("t.txt"), "W_cso 1 2 3 4 5 SP 6\n").unwrap_err().to_string();
    assert!(e.contains("1 name cell(s) then 5 number(s), then 2 more cell(s)"), "{e}");
}

#[test]
fn a_label_twice_in_one_group_is_refused_and_a_missing_round_named() {
    let (p, text) = fixture("twice_in_a_group.txt");
    let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
    assert!(e.contains("line 13, field `label`: `B1` is read twice in group `A::Round1` (lines 12 and 13)"), "{e}");
    let f = read("missing_reading.txt");
    assert!(f.warnings.iter().any(|w| w.contains("`B2` has no reading in group `A::Round2`")), "{:?}", f.warnings);
    let r = crate::measure::assist::assist(
        &crate::measure::assist::AssistInput::from_file(&f, vec![]),
        &Default::default(),
    )
    .unwrap();
    assert!(r.notes.iter().any(|n| n.contains("B2 has no reading in round 2 (group `A::Round2`)")), "{:?}", r.notes);
    // Without groups: the label, its count and its lines.
    let f = parse_tracker_csv(Path::new("t.csv"), "label,x,y\nP,0,0\nC1,1,1\nP,0,0.001\n").unwrap();
    let r = crate::measure::assist::assist(
        &crate::measure::assist::AssistInput::from_file(&f, vec![]),
        &Default::default(),
    )
    .unwrap();
    assert!(
        r.notes
            .iter()
            .any(|n| n
                .contains("C1 is read 1 time(s) (line 3) where other labels are read 2 times: round 2 of C1 missing")),
        "{:?}",
        r.notes
    );
}

#[test]
fn a_3d_export_without_w_points_is_refused() {
    let f = read("no_w_points_3d.csv");
    let e = crate::measure::assist::assist(
        &crate::measure::assist::AssistInput::from_file(&f, vec![]),
        &Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("not in the world frame") && e.contains("no W points"), "{e}");
    // A planar export (the paper's Table 5) is in the world frame already: read.
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("fixtures/paper/table5.csv");
    let t5 = read_tracker_csv(&p).unwrap();
    assert!(
        crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&t5, vec![]),
            &Default::default()
        )
        .is_ok()
    );
}

#[test]
fn a_fault_in_every_row_is_said_once_with_its_count() {
    let (p, text) = fixture("thousands_separators.csv");
    let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("line 3, field `x_mm`: column 7: `20,000.0` is not a number"), "{e}");
    assert!(e.contains("[the same fault in 22 rows: lines 3, 6, 7, 8, 11, 12, ... 33]"), "{e}");
}
