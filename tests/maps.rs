//! The second map kind, `map.kind = "rbf"`: a network that can be the grid
//! runs the grid bit for bit; every shipped search scenario runs on it with
//! `--set map.kind=rbf` alone; it learns through the same traits (the
//! planner reads it: other decisions than on the grid); bad lattices exit 2.

use crate::common;

use coop_core::{RunOptions, Scenario};
use serde_json::Value;

fn load(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    common::load_with(name, overrides)
}

fn run(s: &Scenario, steps: u64, threads: usize) -> coop_core::record::RunResult {
    coop_core::run(
        s,
        &RunOptions {
            steps: Some(steps),
            threads,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn a_network_of_one_narrow_gaussian_per_cell_is_the_grid_bit_for_bit() {
    // Spacing one cell and width a quarter of it: each cell centre reaches
    // only its own weight, and the gradient rule is the chapter's update.
    let grid = load("high_uncertainty_5.toml", &[]);
    let rbf = load(
        "high_uncertainty_5.toml",
        &[
            ("map.kind", "\"rbf\""),
            ("map.rbf.spacing", "1.0"),
            ("map.rbf.width", "0.25"),
        ],
    );
    let (a, b) = (run(&grid, 400, 0), run(&rbf, 400, 0));
    for (x, y) in a.variants.iter().zip(&b.variants) {
        assert_eq!(x.final_metrics, y.final_metrics, "{}", x.name);
        for key in ["trajectories", "final_map"] {
            assert_eq!(x.arrays[key].data, y.arrays[key].data, "{} {key}", x.name);
        }
    }
}

#[test]
fn every_search_scenario_runs_on_an_rbf_map_with_the_kind_alone() {
    for name in [
        "high_uncertainty_2.toml",
        "high_uncertainty_5.toml",
        "low_uncertainty.toml",
        "robustness.toml",
        "search_engage.toml",
    ] {
        let path = common::scenario(name);
        let p = path.to_str().unwrap();
        let json = |extra: &[&str]| -> Value {
            let mut args = vec!["run", p, "--json", "--steps", "120"];
            args.extend_from_slice(extra);
            let o = common::coop_run(&args);
            assert!(
                o.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            serde_json::from_slice(&o.stdout).unwrap()
        };
        let grid = json(&[]);
        let rbf = json(&["--set", "map.kind=rbf"]);
        let unc = |v: &Value| -> Vec<f64> {
            v["variants"]
                .as_object()
                .unwrap()
                .values()
                .map(|m| m["final"]["uncertainty_pct"].as_f64().unwrap())
                .collect()
        };
        let (g, r) = (unc(&grid), unc(&rbf));
        assert_eq!(g.len(), r.len());
        for (x, y) in g.iter().zip(&r) {
            assert!((0.0..=100.0).contains(y), "{name}: {y}");
            assert_ne!(x, y, "{name}: the network is a map of its own");
        }
    }
}

#[test]
fn the_planner_reads_the_network_and_the_baselines_do_not() {
    let grid = load("high_uncertainty_5.toml", &[]);
    let rbf = load("high_uncertainty_5.toml", &[("map.kind", "\"rbf\"")]);
    let (a, b) = (run(&grid, 300, 0), run(&rbf, 300, 0));
    let paths = |r: &coop_core::record::RunResult, v: &str| {
        r.variants.iter().find(|x| x.name == v).unwrap().arrays["trajectories"]
            .data
            .clone()
    };
    // The zamboni and random search never read the map: the same paths.
    assert_eq!(paths(&a, "standard"), paths(&b, "standard"));
    assert_eq!(paths(&a, "random"), paths(&b, "random"));
    // The planner decides on what the network learnt.
    assert_ne!(paths(&a, "cooperative"), paths(&b, "cooperative"));
    // The same visits teach the network less certainty than the grid
    // (it spreads each visit's gain over the neighbouring cells, and the
    // visits of one footprint share weights), but they do teach it.
    let unc = |r: &coop_core::record::RunResult, v: &str| {
        r.variants
            .iter()
            .find(|x| x.name == v)
            .unwrap()
            .final_metrics["uncertainty_pct"]
            .as_f64()
            .unwrap()
    };
    // The uncertainty before any visit: the prior's (its polygons fitted).
    let standard = b.variants.iter().find(|x| x.name == "standard").unwrap();
    let start = match &standard.series["uncertainty_pct"] {
        coop_core::record::Column::Float(v) => v[0].unwrap(),
        _ => unreachable!(),
    };
    assert!(unc(&b, "standard") < start - 10.0);
}

#[test]
fn rbf_runs_are_the_same_on_one_and_two_threads() {
    // A lossy channel: every vehicle keeps its own network.
    let s = load(
        "high_uncertainty_5.toml",
        &[("map.kind", "\"rbf\""), ("comms.loss", "0.3")],
    );
    let (a, b) = (run(&s, 150, 1), run(&s, 150, 2));
    assert_eq!(a.summary(), b.summary());
    for (x, y) in a.variants.iter().zip(&b.variants) {
        assert_eq!(x.arrays["final_map"].data, y.arrays["final_map"].data);
    }
}

#[test]
fn bad_lattices_are_refused_naming_the_key() {
    let p = common::scenario("high_uncertainty_5.toml");
    let p = p.to_str().unwrap();
    let refused = |sets: &[&str], msg: &str| {
        let mut args = vec!["run", p];
        for s in sets {
            args.extend_from_slice(&["--set", s]);
        }
        common::assert_refused(&args, msg);
    };
    refused(
        &["map.kind=rbf", "map.rbf.spacing=0.001"],
        "map.rbf.spacing: gives a lattice of 4.000e10 weights per map (about 320.0 GB",
    );
    refused(
        &["map.kind=rbf", "map.rbf.width=100"],
        "map.rbf.width: the Gaussian width",
    );
    refused(
        &["map.kind=rbf", "map.rbf.support=0.5"],
        "map.rbf.support: must be in [1, 4]",
    );
    refused(
        &["map.kind=rbf", "map.rbf.spacing=0"],
        "map.rbf.spacing: must be > 0",
    );
    refused(&["map.rbf.spacing=3"], "is for `map.kind = \"rbf\"`");
    refused(&["map.kind=rbf", "map.rbf.spasing=3"], "spasing");
    // Valid, but more than the memory allowed: refused with the estimate.
    common::assert_refused(
        &[
            "run",
            p,
            "--set",
            "map.kind=rbf",
            "--set",
            "map.rbf.spacing=0.05",
            "--set",
            "map.rbf.width=0.2",
            "--max-memory",
            "100M",
        ],
        "about 1.6 GB in memory at once, most of it for `map.rbf.spacing`",
    );
}
