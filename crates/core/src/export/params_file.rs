//! Parameter files: the stage description and the controller's parameter set.
//!
//! - RON (`.ron`): a [`StageFile`], either by design dimensions (the nominal stage) or by
//!   21 explicit values per chain (an identification's result). Degrees and millimetres.
//! - CSV (`.csv`): `chain,parameter,value,unit`, one row per parameter (21 rows), values
//!   written at full round-trip precision.

use crate::files::{CsvTable, FileError, exact, read_text};
use crate::model::params::{Chain, Design, N_CHAINS, ParamKind, Params, SliderMode};
use crate::model::pose::THETA0_DEG;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One chain's parameters as a person reads them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChainFile {
    pub alpha_deg: f64,
    pub d0_mm: f64,
    pub beta_deg: f64,
    pub l3_mm: f64,
    pub xa_mm: f64,
    pub ya_mm: f64,
    pub l2_mm: f64,
    #[serde(default)]
    pub mode: SliderMode,
}

impl From<&Chain> for ChainFile {
    fn from(c: &Chain) -> ChainFile {
        ChainFile {
            alpha_deg: c.alpha.to_degrees(),
            d0_mm: c.d0,
            beta_deg: c.beta.to_degrees(),
            l3_mm: c.l3,
            xa_mm: c.xa,
            ya_mm: c.ya,
            l2_mm: c.l2,
            mode: c.mode,
        }
    }
}

impl From<&ChainFile> for Chain {
    fn from(c: &ChainFile) -> Chain {
        Chain {
            alpha: c.alpha_deg.to_radians(),
            d0: c.d0_mm,
            beta: c.beta_deg.to_radians(),
            l3: c.l3_mm,
            xa: c.xa_mm,
            ya: c.ya_mm,
            l2: c.l2_mm,
            mode: c.mode,
        }
    }
}

/// A symmetric stage by its design dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignFile {
    pub l1_mm: f64,
    pub l2_mm: f64,
    pub l3_mm: f64,
    pub alpha_deg: [f64; 3],
    pub beta_deg: [f64; 3],
    #[serde(default)]
    pub modes: [SliderMode; 3],
}

impl DesignFile {
    /// Params: A_i on the L1 circle at 210 + 120 (i-1) deg, alpha and beta as given.
    pub fn params(&self) -> Params {
        let mut p = Params::from_design(Design { l1_mm: self.l1_mm, l2_mm: self.l2_mm, l3_mm: self.l3_mm });
        for i in 0..N_CHAINS {
            p.chains[i].alpha = self.alpha_deg[i].to_radians();
            p.chains[i].beta = self.beta_deg[i].to_radians();
            p.chains[i].mode = self.modes[i];
        }
        p
    }
}

/// A stage or parameter file (RON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageFile {
    #[serde(default)]
    pub name: String,
    /// Operating orientation.
    #[serde(default = "default_theta0")]
    pub theta0_deg: f64,
    /// Design dimensions (used when `chains` is absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignFile>,
    /// Explicit parameters, one entry per chain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chains: Option<Vec<ChainFile>>,
}

fn default_theta0() -> f64 {
    THETA0_DEG
}

impl StageFile {
    /// The paper's stage by design (what `fixtures/nominal.ron` holds).
    pub fn paper() -> StageFile {
        StageFile {
            name: "paper 3PRR stage (L1 210, L2 95, L3 28 mm)".into(),
            theta0_deg: THETA0_DEG,
            design: Some(DesignFile {
                l1_mm: 210.0,
                l2_mm: 95.0,
                l3_mm: 28.0,
                alpha_deg: [0.0, 120.0, 240.0],
                beta_deg: [30.0, 150.0, 270.0],
                modes: [SliderMode::Trailing; 3],
            }),
            chains: None,
        }
    }

    /// A file holding explicit parameters.
    pub fn from_params(name: &str, p: &Params) -> StageFile {
        StageFile {
            name: name.into(),
            theta0_deg: THETA0_DEG,
            design: None,
            chains: Some(p.chains.iter().map(ChainFile::from).collect()),
        }
    }

    /// The parameters this file describes.
    pub fn params(&self, path: &Path) -> Result<Params, FileError> {
        let p = match (&self.chains, &self.design) {
            (Some(ch), _) => {
                if ch.len() != N_CHAINS {
                    return Err(FileError::bad(
                        path,
                        None,
                        Some("chains"),
                        format!("{} chains given; expected 3", ch.len()),
                    ));
                }
                Params { chains: std::array::from_fn(|i| Chain::from(&ch[i])) }
            }
            (None, Some(d)) => d.params(),
            (None, None) => {
                return Err(FileError::bad(
                    path,
                    None,
                    Some("chains"),
                    "neither `chains` nor `design` given; expected one",
                ));
            }
        };
        if let Some(label) = p.first_non_finite() {
            return Err(FileError::bad(path, None, Some(&label), "not a finite number"));
        }
        for (i, c) in p.chains.iter().enumerate() {
            if c.l2 <= 0.0 || c.l3 <= 0.0 {
                return Err(FileError::bad(
                    path,
                    None,
                    Some(&format!("chain {}", i + 1)),
                    "l2 and l3 must be positive lengths",
                ));
            }
        }
        Ok(p)
    }
}

fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Parse a RON stage file; errors name line and column.
pub fn parse_stage_ron(path: &Path, text: &str) -> Result<StageFile, FileError> {
    ron_options().from_str::<StageFile>(text).map_err(|e| {
        FileError::bad(path, Some(e.span.start.line), None, format!("column {}: {}", e.span.start.col, e.code))
    })
}

/// RON text of a stage file.
pub fn stage_ron(sf: &StageFile) -> String {
    let pretty = ron::ser::PrettyConfig::new().depth_limit(3).struct_names(false);
    let body = ron_options().to_string_pretty(sf, pretty).expect("a StageFile always serialises");
    format!("// prrcal stage parameters: degrees and millimetres.\n{body}\n")
}

/// CSV text of a parameter set: `chain,parameter,value,unit`, full precision.
pub fn params_csv(p: &Params) -> String {
    let mut s = String::from("chain,parameter,value,unit\n");
    for (i, ch) in p.chains.iter().enumerate() {
        for k in ParamKind::ALL {
            s += &format!("{},{},{},{}\n", i + 1, k.name(), exact(k.to_display(ch.get(k))), k.display_unit());
        }
    }
    s
}

/// Parse a `chain,parameter,value,unit` CSV. Modes come from `base` (the CSV has none);
/// every one of the 21 parameters must appear exactly once.
pub fn parse_params_csv(path: &Path, text: &str, base: &Params) -> Result<Params, FileError> {
    let t = CsvTable::parse(path, text, &["chain", "parameter", "value", "unit"])?;
    let mut p = *base;
    let mut seen: [[Option<usize>; 7]; 3] = [[None; 7]; 3];
    let mut errors = Vec::new();
    for row in t.rows() {
        let res = (|| {
            let chain_txt = row.required_text("chain")?;
            let chain: usize = match chain_txt.parse() {
                Ok(c @ 1..=3) => c,
                _ => return Err(row.error(Some("chain"), format!("`{chain_txt}`; expected 1, 2 or 3"))),
            };
            let name = row.required_text("parameter")?;
            let kind = ParamKind::from_name(name).ok_or_else(|| {
                row.error(Some("parameter"), format!("`{name}`; expected one of alpha,d0,beta,l3,xa,ya,l2"))
            })?;
            let value = row.number("value")?;
            let unit = row.required_text("unit")?;
            let v = match (kind.is_angle(), unit) {
                (true, "deg") => value.to_radians(),
                (true, "rad") => value,
                (false, "mm") => value,
                _ => {
                    return Err(
                        row.error(Some("unit"), format!("`{unit}` for {name}; expected {}", kind.display_unit()))
                    );
                }
            };
            if let Some(first) = seen[chain - 1][kind.offset()] {
                return Err(row
                    .error(Some("parameter"), format!("{name} of chain {chain} given twice (first on line {first})")));
            }
            seen[chain - 1][kind.offset()] = Some(row.line);
            *p.chains[chain - 1].get_mut(kind) = v;
            Ok(())
        })();
        if let Err(e) = res {
            errors.push(e);
        }
    }
    for (c, row) in seen.iter().enumerate() {
        // Lengths a stage can have: a linkage or platform radius of zero or less is none.
        for k in [ParamKind::L2, ParamKind::L3] {
            let v = p.chains[c].get(k);
            if let Some(line) = row[k.offset()]
                && v <= 0.0
            {
                errors.push(FileError::bad(
                    path,
                    Some(line),
                    Some("value"),
                    format!("{} of chain {} is {v} mm; expected a positive length", k.name(), c + 1),
                ));
            }
        }
        for k in ParamKind::ALL {
            if row[k.offset()].is_none() {
                errors.push(FileError::bad(
                    path,
                    None,
                    Some("parameter"),
                    format!("{} of chain {} is missing", k.name(), c + 1),
                ));
            }
        }
    }
    FileError::all(errors)?;
    Ok(p)
}

/// Load parameters from a `.ron` stage file or a `.csv` parameter table (modes and the
/// rest from the paper's stage when the CSV lacks them).
pub fn load_params(path: &Path) -> Result<Params, FileError> {
    use crate::file_kind::{FileKind, sniff_at};
    let text = read_text(path)?;
    // A file of another kind is named for what it is, not answered in the parser's words
    // (a session parses as a stage file with neither `chains` nor `design`).
    let (kind, line) = sniff_at(path, &text);
    if matches!(kind, FileKind::Session | FileKind::JointsTable | FileKind::Markdown | FileKind::Empty) {
        let hint = kind.instead_of_params(path).map(|h| format!("; {h}")).unwrap_or_default();
        return Err(FileError::bad(
            path,
            line,
            None,
            format!(
                "this is {}, not a parameter file; expected a stage file (.ron, like fixtures/nominal.ron) or a \
                 chain,parameter,value,unit table (.csv){hint}",
                kind.describe()
            ),
        ));
    }
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        parse_params_csv(path, &text, &Params::nominal())
    } else {
        parse_stage_ron(path, &text)?.params(path)
    }
}

/// What an exported parameter file is: written as comment lines at its top (`#` in CSV,
/// `//` in RON), which every reader skips, so a file with or without them loads alike.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsAbout {
    /// The identification method (or "nominal"), with the parameters taken from the assistant.
    pub method: String,
    /// When the file was written (ISO 8601).
    pub date: String,
    /// The session file it comes from.
    pub session: String,
    /// The bench the session measured on (a simulated stage names its scenario and seed).
    pub bench: String,
    /// The measured after of these parameters (validation moves commanded with them), or why
    /// there is none, in words with units.
    pub measured_after: String,
    /// The verdict on them (analysis::verdict's wording).
    pub verdict: String,
    /// The grid's model residual in words (named as a model residual, with its units).
    pub residual: String,
    /// Standard uncertainty per parameter in display units (deg, mm), `None`: not determined.
    pub sigma: [Option<f64>; crate::model::N_PARAMS],
    /// The prrcal version that wrote it.
    pub version: String,
}

impl ParamsAbout {
    /// The comment lines, each after `mark` (`#` or `//`).
    pub fn lines(&self, mark: &str) -> String {
        let mut s = format!("{mark} prrcal calibrated parameters (the chosen set: what the controller commands)\n");
        for (k, v) in [
            ("method", &self.method),
            ("session", &self.session),
            ("bench", &self.bench),
            ("date", &self.date),
            ("measured after", &self.measured_after),
            ("verdict", &self.verdict),
            ("grid model residual", &self.residual),
            ("prrcal version", &self.version),
        ] {
            s += &format!("{mark} {k}: {v}\n");
        }
        s += &format!("{mark} units: lengths in mm, angles in degrees\n");
        s += &format!("{mark} sigma (standard uncertainty) per parameter:\n");
        for (j, sg) in self.sigma.iter().enumerate() {
            let k = ParamKind::ALL[j % crate::model::PER_CHAIN];
            let v = sg
                .filter(|v| v.is_finite())
                .map_or("not determined".to_string(), |v| format!("{} {}", exact(v), k.display_unit()));
            s += &format!("{mark}   {} {v}\n", crate::model::param_label(j));
        }
        s
    }
}

/// The text of a parameter file in the format the extension names, with what it is at
/// its top when `about` is given.
pub fn params_text(path: &Path, name: &str, p: &Params, about: Option<&ParamsAbout>) -> String {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        about.map_or(String::new(), |a| a.lines("#")) + &params_csv(p)
    } else {
        about.map_or(String::new(), |a| a.lines("//")) + &stage_ron(&StageFile::from_params(name, p))
    }
}

/// Write parameters in the format the extension names (`.csv` or `.ron`).
pub fn save_params(path: &Path, name: &str, p: &Params) -> Result<(), FileError> {
    save_params_about(path, name, p, None)
}

/// [`save_params`], saying what the file is (method, date, session, residual, sigma, version).
pub fn save_params_about(path: &Path, name: &str, p: &Params, about: Option<&ParamsAbout>) -> Result<(), FileError> {
    let text = params_text(path, name, p, about);
    crate::files::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::inverse;
    use crate::model::params::ParamVector;
    use crate::model::pose::{Pose, home};

    fn odd_params() -> Params {
        let dq = ParamVector::from_fn(|j, _| ((j as f64) * 0.7311).sin() * 1e-3);
        Params::nominal().perturbed(&dq)
    }

    #[test]
    fn nominal_fixture_is_the_paper_stage() {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/nominal.ron"));
        let p = load_params(path).unwrap();
        assert!((p.to_vector() - Params::nominal().to_vector()).amax() < 1e-12);
        let sf = parse_stage_ron(path, &read_text(path).unwrap()).unwrap();
        assert_eq!(sf.theta0_deg, 60.0);
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let p = odd_params();
        let back = parse_params_csv(Path::new("x.csv"), &params_csv(&p), &Params::nominal()).unwrap();
        for pose in [home(), Pose::from_deg(7.0, -3.0, 61.0)] {
            let (a, b) = (inverse(&p, &pose).unwrap(), inverse(&back, &pose).unwrap());
            for k in 0..3 {
                assert!((a.0[k] - b.0[k]).abs() <= 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn ron_round_trip_is_exact() {
        let p = odd_params();
        let text = stage_ron(&StageFile::from_params("t", &p));
        let back = parse_stage_ron(Path::new("x.ron"), &text).unwrap().params(Path::new("x.ron")).unwrap();
        let (a, b) = (inverse(&p, &home()).unwrap(), inverse(&back, &home()).unwrap());
        for k in 0..3 {
            assert!((a.0[k] - b.0[k]).abs() <= 1e-12);
        }
    }

    #[test]
    fn malformed_csv_names_line_and_field() {
        let mut text = params_csv(&Params::nominal());
        text = text.replacen("1,d0,0.0,mm", "1,d0,abc,mm", 1);
        text = text.replacen("2,l3,28.0,mm", "2,l3,28.0,inch", 1);
        let e = parse_params_csv(Path::new("p.csv"), &text, &Params::nominal()).unwrap_err().to_string();
        assert!(e.contains("p.csv, line 3, field `value`"), "{e}");
        assert!(e.contains("field `unit`") && e.contains("inch"), "{e}");
    }

    #[test]
    fn missing_and_duplicate_parameters_are_errors() {
        let text = params_csv(&Params::nominal());
        let short: String = text.lines().take(21).map(|l| format!("{l}\n")).collect();
        let e = parse_params_csv(Path::new("p.csv"), &short, &Params::nominal()).unwrap_err().to_string();
        assert!(e.contains("l2 of chain 3 is missing"), "{e}");
        let dup = format!("{text}1,alpha,0.0,deg\n");
        let e = parse_params_csv(Path::new("p.csv"), &dup, &Params::nominal()).unwrap_err().to_string();
        assert!(e.contains("given twice"), "{e}");
    }

    #[test]
    fn files_saying_what_they_are_load_like_older_ones() {
        let p = odd_params();
        let mut sigma = [Some(0.0012); crate::model::N_PARAMS];
        sigma[5] = None;
        let about = ParamsAbout {
            method: "fused".into(),
            date: "2026-12-17T18:00:00Z".into(),
            session: "bench/s.ron".into(),
            bench: "simulated stage (not a real one), scenario fig3, seed 1".into(),
            measured_after: "RMS |dp| 8.31 um (max 16.13), RMS dtheta 46.1 arcsec (max 92.4) on 52 validation moves"
                .into(),
            verdict: "accept: measured after over the validation set".into(),
            residual: "grid model residual RMS |dp| 3.1 um, dtheta 30.2 arcsec on 49 poses".into(),
            sigma,
            version: "9.9.9".into(),
        };
        let dir = tempfile::tempdir().unwrap();
        for ext in ["csv", "ron"] {
            let (with, without) = (dir.path().join(format!("a.{ext}")), dir.path().join(format!("b.{ext}")));
            save_params_about(&with, "t", &p, Some(&about)).unwrap();
            save_params(&without, "t", &p).unwrap();
            let text = read_text(&with).unwrap();
            for needle in [
                "method: fused",
                "date: 2026-12-17T18:00:00Z",
                "session: bench/s.ron",
                "prrcal version: 9.9.9",
                "bench: simulated stage (not a real one), scenario fig3, seed 1",
                "measured after: RMS |dp| 8.31 um",
                "verdict: accept: measured after",
                "units: lengths in mm, angles in degrees",
            ] {
                assert!(text.contains(needle), "{ext}: {needle} missing in\n{text}");
            }
            assert!(text.contains("alpha_1 0.0012 deg") && text.contains("ya_1 not determined"), "{text}");
            assert!(text.contains("grid model residual RMS"), "{text}");
            assert!(!read_text(&without).unwrap().contains("method:"), "older form: no header");
            let (a, b) = (load_params(&with).unwrap(), load_params(&without).unwrap());
            assert_eq!(a.to_vector(), b.to_vector(), "{ext}: the header changes nothing read");
        }
    }

    #[test]
    fn malformed_ron_names_line() {
        let e = parse_stage_ron(Path::new("s.ron"), "(\n name: \"x\",\n theta0_deg: oops,\n)").unwrap_err().to_string();
        assert!(e.contains("s.ron, line 3"), "{e}");
    }
}
