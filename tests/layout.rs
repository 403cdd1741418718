//! The layout stays free of import circles (a core a reader can follow): no two source files of the
//! workspace reach each other through `use` or paths, a parent module file included (test modules
//! left out); each crate depends only on the layers its rule allows; and the rooms stay small
//! (no source file over 600 lines, no function of the product over 80 but those named with why).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace's library crates: folder, the name other crates use, and where its modules sit
/// in the one namespace the binary sees (`prrcal::model`, `prrcal::bench`, ...).
const CRATES: [(&str, &str, &[&str]); 6] = [
    ("crates/core", "prrcal_core", &["lib"]),
    ("crates/bench", "prrcal_bench", &["lib", "bench"]),
    ("crates/sim", "prrcal_sim", &["lib", "sim"]),
    ("crates/session", "prrcal_session", &["lib", "session"]),
    ("crates/analysis", "prrcal_analysis", &["lib", "analysis"]),
    ("crates/galil-emu", "prrcal_galil_emu", &["lib", "galil_emu"]),
];

/// Module path (first "lib" or "bin", then as the binary names it) of every source file of
/// `src` outside test folders, with the crate root its `crate::` paths start from.
fn modules_of(src: &Path, root: &[&str], out: &mut BTreeMap<Vec<String>, (PathBuf, Vec<String>)>) {
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.file_name().unwrap() != "tests" {
                    stack.push(p);
                }
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let rel = p.strip_prefix(src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            if parts.last().is_some_and(|l| l == "mod") || parts == ["lib"] || parts == ["main"] {
                parts.pop();
            }
            let bin = root == ["lib"]
                && src.ends_with("src")
                && !src.starts_with(workspace().join("crates"))
                && (rel == Path::new("main") || ["cli", "tui", "perf"].contains(&parts.first().map_or("", |s| s)));
            let base: Vec<String> = if bin { vec!["bin".into()] } else { root.iter().map(|s| s.to_string()).collect() };
            let krate = base.clone();
            let mut module = base;
            module.extend(parts);
            out.insert(module, (p, krate));
        }
    }
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn modules() -> BTreeMap<Vec<String>, (PathBuf, Vec<String>)> {
    let mut out = BTreeMap::new();
    for (dir, _, root) in CRATES {
        modules_of(&workspace().join(dir).join("src"), root, &mut out);
    }
    modules_of(&workspace().join("src"), &["lib"], &mut out);
    out
}

/// The source without its test module and comments.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => &text[..],
    };
    text.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Every path that starts with `crate`, `super`, `self` or `prrcal` (a `{..}` group is
/// expanded one level), as segments.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let at_word = i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':');
        let head = ["crate::", "super::", "self::", "prrcal::"].iter().find(|h| code_at(&chars, i, h));
        let Some(head) = head.filter(|_| at_word) else {
            i += 1;
            continue;
        };
        let mut segs = vec![head.trim_end_matches(':').to_string()];
        i += head.len();
        loop {
            let start = i;
            while i < chars.len() && is_ident(chars[i]) {
                i += 1;
            }
            if i > start {
                segs.push(chars[start..i].iter().collect());
            }
            // `super::{a, b}` (the head ate the `::`) or `super::x::{a, b}`.
            let group_at = if i == start && chars.get(i) == Some(&'{') {
                Some(i + 1)
            } else if code_at(&chars, i, "::{") {
                Some(i + 3)
            } else {
                None
            };
            if let Some(open) = group_at {
                let end = (open..chars.len()).find(|&k| chars[k] == '}').unwrap_or(chars.len());
                let group: String = chars[open..end].iter().collect();
                for item in group.split(',') {
                    let first = item.trim().split("::").next().unwrap_or("").trim().to_string();
                    if !first.is_empty() && first != "self" {
                        out.push([segs.clone(), vec![first]].concat());
                    }
                }
                i = end;
                break;
            }
            if code_at(&chars, i, "::") {
                i += 2;
                continue;
            }
            out.push(segs);
            break;
        }
    }
    out
}

fn code_at(chars: &[char], i: usize, s: &str) -> bool {
    s.chars().enumerate().all(|(k, c)| chars.get(i + k) == Some(&c))
}

/// The file a path reaches: the longest prefix that is a module, from the crate's root, or, for
/// the names a crate takes from the layers below (`crate::model` in the bench crate), from the
/// one namespace.
fn reached<'a>(
    mods: &'a BTreeMap<Vec<String>, (PathBuf, Vec<String>)>,
    module: &[String],
    krate: &[String],
    p: &[String],
) -> Option<&'a Vec<String>> {
    let lib = vec!["lib".to_string()];
    let mut bases: Vec<Vec<String>> = match p[0].as_str() {
        "crate" => vec![krate.to_vec(), lib],
        "prrcal" => vec![lib],
        "self" => vec![module.to_vec()],
        "super" => vec![module[..module.len() - 1].to_vec()],
        name => CRATES.iter().filter(|c| c.1 == name).map(|c| c.2.iter().map(|s| s.to_string()).collect()).collect(),
    };
    let mut rest = &p[1..];
    while rest.first().is_some_and(|s| s == "super") {
        bases.iter_mut().for_each(|b| {
            b.pop();
        });
        rest = &rest[1..];
    }
    // `prrcal::check` is the analysis crate's.
    if rest.first().is_some_and(|s| s == "check") && bases[0] == ["lib"] {
        bases.insert(0, vec!["lib".into(), "analysis".into()]);
    }
    // The candidate that reaches deepest past its base wins; a tie keeps the crate's own.
    let mut best: Option<(usize, &Vec<String>)> = None;
    for base in bases {
        let mut full = base.clone();
        full.extend(rest.iter().cloned());
        if let Some(k) = (base.len()..=full.len()).rev().find_map(|n| mods.get_key_value(&full[..n]).map(|(k, _)| k)) {
            let depth = k.len() - base.len();
            if best.is_none_or(|(d, _)| depth > d) {
                best = Some((depth, k));
            }
        }
    }
    best.map(|(_, k)| k)
}

#[test]
fn no_two_source_files_import_each_other() {
    let mods = modules();
    let mut edges: BTreeMap<&Vec<String>, BTreeSet<&Vec<String>>> = BTreeMap::new();
    for (module, (file, krate)) in &mods {
        let code = code(file);
        for p in paths(&code) {
            if let Some(target) = reached(&mods, module, krate, &p)
                && target != module
            {
                edges.entry(module).or_default().insert(target);
            }
        }
        // Relative paths into a child module (`exact::run` in identify/mod.rs).
        for (child, _) in
            mods.range(module.clone()..).filter(|(k, _)| k.len() == module.len() + 1 && k.starts_with(module))
        {
            let name = format!("{}::", child.last().unwrap());
            let chars: Vec<char> = code.chars().collect();
            let found = (0..chars.len())
                .any(|i| code_at(&chars, i, &name) && (i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':')));
            if found {
                edges.entry(module).or_default().insert(child);
            }
        }
    }
    // A circle: a file that reaches itself.
    let mut circles = Vec::new();
    for start in mods.keys() {
        let mut seen = BTreeSet::new();
        let mut todo: Vec<&Vec<String>> = edges.get(start).map(|e| e.iter().copied().collect()).unwrap_or_default();
        while let Some(m) = todo.pop() {
            if m == start {
                let name = |k: &Vec<String>| mods[k].0.strip_prefix(workspace()).unwrap().display().to_string();
                let reaches: Vec<String> = edges[start].iter().map(|k| name(k)).collect();
                circles.push(format!("{} (imports {})", name(start), reaches.join(", ")));
                break;
            }
            if seen.insert(m) {
                todo.extend(edges.get(m).into_iter().flatten().copied());
            }
        }
    }
    assert!(circles.is_empty(), "files on an import circle:\n{}", circles.join("\n"));
    // The check sees the imports: identify/exact.rs reaches identify/lm.rs, the bench crate's
    // moves the core's Galil export through the name it takes from below.
    let m = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<String>>();
    let reaches = |a: &[&str], b: &[&str]| edges.get(&m(a)).is_some_and(|e| e.contains(&m(b)));
    assert!(reaches(&["lib", "identify", "exact"], &["lib", "identify", "lm"]), "the import graph misses exact -> lm");
    let (moves, galil) = (["lib", "bench", "host_moves"], ["lib", "export", "galil"]);
    assert!(reaches(&moves, &galil), "the import graph misses bench/host_moves -> export/galil");
}

/// The rule of the layers (README "Layout"): which prrcal crates each may depend on. Cargo
/// refuses an import of a crate not declared; this refuses a declaration against the rule.
const MAY_DEPEND_ON: [(&str, &[&str]); 7] = [
    ("crates/core", &[]),
    ("crates/bench", &["prrcal-core"]),
    ("crates/sim", &["prrcal-core", "prrcal-bench"]),
    ("crates/session", &["prrcal-core", "prrcal-bench"]),
    ("crates/analysis", &["prrcal-core", "prrcal-bench", "prrcal-sim", "prrcal-session"]),
    ("crates/galil-emu", &["prrcal-core", "prrcal-bench", "prrcal-sim"]),
    (".", &["prrcal-core", "prrcal-bench", "prrcal-sim", "prrcal-session", "prrcal-analysis", "prrcal-galil-emu"]),
];

/// The prrcal crates a manifest's `[dependencies]` (not its dev-dependencies) name.
fn prrcal_dependencies(manifest: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut section = "";
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line;
        } else if section == "[dependencies]" && line.starts_with("prrcal-") {
            out.push(line.split(['.', ' ', '=']).next().unwrap().to_string());
        }
    }
    out
}

#[test]
fn each_crate_depends_only_on_the_layers_below_it() {
    let mut broken = Vec::new();
    for (dir, allowed) in MAY_DEPEND_ON {
        let manifest = std::fs::read_to_string(workspace().join(dir).join("Cargo.toml")).unwrap();
        for dep in prrcal_dependencies(&manifest) {
            if !allowed.contains(&dep.as_str()) {
                broken.push(format!("{dir}/Cargo.toml depends on {dep}; its rule allows {allowed:?}"));
            }
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
    // The reader sees declarations: the analysis crate's four, the session crate's two.
    let deps =
        |dir: &str| prrcal_dependencies(&std::fs::read_to_string(workspace().join(dir).join("Cargo.toml")).unwrap());
    assert_eq!(deps("crates/analysis").len(), 4);
    assert_eq!(deps("crates/session"), ["prrcal-core", "prrcal-bench"]);
    assert_eq!(
        prrcal_dependencies("[dependencies]\nprrcal-sim.workspace = true\n[dev-dependencies]\nprrcal-session = 1\n"),
        ["prrcal-sim"]
    );
}

/// Functions a reader reads as a table or a script, not holds: named, with why they may be long.
const LONG_ON_PURPOSE: [(&str, &str); 1] = [(
    "crates/analysis/src/montecarlo/mod.rs::fmt",
    "the accuracy study's table, written line by line: its header, a row per method, its notes",
)];

/// The most lines a function of the product may have (a reader holds it whole).
const MAX_FUNCTION_LINES: usize = 80;

/// The most lines a source file may have (one concept a file).
const MAX_FILE_LINES: usize = 600;

/// Every function of `code` that runs over `max` lines: (name, first line, lines). A function
/// starts at a `fn` line and ends at the `}` at its indentation.
fn long_functions(code: &str, max: usize) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        let t = l.trim_start();
        let indent = &l[..l.len() - t.len()];
        let after_vis = t.strip_prefix("pub(crate) ").or(t.strip_prefix("pub(super) ")).or(t.strip_prefix("pub "));
        let after_vis = after_vis.unwrap_or(t);
        let after_const = after_vis.strip_prefix("const ").unwrap_or(after_vis);
        let Some(rest) = after_const.strip_prefix("fn ") else {
            i += 1;
            continue;
        };
        if t.ends_with(';') || t.ends_with('}') {
            i += 1;
            continue;
        }
        let name: String = rest.chars().take_while(|c| is_ident(*c)).collect();
        let close = format!("{indent}}}");
        let end = (i..lines.len()).find(|&j| lines[j] == close).unwrap_or(lines.len() - 1);
        if end - i + 1 > max {
            out.push((name, i + 1, end - i + 1));
        }
        i = end + 1;
    }
    out
}

#[test]
fn the_rooms_are_small_every_file_and_function() {
    let mut long_files = Vec::new();
    let mut long_fns = Vec::new();
    let mut allowed_seen = BTreeSet::new();
    for (path, _) in modules().into_values() {
        let rel = path.strip_prefix(workspace()).unwrap().display().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            long_files.push(format!("{rel}: {n} lines"));
        }
        // A test module's functions are scripts of a test, not rooms of the product.
        if path.file_name().is_some_and(|f| f == "tests.rs") {
            continue;
        }
        for (name, line, n) in long_functions(&code(&path), MAX_FUNCTION_LINES) {
            let key = format!("{rel}::{name}");
            if LONG_ON_PURPOSE.iter().any(|(k, _)| *k == key) {
                allowed_seen.insert(key);
                continue;
            }
            long_fns.push(format!("{rel}:{line} fn {name}: {n} lines"));
        }
    }
    assert!(long_files.is_empty(), "files over {MAX_FILE_LINES} lines:\n{}", long_files.join("\n"));
    assert!(
        long_fns.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines (split them into named pieces, or name them in LONG_ON_PURPOSE \
         with why):\n{}",
        long_fns.join("\n")
    );
    // A name kept after its function was split or renamed would let the next one through.
    let stale: Vec<&str> = LONG_ON_PURPOSE.iter().map(|(k, _)| *k).filter(|k| !allowed_seen.contains(*k)).collect();
    assert!(stale.is_empty(), "LONG_ON_PURPOSE names functions that are short now or gone: {stale:?}");
}

#[test]
fn long_functions_are_found_by_their_closing_brace() {
    let body = |n: usize| (0..n).map(|k| format!("    let x{k} = {k};\n")).collect::<String>();
    let code = format!(
        "fn short() {{\n{}}}\n\npub(crate) fn long(a: u8) -> u8 {{\n{}    a\n}}\nimpl X {{\n    pub fn inner() {{\n{}    }}\n}}\nfn one() {{ }}\n",
        body(3),
        body(80),
        body(81)
    );
    let found = long_functions(&code, 80);
    let names: Vec<(&str, usize)> = found.iter().map(|(n, _, len)| (n.as_str(), *len)).collect();
    assert_eq!(names, [("long", 83), ("inner", 83)]);
}
