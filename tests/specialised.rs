//! Specialised agents (section 2.1, 2.2): each vehicle's own speed, swath
//! and a priori map, and a decision period T_d longer than T_m.

use crate::common;

use coop_core::map::SearchMap;
use coop_core::search::SearchSim;
use coop_core::RunOptions;

fn options(overrides: &[(&str, &str)]) -> coop_core::scenario::SearchOptions {
    common::search_options("high_uncertainty_5.toml", overrides)
}

fn summary(overrides: &[(&str, &str)], steps: u64) -> serde_json::Value {
    let s = common::load_with("high_uncertainty_5.toml", overrides);
    let r = coop_core::run(
        &s,
        &RunOptions {
            steps: Some(steps),
            ..Default::default()
        },
    )
    .unwrap();
    r.summary()["variants"].clone()
}

#[test]
fn per_vehicle_lists_equal_to_the_scalars_change_nothing() {
    let plain = summary(&[], 300);
    let lists = summary(
        &[
            ("vehicles.speeds", "[2.0, 2.0, 2.0, 2.0, 2.0]"),
            ("vehicles.swaths", "[8.0, 8.0, 8.0, 8.0, 8.0]"),
        ],
        300,
    );
    assert_eq!(plain, lists);
    let other = summary(&[("vehicles.speeds", "[2.0, 2.0, 2.0, 2.0, 2.5]")], 300);
    assert_ne!(plain, other);
}

#[test]
fn each_vehicle_flies_at_its_own_speed() {
    let speeds = [1.0, 1.5, 2.0, 3.0, 4.0];
    let o = options(&[("vehicles.speeds", "[1.0, 1.5, 2.0, 3.0, 4.0]")]);
    for variant in ["cooperative", "standard", "random"] {
        let mut sim = SearchSim::new(&o, variant, 2);
        for _ in 0..60 {
            let before: Vec<_> = sim.vehicles.iter().map(|v| v.pose.pos).collect();
            sim.step();
            for (i, v) in sim.vehicles.iter().enumerate() {
                let d = (v.pose.pos - before[i]).norm();
                assert!((d - speeds[i]).abs() < 1e-9, "{variant} vehicle {i}: {d}");
            }
        }
    }
}

#[test]
fn each_vehicle_senses_its_own_swath() {
    // Random search (which does not read the map) from starts without
    // jitter: one step senses a swath x speed rectangle per vehicle, and no
    // two footprints meet.
    let drop = |swaths: &str| {
        let o = options(&[
            ("vehicles.swaths", swaths),
            ("vehicles.start_jitter", "0.0"),
            ("vehicles.heading_jitter_deg", "0.0"),
        ]);
        let mut sim = SearchSim::new(&o, "random", 0);
        let u0 = sim.uncertainty_pct();
        let from = sim.vehicles[4].pose.pos;
        sim.step();
        // Percent of 40 000 cells: the uncertainty removed, in cells.
        let removed = (u0 - sim.uncertainty_pct()) * 400.0;
        (removed, (from, sim.vehicles[4].pose.pos))
    };
    let (base, moved) = drop("[8.0, 8.0, 8.0, 8.0, 8.0]");
    let (wide, same) = drop("[8.0, 8.0, 8.0, 8.0, 12.0]");
    assert_eq!(moved, same, "random search does not read the map");
    // Vehicle 4's footprint is its 12-wide rectangle instead of the 8-wide
    // one: each more cell gains lambda = 0.5.
    let g = coop_core::map::GridGeometry::new(200.0, 200.0, 1.0);
    let cells = |w: f64| {
        let mut s = coop_core::map::Spans::default();
        coop_core::search::sensor::sweep_spans(&g, moved.0, moved.1, w, &mut s);
        let mut n = 0;
        s.for_each_cell(g.cols, |_| n += 1);
        n as f64
    };
    let want = 0.5 * (cells(12.0) - cells(8.0));
    assert!(want >= 3.0);
    assert!(
        (wide - base - want).abs() < 1e-6,
        "{} vs {want}",
        wide - base
    );
}

#[test]
fn between_decisions_a_vehicle_holds_its_turn() {
    let turns_changed = |period: &str| {
        let o = options(&[("vehicles.decision_period", period)]);
        let mut sim = SearchSim::new(&o, "cooperative", 1);
        let mut last: Vec<Option<f64>> = vec![None; 5];
        let mut changes = 0;
        let mut prev: Vec<f64> = sim.vehicles.iter().map(|v| v.pose.heading).collect();
        for _ in 0..400 {
            sim.step();
            for (i, v) in sim.vehicles.iter().enumerate() {
                let turn = coop_core::geom::wrap_angle(v.pose.heading - prev[i]);
                let turn = (turn * 1e6).round() / 1e6;
                if last[i].is_some_and(|t| t != turn) {
                    changes += 1;
                }
                last[i] = Some(turn);
                prev[i] = v.pose.heading;
            }
        }
        changes
    };
    let every = turns_changed("1");
    let fourth = turns_changed("4");
    // A turn can change only at a decision: at most one step in four (the
    // boundary rule may force a few more).
    assert!(fourth <= 5 * 400 / 4 + 20, "{fourth}");
    assert!(fourth < every, "{fourth} vs {every}");
}

#[test]
fn a_vehicle_with_its_own_prior_starts_from_it_and_the_others_do_not() {
    let o = options(&[(
        "vehicles.priors",
        "[{ vehicle = 2, polygons = [{ certainty = 1.0, vertices = [[0, 0], [100, 0], [100, 200], [0, 200]] }] }]",
    )]);
    let sim = SearchSim::new(&o, "cooperative", 0);
    assert!(!sim.shares_knowledge());
    let g = sim.geometry().clone();
    let cell = |x: usize, y: usize| y * g.cols + x;
    // (10, 190) lies in no common polygon; (150, 190) in none either.
    assert_eq!(sim.known_map(2).certainty(cell(10, 190)), 1.0);
    assert_eq!(sim.known_map(2).certainty(cell(150, 190)), 0.0);
    for i in [0, 1, 3, 4] {
        assert_eq!(
            sim.known_map(i).certainty(cell(10, 190)),
            0.0,
            "vehicle {i}"
        );
    }
    // The team's map is the common prior: the metric is not fooled.
    assert_eq!(sim.team_map().certainty(cell(10, 190)), 0.0);
}

#[test]
fn a_vehicle_that_believes_a_region_searched_keeps_out_of_it() {
    // Vehicle 2 is told the right half is searched; it starts in the left.
    let right = "[{ vehicle = 2, polygons = [{ certainty = 1.0, vertices = [[100, 0], [200, 0], [200, 200], [100, 200]] }] }]";
    let share = |o: &coop_core::scenario::SearchOptions| {
        let mut sim = SearchSim::new(o, "cooperative", 0);
        let mut right_steps = 0;
        for _ in 0..1000 {
            sim.step();
            right_steps += usize::from(sim.vehicles[2].pose.pos.x > 100.0);
        }
        right_steps
    };
    let told = share(&options(&[("vehicles.priors", right)]));
    let plain = share(&options(&[]));
    assert!(
        told * 4 < plain,
        "{told} steps on the right, against {plain} untold"
    );
}

#[test]
fn per_vehicle_lists_of_the_wrong_length_and_bad_values_exit_2() {
    let p = common::scenario("high_uncertainty_5.toml");
    let p = p.to_str().unwrap();
    let refused = |set: &str, msg: &str| common::assert_refused(&["run", p, "--set", set], msg);
    refused(
        "vehicles.speeds=[2.0, 2.0]",
        "vehicles.speeds: needs one value per vehicle: 5 vehicles, 2 values",
    );
    refused(
        "vehicles.swaths=[8.0, 8.0, 8.0, 8.0, 8.0, 8.0]",
        "vehicles.swaths: needs one value per vehicle: 5 vehicles, 6 values",
    );
    refused(
        "vehicles.swaths=[8.0, 8.0, -1.0, 8.0, 8.0]",
        "vehicles.swaths[2]",
    );
    refused(
        "vehicles.speeds=[2.0, 2.0, 2.0, 0.0, 2.0]",
        "vehicles.speeds[3]",
    );
    refused(
        "vehicles.comms_period=[5, 5]",
        "vehicles.comms_period: needs one period per vehicle",
    );
    refused(
        "vehicles.decision_period=0",
        "vehicles.decision_period: must be in 1..=1000000",
    );
    refused(
        "vehicles.priors=[{ vehicle = 5, polygons = [] }]",
        "vehicles.priors[0].vehicle: is not a vehicle: vehicles are 0..5 (got 5)",
    );
    refused(
        "vehicles.priors=[{ vehicle = 1, polygons = [{ certainty = 2.0, vertices = [[0, 0], [1, 0], [0, 1]] }] }]",
        "vehicles.priors[0].polygons[0].certainty",
    );
}
