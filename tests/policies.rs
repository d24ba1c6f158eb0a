//! The open engine: strategies as policies, cost terms by name, and
//! variants driven from outside through observations and actions.

use crate::common;

use coop_core::map::SearchMap;
use coop_core::search::cost::j_s1;
use coop_core::search::{SearchOptions, SearchSim};
use coop_core::Scenario;

fn load(path: &str, overrides: &[(&str, &str)]) -> SearchOptions {
    let text = std::fs::read_to_string(common::scenario(path)).expect("scenario");
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    match Scenario::load(&text, &o).expect("valid") {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

fn poses(sim: &SearchSim) -> Vec<[u64; 3]> {
    sim.vehicles
        .iter()
        .map(|v| {
            [
                v.pose.pos.x.to_bits(),
                v.pose.pos.y.to_bits(),
                v.pose.heading.to_bits(),
            ]
        })
        .collect()
}

/// Drives `variant` with the planner's argmax of each observation and
/// checks every step against the variant run by its own strategy.
fn argmax_reproduces(o: &SearchOptions, variant: &str, steps: u64) {
    let mut own = SearchSim::new(o, variant, 3);
    let mut driven = SearchSim::setup(o, variant, 3).driven(true).build();
    for _ in 0..steps {
        let obs = driven.observe();
        let actions: Vec<i64> = (0..obs.vehicles.len())
            .map(|i| obs.planner_action(i))
            .collect();
        driven.step_with(&actions).expect("feasible actions");
        own.step();
        assert_eq!(poses(&driven), poses(&own), "step {}", own.step_index());
    }
    assert_eq!(driven.team_map().values(), own.team_map().values());
    assert_eq!(driven.metrics(), own.metrics());
}

#[test]
fn the_planners_argmax_of_the_observation_is_the_planner() {
    let o = load("high_uncertainty_5.toml", &[]);
    argmax_reproduces(&o, "cooperative", 400);
    // Per-vehicle maps over a lossy channel, and the turn penalty as a term.
    let o = load(
        "high_uncertainty_5.toml",
        &[
            ("comms.loss", "0.3"),
            ("planner.turn_penalty", "0.2"),
            ("vehicles.headings", "5"),
        ],
    );
    let obs = SearchSim::setup(&o, "cooperative", 0)
        .driven(true)
        .build()
        .observe();
    assert_eq!(obs.term_names, ["S1", "S2", "C1", "turn"]);
    argmax_reproduces(&o, "cooperative", 300);
}

#[test]
fn observations_report_the_planners_terms() {
    let o = load("high_uncertainty_5.toml", &[]);
    let mut sim = SearchSim::setup(&o, "cooperative", 0).driven(true).build();
    for _ in 0..50 {
        sim.step_with(&[-1; 5]).unwrap();
    }
    let obs = sim.observe();
    let (m, t) = (obs.m, obs.term_count());
    assert_eq!((obs.vehicles.len(), m, t), (5, 3, 3));
    assert_eq!(obs.step, 50);
    assert_eq!(obs.weights, [0.3125, 0.375, 0.3125].repeat(5));
    for i in 0..5 {
        // The pose chosen from is the last planned one, q = 3 steps ahead.
        let plan = sim.vehicles[i].plan.back().unwrap();
        assert_eq!(obs.pose[i], [plan.pos.x, plan.pos.y, plan.heading]);
        let map = sim.known_map(i);
        let mut region = Default::default();
        let feasible: Vec<usize> = (0..m).filter(|&j| obs.feasible[i * m + j]).collect();
        for &j in &feasible {
            let c = obs.candidates[i * m + j];
            let s1 = j_s1(
                &map,
                coop_core::geom::Vec2::new(obs.pose[i][0], obs.pose[i][1]),
                coop_core::geom::Vec2::new(c[0], c[1]),
                o.vehicles.swath,
                &mut region,
            );
            assert_eq!(obs.raw_terms[(i * m + j) * t], s1);
        }
        // S1 and S2 normalise to a maximum of 1 (or all zero); C1's best is 1.
        for k in 0..3 {
            let max = feasible
                .iter()
                .map(|&j| obs.terms[(i * m + j) * t + k])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(max == 1.0 || (k < 2 && max == 0.0), "term {k}: {max}");
        }
        for j in (0..m).filter(|&j| !obs.feasible[i * m + j]) {
            assert!(obs.terms[(i * m + j) * t].is_nan());
        }
    }
    // Observing changes nothing.
    let again = sim.observe();
    assert_eq!(again, obs);
}

#[test]
fn bad_actions_name_the_vehicle_and_the_step_and_change_nothing() {
    // A vehicle at the right edge heading out: turning toward the wall is
    // infeasible.
    let o = load(
        "high_uncertainty_5.toml",
        &[(
            "vehicles.start",
            "[[5, 5, 0], [50, 50, 0], [100, 100, 0], [150, 150, 0], [199, 100, 0]]",
        )],
    );
    let mut sim = SearchSim::setup(&o, "cooperative", 0).driven(true).build();
    sim.step_with(&[-1; 5]).unwrap();
    let before = poses(&sim);
    let e = sim.step_with(&[-1; 4]).unwrap_err();
    assert_eq!((e.step, e.vehicle), (1, None));
    assert!(e.to_string().contains("4 actions for 5"), "{e}");
    let e = sim.step_with(&[-1, 3, -1, -1, -1]).unwrap_err();
    assert_eq!((e.step, e.vehicle), (1, Some(1)));
    assert!(
        e.to_string().starts_with("step 1, vehicle 1: action 3"),
        "{e}"
    );
    let e = sim.step_with(&[-1, -2, -1, -1, -1]).unwrap_err();
    assert_eq!(e.vehicle, Some(1));
    let obs = sim.observe();
    let (i, j) = (0..5)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .find(|&(i, j)| !obs.feasible[i * 3 + j])
        .expect("a vehicle near a wall has an infeasible candidate");
    let mut actions = vec![-1; 5];
    actions[i] = j as i64;
    let e = sim.step_with(&actions).unwrap_err();
    assert_eq!(e.vehicle, Some(i));
    assert!(e.to_string().contains("not feasible"), "{e}");
    assert_eq!(poses(&sim), before);
    assert_eq!(sim.step_index(), 1);
}

fn with_variant(extra: &str) -> SearchOptions {
    let text = format!("{}\n{extra}", common::SMALL_SEARCH);
    match Scenario::load(&text, &[]).expect("valid") {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

#[test]
fn an_external_variant_runs_only_driven() {
    let o = with_variant("[variants.mine]\nstrategy = \"external\"\n");
    let mut sim = SearchSim::setup(&o, "mine", 0).driven(true).build();
    assert!(sim.is_external());
    let e = sim.step_with(&[-1, -1, -1]).unwrap_err();
    assert!(e.to_string().contains("external"), "{e}");
    for _ in 0..60 {
        let obs = sim.observe();
        let a: Vec<i64> = (0..3).map(|i| obs.planner_action(i)).collect();
        sim.step_with(&a).unwrap();
    }
    let ctl = coop_core::Control::quiet(false);
    let e = coop_core::run::search::run_variant(&o, "mine", 0, 10, &ctl).unwrap_err();
    assert!(e.to_string().contains("strategy = \"external\""), "{e}");
    let file = common::tempdir();
    let path = file.path().join("external.toml");
    std::fs::write(
        &path,
        format!(
            "{}\n[variants.mine]\nstrategy = \"external\"\n",
            common::SMALL_SEARCH
        ),
    )
    .unwrap();
    for cmd in ["run", "sweep"] {
        let out = common::coop_run(&[cmd, path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert!(
            err.contains("variants.mine.strategy") && err.contains("Python"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

#[test]
fn greedy_flies_the_most_s1_gain() {
    let mut o = with_variant("[variants.greedy]\nstrategy = \"greedy\"\n");
    // No messages: each vehicle's map changes only by its own sensing.
    o.comms.period = 1_000_000;
    let mut sim = SearchSim::new(&o, "greedy", 1);
    let kin = coop_core::search::vehicle::Kinematics::new(
        o.vehicles.speed,
        o.vehicles.dt,
        o.vehicles.turn_limit_deg.to_radians(),
        o.vehicles.headings as usize,
        o.region.width,
        o.region.height,
    );
    let mut cands = Vec::new();
    let mut region = Default::default();
    for _ in 0..60 {
        let k = sim.step_index();
        let before: Vec<_> = (0..3)
            .map(|i| {
                let v = &sim.vehicles[i];
                kin.candidates(v.pose, &mut cands);
                let map = sim.known_map(i);
                cands
                    .iter()
                    .filter(|c| c.feasible)
                    .map(|c| {
                        (
                            c.pose,
                            j_s1(&map, v.pose.pos, c.pose.pos, o.vehicles.swath, &mut region),
                        )
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        sim.step();
        for (i, gains) in before.iter().enumerate() {
            if gains.is_empty() {
                continue;
            }
            let best = gains.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
            let flown = gains
                .iter()
                .find(|g| g.0 == sim.vehicles[i].pose)
                .expect("greedy flies a candidate");
            assert_eq!(flown.1, best, "vehicle {i} at step {k}");
        }
    }
}

#[test]
fn weights_by_term_name() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_5.toml")).unwrap();
    let ctl = coop_core::Control::quiet(false);
    let run = |o: &[(String, String)]| match Scenario::load(&text, o).unwrap() {
        Scenario::Search(o) => coop_core::run::search::run_variant(&o, "cooperative", 0, 300, &ctl)
            .unwrap()
            .arrays["trajectories"]
            .data
            .clone(),
        Scenario::Swarm(_) => unreachable!(),
    };
    let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
    // The table in any order is the shorthand.
    assert_eq!(
        run(&set("planner.weights", "[0.25, 0.25, 0.5]")),
        run(&set(
            "planner.weights",
            "{ C1 = 0.5, S2 = 0.25, S1 = 0.25 }"
        ))
    );
    // The weights do steer: other weights, and a turn penalty, fly elsewhere.
    let base = run(&set("planner.weights", "[0.25, 0.25, 0.5]"));
    assert_ne!(base, run(&set("planner.weights", "{ S1 = 1.0 }")));
    assert_ne!(
        base,
        run(&set(
            "planner.weights",
            "{ S1 = 0.25, S2 = 0.25, C1 = 0.5, turn = 0.3 }"
        ))
    );
    // Naming `turn` is the turn penalty.
    assert_eq!(
        run(&set(
            "planner.weights",
            "{ S1 = 0.25, S2 = 0.25, C1 = 0.5, turn = 0.3 }"
        )),
        run(&[
            ("planner.weights".into(), "[0.25, 0.25, 0.5]".into()),
            ("planner.turn_penalty".into(), "0.3".into()),
        ])
    );
    let problem = |k: &str, v: &str| {
        let e = Scenario::load(&text, &set(k, v)).unwrap_err();
        (e.problems[0].path.clone(), e.problems[0].message.clone())
    };
    let (path, msg) = problem("planner.weights", "{ S1 = 0.5, S3 = 0.5 }");
    assert_eq!(path, "planner.weights.S3");
    assert!(
        msg.contains("unknown term `S3`") && msg.contains("S1, S2, C1, SE1, E1, EC1, turn"),
        "{msg}"
    );
    let (path, msg) = problem("planner.weights", "{ S1 = 0.5, S2 = 0.25 }");
    assert_eq!(path, "planner.weights");
    assert!(msg.contains("sum to 1"), "{msg}");
    let (path, _) = problem("planner.weights", "{ S1 = 1.0, turn = -1 }");
    assert_eq!(path, "planner.weights.turn");
    let (path, msg) = problem("planner.weights", "[0.5, 0.5]");
    assert_eq!(path, "planner.weights");
    assert!(msg.contains("expected 3 numbers"), "{msg}");
}

/// Every strategy a variant can name without Python.
const BUILT_IN: [&str; 6] = [
    "planner",
    "random",
    "zamboni",
    "lawnmower",
    "coverage",
    "greedy",
];

/// Runs every built-in strategy from the given starts and checks that each
/// vehicle stays in the 60 x 50 region of `common::SMALL_SEARCH`.
fn every_strategy_stays_in(extra: &[(String, String)], seed: u64, steps: u64) {
    let mut o: Vec<(String, String)> = BUILT_IN
        .iter()
        .map(|s| (format!("variants.{s}_run.strategy"), format!("\"{s}\"")))
        .collect();
    o.extend_from_slice(extra);
    let s = Scenario::load(common::SMALL_SEARCH, &o).expect("valid");
    let r = coop_core::run(
        &s,
        &coop_core::RunOptions {
            seed: Some(seed),
            steps: Some(steps),
            ..Default::default()
        },
    )
    .expect("runs");
    for v in &r.variants {
        let t = &v.arrays["trajectories"];
        assert!(
            t.data
                .chunks(2)
                .all(|p| (0.0..=60.0).contains(&p[0]) && (0.0..=50.0).contains(&p[1])),
            "{}: left the region ({extra:?})",
            v.name
        );
    }
}

fn starts(s: &[[f64; 3]]) -> Vec<(String, String)> {
    let list: Vec<String> = s
        .iter()
        .map(|[x, y, h]| format!("[{x:?}, {y:?}, {h:?}]"))
        .collect();
    vec![
        ("vehicles.count".into(), s.len().to_string()),
        ("vehicles.start".into(), format!("[{}]", list.join(", "))),
        ("vehicles.start_jitter".into(), "0.0".into()),
        ("vehicles.heading_jitter_deg".into(), "0.0".into()),
    ]
}

#[test]
fn a_vehicle_with_no_feasible_move_falls_back_under_every_strategy() {
    // In a corner heading out, every candidate leaves the region: the issue's
    // reproducers (greedy indexed an empty candidate list).
    every_strategy_stays_in(&starts(&[[1.0, 1.0, 225.0], [59.0, 49.0, 45.0]]), 0, 10);
    let mut fast = starts(&[[1.0, 1.0, 225.0]]);
    fast.push(("vehicles.speed".into(), "5.0".into()));
    every_strategy_stays_in(&fast, 1, 10);
    let o = common::search_options(
        "high_uncertainty_5.toml",
        &[
            ("vehicles.speed", "5"),
            ("variants.g.strategy", "\"greedy\""),
        ],
    );
    let mut sim = SearchSim::new(&o, "g", 0);
    for _ in 0..50 {
        sim.step();
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Starts anywhere, on the edges and in the corners included, at any
    /// heading, speed and turn limit: no strategy panics and none leaves the
    /// region.
    #[test]
    fn every_built_in_strategy_stays_in_the_region_from_any_start(
        seed in 0u64..1_000,
        xs in proptest::collection::vec(
            proptest::prop_oneof![proptest::strategy::Just(0.0), proptest::strategy::Just(1.0),
                proptest::strategy::Just(59.0), proptest::strategy::Just(60.0), 0.0f64..60.0],
            1..4),
        ys in proptest::collection::vec(
            proptest::prop_oneof![proptest::strategy::Just(0.0), proptest::strategy::Just(1.0),
                proptest::strategy::Just(49.0), proptest::strategy::Just(50.0), 0.0f64..50.0],
            3),
        headings in proptest::collection::vec(0.0f64..360.0, 3),
        speed in 0.5f64..8.0,
        turn in 0.0f64..45.0,
        m in 1u32..6,
    ) {
        let s: Vec<[f64; 3]> = xs.iter().enumerate().map(|(i, &x)| [x, ys[i], headings[i]]).collect();
        let mut o = starts(&s);
        o.push(("vehicles.speed".into(), speed.to_string()));
        o.push(("vehicles.turn_limit_deg".into(), turn.to_string()));
        o.push(("vehicles.headings".into(), m.to_string()));
        every_strategy_stays_in(&o, seed, 12);
    }
}
