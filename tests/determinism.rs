//! The determinism contract: a run is a pure function of (scenario, seed,
//! steps). The same seed twice gives identical log bytes and summaries; one
//! thread and several threads give identical bytes; another seed gives
//! different results.

use crate::common;

use coop_core::{RunOptions, Scenario};

fn log_bytes(s: &Scenario, seed: u64, threads: usize) -> Vec<u8> {
    common::log_and_summary(s, seed, None, threads).0
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let s = Scenario::load(common::SMALL_SEARCH, &[]).unwrap();
    let a = log_bytes(&s, 7, 1);
    let b = log_bytes(&s, 7, 1);
    let c = log_bytes(&s, 8, 1);
    assert_eq!(a, b);
    assert_ne!(a, c);
    let ra = coop_core::run(
        &s,
        &RunOptions {
            seed: Some(7),
            ..Default::default()
        },
    )
    .unwrap();
    let rc = coop_core::run(
        &s,
        &RunOptions {
            seed: Some(8),
            ..Default::default()
        },
    )
    .unwrap();
    assert_ne!(ra.summary()["variants"], rc.summary()["variants"]);
}

#[test]
fn one_thread_and_two_threads_give_identical_bytes() {
    let s = Scenario::load(common::SMALL_SEARCH, &[]).unwrap();
    assert_eq!(log_bytes(&s, 3, 1), log_bytes(&s, 3, 2));
}

#[test]
fn parallel_vehicle_decisions_do_not_change_results() {
    // 40 vehicles: decisions run on the thread pool (from 32 vehicles on).
    let starts: Vec<String> = (0..40)
        .map(|i| {
            format!(
                "[{}.0, {}.0, {}.0]",
                10 + (i % 8) * 20,
                10 + (i / 8) * 30,
                i * 9
            )
        })
        .collect();
    let text = common::SMALL_SEARCH
        .replace("width = 60.0", "width = 200.0")
        .replace("height = 50.0", "height = 200.0")
        .replace("count = 3", "count = 40")
        .replace(
            "start = [[10.0, 30.0, 0.0], [20.0, 25.0, 90.0], [30.0, 40.0, 180.0]]",
            &format!("start = [{}]", starts.join(", ")),
        )
        .replace("steps = 60", "steps = 25");
    let s = Scenario::load(&text, &[]).unwrap();
    assert_eq!(log_bytes(&s, 11, 1), log_bytes(&s, 11, 2));
    // The ledger's windows, relaying and resynchronisation in parallel too.
    let set = [
        ("comms.range", "60"),
        ("comms.relay", "2"),
        ("comms.resync", "3"),
    ]
    .map(|(k, v)| (k.to_string(), v.to_string()));
    let s = Scenario::load(&text, &set).unwrap();
    assert_eq!(log_bytes(&s, 12, 1), log_bytes(&s, 12, 2));
}

#[test]
fn the_cli_writes_identical_files_on_one_and_two_threads() {
    for name in ["low_uncertainty.toml", "swarm_formation.toml"] {
        cli_threads_agree(name);
    }
}

fn cli_threads_agree(name: &str) {
    let dir = common::tempdir();
    let scenario = common::scenario(name);
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.mcap"));
        let o = common::coop_run(&[
            "run",
            scenario.to_str().unwrap(),
            "--steps",
            "80",
            "--threads",
            threads,
            "-o",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push((std::fs::read(&out).unwrap(), o.stdout));
    }
    assert_eq!(
        files[0].0, files[1].0,
        "log bytes differ between 1 and 2 threads"
    );
    assert_eq!(
        files[0].1, files[1].1,
        "--json output differs between 1 and 2 threads"
    );
}

#[test]
fn sweep_rows_do_not_depend_on_threads() {
    let s = Scenario::load(common::SMALL_SEARCH, &[]).unwrap();
    // 11 seeds: blocks of 4 seeds a thread, so 3 blocks on 1 thread and 2
    // on 2 threads; the rows are the same, in the same order.
    let opts = |threads| coop_core::SweepOptions {
        steps: Some(30),
        threads,
        ..Default::default()
    };
    let seeds: Vec<u64> = (0..11).collect();
    let a = coop_core::sweep(&s, &seeds, &opts(1)).unwrap();
    let b = coop_core::sweep(&s, &seeds, &opts(2)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.len(), 33);
    let order: Vec<(u64, &str)> = a.iter().map(|r| (r.seed, r.variant.as_str())).collect();
    assert_eq!(
        order[..4],
        [
            (0, "cooperative"),
            (0, "standard"),
            (0, "random"),
            (1, "cooperative")
        ]
    );
    // Streaming hands over the same rows, and stops when asked.
    let mut streamed = Vec::new();
    coop_core::sweep_each(&s, &seeds, &opts(2), |r| {
        streamed.push(r);
        streamed.len() < 20
    })
    .unwrap();
    assert_eq!(streamed[..], a[..20]);
    // A sweep row is the same run as `run` with that seed.
    let r = coop_core::run(
        &s,
        &RunOptions {
            seed: Some(4),
            steps: Some(30),
            ..Default::default()
        },
    )
    .unwrap();
    let row = a
        .iter()
        .find(|x| x.seed == 4 && x.variant == "random")
        .unwrap();
    assert_eq!(row.metrics, r.variants[2].final_metrics);
}
