//! The watched tracker file: on each tick, rows appended since the last look become
//! captures. The file is re-read with the core tracker reader (any dialect it knows; files
//! are small) and only complete lines count, so a row the tracker is still writing waits for
//! the next tick.

use super::state::WatchState;
use prrcal::measure::TrackerPoint;
use prrcal::measure::tracker_csv::parse_tracker_rows;

/// New complete rows since the last call, or an error naming the file, line and field.
/// A file that does not exist yet is not an error: the tracker has not started.
pub fn poll(w: &mut WatchState) -> Result<Vec<TrackerPoint>, String> {
    let len = match std::fs::metadata(&w.path) {
        Ok(m) if !m.is_file() => {
            return Err(prrcal::files::require_regular_file(&w.path, "the tracker's CSV file")
                .err()
                .map_or_else(|| format!("{}: not a regular file", w.path.display()), |e| e.to_string()));
        }
        Ok(m) => m.len(),
        Err(_) => return Ok(Vec::new()),
    };
    if len == w.offset {
        return Ok(Vec::new());
    }
    let text = prrcal::files::read_text_as(&w.path, "the tracker's CSV file").map_err(|e| e.to_string())?;
    let complete = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => return Ok(Vec::new()),
    };
    let (_, rows) = parse_tracker_rows(&w.path, complete).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for row in rows.into_iter().skip(w.lines) {
        w.lines += 1;
        match row {
            Ok(r) => out.push(r.point),
            Err(e) => {
                w.offset = complete.len() as u64;
                return Err(e.to_string());
            }
        }
    }
    w.offset = complete.len() as u64;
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
        let mut w = WatchState { path: path.clone(), offset: 0, lines: 0, columns: None };
        assert!(poll(&mut w).unwrap().is_empty(), "no file yet");
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "label,x_mm,y_mm,z_mm\nW_cso,1,2,3\nW_csx,21,2").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w).unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!((got[0].label.as_str(), got[0].z_mm), ("W_cso", 3.0));
        write!(f, ",3\nW_csy,1,22,3\n").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w).unwrap();
        assert_eq!(got.iter().map(|p| p.label.as_str()).collect::<Vec<_>>(), ["W_csx", "W_csy"]);
        assert!(poll(&mut w).unwrap().is_empty());
        writeln!(f, "P,abc,1,1").unwrap();
        f.flush().unwrap();
        let e = poll(&mut w).unwrap_err();
        assert!(e.contains("line 5") && e.contains("x_mm"), "{e}");
    }

    #[test]
    fn a_spatialanalyzer_export_is_watched_in_mm() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sa.txt");
        let mut w = WatchState { path: path.clone(), offset: 0, lines: 0, columns: None };
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "// Units: Inches\n// Collection Group Target X Y Z\nA R1 W_cso 1 0 0\nA R1 X_L_2 0,5 1").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w).unwrap();
        assert_eq!((got.len(), got[0].x_mm), (1, 25.4));
        writeln!(f, " 0").unwrap();
        f.flush().unwrap();
        let got = poll(&mut w).unwrap();
        assert_eq!((got[0].label.as_str(), got[0].x_mm), ("X_L", 12.7));
    }
}
