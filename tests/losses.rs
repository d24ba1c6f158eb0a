//! Lost vehicles: at a given step or by a seeded hazard rate, a lost
//! vehicle stops sensing, deciding and sending; the others carry on. And
//! communication blackouts.

use crate::common;

use coop_core::search::SearchSim;
use coop_core::Scenario;

fn options(overrides: &[(&str, &str)]) -> coop_core::scenario::SearchOptions {
    common::search_options("high_uncertainty_5.toml", overrides)
}

#[test]
fn a_vehicle_lost_at_a_step_stops_there_and_sends_nothing_more() {
    let o = options(&[("losses.at", "[{ vehicle = 1, step = 33 }]")]);
    let plain = options(&[]);
    let mut sim = SearchSim::new(&o, "cooperative", 4);
    let mut before = SearchSim::new(&plain, "cooperative", 4);
    let mut stopped_at = None;
    for k in 1..=80u64 {
        let prev0 = sim.vehicles[0].pose;
        sim.step();
        before.step();
        if k <= 33 {
            // Until the loss, the run is the run without it.
            for (a, b) in sim.vehicles.iter().zip(&before.vehicles) {
                assert_eq!(a.pose, b.pose, "step {k}");
            }
        }
        assert_eq!(sim.is_flying(1), k < 33, "step {k}");
        assert_eq!(sim.vehicles_lost(), u64::from(k >= 33));
        if k == 33 {
            stopped_at = Some(sim.vehicles[1].pose);
        }
        if k > 33 {
            assert_eq!(
                Some(sim.vehicles[1].pose),
                stopped_at,
                "a lost vehicle does not move"
            );
            // The others carry on moving.
            assert!(sim.is_flying(0));
            assert_ne!(sim.vehicles[0].pose, prev0, "step {k}");
        }
    }
    // An ideal channel counts 4 receivers per sender and exchange: 16
    // exchanges of 5 senders, of which 10 after step 33 without vehicle 1.
    let (sent, _) = sim.message_counts();
    assert_eq!(sent, (6 * 5 + 10 * 4) * 4);
    assert_eq!(sim.metrics()["vehicles_lost"], 1);
}

#[test]
fn the_hazard_is_seeded_the_same_in_every_variant_and_certain_at_one() {
    let o = options(&[("losses.hazard", "0.01")]);
    let lost_steps = |variant: &str| {
        let mut sim = SearchSim::new(&o, variant, 9);
        let mut when = vec![None; 5];
        for k in 1..=300u64 {
            sim.step();
            for (i, w) in when.iter_mut().enumerate() {
                if !sim.is_flying(i) && w.is_none() {
                    *w = Some(k);
                }
            }
        }
        when
    };
    let a = lost_steps("cooperative");
    assert_eq!(a, lost_steps("random"));
    assert_eq!(a, lost_steps("standard"));
    // 5 vehicles, 300 steps at 1 %: P(none lost) = 0.99^1500, about 3e-7.
    assert!(a.iter().any(|w| w.is_some()), "{a:?}");
    let o = options(&[("losses.hazard", "1")]);
    let mut sim = SearchSim::new(&o, "cooperative", 0);
    sim.step();
    assert_eq!(sim.vehicles_lost(), 5);
}

#[test]
fn bad_losses_name_the_key() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    for (k, v, key) in [
        (
            "losses.at",
            "[{ vehicle = 1, step = 100000001 }]",
            "losses.at[0].step",
        ),
        (
            "losses.at",
            "[{ vehicle = 1, step = 0 }]",
            "losses.at[0].step",
        ),
        (
            "losses.at",
            "[{ vehicle = 5, step = 10 }]",
            "losses.at[0].vehicle",
        ),
        ("losses.hazard", "1.5", "losses.hazard"),
        ("losses.hazard", "-0.1", "losses.hazard"),
    ] {
        let e = Scenario::load(&text, &[(k.into(), v.into())]).unwrap_err();
        assert_eq!(
            e.problems[0].path, key,
            "{k} = {v}: {}",
            e.problems[0].message
        );
    }
    // A loss after the last step is allowed, and does not happen: a short
    // run of a scenario with losses is still that scenario.
    let s = Scenario::load(
        &text,
        &[("losses.at".into(), "[{ vehicle = 1, step = 2001 }]".into())],
    )
    .expect("a loss after the run is no error");
    let r = coop_core::run(&s, &coop_core::RunOptions::default()).unwrap();
    for v in &r.variants {
        assert_eq!(v.final_metrics["vehicles_lost"], 0, "{}", v.name);
    }
    let dir = common::tempdir();
    let f = dir.path().join("l.toml");
    std::fs::write(
        &f,
        format!("{text}\n[losses]\nat = [{{ vehicle = 0, step = 0 }}]\n"),
    )
    .unwrap();
    common::assert_refused(&["validate", f.to_str().unwrap()], "losses.at[0].step");
}

#[test]
fn a_blackout_keeps_dense_maps_and_drops_what_is_sent_in_its_window() {
    let o = options(&[("comms.blackouts", "[{ from = 10, to = 29 }]")]);
    let mut sim = SearchSim::new(&o, "cooperative", 2);
    assert!(
        !sim.shares_knowledge(),
        "a blackout is not an ideal channel"
    );
    for _ in 0..40 {
        sim.step();
    }
    // Exchanges at 5, 10, ..., 40, 20 messages each; those at 10, 15, 20
    // and 25 fall in the window.
    assert_eq!(sim.message_counts(), (8 * 20, 4 * 20));
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    for (v, key) in [
        ("[{ from = 10, to = 9 }]", "comms.blackouts[0].to"),
        (
            "[{ from = 1, to = 9, region = [5, 5, 1, 9] }]",
            "comms.blackouts[0].region",
        ),
    ] {
        let e = Scenario::load(&text, &[("comms.blackouts".into(), v.into())]).unwrap_err();
        assert_eq!(e.problems[0].path, key, "{v}: {}", e.problems[0].message);
    }
}

#[test]
fn robustness_without_its_losses_and_blackout_is_the_fig_1_10_study() {
    let run = |name: &str, overrides: &[(&str, &str)]| {
        let text = std::fs::read_to_string(common::scenario(name)).unwrap();
        let o: Vec<(String, String)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let s = Scenario::load(&text, &o).unwrap();
        let r = coop_core::run(
            &s,
            &coop_core::RunOptions {
                seed: Some(1),
                steps: Some(1100),
                ..Default::default()
            },
        )
        .unwrap();
        r.variants
            .iter()
            .map(|v| v.final_metrics.clone())
            .collect::<Vec<_>>()
    };
    let bare = run(
        "robustness.toml",
        &[("losses.at", "[]"), ("comms.blackouts", "[]")],
    );
    assert_eq!(bare, run("high_uncertainty_5.toml", &[]));
    let full = run("robustness.toml", &[]);
    for (f, b) in full.iter().zip(&bare) {
        assert_eq!(f["vehicles_lost"], 2);
        // Two vehicles fewer for 600 and 100 steps leave more uncertain.
        assert!(f["uncertainty_pct"].as_f64() > b["uncertainty_pct"].as_f64());
    }
}

#[test]
fn a_driven_run_ignores_the_actions_of_a_lost_vehicle() {
    let o = options(&[("losses.at", "[{ vehicle = 0, step = 2 }]")]);
    let mut sim = SearchSim::setup(&o, "cooperative", 0).driven(true).build();
    for _ in 0..2 {
        sim.observe();
        sim.step_with(&[1, 1, 1, 1, 1]).unwrap();
    }
    assert!(!sim.moves(0) && sim.moves(1));
    let at = sim.vehicles[0].pose;
    sim.observe();
    // Any action for the lost vehicle is ignored, not refused...
    sim.step_with(&[99, 1, 1, 1, 1]).unwrap();
    assert_eq!(sim.vehicles[0].pose, at);
    // ...while the others' are still checked.
    sim.observe();
    let e = sim.step_with(&[1, 99, 1, 1, 1]).unwrap_err();
    assert_eq!(e.vehicle, Some(1));
}

#[test]
fn each_vehicle_sends_at_its_own_period() {
    let o = options(&[("vehicles.comms_period", "[1, 2, 5, 10, 40]")]);
    let mut sim = SearchSim::new(&o, "cooperative", 0);
    for _ in 0..40 {
        sim.step();
    }
    // Over 40 steps: 40 + 20 + 8 + 4 + 1 messages, each to 4 receivers.
    assert_eq!(sim.message_counts().0, (40 + 20 + 8 + 4 + 1) * 4);
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    for (v, key) in [
        ("[5, 5, 5]", "vehicles.comms_period"),
        ("[5, 5, 0, 5, 5]", "vehicles.comms_period[2]"),
    ] {
        let e = Scenario::load(&text, &[("vehicles.comms_period".into(), v.into())]).unwrap_err();
        assert_eq!(e.problems[0].path, key, "{v}: {}", e.problems[0].message);
    }
}
