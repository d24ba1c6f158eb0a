//! The `coop` command line: the --json summary's shape, overrides, seeds,
//! validate, inspect, sweep, no partial file after an interrupt, and quiet
//! output into a closed pipe.

use crate::common;

use std::time::Duration;

use serde_json::Value;

fn json_run(args: &[&str]) -> Value {
    let o = common::coop_run(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("--json prints one JSON object")
}

#[test]
fn json_summary_has_the_documented_shape() {
    let s = common::scenario("low_uncertainty.toml");
    let v = json_run(&[
        "run",
        s.to_str().unwrap(),
        "--json",
        "--steps",
        "40",
        "--seed",
        "5",
    ]);
    assert_eq!(v["scenario"], "low_uncertainty");
    assert_eq!(v["seed"], 5);
    assert_eq!(v["steps"], 40);
    let variants = v["variants"].as_object().unwrap();
    let names: Vec<&String> = variants.keys().collect();
    assert_eq!(
        names,
        ["cooperative", "weakly_cooperative", "non_cooperative"]
    );
    for (name, var) in variants {
        let f = &var["final"];
        let gain = f["target_gain_pct"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&gain), "{name}: {gain}");
        let series = &var["series"];
        assert_eq!(series["step"].as_array().unwrap().len(), 41);
        assert_eq!(series["step"][40], 40);
        let g = series["target_gain_pct"].as_array().unwrap();
        assert_eq!(g.len(), 41);
        assert_eq!(g[0].as_f64(), Some(0.0));
        assert_eq!(g[40].as_f64(), Some(gain), "final is the last series value");
        // Gain never falls.
        let g: Vec<f64> = g.iter().map(|x| x.as_f64().unwrap()).collect();
        assert!(g.windows(2).all(|w| w[1] >= w[0]));
    }
    // A metric that does not apply is null.
    let s = common::scenario("high_uncertainty_2.toml");
    let v = json_run(&["run", s.to_str().unwrap(), "--json", "--steps", "20"]);
    assert!(v["variants"]["cooperative"]["final"]["target_gain_pct"].is_null());
    let u0 = v["variants"]["cooperative"]["series"]["uncertainty_pct"][0]
        .as_f64()
        .unwrap();
    assert!(
        (84.0..86.0).contains(&u0),
        "about 85 % initial uncertainty (got {u0})"
    );
}

#[test]
fn overrides_and_seeds_change_results() {
    let s = common::scenario("low_uncertainty.toml");
    let p = s.to_str().unwrap();
    let base = json_run(&["run", p, "--json", "--steps", "30"]);
    let again = json_run(&["run", p, "--json", "--steps", "30"]);
    let other_seed = json_run(&["run", p, "--json", "--steps", "30", "--seed", "1"]);
    let slower = json_run(&[
        "run",
        p,
        "--json",
        "--steps",
        "30",
        "--set",
        "vehicles.speed=1.0",
    ]);
    assert_eq!(base, again);
    assert_ne!(base["variants"], other_seed["variants"]);
    assert_ne!(base["variants"], slower["variants"]);
}

#[test]
fn validate_and_the_table() {
    let s = common::scenario("high_uncertainty_5.toml");
    let o = common::coop_run(&["validate", s.to_str().unwrap()]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("ok") && out.contains("cooperative, standard, random"),
        "{out}"
    );
    let o = common::coop_run(&["run", s.to_str().unwrap(), "--steps", "10"]);
    let out = String::from_utf8_lossy(&o.stdout);
    for w in [
        "variant",
        "uncertainty_pct",
        "cooperative",
        "standard",
        "random",
    ] {
        assert!(out.contains(w), "{w} missing from table:\n{out}");
    }
}

#[test]
fn inspect_tells_what_a_log_holds_and_it_repeats_the_run() {
    let dir = common::tempdir();
    let log = dir.path().join("run.mcap");
    let s = common::scenario("low_uncertainty.toml");
    let first = json_run(&[
        "run",
        s.to_str().unwrap(),
        "--json",
        "--steps",
        "25",
        "--seed",
        "9",
        "--set",
        "vehicles.swath=6",
        "-o",
        log.to_str().unwrap(),
    ]);
    let o = common::coop_run(&["inspect", log.to_str().unwrap()]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for w in [
        "/cooperative/agents",
        "foxglove.SceneUpdate",
        "/cooperative/search_map",
        "foxglove.Grid",
        "/non_cooperative/metrics",
        "seed:     9",
        "target_gain_pct",
    ] {
        assert!(out.contains(w), "{w} missing:\n{out}");
    }
    // The resolved scenario in the log repeats the run exactly.
    let o = common::coop_run(&["inspect", log.to_str().unwrap(), "--scenario"]);
    let toml = dir.path().join("resolved.toml");
    std::fs::write(&toml, &o.stdout).unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("swath = 6"));
    let again = json_run(&[
        "run",
        toml.to_str().unwrap(),
        "--json",
        "--steps",
        "25",
        "--seed",
        "9",
    ]);
    assert_eq!(first, again);
    // It holds the run's seed and step count too: the file alone repeats it.
    let alone = json_run(&["run", toml.to_str().unwrap(), "--json"]);
    assert_eq!(first, alone);
}

#[test]
fn sweep_summarises_and_lists_rows() {
    let s = common::scenario("low_uncertainty.toml");
    let o = common::coop_run(&[
        "sweep",
        s.to_str().unwrap(),
        "--seeds",
        "0..3",
        "--steps",
        "20",
        "--csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 9, "{out}");
    assert!(lines[0].starts_with("seed,variant,"));
    // Each row equals the single run with that seed.
    let one = json_run(&[
        "run",
        s.to_str().unwrap(),
        "--json",
        "--steps",
        "20",
        "--seed",
        "2",
    ]);
    let gain = one["variants"]["weakly_cooperative"]["final"]["target_gain_pct"]
        .as_f64()
        .unwrap();
    let row = lines
        .iter()
        .find(|l| l.starts_with("2,weakly_cooperative,"))
        .unwrap();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header.iter().position(|h| *h == "target_gain_pct").unwrap();
    let v: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
    assert_eq!(v, gain);
    let o = common::coop_run(&["sweep", s.to_str().unwrap(), "--seeds", "x"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn an_interrupted_run_leaves_no_file() {
    // Ctrl-C, and the SIGTERM that `timeout`, CI runners and kill send.
    for signal in ["-INT", "-TERM"] {
        interrupt_with(signal);
    }
}

fn interrupt_with(signal: &str) {
    let dir = common::tempdir();
    let out = dir.path().join("never.mcap");
    let s = common::scenario("high_uncertainty_5.toml");
    let mut child = common::coop()
        .args([
            "run",
            s.to_str().unwrap(),
            "--steps",
            "100000000",
            // Interrupted long before the memory it would need.
            "--max-memory",
            "none",
            "-o",
            out.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    let status = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130), "{signal}");
    assert!(!out.exists(), "no file at the output path");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(
        leftovers.is_empty(),
        "no temporary file left behind: {leftovers:?}"
    );
}

#[test]
fn output_stops_quietly_when_the_reader_goes_away() {
    // `coop inspect run.mcap | head -1`: the reader closes the pipe before
    // coop writes (it is still reading the log). coop must neither panic
    // nor report an error, and a full disk must still be an error.
    let dir = common::tempdir();
    let s = common::scenario("low_uncertainty.toml");
    let log = logged_run(dir.path(), &s, "50");
    let commands: [&[&str]; 3] = [
        &["inspect", log.to_str().unwrap()],
        &["run", s.to_str().unwrap(), "--steps", "50"],
        &[
            "sweep",
            s.to_str().unwrap(),
            "--seeds",
            "0..2",
            "--steps",
            "20",
        ],
    ];
    for args in commands {
        let mut child = common::coop()
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {:?} {stderr}", o.status);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
    if std::path::Path::new("/dev/full").exists() {
        let o = common::coop()
            .args(["inspect", log.to_str().unwrap()])
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write to stdout"));
    }
}

#[cfg(unix)]
#[test]
fn output_paths_that_a_rename_would_destroy_are_refused() {
    use std::os::unix::fs::FileTypeExt;
    let dir = common::tempdir();
    let s = common::scenario("low_uncertainty.toml");
    let run = |out: &std::path::Path| {
        common::coop_run(&[
            "run",
            s.to_str().unwrap(),
            "--steps",
            "5",
            "-o",
            out.to_str().unwrap(),
        ])
    };
    // A pipe (like /dev/null, a device) would be replaced by the log.
    let fifo = dir.path().join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let o = run(&fifo);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not a regular file"), "{err}");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // A link is followed: the file it names gets the log, the link stays.
    let real = dir.path().join("real.mcap");
    std::fs::write(&real, b"old").unwrap();
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink("real.mcap", &link).unwrap();
    let o = run(&link);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read(&real).unwrap().starts_with(b"\x89MCAP"));
    // A file where a directory should be: refused before the run.
    let o = run(&real.join("x.mcap"));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a directory"));
}

#[test]
fn damaged_logs_are_input_errors_not_crashes() {
    let dir = common::tempdir();
    let log = logged_run(dir.path(), &common::scenario("swarm_async.toml"), "10");
    let good = std::fs::read(&log).unwrap();
    let bad = dir.path().join("bad.mcap");
    let inspect = |bytes: &[u8]| {
        std::fs::write(&bad, bytes).unwrap();
        common::coop_run(&["inspect", bad.to_str().unwrap()])
    };
    // The first chunk's stated uncompressed size (after the 8-byte magic, the
    // header record, the chunk's opcode and length, and two timestamps).
    let header_len = u64::from_le_bytes(good[9..17].try_into().unwrap()) as usize;
    let chunk = 8 + 9 + header_len;
    assert_eq!(good[chunk], 0x06, "a chunk follows the header");
    let mut huge = good.clone();
    huge[chunk + 9 + 16..chunk + 9 + 24].copy_from_slice(&u64::MAX.to_le_bytes());
    // Eight bytes of compressed data overwritten (this used to make the
    // reader reserve exabytes and abort), and single bits flipped all over.
    let mut smashed = good.clone();
    smashed[chunk + 200..chunk + 208].copy_from_slice(&[0xff; 8]);
    let mut cases = vec![huge, smashed];
    for at in (8..good.len()).step_by(good.len() / 40) {
        let mut b = good.clone();
        b[at] ^= 0x10;
        cases.push(b);
    }
    for (i, bytes) in cases.iter().enumerate() {
        let o = inspect(bytes);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.starts_with("error: ") && err.lines().count() == 1,
            "case {i}: {err}"
        );
    }
    assert!(inspect(&good).status.success());
}

/// `coop run SCENARIO --steps STEPS -o DIR/run.mcap`, which must succeed.
fn logged_run(
    dir: &std::path::Path,
    scenario: &std::path::Path,
    steps: &str,
) -> std::path::PathBuf {
    let log = dir.join("run.mcap");
    let o = common::coop_run(&[
        "run",
        scenario.to_str().unwrap(),
        "--steps",
        steps,
        "-o",
        log.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    log
}

#[test]
fn an_unwritable_stderr_or_a_closed_stdout_is_no_panic_and_no_silent_success() {
    // `2>/dev/full`: the error cannot be told, but the exit code says it.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = common::coop()
        .args(["validate", "/nonexistent/scenario.toml"])
        .stderr(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // `>&-`: nothing can be printed, so the command fails.
    let sc = common::scenario("low_uncertainty.toml");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("exec \"$0\" validate \"$1\" >&-")
        .arg(env!("CARGO_BIN_EXE_coop"))
        .arg(&sc)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("standard output is closed"));
    // `>/dev/null` is the user's choice and succeeds.
    let out = common::coop()
        .args(["validate", sc.to_str().unwrap()])
        .stdout(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/null")
                .unwrap(),
        )
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    // /dev/null opened read-write (Python's subprocess.DEVNULL, service
    // managers) is no closed stdout either: it was taken for one.
    let out = common::coop()
        .args(["validate", sc.to_str().unwrap()])
        .stdout(
            std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .open("/dev/null")
                .unwrap(),
        )
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    // --help and --version succeed whatever stdout is.
    for args in [&["--help"][..], &["--version"], &["run", "--help"]] {
        for redirect in [">/dev/full", ">&-"] {
            let out = std::process::Command::new("sh")
                .arg("-c")
                .arg(format!("exec \"$0\" \"$@\" {redirect}"))
                .arg(env!("CARGO_BIN_EXE_coop"))
                .args(args)
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(0), "{args:?} {redirect}: {out:?}");
        }
    }
}

#[test]
fn the_log_may_not_replace_its_own_scenario() {
    let dir = common::tempdir();
    let path = dir.path().join("s.toml");
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    std::fs::write(&path, &text).unwrap();
    // The same file under another spelling of its path.
    let other = dir.path().join(".").join("s.toml");
    let out = common::coop_run(&[
        "run",
        path.to_str().unwrap(),
        "-o",
        other.to_str().unwrap(),
        "--steps",
        "2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is the scenario file itself"));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

#[test]
fn sweep_csv_quotes_variant_names() {
    let dir = common::tempdir();
    let path = dir.path().join("q.toml");
    let text = format!(
        "{}\n[variants.\"a,b\\\"c\"]\nstrategy = \"random\"\n",
        common::SMALL_SEARCH
    );
    std::fs::write(&path, text).unwrap();
    let out = common::coop_run(&[
        "sweep",
        path.to_str().unwrap(),
        "--seeds",
        "0..2",
        "--steps",
        "3",
        "--csv",
    ]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let csv = String::from_utf8(out.stdout).unwrap();
    let header = csv.lines().next().unwrap();
    let columns = header.split(',').count();
    let quoted: Vec<&str> = csv.lines().filter(|l| l.contains("\"a,b\"\"c\"")).collect();
    assert_eq!(quoted.len(), 2, "{csv}");
    for l in quoted {
        // The name's comma is inside the quotes: one field more only in a naive split.
        assert_eq!(l.split(',').count(), columns + 1, "{l}");
        assert!(l.contains(",\"a,b\"\"c\","), "{l}");
    }
}

#[test]
fn bytes_after_a_logs_end_make_it_damaged() {
    let dir = common::tempdir();
    let log = dir.path().join("a.mcap");
    let sc = common::scenario("swarm_async.toml");
    let out = common::coop_run(&[
        "run",
        sc.to_str().unwrap(),
        "--steps",
        "3",
        "-o",
        log.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let bytes = std::fs::read(&log).unwrap();
    assert!(coop_core::record::mcap::read_log(&bytes, true).is_ok());
    for (name, tail) in [("joined", bytes.clone()), ("one byte", b"x".to_vec())] {
        let bad = dir.path().join("bad.mcap");
        std::fs::write(&bad, [bytes.clone(), tail.clone()].concat()).unwrap();
        let out = common::coop_run(&["inspect", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("{} bytes follow the end of the log", tail.len())),
            "{name}: {err}"
        );
    }
}

#[test]
fn seeds_live_in_one_domain_that_every_log_can_store() {
    let s = common::scenario("swarm_async.toml");
    let s = s.to_str().unwrap();
    let dir = common::tempdir();
    // 2^63 cannot be written back as a TOML integer: refused before it runs.
    let log = dir.path().join("x.mcap");
    let o = common::coop_run(&[
        "run",
        s,
        "--steps",
        "3",
        "--seed",
        "9223372036854775808",
        "-o",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("9223372036854775807"), "{err}");
    assert!(!log.exists());
    let o = common::coop_run(&[
        "sweep",
        s,
        "--steps",
        "3",
        "--seeds",
        "9223372036854775806..9223372036854775809",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The largest seed runs, and the log's scenario repeats the run.
    let max = "9223372036854775807";
    let o = common::coop_run(&[
        "run",
        s,
        "--steps",
        "3",
        "--seed",
        max,
        "-o",
        log.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first: Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = common::coop_run(&["inspect", log.to_str().unwrap(), "--scenario"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = dir.path().join("again.toml");
    std::fs::write(&again, &o.stdout).unwrap();
    let o = common::coop_run(&["run", again.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let second: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(second["seed"].as_u64(), Some(i64::MAX as u64));
    assert_eq!(first["variants"], second["variants"]);
}

#[test]
fn an_output_name_too_long_is_refused_before_the_run() {
    let s = common::scenario("low_uncertainty.toml");
    let dir = common::tempdir();
    let out = dir.path().join(format!("{}.mcap", "r".repeat(300)));
    common::assert_refused(
        &[
            "run",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--json",
        ],
        "longer than the file system allows",
    );
}

#[test]
fn completions_and_the_man_page_come_from_the_cli_itself() {
    for (shell, marker) in [
        ("bash", "_coop()"),
        ("zsh", "#compdef coop"),
        ("fish", "complete -c coop"),
    ] {
        let o = common::coop_run(&["completions", shell]);
        assert!(o.status.success(), "{shell}");
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.contains(marker), "{shell}: {text}");
        for sub in ["run", "validate", "sweep", "inspect", "seeds"] {
            assert!(text.contains(sub), "{shell} completes {sub}");
        }
    }
    let o = common::coop_run(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    let o = common::coop_run(&["man"]);
    assert!(o.status.success());
    let man = String::from_utf8(o.stdout).unwrap();
    assert!(man.contains(".TH coop 1"), "{man}");
    assert!(man.contains("sweep"), "{man}");
    // The pages the top page refers to, coop-run(1) and the others, exist
    // and document their options.
    for (sub, options) in [
        (
            "run",
            &["\\-\\-set", "\\-\\-seed", "\\-\\-max\\-memory"][..],
        ),
        ("sweep", &["\\-\\-seeds", "\\-\\-grid", "\\-\\-csv"]),
        ("validate", &["\\-\\-set"]),
        ("inspect", &["\\-\\-scenario"]),
    ] {
        let o = common::coop_run(&["man", sub]);
        assert!(o.status.success(), "{o:?}");
        let page = String::from_utf8(o.stdout).unwrap();
        assert!(page.contains(&format!(".TH coop-{sub} 1")), "{page}");
        for opt in options {
            assert!(page.contains(opt), "coop man {sub}: {opt} missing:\n{page}");
        }
    }
    common::assert_refused(&["man", "rn"], "no such subcommand");
    // --threads says what 0 means, once.
    let o = common::coop_run(&["run", "--help"]);
    let help = String::from_utf8(o.stdout).unwrap();
    assert!(help.contains("0, the default, is one per core"), "{help}");
    assert!(!help.contains("[default: 0]"), "{help}");
}

#[test]
fn sweep_grids_cross_every_value_with_every_seed() {
    let s = common::scenario("high_uncertainty_2.toml");
    let s = s.to_str().unwrap();
    let base = ["sweep", s, "--seeds", "0..2", "--steps", "8"];
    let grid = [
        "--grid",
        "planner.ahead_length=10,20,30",
        "--grid",
        "vehicles.swath=6,8",
    ];
    let o = common::coop_run(&[&base[..], &grid[..], &["--json"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3 * 2 * 2 * 3);
    assert_eq!(
        v["grid"]["planner.ahead_length"],
        serde_json::json!([10, 20, 30])
    );
    // Each grid point's rows are the sweep run with that point as --set.
    let one = common::coop_run(
        &[
            &base[..],
            &[
                "--set",
                "planner.ahead_length=20",
                "--set",
                "vehicles.swath=8",
                "--json",
            ],
        ]
        .concat(),
    );
    let one: Value = serde_json::from_slice(&one.stdout).unwrap();
    let point: Vec<&Value> = rows
        .iter()
        .filter(|r| r["planner.ahead_length"] == 20 && r["vehicles.swath"] == 8)
        .collect();
    let want = one["rows"].as_array().unwrap();
    assert_eq!(point.len(), want.len());
    for (a, b) in point.iter().zip(want) {
        assert_eq!(a["uncertainty_pct"], b["uncertainty_pct"]);
        assert_eq!((&a["seed"], &a["variant"]), (&b["seed"], &b["variant"]));
    }
    let o = common::coop_run(&[&base[..], &grid[..], &["--csv"]].concat());
    let csv = String::from_utf8(o.stdout).unwrap();
    assert!(
        csv.starts_with("seed,variant,planner.ahead_length,vehicles.swath,uncertainty_pct"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 1 + 36);
    // The table: one row per point and variant; constant counts as themselves.
    let o = common::coop_run(&[&base[..], &grid[..]].concat());
    let table = String::from_utf8(o.stdout).unwrap();
    assert_eq!(table.lines().count(), 2 + 18, "{table}");
    assert!(!table.contains("± 0.00 [8.000, 8.000]"), "{table}");
    let o = common::coop_run(&[&base[..], &["--grid", "planner.ahead_length="]].concat());
    assert_eq!(o.status.code(), Some(2));
    // A bad grid value or key is blamed on its --grid, not on a --set.
    for (grid, says) in [
        (
            "vehicles.swath=8,abc",
            "--grid vehicles.swath=abc: invalid type",
        ),
        (
            "vehicles.swath=8,-1",
            "--grid vehicles.swath=-1: must be > 0",
        ),
        ("vehicles.swth=8", "--grid vehicles.swth=8: unknown field"),
    ] {
        common::assert_refused(&[&base[..], &["--grid", grid]].concat(), says);
    }
}

#[test]
fn runs_that_cannot_fit_in_memory_are_refused_up_front() {
    let search = common::scenario("high_uncertainty_5.toml");
    let swarm = common::scenario("swarm_async.toml");
    for (s, key) in [
        (&search, "--steps=100000000"),
        (&swarm, "--steps=100000000"),
    ] {
        for says in ["would hold about", "more than the 4.0 GB allowed"] {
            common::assert_refused(
                &[
                    "run",
                    s.to_str().unwrap(),
                    key,
                    "--max-memory",
                    "4G",
                    "--json",
                ],
                says,
            );
        }
    }
    // A small limit refuses a logged run that fits without the log.
    let s = search.to_str().unwrap();
    let o = common::coop_run(&[
        "run",
        s,
        "--steps",
        "2000",
        "--max-memory",
        "60M",
        "-o",
        "/dev/null/x.mcap",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = common::coop_run(&["run", s, "--steps", "5", "--max-memory", "none", "--json"]);
    assert!(o.status.success());
    let o = common::coop_run(&["run", s, "--steps", "5", "--max-memory", "lots"]);
    assert_eq!(o.status.code(), Some(2));
    // What a run holds from its first step, a large map here, counts too,
    // for runs and for sweeps (whose threads each set one up), and the
    // message names the key that drives it.
    let big = ["--set", "region.width=8000", "--set", "region.height=8000"];
    for cmd in [&["run", s][..], &["sweep", s, "--seeds", "0..4"][..]] {
        common::assert_refused(
            &[cmd, &big[..], &["--steps", "1", "--max-memory", "1G"][..]].concat(),
            "most of it for `region` of 8000 x 8000 cells",
        );
    }
}

/// Every shipped scenario, by file name.
fn shipped() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(common::root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    names
}

#[test]
fn every_shipped_scenarios_short_log_repeats_its_run() {
    // robustness.toml loses vehicles at steps 500 and 1000: a 20-step run
    // of it stored a scenario that its own check refused.
    let dir = common::tempdir();
    for name in shipped() {
        let s = common::scenario(&name);
        let s = s.to_str().unwrap();
        let log = dir.path().join(format!("{name}.mcap"));
        let first = json_run(&[
            "run",
            s,
            "--json",
            "--steps",
            "20",
            "-o",
            log.to_str().unwrap(),
        ]);
        let set = json_run(&["run", s, "--json", "--set", "steps=20"]);
        assert_eq!(first, set, "{name}: --steps 20 and --set steps=20 differ");
        let o = common::coop_run(&["inspect", log.to_str().unwrap(), "--scenario"]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let toml = dir.path().join(format!("{name}.again.toml"));
        std::fs::write(&toml, &o.stdout).unwrap();
        let again = json_run(&["run", toml.to_str().unwrap(), "--json"]);
        assert_eq!(first, again, "{name}: the stored scenario runs differently");
    }
}

#[test]
fn endless_or_huge_inputs_are_refused_after_a_bounded_read() {
    // /dev/zero read whole reached 4 GB in 5 s; now each command stops at
    // the scenario cap, or at the log's magic bytes.
    for args in [
        &["run", "/dev/zero"][..],
        &["validate", "/dev/zero"],
        &["inspect", "/dev/zero"],
        &["layout", "/dev/zero"],
    ] {
        let o = common::coop_run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("larger than") || err.contains("not an MCAP log"),
            "{args:?}: {err}"
        );
    }
    // A scenario file one byte over the cap is refused whole.
    let dir = common::tempdir();
    let big = dir.path().join("big.toml");
    let mut text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    text.push_str(&"#".repeat(coop_cli::input::MAX_SCENARIO_BYTES + 1 - text.len()));
    std::fs::write(&big, &text).unwrap();
    common::assert_refused(&["validate", big.to_str().unwrap()], "larger than 1 MiB");
    text.pop();
    std::fs::write(&big, &text).unwrap();
    let o = common::coop_run(&["validate", big.to_str().unwrap()]);
    assert!(o.status.success(), "{o:?}");
}

#[test]
fn layout_reads_a_log_as_well_as_its_scenario() {
    let dir = common::tempdir();
    let s = common::scenario("low_uncertainty.toml");
    let log = logged_run(dir.path(), &s, "3");
    let from_log = common::coop_run(&["layout", log.to_str().unwrap()]);
    assert!(from_log.status.success(), "{from_log:?}");
    let from_scenario = common::coop_run(&["layout", s.to_str().unwrap()]);
    assert_eq!(from_log.stdout, from_scenario.stdout);
}

#[test]
fn validate_refuses_what_run_would_refuse_on_memory() {
    let s = common::scenario("large_team.toml");
    let s = s.to_str().unwrap();
    let huge = ["--set", "planner.ahead_length=20000"];
    let run = common::coop_run(&[&["run", s][..], &huge, &["--max-memory", "8G"]].concat());
    assert_eq!(run.status.code(), Some(2));
    let v = common::coop_run(&[&["validate", s][..], &huge, &["--max-memory", "8G"]].concat());
    assert_eq!(v.status.code(), Some(2), "{v:?}");
    assert!(
        String::from_utf8_lossy(&v.stderr).contains("in memory"),
        "{v:?}"
    );
    // Without a limit it is a valid scenario.
    let v = common::coop_run(&[&["validate", s][..], &huge, &["--max-memory", "none"]].concat());
    assert!(v.status.success(), "{v:?}");
}

#[test]
fn an_address_space_limit_is_a_memory_limit() {
    // Under `ulimit -v 4194304` this run (about 3 GB estimated) aborted on
    // a failed allocation (exit 134): now it is refused up front.
    let s = common::scenario("large_team.toml");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304 && exec \"$0\" run \"$1\" --steps 20 --set planner.ahead_length=200 --json")
        .arg(env!("CARGO_BIN_EXE_coop"))
        .arg(&s)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("in memory"),
        "{out:?}"
    );
}

#[test]
fn an_interrupted_sweep_says_what_it_wrote() {
    use std::io::{BufRead, Read};
    let s = common::scenario("high_uncertainty_2.toml");
    let mut child = common::coop()
        .args([
            "sweep",
            s.to_str().unwrap(),
            "--seeds",
            "0..100000",
            "--steps",
            "30",
            "--threads",
            "1",
            "--csv",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    // The header and a first block of rows, then Ctrl-C.
    let mut lines = 0;
    let mut line = String::new();
    while lines < 5 && stdout.read_line(&mut line).unwrap() > 0 {
        lines += 1;
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let mut rest = String::new();
    stdout.read_to_string(&mut rest).unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(child.wait().unwrap().code(), Some(130), "{err}");
    assert!(!err.contains("no output was written"), "{err}");
    let rows = rest.lines().count() + lines - 1;
    assert!(
        err.contains(&format!("interrupted after {rows} rows")),
        "{rows} rows: {err}"
    );
}

#[test]
fn the_sweep_table_leaves_out_metrics_that_cannot_apply() {
    let s = common::scenario("high_uncertainty_2.toml");
    let o = common::coop_run(&[
        "sweep",
        s.to_str().unwrap(),
        "--seeds",
        "0..2",
        "--steps",
        "10",
    ]);
    assert!(o.status.success(), "{o:?}");
    let table = String::from_utf8_lossy(&o.stdout);
    let header = table.lines().nth(1).unwrap();
    for idle in [
        "targets_detected",
        "targets_engaged",
        "fuel_left_min",
        "vehicles_lost",
    ] {
        assert!(!header.contains(idle), "{idle} in {header}");
    }
    assert!(header.contains("uncertainty_pct"), "{header}");
    // They stay in the rows, where a script reads them by name.
    let o = common::coop_run(&[
        "sweep",
        s.to_str().unwrap(),
        "--seeds",
        "0..2",
        "--steps",
        "10",
        "--csv",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout)
        .lines()
        .next()
        .unwrap()
        .contains("targets_detected"));
}

#[test]
fn an_override_that_adds_a_variant_says_so() {
    let s = common::scenario("high_uncertainty_2.toml");
    let s = s.to_str().unwrap();
    let o = common::coop_run(&[
        "validate",
        s,
        "--set",
        "variants.cooprative.strategy=\"random\"",
    ]);
    assert!(o.status.success(), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`cooprative` is a new variant"), "{err}");
    assert!(err.contains("did you mean `cooperative`?"), "{err}");
    // Changing a variant of the file's adds none, and says nothing.
    let o = common::coop_run(&[
        "validate",
        s,
        "--set",
        "variants.cooperative.strategy=\"random\"",
    ]);
    assert!(o.status.success() && o.stderr.is_empty(), "{o:?}");
}

#[test]
fn a_written_log_is_confirmed_with_its_size_and_messages() {
    let dir = common::tempdir();
    let log = dir.path().join("run.mcap");
    let s = common::scenario("low_uncertainty.toml");
    let o = common::coop_run(&[
        "run",
        s.to_str().unwrap(),
        "--steps",
        "5",
        "-o",
        log.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{o:?}");
    let bytes = std::fs::read(&log).unwrap();
    let contents = coop_core::record::mcap::read_log(&bytes, false).unwrap();
    let messages: u64 = contents.channels.iter().map(|c| c.count).sum();
    let err = String::from_utf8_lossy(&o.stderr);
    let want = format!(
        "wrote {} ({}, {messages} messages)",
        log.display(),
        coop_core::human_bytes(bytes.len() as u64)
    );
    assert_eq!(err.trim(), want);
}

#[test]
fn the_memory_estimate_counts_targets_and_what_every_variant_keeps() {
    // 100 000 targets for 5000 steps passed 9 GB in 8 s, estimated at 36 MB.
    let s = common::scenario("search_engage.toml");
    common::assert_refused(
        &[
            "run",
            s.to_str().unwrap(),
            "--steps",
            "5000",
            "--set",
            "targets.draw={ count = 100000 }",
            "--max-memory",
            "1G",
        ],
        "in memory",
    );
    // 10 003 variants of 200 steps peaked at 3.65 GB (7.2 GB with the log),
    // estimated at 1.7 GB: every variant's final map and log are held to the
    // end.
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    let mut many = text[..text.find("[variants.").unwrap()].to_owned();
    for i in 0..10_000 {
        many.push_str(&format!("[variants.v{i}]\nstrategy = \"random\"\n"));
    }
    let many = coop_core::Scenario::load(&many, &[]).unwrap();
    let plain = coop_core::memory_estimate(&many, 200, false, 2);
    let logged = coop_core::memory_estimate(&many, 200, true, 2);
    assert!(plain > 3_300_000_000, "{plain}");
    assert!(logged > 7_200_000_000, "{logged}");
}
