//! The layers import one way (ARCHITECTURE.md): no non-test source file of
//! the models and their results (`map/`, `search/`, `swarm/`, `record/`)
//! names the driving layer (`run/`), the scenario reader (`scenario/`), or
//! what the crate root re-exports of them.

use crate::common;

/// What a lower layer may not name from the crate root.
const UPWARD: &[&str] = &[
    "run",
    "scenario",
    "Scenario",
    "ScenarioError",
    "RunError",
    "RunOptions",
    "Control",
    "SweepOptions",
    "SweepRow",
    "ProgressFn",
    "check_seed",
    "check_run_memory",
    "MAX_SEED",
    "human_bytes",
    "memory_estimate",
    "sweep",
    "sweep_each",
];

/// The first path segment of every `crate::` path on `line`, braces
/// expanded (`crate::{Control, RunError}` names both).
fn crate_names(line: &str) -> Vec<&str> {
    fn ident(s: &str) -> &str {
        let end = s
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(s.len());
        &s[..end]
    }
    let mut out = Vec::new();
    for (i, _) in line.match_indices("crate::") {
        let rest = &line[i + "crate::".len()..];
        match rest.strip_prefix('{') {
            Some(group) => {
                let group = group.split('}').next().unwrap_or("");
                out.extend(group.split(',').map(|p| ident(p.trim())));
            }
            None => out.push(ident(rest)),
        }
    }
    out
}

/// The Rust files under `dir` that are not test-only (declared under
/// `#[cfg(test)]`), each with its text up to its first `#[cfg(test)]`.
fn sources(dir: &std::path::Path, out: &mut Vec<(std::path::PathBuf, String)>) {
    let mut test_only = Vec::new();
    let mut here = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            for w in lines.windows(2) {
                if w[0].trim() == "#[cfg(test)]" {
                    if let Some(m) = w[1]
                        .trim()
                        .strip_prefix("mod ")
                        .and_then(|m| m.strip_suffix(';'))
                    {
                        test_only.push(format!("{m}.rs"));
                    }
                }
            }
            let code = text.split("#[cfg(test)]").next().unwrap_or("").to_owned();
            here.push((p, code));
        }
    }
    out.extend(here.into_iter().filter(|(p, _)| {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        !test_only.contains(&name)
    }));
}

#[test]
fn the_models_and_results_never_import_the_layers_above_them() {
    let src = common::root().join("crates/coop-core/src");
    let mut files = Vec::new();
    for dir in ["map", "search", "swarm", "record"] {
        sources(&src.join(dir), &mut files);
    }
    assert!(files.len() > 40, "found {} files", files.len());
    let mut found = Vec::new();
    for (p, code) in &files {
        for (i, line) in code.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            if crate_names(line).iter().any(|n| UPWARD.contains(n)) {
                found.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "imports up a layer:\n{}",
        found.join("\n")
    );
}

#[test]
fn an_upward_import_is_seen_however_it_is_spelt() {
    assert_eq!(
        crate_names("use crate::{Control, RunError};"),
        ["Control", "RunError"]
    );
    assert_eq!(crate_names("let x = crate::run::pool(2)?;"), ["run"]);
    assert_eq!(crate_names("use crate::map::{Grid, Spans};"), ["map"]);
}
