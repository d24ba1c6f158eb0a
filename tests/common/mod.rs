//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("workspace root")
}

/// A shipped scenario's path.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

/// A run of `s` under `seed` (for `steps`, else the scenario's) on
/// `threads` threads: its MCAP log's bytes and its summary JSON.
pub fn log_and_summary(
    s: &coop_core::Scenario,
    seed: u64,
    steps: Option<u64>,
    threads: usize,
) -> (Vec<u8>, String) {
    let r = coop_core::run(
        s,
        &coop_core::RunOptions {
            seed: Some(seed),
            steps,
            threads,
            log: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    coop_core::record::mcap::write_log(&mut buf, &r).unwrap();
    (buf.into_inner(), r.summary().to_string())
}

/// The `coop` binary.
pub fn coop() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coop"))
}

/// Runs `coop` with `args`.
pub fn coop_run(args: &[&str]) -> Output {
    coop().args(args).output().expect("coop runs")
}

/// Runs `coop` with `args` and checks that it refuses them as bad input:
/// exit code 2, no panic, `expect_in_message` on stderr, nothing on stdout.
pub fn assert_refused(args: &[&str], expect_in_message: &str) {
    let o = coop_run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
    assert!(
        err.contains(expect_in_message),
        "`{expect_in_message}` not in: {err}"
    );
    assert!(o.stdout.is_empty(), "nothing runs for bad input");
}

/// A fresh temporary directory, removed on drop.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("coop-test-")
        .tempdir()
        .expect("temp dir")
}

/// A small but complete search scenario, valid as it is.
pub const SMALL_SEARCH: &str = r#"
kind = "search"
name = "small"
steps = 60

[region]
width = 60.0
height = 50.0

[map]
learning_rate = 0.5

[[map.polygons]]
certainty = 1.0
vertices = [[5, 5], [20, 5], [12, 20]]

[map.targets]
centers = [[40.0, 30.0]]

[vehicles]
count = 3
start = [[10.0, 30.0, 0.0], [20.0, 25.0, 90.0], [30.0, 40.0, 180.0]]
start_jitter = 3.0
heading_jitter_deg = 10.0

[comms]
period = 5
delay = 2
delay_jitter = 3
loss = 0.2
range = 40.0

[variants.cooperative]
strategy = "planner"

[variants.standard]
strategy = "zamboni"

[variants.random]
strategy = "random"
"#;

/// A shipped scenario loaded with `--set`-style overrides.
pub fn load_with(name: &str, overrides: &[(&str, &str)]) -> coop_core::Scenario {
    let text = std::fs::read_to_string(scenario(name)).expect("shipped scenario");
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    coop_core::Scenario::load(&text, &o).expect("the scenario loads")
}

/// A shipped search scenario's options, with overrides.
pub fn search_options(
    name: &str,
    overrides: &[(&str, &str)],
) -> coop_core::scenario::SearchOptions {
    match load_with(name, overrides) {
        coop_core::Scenario::Search(o) => o,
        coop_core::Scenario::Swarm(_) => panic!("{name} is a swarm scenario"),
    }
}
