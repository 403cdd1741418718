//! What an exported file says of itself, from the session it comes from: the bench (a
//! simulated stage names its scenario and seed), the parameter set, the measured after, the
//! verdict. The workbench's export step and `prrcal replay --export` write the same lines.

use crate::export::joints_table::JointsAbout;
use crate::export::params_file::ParamsAbout;
use crate::model::PER_CHAIN;
use crate::session::Session;
use crate::session::schema::{Bench, Results};

/// The bench in words.
pub fn bench_words(b: &Bench) -> String {
    match b {
        Bench::Simulated { scenario, seed, .. } => {
            format!("simulated stage (not a real one), scenario {scenario}, seed {seed}")
        }
        Bench::Manual => "manual entry of tracker readings".into(),
        Bench::TrackerFile { path, .. } => format!("tracker file {path}"),
        Bench::Imported { files } => format!("imported from {}", files.join(", ")),
        Bench::Galil { address, revision, emscon: Some(t), .. } => {
            format!("Galil controller at {address} ({revision}), tracker on emScon {t}")
        }
        Bench::Galil { address, revision, .. } => format!("Galil controller at {address} ({revision})"),
    }
}

/// The measured after of the chosen parameters, or why there is none, in words.
pub fn measured_after_words(r: &Results) -> String {
    match &r.validation {
        Some(v) => match &v.measured_after {
            Some(a) => format!(
                "RMS |dp| {:.2} um (max {:.2}), RMS dtheta {:.1} arcsec (max {:.1}) on {} validation moves commanded \
                 with these parameters (measured - target)",
                a.rms_dp_um, a.max_dp_um, a.rms_dtheta_arcsec, a.max_dtheta_arcsec, v.moves
            ),
            None => format!(
                "none: the {} validation moves were commanded with the {} parameters, not these (their model \
                 residual is RMS |dp| {:.2} um, dtheta {:.1} arcsec)",
                v.moves, v.commanded_with, v.model_residual.rms_dp_um, v.model_residual.rms_dtheta_arcsec
            ),
        },
        None => "none: not validated (no validation moves measured with these parameters)".into(),
    }
}

/// The grid's model residual in words, or `None` without an identification.
pub fn grid_residual_words(r: &Results) -> Option<String> {
    let id = r.identification.as_ref()?;
    let f = &id.residuals_after;
    Some(format!(
        "measured - FK(calibrated, q) on the {} grid moves: RMS |dp| {:.2} um, dtheta {:.1} arcsec, chi2/dof {:.2} \
         (how well the model explains its data; not an accuracy)",
        id.poses, f.rms_dp_um, f.rms_dtheta_arcsec, id.chi2_per_dof
    ))
}

/// What the parameter files exported from `s` (with its results) say of themselves;
/// `None` before an identification.
pub fn params_about(s: &Session, session_path: &str, date: &str) -> Option<ParamsAbout> {
    let r = &s.results;
    let id = r.identification.as_ref()?;
    let chosen = r.chosen.as_ref().unwrap_or(&id.params);
    let sigma = std::array::from_fn(|j: usize| {
        chosen.sigma[j / PER_CHAIN].values()[j % PER_CHAIN].filter(|v: &f64| v.is_finite())
    });
    let assist = if s.choices.assist_params.is_empty() {
        String::new()
    } else {
        format!(", with {} taking the assistant value", s.choices.assist_params.join(", "))
    };
    Some(ParamsAbout {
        method: format!("{}{assist}", id.method),
        date: date.to_string(),
        session: session_path.to_string(),
        bench: bench_words(&s.bench),
        measured_after: measured_after_words(r),
        verdict: super::report::verdict(s).1,
        residual: grid_residual_words(r).unwrap_or_default(),
        sigma,
        version: env!("CARGO_PKG_VERSION").to_string(),
    })
}

/// What a joint-command table computed with `parameter_set` says of itself (`session`: the
/// session it belongs to, with its file name).
pub fn joints_about(parameter_set: &str, session: Option<(&Session, &str)>, date: &str) -> JointsAbout {
    JointsAbout {
        parameter_set: parameter_set.to_string(),
        session: session.map(|(_, p)| p.to_string()),
        bench: session.map(|(s, _)| bench_words(&s.bench)),
        date: date.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::N_PARAMS;
    use std::path::Path;

    fn example(name: &str) -> Session {
        crate::session::read_session(
            &Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("sessions").join(name),
        )
        .unwrap()
    }

    #[test]
    fn a_validated_simulated_session_says_its_bench_measured_after_and_verdict() {
        let s = example("fig4-seed1.ron");
        let a = params_about(&s, "sessions/fig4-seed1.ron", "2026-12-17T18:00:00Z").unwrap();
        assert_eq!(a.bench, "simulated stage (not a real one), scenario fig4, seed 1");
        let after = s.results.validation.as_ref().unwrap().measured_after.unwrap();
        assert!(
            a.measured_after.starts_with(&format!("RMS |dp| {:.2} um", after.rms_dp_um))
                && a.measured_after.contains("52 validation moves commanded with these parameters"),
            "{}",
            a.measured_after
        );
        assert_eq!(a.verdict, crate::report::verdict(&s).1);
        assert!(a.residual.starts_with("measured - FK(calibrated, q) on the 49 grid moves"), "{}", a.residual);
        let text = a.lines("#");
        for key in ["# bench: simulated stage", "# measured after: RMS |dp|", "# verdict: ", "# grid model residual: "]
        {
            assert!(text.contains(key), "{key} missing:\n{text}");
        }
        assert_eq!(a.sigma.iter().filter(|s| s.is_some()).count(), N_PARAMS, "{:?}", a.sigma);
    }

    #[test]
    fn a_session_not_validated_says_there_is_no_measured_after() {
        let s = example("fig5-seed2-interrupted.ron");
        let a = params_about(&s, "x.ron", "d").unwrap();
        assert!(a.measured_after.starts_with("none: not validated"), "{}", a.measured_after);
        assert!(example("paper-tables-5-7.ron").results.identification.is_none());
        assert!(params_about(&example("paper-tables-5-7.ron"), "p.ron", "d").is_none(), "nothing identified");
    }
}
