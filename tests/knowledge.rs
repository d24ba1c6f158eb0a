//! The team's knowledge representations are exact. With an ideal channel
//! and no decay, a shared map of delivered visits plus each vehicle's
//! pending visits; on any other channel, where visits commute, the ledger
//! of heard batches with each vehicle's map materialised around it: both
//! give bit-for-bit the maps, decisions, metrics, message and byte counts of
//! one dense map per vehicle. Decaying and RBF maps keep dense maps.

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

/// 40 starts on an 8 x 5 lattice 10 apart, headings 9 degrees apart.
fn crowd_starts() -> String {
    let starts: Vec<String> = (0..40)
        .map(|i| format!("[{}, {}, {}]", 60 + (i % 8) * 10, 60 + (i / 8) * 10, i * 9))
        .collect();
    format!("[{}]", starts.join(", "))
}

fn assert_same(o: &coop_core::scenario::SearchOptions, variant: &str, seed: u64, steps: u64) {
    assert_same_as_dense(o, variant, seed, steps, "shared");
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
    let o = options(
        &text,
        &[
            ("vehicles.count", "40"),
            ("vehicles.start", &crowd_starts()),
            ("comms.period", "2"),
        ],
    );
    assert_same(&o, "cooperative", 2, 60);
}

#[test]
fn lossy_ranged_jittered_or_decaying_runs_do_not_share_one_map() {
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

/// Runs `o` with the knowledge `Auto` picks (or the ledger, when `expect`
/// is `"ledger"`), expected to be `expect`, and with dense maps, asserting
/// identical poses, known plans, maps, metrics, message and byte counts at
/// every step.
fn assert_same_as_dense(
    o: &coop_core::scenario::SearchOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    expect: &str,
) {
    let knowledge = if expect == "ledger" {
        Knowledge::Ledger
    } else {
        Knowledge::Auto
    };
    let mut auto = SearchSim::setup(o, variant, seed)
        .knowledge(knowledge)
        .build();
    let mut dense = SearchSim::setup(o, variant, seed)
        .knowledge(Knowledge::Dense)
        .build();
    assert_eq!(auto.knowledge_representation(), expect);
    assert_eq!(dense.knowledge_representation(), "dense");
    for k in 0..steps {
        auto.step();
        dense.step();
        for i in 0..auto.vehicles.len() {
            assert_eq!(
                auto.vehicles[i].pose, dense.vehicles[i].pose,
                "{variant}: vehicle {i} at step {k}"
            );
            assert_eq!(
                auto.known_paths(i),
                dense.known_paths(i),
                "{variant}: plans known to {i} at step {k}"
            );
        }
        if k % 9 == 0 || k + 1 == steps {
            for i in 0..auto.vehicles.len() {
                let (a, d) = (auto.known_map(i).to_vec(), dense.known_map(i).to_vec());
                let first = a
                    .iter()
                    .zip(&d)
                    .position(|(x, y)| x.to_bits() != y.to_bits());
                assert_eq!(
                    first, None,
                    "{variant}: first cell that differs, map of {i} at step {k}"
                );
            }
        }
        assert_eq!(auto.metrics(), dense.metrics(), "{variant}: step {k}");
        assert_eq!(auto.message_counts(), dense.message_counts());
        assert_eq!(auto.bytes_sent(), dense.bytes_sent());
    }
    assert!(auto.bytes_sent() > 0);
}

#[test]
fn the_ledger_equals_dense_maps_bit_for_bit_on_every_channel() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let cases: &[&[(&str, &str)]] = &[
        &[("comms.loss", "0.3")],
        &[("comms.delay", "2"), ("comms.delay_jitter", "3")],
        &[("comms.range", "60")],
        &[
            ("comms.range", "50"),
            ("comms.relay", "2"),
            ("comms.loss", "0.2"),
        ],
        &[
            ("comms.loss", "0.5"),
            ("comms.resync", "3"),
            ("comms.delay", "1"),
        ],
        &[
            ("comms.range", "70"),
            ("comms.relay", "1"),
            ("comms.resync", "2"),
            ("comms.delay_jitter", "2"),
        ],
        &[("comms.blackouts", "[{ from = 20, to = 60 }]")],
        &[
            ("comms.loss", "0.2"),
            ("vehicles.comms_period", "[1, 3, 5, 7, 11]"),
            ("losses.at", "[{ vehicle = 1, step = 33 }]"),
        ],
    ];
    for (k, set) in cases.iter().enumerate() {
        let o = options(&text, set);
        assert_same_as_dense(&o, "cooperative", 11 + k as u64, 150, "ledger");
    }
    let o = options(&text, &[("comms.loss", "0.2"), ("comms.relay", "1")]);
    for variant in ["random", "standard"] {
        assert_same_as_dense(&o, variant, 4, 100, "ledger");
    }
    // lambda = 1 and a Gaussian prior.
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    let o = options(
        &text,
        &[("comms.loss", "0.25"), ("comms.delay_jitter", "1")],
    );
    assert_same_as_dense(&o, "cooperative", 1, 120, "ledger");
    // 40 vehicles deciding in parallel, ranged and relaying on a small
    // cell size, so windows cross many tiles.
    let o = options(
        &text,
        &[
            ("vehicles.count", "40"),
            ("vehicles.start", &crowd_starts()),
            ("comms.range", "30"),
            ("comms.relay", "3"),
            ("comms.loss", "0.1"),
        ],
    );
    assert_same_as_dense(&o, "cooperative", 2, 60, "ledger");
}

#[test]
fn decay_rbf_and_own_priors_keep_dense_maps() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_2.toml")).unwrap();
    let o = options(&text, &[("comms.loss", "0.1"), ("map.decay", "0.001")]);
    assert_same_as_dense(&o, "cooperative", 0, 40, "dense");
    let o = options(&text, &[("comms.loss", "0.1"), ("map.kind", "\"rbf\"")]);
    let sim = SearchSim::setup(&o, "cooperative", 0)
        .knowledge(Knowledge::Ledger)
        .build();
    assert_eq!(sim.knowledge_representation(), "dense");
}

#[test]
fn auto_keeps_small_teams_on_dense_maps_and_large_ones_on_the_ledger() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let small = options(&text, &[("comms.loss", "0.2")]);
    assert_eq!(
        SearchSim::new(&small, "cooperative", 0).knowledge_representation(),
        "dense",
        "5 vehicles on 200 x 200: 2 x 10^5 vehicle-cells"
    );
    let large = options(
        &text,
        &[
            ("comms.loss", "0.2"),
            ("region.width", "400"),
            ("region.height", "400"),
        ],
    );
    assert_eq!(
        SearchSim::new(&large, "cooperative", 0).knowledge_representation(),
        "ledger",
        "5 vehicles on 400 x 400: 8 x 10^5 vehicle-cells"
    );
    // The ledger on an ideal channel equals the shared map.
    let ideal = options(&text, &[]);
    assert_same_as_dense(&ideal, "cooperative", 9, 60, "ledger");
}

/// The certainty vehicle `i` holds in all, summed over its map.
fn known_total(s: &SearchSim, i: usize) -> f64 {
    s.known_map(i).to_vec().iter().sum()
}

#[test]
fn relaying_and_resynchronisation_spread_what_the_team_sensed() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let run = |set: &[(&str, &str)]| {
        let o = options(&text, set);
        let mut s = SearchSim::new(&o, "cooperative", 5);
        for _ in 0..200 {
            s.step();
        }
        let known: f64 = (0..5).map(|i| known_total(&s, i)).sum();
        (known, s.bytes_sent(), s.metrics())
    };
    // A range of 40 splits the team: relaying carries batches across it.
    let (alone, b0, _) = run(&[("comms.range", "40")]);
    let (relayed, b1, _) = run(&[("comms.range", "40"), ("comms.relay", "3")]);
    assert!(relayed > alone, "relayed {relayed} vs {alone}");
    assert!(b1 > b0, "forwarding costs bytes: {b1} vs {b0}");
    // Half the messages lost: resynchronising every 2 messages repairs.
    let (lossy, b2, _) = run(&[("comms.loss", "0.5")]);
    let (repaired, b3, _) = run(&[("comms.loss", "0.5"), ("comms.resync", "2")]);
    assert!(repaired > lossy, "repaired {repaired} vs {lossy}");
    assert!(b3 > b2);
    // Nothing to repair on an ideal channel: resynchronising only costs.
    let (ideal, b4, m4) = run(&[]);
    let (ideal_resync, b5, m5) = run(&[("comms.resync", "2")]);
    assert_eq!(ideal, ideal_resync);
    assert_eq!(m4, m5, "the same decisions");
    assert!(b5 > b4);
}

#[test]
fn bytes_sent_counts_each_broadcast_in_the_wire_format() {
    use coop_core::search::gossip::message_bytes;
    // Ideal channel, shared map: every 5 steps each of 5 vehicles sends one
    // batch of the visits it sensed since its last message.
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let o = options(&text, &[]);
    let mut s = SearchSim::new(&o, "cooperative", 2);
    assert_eq!(s.knowledge_representation(), "shared");
    for _ in 0..50 {
        s.step();
    }
    // 10 exchanges of 5 messages, each one batch: every visit sent once.
    assert_eq!(s.bytes_sent(), 50 * message_bytes(1, 0) + 4 * s.visits());
    // The same on dense maps and on the ledger (a lossy channel).
    let o = options(&text, &[("comms.loss", "0.3")]);
    let mut s = SearchSim::new(&o, "cooperative", 2);
    for _ in 0..50 {
        s.step();
    }
    assert_eq!(s.bytes_sent(), 50 * message_bytes(1, 0) + 4 * s.visits());
    // The metric is that total, like messages_sent; the rate has its own name.
    let m = s.final_metrics();
    assert_eq!(m["bytes_sent"].as_u64(), Some(s.bytes_sent()));
    assert_eq!(m["messages_sent"].as_u64(), Some(s.message_counts().0));
    let rate = m["bytes_per_vehicle_step"].as_f64().unwrap();
    assert_eq!(rate, s.bytes_sent() as f64 / (5.0 * 50.0));
}

/// `comms.share_maps = false`: messages carry plan points only. On a
/// map-blind pattern (the same paths whatever is heard) each vehicle's map
/// is then exactly the one it would hold if nothing were ever sent, its
/// plan points still reach the others, and a message costs its header only.
#[test]
fn without_shared_maps_a_vehicle_knows_its_own_sensing_and_the_others_plans() {
    use coop_core::search::gossip::message_bytes;
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let run = |set: &[(&str, &str)], knowledge: Knowledge| {
        let o = options(&text, set);
        let mut s = SearchSim::setup(&o, "standard", 2)
            .knowledge(knowledge)
            .build();
        for _ in 0..120 {
            s.step();
        }
        s
    };
    for knowledge in [Knowledge::Auto, Knowledge::Ledger, Knowledge::Dense] {
        let plans = run(&[("comms.share_maps", "false")], knowledge);
        let silent = run(&[("comms.period", "100000")], knowledge);
        let shared = run(&[], knowledge);
        for i in 0..5 {
            assert_eq!(
                plans.known_map(i).to_vec(),
                silent.known_map(i).to_vec(),
                "{i}"
            );
            assert_ne!(
                plans.known_map(i).to_vec(),
                shared.known_map(i).to_vec(),
                "{i}"
            );
            let heard = plans.known_plans(i).iter().filter(|p| p.is_some()).count();
            assert_eq!(heard, 4, "vehicle {i} hears every other's plan point");
            assert!(silent.known_plans(i).iter().all(|p| p.is_none()));
        }
        let (sent, _) = plans.message_counts();
        // 120 steps, a message every 5 from each of 5 vehicles to 4 others.
        assert_eq!(sent, 24 * 5 * 4);
        assert_eq!(plans.bytes_sent(), 24 * 5 * message_bytes(0, 0));
        assert!(shared.bytes_sent() > plans.bytes_sent());
        assert_eq!(
            plans.uncertainty_pct(),
            shared.uncertainty_pct(),
            "the same paths"
        );
    }
}
