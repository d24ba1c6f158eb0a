//! Discrete targets: detection with p_d and p_fa, each vehicle's target
//! map, moving targets, the metrics, and the bad input they can bring.

use crate::common;

use coop_core::search::SearchSim;
use coop_core::{RunOptions, Scenario};

const TARGETS: &str = r#"
[targets]
p_d = 0.9
p_fa = 0.001
draw = { count = 6, priority = [1, 3] }
motion = { kind = "random_walk", sigma = 0.5 }
diffusion = 0.01

[[targets.list]]
x = 30.0
y = 25.0
priority = 3
"#;

fn with_targets(extra: &str) -> String {
    // Before the first variant table, so the keys land in `[targets]`.
    let at = common::SMALL_SEARCH
        .find("[variants.")
        .expect("variants in the base");
    format!(
        "{}{extra}\n{}",
        &common::SMALL_SEARCH[..at],
        &common::SMALL_SEARCH[at..]
    )
}

fn search(text: &str) -> coop_core::scenario::SearchOptions {
    match Scenario::load(text, &[]).unwrap() {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

fn first_problem(text: &str) -> (String, Option<usize>, String) {
    let e = Scenario::load(text, &[]).expect_err("the scenario must be refused");
    let p = &e.problems[0];
    (p.path.clone(), p.line, p.message.clone())
}

#[test]
fn watching_for_targets_changes_no_move() {
    // The targets are observed, not acted on: every path and every search
    // metric are those of the same scenario without them.
    let plain = search(common::SMALL_SEARCH);
    let watched = search(&with_targets(TARGETS));
    for variant in ["cooperative", "standard", "random"] {
        let mut a = SearchSim::new(&plain, variant, 3);
        let mut b = SearchSim::new(&watched, variant, 3);
        for _ in 0..60 {
            a.step();
            b.step();
            for (x, y) in a.vehicles.iter().zip(&b.vehicles) {
                assert_eq!(x.pose, y.pose, "{variant}");
            }
            assert_eq!(a.uncertainty_pct(), b.uncertainty_pct());
            assert_eq!(a.overlap_pct(), b.overlap_pct());
        }
        assert!(a.targets().is_none());
        assert_eq!(b.targets().unwrap().truth().targets.len(), 7);
    }
}

#[test]
fn a_perfect_sensor_reports_the_target_under_the_first_sweep() {
    // Vehicle 0 starts at (10, 30) heading east (jitter off): its first
    // sweep covers (11, 30).
    let text = with_targets(
        "[targets]\np_d = 1.0\np_fa = 0.0\nlist = [{ x = 11.5, y = 30.5, priority = 2 }]\n",
    )
    .replace("start_jitter = 3.0", "start_jitter = 0.0")
    .replace("heading_jitter_deg = 10.0", "heading_jitter_deg = 0.0");
    let o = search(&text);
    let mut sim = SearchSim::new(&o, "random", 0);
    sim.step();
    let t = sim.targets().unwrap();
    assert_eq!(t.detected_at(), &[Some(1)]);
    assert_eq!(t.first_detection_step(), Some(1));
    assert_eq!(t.false_alarms(), 0);
    let cell = 30 * 60 + 11;
    assert_eq!(t.map(0).get(cell), 1.0);
    assert_eq!(t.tracks(0).collect::<Vec<_>>(), vec![cell]);
    // Vehicle 1 never looked there: its target map is still the prior.
    assert_eq!(t.map(1).get(cell), 0.01);
    let m = sim.metrics();
    assert_eq!(m["targets_detected"], 1);
    assert_eq!(m["false_alarms"], 0);
    assert_eq!(m["first_detection_step"], 1);
}

#[test]
fn target_metrics_series_and_arrays_and_none_without_targets() {
    let run = |text: &str, threads| {
        coop_core::run(
            &Scenario::load(text, &[]).unwrap(),
            &RunOptions {
                seed: Some(5),
                threads,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let plain = run(common::SMALL_SEARCH, 1);
    for v in &plain.variants {
        assert_eq!(v.final_metrics["targets_detected"], 0);
        assert_eq!(v.final_metrics["false_alarms"], 0);
        assert!(v.final_metrics["first_detection_step"].is_null());
        assert!(!v.arrays.contains_key("target_map"));
    }
    let text = with_targets(TARGETS);
    let one = run(&text, 1);
    let two = run(&text, 2);
    assert_eq!(
        one.summary().to_string(),
        two.summary().to_string(),
        "the same bytes on 1 or 2 threads"
    );
    for v in &one.variants {
        assert_eq!(v.arrays["target_tracks"].shape, vec![7, 61, 2]);
        assert_eq!(v.arrays["target_map"].shape, vec![3, 50, 60]);
        assert_eq!(v.arrays["target_priority"].data[0], 3.0);
        // Random walks move the targets, the same way in every variant.
        let tracks = &v.arrays["target_tracks"].data;
        assert_ne!(tracks[0..2], tracks[120..122]);
        assert_eq!(tracks, &one.variants[0].arrays["target_tracks"].data);
        // The series end at the final values and never fall.
        let final_detected = v.final_metrics["targets_detected"].as_u64().unwrap();
        match &v.series["targets_detected"] {
            coop_core::record::Column::Int(s) => {
                assert_eq!(*s.last().unwrap(), final_detected);
                assert!(s.windows(2).all(|w| w[0] <= w[1]));
                assert_eq!(s[0], 0);
            }
            _ => panic!("targets_detected is an integer series"),
        }
        let steps = &v.arrays["target_detected_step"].data;
        assert_eq!(
            steps.iter().filter(|&&k| k >= 0.0).count() as u64,
            final_detected
        );
    }
}

#[test]
fn bad_target_input_names_the_key() {
    let cases: &[(&str, &str)] = &[
        (
            "[targets]\nlist = [{ x = 1, y = 1, priorty = 2 }]",
            "targets.list[0].priorty",
        ),
        (
            "[targets]\np_d = 1.5\nlist = [{ x = 1, y = 1 }]",
            "targets.p_d",
        ),
        (
            "[targets]\np_fa = -0.1\nlist = [{ x = 1, y = 1 }]",
            "targets.p_fa",
        ),
        (
            "[targets]\np_d = 0.1\np_fa = 0.2\nlist = [{ x = 1, y = 1 }]",
            "targets.p_d",
        ),
        ("[targets]\nlist = [{ x = 61, y = 1 }]", "targets.list[0]"),
        (
            "[targets]\nlist = [{ x = 1, y = 1, priority = 0 }]",
            "targets.list[0].priority",
        ),
        ("[targets]\np_d = 0.9", "targets"),
        (
            "[targets]\nlist = [{ x = 1, y = 1, velocity = [1, 0] }]",
            "targets.list[0].velocity",
        ),
        (
            "[targets]\ndraw = { count = 2, priority = [3, 1] }",
            "targets.draw.priority",
        ),
        (
            "[targets]\ndraw = { count = 2 }\nmotion = { kind = \"teleport\" }",
            "targets.motion.kind",
        ),
        (
            "[targets]\ndraw = { count = 2 }\nmotion = { kind = \"random_walk\", sigma = -1 }",
            "targets.motion.sigma",
        ),
        (
            "[targets]\ndraw = { count = 2 }\ninitial_probability = 0",
            "targets.initial_probability",
        ),
        ("[targets]\ndraw = { count = 200000 }", "targets.draw.count"),
    ];
    for (extra, key) in cases {
        let (path, line, msg) = first_problem(&with_targets(extra));
        assert_eq!(&path, key, "for `{extra}`: {msg}");
        assert!(line.is_some(), "no line for `{extra}`: {msg}");
    }
    let place = "[targets]\ndraw = { count = 2 }\n";
    let engage_cases: &[(String, &str)] = &[
        (
            format!("{place}[engage]\nfuel = -1\nreserve = 1"),
            "engage.fuel",
        ),
        (
            format!("{place}[engage]\nfuel = 10\nreserve = 1\nburn = -1"),
            "engage.burn",
        ),
        (
            format!("{place}[engage]\nfuel = 10\nreserve = 1\nturn_burn = -0.5"),
            "engage.turn_burn",
        ),
        ("[engage]\nfuel = 10\nreserve = 1".to_string(), "engage"),
    ];
    for (extra, key) in engage_cases {
        let (path, line, msg) = first_problem(&with_targets(extra));
        assert_eq!(&path, key, "for `{extra}`: {msg}");
        assert!(line.is_some(), "no line for `{extra}`: {msg}");
    }
    // A weight for a term the variant cannot compute.
    let weighted = |w: &str| {
        common::SMALL_SEARCH.replacen(
            "[variants.cooperative]\nstrategy = \"planner\"",
            &format!("[variants.cooperative]\nstrategy = \"planner\"\nweights = {w}"),
            1,
        )
    };
    let (path, _, msg) = first_problem(&weighted("{ S1 = 0.5, SE1 = 0.5 }"));
    assert_eq!(path, "variants.cooperative.weights.SE1");
    assert!(msg.contains("no [targets]"), "{msg}");
    let (path, _, msg) = first_problem(&weighted("{ S1 = 0.5, EC1 = 0.5 }"));
    assert_eq!(path, "variants.cooperative.weights.EC1", "{msg}");
    let with_place = with_targets(place);
    let e1 = with_place.replacen(
        "[variants.cooperative]\nstrategy = \"planner\"",
        "[variants.cooperative]\nstrategy = \"planner\"\nweights = { S1 = 0.5, E1 = 0.5 }",
        1,
    );
    let (path, _, msg) = first_problem(&e1);
    assert_eq!(path, "variants.cooperative.weights.E1");
    assert!(msg.contains("no [engage]"), "{msg}");
    // The CLI: exit code 2, the key named.
    let dir = common::tempdir();
    let f = dir.path().join("t.toml");
    std::fs::write(
        &f,
        with_targets("[targets]\np_fa = 2\ndraw = { count = 1 }"),
    )
    .unwrap();
    common::assert_refused(&["validate", f.to_str().unwrap()], "targets.p_fa");
}

#[test]
fn forty_vehicles_deciding_in_parallel_give_the_same_bytes_on_one_or_two_threads() {
    // From 32 vehicles decisions run in parallel, each reading its own
    // target knowledge; looks, fuel and engagements stay in id order.
    let text = std::fs::read_to_string(common::scenario("search_engage.toml")).unwrap();
    let starts: Vec<String> = (0..40)
        .map(|i| format!("[{:.1}, 10.0, 90.0]", 5.0 + 4.5 * f64::from(i)))
        .collect();
    let s = Scenario::load(
        &text,
        &[
            ("vehicles.count".into(), "40".into()),
            ("vehicles.start".into(), format!("[{}]", starts.join(", "))),
            ("engage.fuel".into(), "120".into()),
            ("engage.reserve".into(), "60".into()),
        ],
    )
    .unwrap();
    let run = |threads| {
        coop_core::run(
            &s,
            &RunOptions {
                seed: Some(3),
                steps: Some(150),
                threads,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.summary().to_string(), two.summary().to_string());
    let last = &one.variants[3].final_metrics;
    assert!(last["targets_engaged"].as_u64().unwrap() > 0, "{last:?}");
}

#[test]
fn the_run_table_leaves_out_metrics_the_scenario_cannot_change_and_json_keeps_them() {
    let path = common::scenario("low_uncertainty.toml");
    let p = path.to_str().unwrap();
    let table = common::coop_run(&["run", p, "--steps", "5"]);
    assert!(table.status.success());
    let text = String::from_utf8_lossy(&table.stdout);
    let header = text.lines().nth(1).unwrap();
    assert!(
        header.contains("uncertainty_pct") && header.contains("overlap_pct"),
        "{header}"
    );
    for idle in [
        "targets_detected",
        "false_alarms",
        "fuel_left_min",
        "vehicles_lost",
    ] {
        assert!(!header.contains(idle), "{header}");
    }
    let json = common::coop_run(&["run", p, "--steps", "5", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let f = &v["variants"]["cooperative"]["final"];
    assert_eq!(f["targets_detected"], 0);
    assert!(f["fuel_left_min"].is_null());
    // With targets and fuel, the columns are there.
    let engage = common::scenario("search_engage.toml");
    let o = common::coop_run(&["run", engage.to_str().unwrap(), "--steps", "5"]);
    let text = String::from_utf8_lossy(&o.stdout);
    let header = text.lines().nth(1).unwrap();
    for k in [
        "targets_detected",
        "targets_engaged",
        "fuel_left_min",
        "vehicles_lost",
    ] {
        assert!(header.contains(k), "{header}");
    }
}

#[test]
fn a_log_of_many_static_targets_updates_only_what_changed_and_reads_back_whole() {
    use coop_core::record::decode::read_arrays;
    use coop_core::record::mcap::write_log;
    for motion in [
        "{ kind = \"static\" }",
        "{ kind = \"random_walk\", sigma = 0.5 }",
    ] {
        let s = common::load_with(
            "search_engage.toml",
            &[
                ("targets.draw", "{ count = 400, priority = [1, 3] }"),
                ("targets.motion", motion),
            ],
        );
        let steps = 120;
        let r = coop_core::run(
            &s,
            &RunOptions {
                steps: Some(steps),
                log: true,
                ..Default::default()
            },
        )
        .unwrap();
        let mut bytes = std::io::Cursor::new(Vec::new());
        write_log(&mut bytes, &r).unwrap();
        let (_, decoded) = read_arrays(bytes.get_ref(), None).unwrap();
        for v in &r.variants {
            let d = &decoded[&v.name];
            let back: std::collections::BTreeMap<_, _> = d
                .target_arrays(coop_core::record::foxglove::LOG_START_NS, 1_000_000_000)
                .into_iter()
                .collect();
            for key in [
                "target_tracks",
                "target_priority",
                "target_detected_step",
                "engagements",
            ] {
                assert_eq!(back[key].shape, v.arrays[key].shape, "{} {key}", v.name);
                assert_eq!(
                    back[key].data, v.arrays[key].data,
                    "{} {key} ({motion})",
                    v.name
                );
            }
            // Static targets: the first scene draws all 400, later ones only
            // the few that changed; moving ones are drawn every step.
            let targets: Vec<&coop_core::record::LogMessage> = v
                .log
                .iter()
                .filter(|m| m.topic == coop_core::record::Topic::Targets)
                .collect();
            let first = targets[0].data.len();
            let rest: usize = targets[1..].iter().map(|m| m.data.len()).sum();
            if motion.contains("static") {
                assert!(targets.len() > 1, "{}: something changed", v.name);
                assert!(
                    rest < first,
                    "{}: {rest} bytes of updates against {first}",
                    v.name
                );
            } else {
                assert_eq!(targets.len() as u64, steps + 1);
            }
        }
    }
}

/// `targets.motion = { kind = "drift" }` with `targets.predict`: the
/// prediction changes only what vehicles believe, so a variant that reads
/// no target map flies the same with and without it, while the target
/// maps, and the variants that read them, differ; `predict` without a
/// drift is refused, naming the key.
#[test]
fn predicting_a_drift_changes_beliefs_not_the_world() {
    let text = std::fs::read_to_string(crate::common::scenario("search_engage.toml")).unwrap();
    let run = |predict: bool| {
        let set = [
            (
                "targets.motion".to_owned(),
                "{ kind = \"drift\", current = [0.5, 0.2], diffusion = 0.2 }".to_owned(),
            ),
            ("targets.predict".to_owned(), predict.to_string()),
        ];
        let s = coop_core::Scenario::load(&text, &set).unwrap();
        coop_core::run(
            &s,
            &coop_core::RunOptions {
                steps: Some(150),
                threads: 1,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (plain, predicted) = (run(false), run(true));
    let variant = |r: &coop_core::record::RunResult, n: &str| {
        r.variants.iter().find(|v| v.name == n).unwrap().clone()
    };
    let (a, b) = (
        variant(&plain, "search_only"),
        variant(&predicted, "search_only"),
    );
    assert_eq!(a.arrays["trajectories"].data, b.arrays["trajectories"].data);
    assert_eq!(
        a.arrays["target_tracks"].data, b.arrays["target_tracks"].data,
        "the same world"
    );
    assert_ne!(
        a.arrays["target_map"].data, b.arrays["target_map"].data,
        "other beliefs"
    );
    let (c, d) = (variant(&plain, "se1"), variant(&predicted, "se1"));
    assert_ne!(c.arrays["trajectories"].data, d.arrays["trajectories"].data);
    crate::common::assert_refused(
        &[
            "validate",
            crate::common::scenario("search_engage.toml")
                .to_str()
                .unwrap(),
            "--set",
            "targets.predict=true",
        ],
        "targets.predict",
    );
}

/// search_engage.toml with two recharging bases (`engage.bases`), every
/// variant's strategy replaced by `strategy` (`None`: as shipped).
fn with_bases(strategy: Option<&str>, bases: bool) -> coop_core::Scenario {
    let mut set = vec![];
    if bases {
        set.push((
            "engage.bases".to_owned(),
            "[[100.0, 100.0], [20.0, 180.0]]".to_owned(),
        ));
        set.push(("engage.recharge_steps".to_owned(), "25".to_owned()));
    }
    if let Some(s) = strategy {
        for v in ["search_only", "se1", "se1_e1", "se1_e1_ec1"] {
            set.push((format!("variants.{v}.strategy"), format!("\"{s}\"")));
        }
    }
    let text = std::fs::read_to_string(crate::common::scenario("search_engage.toml")).unwrap();
    coop_core::Scenario::load(&text, &set).unwrap()
}

/// `engage.bases`: 1200 steps need three budgets of 400 fuel. With bases
/// no vehicle of any strategy is lost for fuel, every vehicle recharges at
/// least twice (those that commit to a target with E1 stop there), each
/// recharge lasts `recharge_steps` without a move, on the base; without
/// bases the vehicles that do not engage are all lost.
#[test]
fn a_vehicle_with_a_base_never_runs_out_of_fuel() {
    let bases = [[100.0, 100.0], [20.0, 180.0]];
    for strategy in [None, Some("zamboni"), Some("coverage"), Some("random")] {
        let run = |b: bool| {
            coop_core::run(
                &with_bases(strategy, b),
                &coop_core::RunOptions {
                    steps: Some(1200),
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let (with, without) = (run(true), run(false));
        for (v, w) in with.variants.iter().zip(&without.variants) {
            let name = format!("{strategy:?}/{}", v.name);
            let lost = |x: &coop_core::record::VariantResult| {
                x.final_metrics["vehicles_lost"].as_u64().unwrap()
            };
            assert_eq!(lost(v), 0, "{name}: lost with bases");
            // Vehicles that engaged a target stopped there (E1).
            let mut engaging: Vec<usize> = v.arrays["engagements"]
                .data
                .chunks(4)
                .map(|row| row[1] as usize)
                .collect();
            engaging.sort_unstable();
            engaging.dedup();
            let engaged = engaging.len() as u64;
            let r = &v.arrays["recharges"];
            let mut per = [0; 5];
            let t = &v.arrays["trajectories"];
            let len = t.shape[1];
            for row in r.data.chunks(4) {
                let (landed, i, base, resumed) = (row[0], row[1] as usize, row[2] as usize, row[3]);
                per[i] += 1;
                let at = |k: usize| [t.data[2 * (i * len + k)], t.data[2 * (i * len + k) + 1]];
                let p = at(landed as usize);
                let d = ((p[0] - bases[base][0]).powi(2) + (p[1] - bases[base][1]).powi(2)).sqrt();
                assert!(d <= 4.0, "{name}: landed {d} from its base");
                if resumed >= 0.0 {
                    assert_eq!(resumed - landed, 25.0, "{name}");
                    for k in landed as usize..=resumed as usize {
                        assert_eq!(at(k), p, "{name}: vehicle {i} moved while recharging");
                    }
                }
            }
            let twice = per.iter().filter(|&&n| n >= 2).count() as u64;
            assert!(
                twice + engaged >= 5,
                "{name}: recharges per vehicle {per:?}, {engaged} engaged"
            );
            assert_eq!(
                v.final_metrics["recharges"].as_u64().unwrap(),
                r.shape[0] as u64
            );
            assert!(!w.final_metrics.contains_key("recharges"));
            assert!(!w.arrays.contains_key("recharges"));
            if engaged == 0 {
                assert_eq!(lost(w), 5, "{name}: without bases all run dry");
            }
        }
    }
}

#[test]
fn recharging_is_the_same_on_one_and_two_threads_and_its_log_counts_it() {
    let s = with_bases(None, true);
    let one = crate::common::log_and_summary(&s, 2, Some(500), 1);
    let two = crate::common::log_and_summary(&s, 2, Some(500), 2);
    assert!(one.0 == two.0, "the logs differ");
    assert_eq!(one.1, two.1);
    // The metrics messages carry the count, with bases only.
    let count = |bytes: &[u8]| {
        let log = coop_core::record::mcap::read_log(bytes, true).unwrap();
        let metrics: Vec<usize> = (0..log.channels.len())
            .filter(|&c| log.channels[c].topic.ends_with("/metrics"))
            .collect();
        let last = log
            .messages
            .iter()
            .filter(|m| metrics.contains(&m.channel))
            .filter_map(|m| {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                v.get("recharges").map(|r| r.as_u64().unwrap())
            })
            .max();
        last
    };
    assert!(
        count(&one.0).is_some_and(|n| n > 0),
        "the log counts recharges"
    );
    let plain = crate::common::log_and_summary(&with_bases(None, false), 2, Some(100), 1);
    assert_eq!(count(&plain.0), None, "and a log without bases does not");
}

#[test]
fn bases_are_checked_naming_the_key() {
    let path = crate::common::scenario("search_engage.toml");
    let path = path.to_str().unwrap();
    for (set, expect) in [
        (vec!["engage.bases=[[10.0, 10.0]]"], "engage.recharge_steps"),
        (vec!["engage.recharge_steps=5"], "engage.recharge_steps"),
        (
            vec!["engage.bases=[[10.0, 250.0]]", "engage.recharge_steps=5"],
            "engage.bases[0]",
        ),
        (
            vec!["engage.bases=[[10.0, 10.0]]", "engage.recharge_steps=0"],
            "engage.recharge_steps",
        ),
    ] {
        let mut args = vec!["validate", path];
        for s in &set {
            args.push("--set");
            args.push(s);
        }
        crate::common::assert_refused(&args, expect);
    }
}
