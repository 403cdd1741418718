//! `prrcal replay CHECK.ron [--check]`: a check file judged again from its own captures
//! (`prrcal check` writes them; `replay` hands a check file here).

use super::error::BadInput;
use anyhow::Result;
use prrcal::check::judge;
use prrcal::check::prepare;
use prrcal::check::schema::{CheckFile, parse_check};
use prrcal::session::replay::compare_serialized;
use std::path::Path;

/// `prrcal replay CHECK.ron [--check]`: judge a check file again from its raw captures and,
/// with `--check`, compare with the stored answer (exit 1 listing each difference).
pub fn replay(path: &Path, text: &str, check: bool) -> Result<()> {
    let file: CheckFile = parse_check(path, text)?;
    let result = judge(&file).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    println!("check of {} ({}), {}: {}", file.session, file.stage_id, file.created, result.words);
    for line in &result.reasons {
        println!("  {line}");
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::read(dir.join(&file.session)) {
        Ok(b) if prepare::digest(&b) == file.session_digest => {
            println!("the checked session {} is as it was checked", file.session)
        }
        Ok(_) => println!("the checked session {} has changed since it was checked", file.session),
        Err(_) => println!("the checked session {} is not beside the check", file.session),
    }
    if check {
        let Some(stored) = &file.result else {
            anyhow::bail!("check: {} has no stored answer (the check was interrupted)", path.display());
        };
        let mut diffs = compare_serialized(stored, &result);
        // RON's generic value does not keep a unit variant's name: the answer compared itself.
        if stored.verdict != result.verdict {
            diffs.insert(
                0,
                prrcal::session::replay::Difference {
                    field: "result.verdict".into(),
                    stored: format!("{:?}", stored.verdict),
                    recomputed: format!("{:?}", result.verdict),
                    tolerance: None,
                },
            );
        }
        if !diffs.is_empty() {
            let list: Vec<String> = diffs.iter().map(|d| format!("  {d}")).collect();
            anyhow::bail!(
                "check: {} difference(s) between the stored and the recomputed answer of {}:\n{}",
                diffs.len(),
                path.display(),
                list.join("\n")
            );
        }
        println!("check: the stored answer matches the one recomputed from the {} captures", file.captures.len());
    }
    Ok(())
}
