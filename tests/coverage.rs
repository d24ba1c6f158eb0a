//! The standard coverage patterns (section 4.2's baseline): the zamboni
//! pattern covers the region in one pass, leaving unsensed only what its
//! turn zones can miss, and the lawnmower flies the same lanes in order.

use coop_core::map::SearchMap;
use coop_core::search::SearchSim;
use coop_core::Scenario;

/// An empty 200 x 200 region where one visit makes a cell certain, `n`
/// vehicles starting along the bottom edge, heading north.
fn empty_region(n: usize, strategy: &str) -> coop_core::scenario::SearchOptions {
    let starts: Vec<String> = (0..n)
        .map(|i| format!("[{}, 15.0, 90.0]", 20.0 + 15.0 * i as f64))
        .collect();
    let text = format!(
        r#"
kind = "search"
steps = 1
[region]
width = 200.0
height = 200.0
[map]
learning_rate = 1.0
[vehicles]
count = {n}
speed = 2.0
turn_limit_deg = 15.0
headings = 3
swath = 8.0
start = [{}]
[variants.pattern]
strategy = "{strategy}"
"#,
        starts.join(", ")
    );
    match Scenario::load(&text, &[]).expect("valid scenario") {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

/// The fraction of cells never sensed after `steps` steps.
fn never_sensed(o: &coop_core::scenario::SearchOptions, steps: u64) -> f64 {
    let mut sim = SearchSim::new(o, "pattern", 0);
    for _ in 0..steps {
        sim.step();
    }
    let map = sim.team_map().values();
    map.iter().filter(|&&c| c == 0.0).count() as f64 / map.len() as f64
}

/// Turn radius at 2 units per step and 15 degrees per step.
fn turn_radius() -> f64 {
    2.0 / (2.0 * 7.5f64.to_radians().sin())
}

/// The steps a single covering pass needs, at 16 cells per vehicle-step,
/// plus 25 %.
fn one_pass_plus_a_quarter(n: usize) -> u64 {
    (1.25 * 40_000.0 / (n as f64 * 2.0 * 8.0)).ceil() as u64
}

#[test]
fn the_zamboni_covers_the_region_in_one_pass_but_its_turn_zones() {
    let (r, w) = (turn_radius(), 8.0);
    for n in 1..=5usize {
        let o = empty_region(n, "zamboni");
        let steps = one_pass_plus_a_quarter(n);
        let mut sim = SearchSim::new(&o, "pattern", 0);
        for _ in 0..steps {
            sim.step();
        }
        let map = sim.team_map().values();
        // Lanes span every column between the turn bands at the top and
        // bottom, each W/2 + r deep plus two steps (the pursuit leaves a
        // lane a step before its end and is on centre two steps into the
        // next): nothing between them stays unsensed (a lane off centre
        // leaves strips at the sector borders).
        let band = w / 2.0 + r + 2.0 * 2.0;
        let missed_between = (0..map.len())
            .filter(|&c| {
                let y = (c / 200) as f64 + 0.5;
                map[c] == 0.0 && y > band && y < 200.0 - band
            })
            .count();
        assert_eq!(
            missed_between, 0,
            "{n} vehicles: cells missed between the turn bands"
        );
        // In the bands, each lane end's turn is an arc of radius r, sensed
        // W/2 to either side; outside it a square corner of side r + W/2,
        // less a quarter disc, is never reached: (r + W/2)^2 (1 - pi/4)
        // = 29.2 cells per lane end, at most 2 x lanes x 29.2 in all
        // (3.6 % with 25 lanes, 4.1 % with 28).
        let lanes = n * (200.0 / n as f64 / w).ceil() as usize;
        let corner = (r + w / 2.0).powi(2) * (1.0 - std::f64::consts::FRAC_PI_4);
        let bound = 2.0 * lanes as f64 * corner / map.len() as f64;
        let missed = map.iter().filter(|&&c| c == 0.0).count() as f64 / map.len() as f64;
        assert!(
            missed <= bound,
            "{n} vehicles: {:.2} % never sensed, bound {:.2} %",
            100.0 * missed,
            100.0 * bound
        );
        // Random search over the same steps leaves about e^-1.25 = 29 %.
        let random = never_sensed(&empty_region(n, "random"), steps);
        assert!(random > 0.2, "{n} vehicles: random left {random}");
    }
}

#[test]
fn every_zamboni_lane_change_spans_a_turn_diameter() {
    use coop_core::search::coverage::{Coverage, LaneOrder};
    let d = 2.0 * turn_radius();
    for n in 1..=5usize {
        let sector = 200.0 / n as f64;
        for i in 0..n {
            let (x0, x1) = (sector * i as f64, sector * (i + 1) as f64);
            let z = Coverage::new(LaneOrder::Zamboni, x0, x1, 200.0, 8.0, turn_radius(), 2.0);
            let xs = z.lane_order();
            let mut sorted = xs.to_vec();
            sorted.sort_by(f64::total_cmp);
            // Lanes at most a swath apart, across the whole sector.
            assert!(sorted[0] - x0 <= 4.0 && x1 - sorted[sorted.len() - 1] <= 4.0);
            assert!(sorted
                .windows(2)
                .all(|w| w[1] - w[0] > 0.0 && w[1] - w[0] <= 8.0));
            for w in xs.windows(2) {
                assert!((w[1] - w[0]).abs() >= d, "{n} vehicles, sector {i}: {xs:?}");
            }
            // The lawnmower's changes are one lane spacing: under D.
            let l = Coverage::new(LaneOrder::Lawnmower, x0, x1, 200.0, 8.0, turn_radius(), 2.0);
            assert!(l.lane_order().windows(2).all(|w| (w[1] - w[0]).abs() < d));
        }
    }
}

/// `redivide = true`: when a vehicle is lost the patterns' survivors divide
/// the region anew, so its sector is flown too; without it the sector is
/// left. An empty region where one visit makes a cell certain, vehicle 1 of
/// 2 lost at step 5, and the steps one vehicle needs for the whole region.
#[test]
fn a_redividing_pattern_takes_over_a_lost_vehicles_sector() {
    for strategy in ["zamboni", "lawnmower"] {
        let mut o = empty_region(2, strategy);
        o.losses = Some(coop_core::search::options::LossOptions {
            at: vec![coop_core::search::options::LossAt {
                vehicle: 1,
                step: 5,
            }],
            hazard: 0.0,
        });
        let steps = one_pass_plus_a_quarter(1);
        let fixed = never_sensed(&o, steps);
        o.variants.get_mut("pattern").unwrap().redivide = true;
        let fair = never_sensed(&o, steps);
        // Fixed sectors leave the lost vehicle's half (less its first
        // five steps); re-divided, the survivor flies the whole region.
        assert!(
            fixed > 0.45,
            "{strategy}: {:.1} % never sensed with fixed sectors",
            100.0 * fixed
        );
        assert!(
            fair < 0.10,
            "{strategy}: {:.1} % never sensed re-divided",
            100.0 * fair
        );
    }
}

#[test]
fn redivide_is_a_patterns_option() {
    crate::common::assert_refused(
        &[
            "validate",
            crate::common::scenario("robustness.toml").to_str().unwrap(),
            "--set",
            "variants.cooperative.redivide=true",
        ],
        "not `zamboni`, `lawnmower` or `coverage`",
    );
}

/// `strategy = "coverage"`, map-aware coverage: on an empty region it is a
/// pattern, covering everything but its turn zones in one pass (at most
/// what the zamboni may leave there), from any number of vehicles.
#[test]
fn map_aware_coverage_covers_an_empty_region_in_one_pass_but_its_turn_zones() {
    let (r, w) = (turn_radius(), 8.0);
    for n in 1..=5usize {
        let steps = one_pass_plus_a_quarter(n);
        let missed = never_sensed(&empty_region(n, "coverage"), steps);
        // The zamboni's bound on its turn zones (above): two corners of
        // (r + W/2)^2 (1 - pi/4) cells per lane.
        let lanes = n * (200.0 / n as f64 / w).ceil() as usize;
        let corner = (r + w / 2.0).powi(2) * (1.0 - std::f64::consts::FRAC_PI_4);
        let bound = 2.0 * lanes as f64 * corner / 40_000.0;
        assert!(
            missed <= bound,
            "{n} vehicles: {:.2} % never sensed, bound {:.2} %",
            100.0 * missed,
            100.0 * bound
        );
    }
}

/// The fraction of vehicle-steps of `steps` flown more than `inset` inside
/// the band `y0..y1`.
fn share_inside(o: &coop_core::scenario::SearchOptions, steps: u64, y0: f64, y1: f64) -> f64 {
    let mut sim = SearchSim::new(o, "pattern", 0);
    let mut inside = 0usize;
    let n = sim.vehicles.len();
    for _ in 0..steps {
        sim.step();
        inside += sim
            .vehicles
            .iter()
            .filter(|v| v.pose.pos.y > y0 && v.pose.pos.y < y1)
            .count();
    }
    inside as f64 / (n as u64 * steps) as f64
}

/// A region whose middle third is known (certainty 0.95, over
/// `skip_known`): map-aware coverage flies the two unknown bands and
/// crosses the known one only to get from one to the other, where the
/// zamboni's lanes cross it every pass; and it senses the unknown bands at
/// least as fast.
#[test]
fn map_aware_coverage_leaves_what_its_map_knows() {
    let known = |strategy: &str| {
        let mut o = empty_region(2, strategy);
        o.map.learning_rate = 0.5;
        o.map.polygons = vec![coop_core::map::PolygonOptions {
            certainty: 0.95,
            vertices: vec![[0.0, 70.0], [200.0, 70.0], [200.0, 130.0], [0.0, 130.0]],
        }];
        o
    };
    // Over the time the zamboni takes for a pass (13 lanes of 177 and
    // their turns in each 100-wide sector: about 1300 steps).
    let steps = 1300;
    // Well inside the band: more than a turn radius and half a swath.
    let inset = turn_radius() + 4.0;
    let aware = share_inside(&known("coverage"), steps, 70.0 + inset, 130.0 - inset);
    let zamboni = share_inside(&known("zamboni"), steps, 70.0 + inset, 130.0 - inset);
    assert!(
        aware < 0.05,
        "coverage spent {:.1} % in the known band",
        100.0 * aware
    );
    assert!(zamboni > 0.12, "the zamboni spent {:.1} %", 100.0 * zamboni);
    let left = |strategy: &str| {
        let mut sim = SearchSim::new(&known(strategy), "pattern", 0);
        for _ in 0..steps {
            sim.step();
        }
        sim.uncertainty_pct()
    };
    let (aware, zamboni) = (left("coverage"), left("zamboni"));
    assert!(
        aware < zamboni,
        "coverage left {aware} %, the zamboni {zamboni} %"
    );
}

/// Map-aware coverage re-divides the region by itself when a loss becomes
/// known (no `redivide` needed): vehicle 1 of 2 lost at step 5, and the
/// steps one vehicle needs for the whole region.
#[test]
fn map_aware_coverage_takes_over_a_lost_vehicles_sector_by_itself() {
    let mut o = empty_region(2, "coverage");
    o.losses = Some(coop_core::search::options::LossOptions {
        at: vec![coop_core::search::options::LossAt {
            vehicle: 1,
            step: 5,
        }],
        hazard: 0.0,
    });
    let missed = never_sensed(&o, one_pass_plus_a_quarter(1));
    assert!(missed < 0.10, "{:.1} % never sensed", 100.0 * missed);
}

/// The same bytes on one and two threads, with a loss (the survivors lay
/// their sectors again) and a lossy channel.
#[test]
fn map_aware_coverage_is_the_same_on_one_and_two_threads() {
    let s = crate::common::load_with(
        "robustness.toml",
        &[
            ("variants.cooperative.strategy", "\"coverage\""),
            ("comms.loss", "0.3"),
        ],
    );
    let one = crate::common::log_and_summary(&s, 4, Some(400), 1);
    let two = crate::common::log_and_summary(&s, 4, Some(400), 2);
    assert!(one.0 == two.0, "the logs differ");
    assert_eq!(one.1, two.1);
}

#[test]
fn map_aware_coverage_options_are_checked_naming_the_key() {
    let path = crate::common::scenario("high_uncertainty_2.toml");
    let path = path.to_str().unwrap();
    for (set, expect) in [
        (
            "variants.cooperative.coverage={ skip_known = 0.0 }",
            "variants.cooperative.coverage.skip_known",
        ),
        (
            "variants.cooperative.coverage={ skip_known = 1.5 }",
            "variants.cooperative.coverage.skip_known",
        ),
        (
            "variants.cooperative.coverage={ stretch = 0.25 }",
            "variants.cooperative.coverage.stretch",
        ),
        (
            "variants.cooperative.coverage={ skip = 0.5 }",
            "variants.cooperative.coverage.skip",
        ),
    ] {
        crate::common::assert_refused(
            &[
                "validate",
                path,
                "--set",
                "variants.cooperative.strategy=\"coverage\"",
                "--set",
                set,
            ],
            expect,
        );
    }
    // On a variant that does not fly it.
    crate::common::assert_refused(
        &[
            "validate",
            path,
            "--set",
            "variants.cooperative.coverage={ stretch = 8.0 }",
        ],
        "not `coverage`",
    );
}
