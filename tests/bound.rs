//! The coverage bound (`coop bound`, `search::bound`): no shipped
//! strategy beats it, it is the prior's uncertainty with no visits, and
//! more steps only lower it.

use coop_core::search::bound::{coverage_bound, visits};
use coop_core::search::SearchOptions;
use coop_core::{run, RunOptions, Scenario};

use crate::common;

fn search(name: &str, overrides: &[(&str, &str)]) -> (Scenario, SearchOptions) {
    let text = std::fs::read_to_string(common::scenario(name)).unwrap();
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    let s = Scenario::load(&text, &o).unwrap();
    let Scenario::Search(opts) = &s else {
        panic!("a search scenario")
    };
    let opts = opts.clone();
    (s, opts)
}

#[test]
fn no_strategy_beats_the_bound_and_it_starts_at_the_prior() {
    for (name, steps) in [
        ("high_uncertainty_2.toml", 400),
        ("high_uncertainty_5.toml", 300),
        ("low_uncertainty.toml", 100),
    ] {
        let (s, o) = search(name, &[]);
        let b = coverage_bound(&o, steps, None).unwrap();
        assert_eq!(b.visits, visits(&o, steps));
        let opts = RunOptions {
            steps: Some(steps),
            threads: 1,
            ..RunOptions::default()
        };
        let r = run(&s, &opts).unwrap();
        for v in &r.variants {
            let unc = v.final_metrics["uncertainty_pct"].as_f64().unwrap();
            assert!(
                b.uncertainty_pct <= unc,
                "{name} {}: {} > {unc}",
                v.name,
                b.uncertainty_pct
            );
            if let Some(g) = v.final_metrics["target_gain_pct"].as_f64() {
                assert!(b.target_gain_pct.unwrap() >= g, "{name} {}", v.name);
            }
            // With no visits the bound is where every run starts.
            let coop_core::record::Column::Float(series) = &v.series["uncertainty_pct"] else {
                panic!("a float series")
            };
            let at0 = series[0].unwrap();
            let none = coverage_bound(&o, 0, None).unwrap();
            assert!(
                (none.uncertainty_pct - at0).abs() < 1e-9,
                "{name}: {} vs {at0}",
                none.uncertainty_pct
            );
        }
        // More steps, less uncertainty left, and more target gain.
        let later = coverage_bound(&o, steps * 2, None).unwrap();
        assert!(later.uncertainty_pct < b.uncertainty_pct);
        if let (Some(a), Some(c)) = (b.target_gain_pct, later.target_gain_pct) {
            assert!(c >= a);
        }
    }
}

#[test]
fn a_faster_or_wider_team_has_a_lower_bound() {
    let (_, o) = search("high_uncertainty_2.toml", &[]);
    let (_, wide) = search("high_uncertainty_2.toml", &[("vehicles.swath", "12.0")]);
    let (_, fast) = search("high_uncertainty_2.toml", &[("vehicles.speed", "3.0")]);
    let base = coverage_bound(&o, 500, None).unwrap();
    assert_eq!(base.visits, 2 * 500 * 16);
    for other in [wide, fast] {
        let b = coverage_bound(&other, 500, None).unwrap();
        assert!(b.visits > base.visits && b.uncertainty_pct < base.uncertainty_pct);
    }
}

#[test]
fn coop_bound_prints_the_bound_and_refuses_what_it_cannot_bound() {
    let s = common::scenario("low_uncertainty.toml");
    let o = common::coop_run(&["bound", s.to_str().unwrap(), "--steps", "50", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (_, opts) = search("low_uncertainty.toml", &[]);
    let b = coverage_bound(&opts, 50, None).unwrap();
    assert_eq!(v["uncertainty_pct"].as_f64(), Some(b.uncertainty_pct));
    assert_eq!(v["target_gain_pct"].as_f64(), b.target_gain_pct);
    assert_eq!(
        (v["steps"].as_u64(), v["visits"].as_u64()),
        (Some(50), Some(b.visits))
    );
    // No target prior: no target gain key.
    let s2 = common::scenario("high_uncertainty_2.toml");
    let o = common::coop_run(&["bound", s2.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("target_gain_pct").is_none() && v["steps"] == 2000);
    common::assert_refused(
        &[
            "bound",
            common::scenario("swarm_async.toml").to_str().unwrap(),
        ],
        "takes a search scenario",
    );
    common::assert_refused(
        &["bound", s2.to_str().unwrap(), "--steps", "0"],
        "--steps must be in 1..=",
    );
}
