//! The watched tracker file: on each tick, rows appended since the last look become
//! captures. The file is followed by the bench's follower (`bench::TrackerFile`: re-read
//! when it changed, any dialect the core reader knows, only complete lines), so a row the
//! tracker is still writing waits for the next tick.

use super::state::WatchState;
use prrcal::measure::TrackerPoint;
use prrcal::measure::tracker_csv::scale::check_scale;
use prrcal::measure::tracker_csv::{TrackerReadings, is_known_label};
use prrcal::model::Params;

/// New complete rows since the last call, or an error naming the file, line and field.
/// A file that does not exist yet is not an error: the tracker has not started. The unit
/// rules are `assist`'s: a unit named in a header or comment is converted (disagreeing ones
/// refused), and numbers with no unit named whose design distances say another unit (W
/// points 0.79 apart: inches) are refused, naming the unit; refused rows are not captured,
/// and the file is not read again until it changes.
pub fn poll(w: &mut WatchState, nominal: &Params) -> Result<Vec<TrackerPoint>, String> {
    let Some((detected, rows)) = w.file.rows_if_changed().map_err(|e| e.to_string())? else {
        return Ok(Vec::new());
    };
    let readings = rows.iter().filter_map(|r| r.as_ref().ok()).filter(|r| is_known_label(&r.point.label)).cloned();
    let file = TrackerReadings {
        readings: readings.collect(),
        planar: detected.planar,
        detected,
        ..TrackerReadings::default()
    };
    let w_axis_mm = prrcal::measure::assist::AssistOptions::default().w_axis_mm;
    if let Err(e) = check_scale(&file, w.path(), w_axis_mm, nominal) {
        return Err(format!("{e}; its new rows are not captured"));
    }
    let mut out = Vec::new();
    for row in rows.into_iter().skip(w.lines) {
        w.lines += 1;
        match row {
            Ok(r) => out.push(r.point),
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn appended_rows_arrive_once_and_partial_lines_wait() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut w = WatchState::new(&path);
        assert!(poll(&mut w, &Params::nominal()).unwrap().is_empty(), "no file yet");
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "label,x_mm,y_mm,z_mm\nW_cso,1,2,3\nW_csx,21,2").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w, &Params::nominal()).unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!((got[0].label.as_str(), got[0].z_mm), ("W_cso", 3.0));
        write!(f, ",3\nW_csy,1,22,3\n").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w, &Params::nominal()).unwrap();
        assert_eq!(got.iter().map(|p| p.label.as_str()).collect::<Vec<_>>(), ["W_csx", "W_csy"]);
        assert!(poll(&mut w, &Params::nominal()).unwrap().is_empty());
        writeln!(f, "P,abc,1,1").unwrap();
        f.flush().unwrap();
        let e = poll(&mut w, &Params::nominal()).unwrap_err();
        assert!(e.contains("line 5") && e.contains("x_mm"), "{e}");
    }

    #[test]
    fn inch_numbers_with_no_unit_named_are_refused_as_assist_refuses_them() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut w = WatchState::new(&path);
        // The W points 20 mm apart, written in inches under a header that names no unit.
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "label,x,y,z\nW_cso,0,0,0\nW_csx,0.7874016,0,0\n").unwrap();
        f.flush().unwrap();
        let e = poll(&mut w, &Params::nominal()).unwrap_err();
        assert!(e.contains("look like inches") && e.contains("not captured"), "{e}");
        // Not read again (nor said again) until the file changes.
        assert!(poll(&mut w, &Params::nominal()).unwrap().is_empty());
        // Named in inches: converted, and captured.
        std::fs::write(&path, "label,x_in,y_in,z_in\nW_cso,0,0,0\nW_csx,0.7874016,0,0\n").unwrap();
        let got = poll(&mut w, &Params::nominal()).unwrap();
        assert_eq!(got.len(), 2);
        assert!((got[1].x_mm - 20.0).abs() < 1e-5, "{:?}", got[1]);
    }

    #[test]
    fn a_spatialanalyzer_export_is_watched_in_mm() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sa.txt");
        let mut w = WatchState::new(&path);
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "// Units: Inches\n// Collection Group Target X Y Z\nA R1 W_cso 1 0 0\nA R1 X_L_2 0,5 1").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w, &Params::nominal()).unwrap();
        assert_eq!((got.len(), got[0].x_mm), (1, 25.4));
        writeln!(f, " 0").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w, &Params::nominal()).unwrap();
        assert_eq!((got[0].label.as_str(), got[0].x_mm), ("X_L", 12.7));
    }
}
