//! The shared-knowledge representation is exact: with an ideal channel and
//! no decay, a shared map of delivered visits plus each vehicle's pending
//! visits gives bit-for-bit the maps, decisions and metrics of one dense map
//! per vehicle. Any other channel keeps dense maps.

use crate::common;

use coop_core::search::{Knowledge, SearchSim};
use coop_core::Scenario;

fn options(text: &str, overrides: &[(&str, &str)]) -> coop_core::scenario::SearchOptions {
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    match Scenario::load(text, &o).unwrap() {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

fn assert_same(o: &coop_core::scenario::SearchOptions, variant: &str, seed: u64, steps: u64) {
    let mut shared = SearchSim::new(o, variant, seed);
    let mut dense = SearchSim::with_knowledge(o, variant, seed, Knowledge::Dense);
    assert!(
        shared.shares_knowledge(),
        "an ideal channel shares knowledge"
    );
    assert!(!dense.shares_knowledge());
    for k in 0..steps {
        shared.step();
        dense.step();
        for i in 0..shared.vehicles.len() {
            assert_eq!(
                shared.vehicles[i].pose, dense.vehicles[i].pose,
                "{variant}: vehicle {i} at step {k}"
            );
            assert_eq!(
                shared.known_paths(i),
                dense.known_paths(i),
                "{variant}: plans known to {i} at step {k}"
            );
        }
        if k % 7 == 0 || k + 1 == steps {
            for i in 0..shared.vehicles.len() {
                assert_eq!(
                    shared.known_map(i).to_vec(),
                    dense.known_map(i).to_vec(),
                    "{variant}: map of {i} at step {k}"
                );
            }
        }
        assert_eq!(shared.metrics(), dense.metrics());
    }
}

#[test]
fn shared_knowledge_equals_dense_maps_bit_for_bit() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let o = options(&text, &[]);
    for variant in ["cooperative", "random", "standard"] {
        assert_same(&o, variant, 3, 120);
    }
    // With a delivery delay, pending visits wait several steps.
    let o = options(&text, &[("comms.delay", "7"), ("comms.period", "3")]);
    assert_same(&o, "cooperative", 5, 80);
    // Vehicles lost mid-period, with visits not yet sent and a delay: what
    // they had not sent is lost with them, in both representations.
    let o = options(
        &text,
        &[
            ("comms.delay", "2"),
            (
                "losses.at",
                "[{ vehicle = 1, step = 33 }, { vehicle = 3, step = 41 }]",
            ),
            ("losses.hazard", "0.01"),
        ],
    );
    for variant in ["cooperative", "random"] {
        assert_same(&o, variant, 7, 120);
    }
    // Specialised agents: each vehicle at its own T_c.
    let o = options(
        &text,
        &[
            ("comms.delay", "1"),
            ("vehicles.comms_period", "[1, 3, 5, 7, 11]"),
        ],
    );
    assert_same(&o, "cooperative", 8, 90);
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    let o = options(&text, &[]);
    assert_same(&o, "cooperative", 1, 100);
    // 40 vehicles in a crowd: the rivaling force comes from the spatial
    // index in shared mode and from a scan of every vehicle in dense mode.
    let starts: Vec<String> = (0..40)
        .map(|i| format!("[{}, {}, {}]", 60 + (i % 8) * 10, 60 + (i / 8) * 10, i * 9))
        .collect();
    let o = options(
        &text,
        &[
            ("vehicles.count", "40"),
            ("vehicles.start", &format!("[{}]", starts.join(", "))),
            ("comms.period", "2"),
        ],
    );
    assert_same(&o, "cooperative", 2, 60);
}

#[test]
fn lossy_ranged_jittered_or_decaying_runs_keep_dense_maps() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_2.toml")).unwrap();
    for (k, v) in [
        ("comms.loss", "0.1"),
        ("comms.range", "50"),
        ("comms.delay_jitter", "2"),
        ("map.decay", "0.001"),
    ] {
        let o = options(&text, &[(k, v)]);
        assert!(
            !SearchSim::new(&o, "cooperative", 0).shares_knowledge(),
            "{k}"
        );
    }
}
