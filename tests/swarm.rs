//! The swarm engine against section 5 of the chapter.
//!
//! Contracts pinned here, over many seeds, N, M, B, beta and eta:
//! - g_f under partial asynchronism (Lemma 2, Theorem 1): the swarm converges
//!   within B [beta/eta (sum_i (|e^i(0)| - d) - eta) + 2] steps for N = 2, and
//!   within that plus one window of B steps per link beyond the first for
//!   N > 2 (the printed bound alone can be short: see
//!   `theorem_1s_printed_bound_misses_the_pipeline_of_a_synchronous_chain`),
//!   on lines and trees; with no collisions on lines and on trees where only
//!   member 1 leads several followers;
//! - g_a under total asynchronism (Lemma 1): the errors keep shrinking toward
//!   zero, and for N = 2 |e(t)| falls to d from above;
//! - V(t) need not fall at every step (Fig. 1.13(b)) but reaches zero;
//! - a mobile leader is followed, a line or V formation is kept, without
//!   collisions;
//! - outputs have the documented keys and shapes, and every scene validates
//!   against Foxglove's schema in 1, 2, 3 and 4 dimensions;
//! - every impossible scenario value is refused, naming its key, never a panic,
//!   and `coop run` exits with code 2.

use crate::common;

use coop_core::record::{Column, Topic, VariantResult};
use coop_core::{run, RunOptions, Scenario};
use proptest::prelude::*;
use serde_json::Value;

fn load(text: &str) -> Scenario {
    Scenario::load(text, &[]).unwrap_or_else(|e| panic!("{e}\n---\n{text}"))
}

fn run_steps(sc: &Scenario, seed: u64, steps: u64, log: bool) -> Vec<VariantResult> {
    let opts = RunOptions {
        seed: Some(seed),
        steps: Some(steps),
        threads: 1,
        log,
        ..RunOptions::default()
    };
    run(sc, &opts).expect("the run completes").variants
}

fn f(v: &VariantResult, key: &str) -> Value {
    v.final_metrics
        .get(key)
        .cloned()
        .unwrap_or_else(|| panic!("final metric {key} missing"))
}

fn num(v: &VariantResult, key: &str) -> f64 {
    f(v, key)
        .as_f64()
        .unwrap_or_else(|| panic!("{key} = {} is not a number", f(v, key)))
}

fn rows(v: &VariantResult) -> &[Vec<f64>] {
    match &v.series["distances"] {
        Column::Rows(r) => r,
        other => panic!("distances is not rows: {other:?}"),
    }
}

fn floats(v: &VariantResult, key: &str) -> Vec<f64> {
    match &v.series[key] {
        Column::Float(x) => x.iter().map(|v| v.expect("a number")).collect(),
        other => panic!("{key} is not floats: {other:?}"),
    }
}

/// A swarm scenario with one variant `a` and the given tables; w = 0.15 and
/// epsilon = 0.5 unless `swarm` sets them (d is 1).
fn scenario(swarm: &str, rest: &str, variant: &str) -> String {
    let mut body = swarm.to_owned();
    for (key, value) in [("radius", "0.15"), ("sensor_range", "0.5")] {
        if !swarm.contains(key) {
            body.push_str(&format!("\n{key} = {value}"));
        }
    }
    format!("kind = \"swarm\"\nsteps = 10\n[swarm]\n{body}\n{rest}\n[variants.a]\n{variant}\n")
}

/// Runs variant `a` of an N-member swarm long enough to pass its Theorem 1
/// bound and the allowance of [`check_theorem1`]; returns the result.
fn run_past_bound(text: &str, seed: u64, b: u64, n: u64) -> VariantResult {
    let sc = load(text);
    let first = run_steps(&sc, seed, 1, false).remove(0);
    let bound = num(&first, "theorem1_bound");
    let steps = bound.ceil() as u64 + b * n + 2;
    run_steps(&sc, seed, steps, false).remove(0)
}

/// Theorem 1 as the run shows it: converged, no collisions, delays under B.
/// For N = 2 the bound is Lemma 2's and holds as printed. For N > 2 the
/// printed bound can be short by the pipeline along the chain (each member
/// settles only after the one it follows has stopped; see
/// `theorem_1s_printed_bound_misses_the_pipeline_of_a_synchronous_chain`):
/// it holds here with one window of B steps per link beyond the first.
fn check_theorem1(v: &VariantResult, b: u64, n: u64) -> Result<(), TestCaseError> {
    let bound = num(v, "theorem1_bound");
    let conv = f(v, "convergence_step").as_u64();
    prop_assert!(conv.is_some(), "did not converge");
    let conv = conv.unwrap() as f64;
    prop_assert!(
        conv <= bound + (b * (n - 2)) as f64,
        "converged at {conv}, bound {bound} + {} windows",
        n - 2
    );
    if n == 2 {
        prop_assert!(conv <= bound, "Lemma 2: converged at {conv}, bound {bound}");
    }
    prop_assert_eq!(f(v, "within_bound"), Value::Bool(conv <= bound));
    prop_assert_eq!(num(v, "collisions"), 0.0);
    prop_assert!(num(v, "min_pair_distance") > 0.3);
    prop_assert!(num(v, "max_delay") < b as f64);
    prop_assert!(num(v, "max_error") <= 1e-6);
    let last = rows(v).last().unwrap();
    prop_assert!(last.iter().all(|e| (e - 1.0).abs() <= 1e-6), "{last:?}");
    Ok(())
}

/// `cases` cases from a fixed seed (the same cases on every run), and no
/// regression files written into the source tree.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn g_f_under_partial_asynchrony_converges_within_theorem_1s_bound(
        seed in 0u64..1_000_000,
        n in 2u32..=9,
        m in 1u32..=4,
        b in 1u64..=6,
        beta in 1.1f64..4.0,
        eta in 0.2f64..1.0,
        gain_at in 0.01f64..0.99,
        spread in 0.0f64..30.0,
    ) {
        let gain = 1.0 / beta + gain_at * (1.0 - 1.0 / beta);
        let text = scenario(
            &format!("members = {n}\ndimensions = {m}"),
            &format!("[initial]\nspread_deg = {spread}"),
            &format!("step = \"g_f\"\nbeta = {beta}\neta = {eta}\ngain = {gain}\nbound = {b}"),
        );
        let v = run_past_bound(&text, seed, b, n.into());
        check_theorem1(&v, b, n.into())?;
        if n == 2 {
            prop_assert_eq!(f(&v, "lemma2_bound"), f(&v, "theorem1_bound"));
        } else {
            prop_assert_eq!(f(&v, "lemma2_bound"), Value::Null);
        }
    }

    /// Theorem 1 is proved by induction over the topology, so its bound holds
    /// on any tree. The walk keeps every follower of member 1 apart, so trees
    /// in which only member 1 leads several followers are collision-free;
    /// where another member leads several, its travel towards member 1 drags
    /// them together (docs/swarm.md), and only the bound is pinned.
    #[test]
    fn g_f_under_partial_asynchrony_converges_on_trees(
        seed in 0u64..1_000_000,
        picks in proptest::collection::vec(0.0f64..1.0, 2..9),
        m in 2u32..=3,
        b in 1u64..=5,
        beta in 1.1f64..3.0,
        eta in 0.3f64..1.0,
        only_member_1_branches in any::<bool>(),
    ) {
        // Member k + 2 follows one of members 1..=k + 1, which leads at most
        // three (member 1) or three or one (the others) followers.
        let room = |q: u64| if q > 1 && only_member_1_branches { 1 } else { 3 };
        let mut parents: Vec<u64> = Vec::new();
        let mut kids = vec![0u32; picks.len() + 2];
        for (k, p) in picks.iter().enumerate() {
            let open: Vec<u64> = (1..=(k as u64 + 1)).filter(|&q| kids[q as usize] < room(q)).collect();
            let q = open[((p * open.len() as f64) as usize).min(open.len() - 1)];
            kids[q as usize] += 1;
            parents.push(q);
        }
        let n = parents.len() + 1;
        let text = scenario(
            &format!("members = {n}\ndimensions = {m}"),
            &format!("[topology]\nshape = \"tree\"\nparents = {parents:?}"),
            &format!("beta = {beta}\neta = {eta}\nbound = {b}"),
        );
        let v = run_past_bound(&text, seed, b, n as u64);
        if kids[2..].iter().all(|&k| k <= 1) {
            check_theorem1(&v, b, n as u64)?;
        } else {
            let conv = f(&v, "convergence_step").as_u64();
            let allowed = num(&v, "theorem1_bound") + (b * (n as u64 - 2)) as f64;
            prop_assert!(conv.is_some_and(|c| c as f64 <= allowed));
        }
    }

    #[test]
    fn g_a_under_total_asynchrony_keeps_shrinking_the_errors(
        seed in 0u64..1_000_000,
        n in 2u32..=6,
        m in 1u32..=3,
        beta in 1.1f64..3.0,
        scale in 0.3f64..1.5,
    ) {
        let text = scenario(
            &format!("members = {n}\ndimensions = {m}"),
            "",
            &format!("step = \"g_a\"\nbeta = {beta}\nasynchrony = \"total\"\ndelay_scale = {scale}"),
        );
        let sc = load(&text);
        let steps = 1200;
        let v = run_steps(&sc, seed, steps, false).remove(0);
        prop_assert_eq!(f(&v, "theorem1_bound"), Value::Null);
        prop_assert_eq!(num(&v, "collisions"), 0.0);
        // The largest error over each quarter of the run is below the last.
        let err = floats(&v, "max_error");
        let q = err.len() / 4;
        let peaks: Vec<f64> = err.chunks(q).take(4).map(|c| c.iter().cloned().fold(0.0, f64::max)).collect();
        for w in peaks.windows(2) {
            // Strictly, until |e| - d is below what floating point resolves at d.
            prop_assert!(w[1] < w[0] || w[1] < 1e-12, "quarter peaks {peaks:?}");
        }
        prop_assert!(*err.last().unwrap() < 1e-3 * err[0].max(1.0), "{} from {}", err.last().unwrap(), err[0]);
        if n == 2 {
            // Lemma 1: |e(t)| falls towards d from above, into [d, d + gamma].
            let e: Vec<f64> = rows(&v).iter().map(|r| r[0]).collect();
            for w in e.windows(2) {
                // (to within the rounding of the position update)
                prop_assert!(w[1] <= w[0] + 1e-12, "{} after {}", w[1], w[0]);
            }
            prop_assert!(e.iter().all(|&x| x >= 1.0 - 1e-12), "went below d");
            prop_assert!(*e.last().unwrap() <= 1.0 + 1e-6);
        }
    }
}

/// A hand-checked instance of eq. 15 that takes longer than Theorem 1's
/// bound as printed. B = 1, beta = 1.2 (gain 11/12), eta = 0.9, in 1-D:
/// member 2 starts 0.95 beyond d, member 3 0.5 beyond; S - eta = 0.55, so
/// the bound is 1.2 / 0.9 * 0.55 + 2 = 2.73. Member 2 needs two moves (0.95 >
/// eta, then exact), and member 3 re-closes the gap it leaves after each:
/// converged only at t = 3.
#[test]
fn theorem_1s_printed_bound_misses_the_pipeline_of_a_synchronous_chain() {
    let text = scenario(
        "members = 3\ndimensions = 1",
        "[initial]\ngenerator = \"given\"\npositions = [[0.0], [1.95], [3.45]]",
        "beta = 1.2\neta = 0.9\nasynchrony = \"synchronous\"",
    );
    let v = run_steps(&load(&text), 0, 6, false).remove(0);
    let x = &v.arrays["positions"].data;
    let c = 1.0 - (1.0 + 1.0 / 1.2) / 2.0;
    let want_2 = [1.95, 1.0 + c * 0.95, 1.0, 1.0];
    let want_3 = [3.45, 2.95, 2.0 + c * 0.95, 2.0];
    for t in 0..4 {
        assert!(
            (x[7 + t] - want_2[t]).abs() < 1e-12,
            "member 2 at t = {t}: {}",
            x[7 + t]
        );
        assert!(
            (x[14 + t] - want_3[t]).abs() < 1e-12,
            "member 3 at t = {t}: {}",
            x[14 + t]
        );
    }
    let bound = num(&v, "theorem1_bound");
    assert!((bound - (1.2 / 0.9 * 0.55 + 2.0)).abs() < 1e-9, "{bound}");
    assert_eq!(f(&v, "convergence_step"), Value::from(3));
    assert_eq!(f(&v, "within_bound"), Value::Bool(false));
    assert!(
        3.0 <= bound + 1.0,
        "within one extra window for the one extra link"
    );
}

#[test]
fn v_need_not_fall_at_every_step_but_reaches_zero() {
    let text = std::fs::read_to_string(common::scenario("swarm_async.toml")).unwrap();
    let sc = load(&text);
    let mut rises = 0;
    for seed in 0..20 {
        let v = run_steps(&sc, seed, 200, false).remove(0);
        let vs = floats(&v, "V");
        rises += vs.windows(2).filter(|w| w[1] > w[0]).count();
        assert_eq!(
            num(&v, "V_rises") as usize,
            vs.windows(2).filter(|w| w[1] > w[0]).count()
        );
        assert!(vs[0] > 4.0, "V(0) = {}", vs[0]);
        assert!(
            *vs.last().unwrap() <= 9.0 * 1e-6,
            "V = {}",
            vs.last().unwrap()
        );
        let sum: f64 = rows(&v)[0].iter().map(|e| (e - 1.0).abs()).sum();
        assert!((sum - vs[0]).abs() < 1e-9, "V is sum ||e| - d|");
    }
    assert!(
        rises > 0,
        "V fell at every step of every seed: no delays at work?"
    );
}

#[test]
fn the_fig_1_13_scenario_converges_within_its_bound() {
    let text = std::fs::read_to_string(common::scenario("swarm_async.toml")).unwrap();
    let sc = load(&text);
    let Scenario::Swarm(o) = &sc else { panic!() };
    assert_eq!((o.swarm.members, o.swarm.dimensions), (10, 2));
    let v = run_steps(&sc, sc.seed(), sc.steps(), false).remove(0);
    let conv = f(&v, "convergence_step").as_u64().expect("converges");
    assert!(conv as f64 <= num(&v, "theorem1_bound"));
    assert_eq!(num(&v, "collisions"), 0.0);
    assert!(num(&v, "min_pair_distance") > 0.9);
    assert_eq!(rows(&v).len() as u64, sc.steps() + 1);
    assert!(rows(&v).iter().all(|r| r.len() == 9));
}

#[test]
fn the_formation_scenario_flies_its_v_and_settles_behind_the_last_waypoint() {
    let text = std::fs::read_to_string(common::scenario("swarm_formation.toml")).unwrap();
    let sc = load(&text);
    let Scenario::Swarm(o) = &sc else { panic!() };
    assert_eq!(o.swarm.dimensions, 3);
    let steps = sc.steps();
    for v in run_steps(&sc, sc.seed(), steps, false) {
        assert_eq!(num(&v, "collisions"), 0.0, "{}", v.name);
        assert!(num(&v, "min_pair_distance") > 0.3);
        assert!(num(&v, "formation_error") < 1e-6, "{}", v.name);
        assert!(f(&v, "convergence_step").as_u64().is_some());
        assert_eq!(f(&v, "theorem1_bound"), Value::Null);
        // The leader ended on its last waypoint, members 2 and 3 at the V's
        // first places: d behind it, 35 degrees either side, in the tilted plane.
        let pos = &v.arrays["positions"];
        assert_eq!(pos.shape, vec![9, steps as usize + 1, 3]);
        let at = |i: usize| -> Vec<f64> {
            let k = (i * (steps as usize + 1) + steps as usize) * 3;
            pos.data[k..k + 3].to_vec()
        };
        let lead = at(0);
        for (a, b) in lead.iter().zip([35.0, 0.0, 12.0]) {
            assert!((a - b).abs() < 1e-9, "{lead:?}");
        }
        let (c, s) = (35f64.to_radians().cos(), 35f64.to_radians().sin());
        let p = [0.0, 1.0 / 1.25f64.sqrt(), 0.5 / 1.25f64.sqrt()];
        for (member, sign) in [(1, 1.0), (2, -1.0)] {
            let x = at(member);
            for k in 0..3 {
                let want = lead[k] - c * [1.0, 0.0, 0.0][k] + sign * s * p[k];
                assert!((x[k] - want).abs() < 1e-5, "member {} at {x:?}", member + 1);
            }
        }
    }
}

#[test]
fn a_line_formation_in_2d_settles_in_echelon_behind_its_leader() {
    let text = scenario(
        "members = 5\ndimensions = 2",
        "[leader]\nmotion = \"waypoints\"\nwaypoints = [[5.0, 0.0]]\nspeed = 0.1\n\
         [formation]\nshape = \"line\"\nbearing_deg = 30.0",
        "bound = 4",
    );
    let sc = load(&text);
    for seed in 0..5 {
        let v = run_steps(&sc, seed, 300, false).remove(0);
        assert_eq!(num(&v, "collisions"), 0.0);
        assert!(num(&v, "formation_error") < 1e-6);
        let pos = &v.arrays["positions"];
        let u = [-30f64.to_radians().cos(), 30f64.to_radians().sin()];
        for k in 0..5 {
            let at = (k * 301 + 300) * 2;
            let (x, y) = (pos.data[at], pos.data[at + 1]);
            let want = (5.0 + k as f64 * u[0], k as f64 * u[1]);
            assert!(
                (x - want.0).abs() < 1e-5 && (y - want.1).abs() < 1e-5,
                "member {}: ({x}, {y})",
                k + 1
            );
        }
    }
}

#[test]
fn a_mobile_leader_is_followed_at_a_bounded_lag() {
    for (m, vel) in [(1, "[0.05]"), (2, "[0.05, 0.02]"), (3, "[0.0, 0.05, 0.0]")] {
        let text = scenario(
            &format!("members = 6\ndimensions = {m}"),
            &format!("[leader]\nmotion = \"velocity\"\nvelocity = {vel}"),
            "bound = 3",
        );
        let sc = load(&text);
        for seed in 0..5 {
            let v = run_steps(&sc, seed, 400, false).remove(0);
            assert_eq!(num(&v, "collisions"), 0.0, "M = {m}, seed {seed}");
            // The leader has flown 20 d by step 400; every follower still
            // keeps within d of its comfortable distance to the member ahead.
            let err = floats(&v, "max_error");
            let late = err[300..].iter().cloned().fold(0.0, f64::max);
            assert!(late < 1.0, "M = {m}, seed {seed}: late error {late}");
            assert_eq!(f(&v, "theorem1_bound"), Value::Null);
        }
    }
}

#[test]
fn outputs_have_the_documented_shapes() {
    let text = scenario(
        "members = 4\ndimensions = 3",
        "",
        "beta = 2.0\n[variants.b]\nstep = \"g_a\"\nasynchrony = \"synchronous\"",
    );
    let sc = load(&text);
    let vs = run_steps(&sc, 7, 30, true);
    assert_eq!(vs.len(), 2);
    for v in &vs {
        for k in [
            "convergence_step",
            "theorem1_bound",
            "lemma2_bound",
            "min_pair_distance",
            "collisions",
            "max_error",
        ] {
            assert!(v.final_metrics.contains_key(k), "{k}");
        }
        assert!(matches!(&v.series["step"], Column::Int(s) if s.len() == 31 && s[30] == 30));
        assert!(matches!(&v.series["V"], Column::Float(s) if s.len() == 31));
        assert_eq!(rows(v).len(), 31);
        assert_eq!(v.arrays["positions"].shape, vec![4, 31, 3]);
        assert_eq!(v.arrays["distances"].shape, vec![3, 31]);
        assert_eq!(v.arrays["distances"].data[2 * 31 + 30], rows(v)[30][2]);
        let metrics: Vec<_> = v.log.iter().filter(|l| l.topic == Topic::Metrics).collect();
        assert_eq!(metrics.len(), 31);
        let last: Value = serde_json::from_slice(&metrics[30].data).unwrap();
        assert_eq!(last["step"], 30);
        assert_eq!(last["distances"].as_array().unwrap().len(), 3);
        assert!(last["V"].is_number());
        assert_eq!(
            metrics[30].log_time,
            coop_core::record::foxglove::LOG_START_NS + 30_000_000_000
        );
    }
    // Theorem 1 is only claimed for g_f.
    assert_ne!(f(&vs[0], "theorem1_bound"), Value::Null);
    assert_eq!(f(&vs[1], "theorem1_bound"), Value::Null);
}

#[test]
fn same_seed_same_result_other_seed_other_result() {
    let text = scenario("members = 5", "", "bound = 4");
    let sc = load(&text);
    let a = run_steps(&sc, 3, 50, true).remove(0);
    let b = run_steps(&sc, 3, 50, true).remove(0);
    let c = run_steps(&sc, 4, 50, true).remove(0);
    assert_eq!(a.arrays["positions"], b.arrays["positions"]);
    assert_eq!(a.log, b.log);
    assert_ne!(a.arrays["positions"], c.arrays["positions"]);
}

#[test]
fn scenes_show_members_and_links_in_every_dimension() {
    // That they validate, in every dimension: test_schemas.py.
    for m in 1..=4 {
        let heading: Vec<f64> = (0..m).map(|k| if k == 0 { 1.0 } else { 0.0 }).collect();
        let formation = if m >= 2 {
            format!("[formation]\nshape = \"v\"\nheading = {heading:?}")
        } else {
            String::new()
        };
        let text = scenario(
            &format!("members = 5\ndimensions = {m}"),
            &format!("[topology]\nshape = \"v\"\n{formation}"),
            "bound = 2",
        );
        let sc = load(&text);
        let v = run_steps(&sc, 1, 12, true).remove(0);
        let scenes: Vec<Value> = v
            .log
            .iter()
            .filter(|l| l.topic == Topic::Swarm)
            .map(|l| serde_json::from_slice(&l.data).unwrap())
            .collect();
        assert_eq!(scenes.len(), 13);
        let last = scenes.last().unwrap();
        let ents = last["entities"].as_array().unwrap();
        let members: Vec<&Value> = ents
            .iter()
            .filter(|e| e["id"].as_str().unwrap().starts_with("member/"))
            .collect();
        assert_eq!(members.len(), 5);
        let pos = &v.arrays["positions"];
        for (i, e) in members.iter().enumerate() {
            let sp = &e["spheres"][0];
            assert_eq!(sp["size"]["x"], 0.3, "diameter 2w");
            let p = &sp["pose"]["position"];
            let k = (i * 13 + 12) * m;
            assert_eq!(p["x"], pos.data[k]);
            match m {
                1 => assert!(p["y"] == 0.0 && p["z"] == 0.0),
                2 => assert!(p["y"] == pos.data[k + 1] && p["z"] == 0.0),
                _ => assert!(p["z"] == pos.data[k + 2]),
            }
        }
        let links = ents.iter().find(|e| e["id"] == "links").unwrap();
        assert_eq!(links["lines"][0]["points"].as_array().unwrap().len(), 8);
    }
}

/// Each bad scenario and the key its first problem must name.
const BAD: &[(&str, &str, &str, &str)] = &[
    ("", "", "beta = 1.0", "variants.a.beta"),
    ("", "", "beta = 0.5", "variants.a.beta"),
    ("", "", "eta = 0.0", "variants.a.eta"),
    ("", "", "eta = -1.0", "variants.a.eta"),
    ("", "", "gain = 0.4", "variants.a.gain"),
    ("", "", "gain = 1.0", "variants.a.gain"),
    ("", "", "bound = 0", "variants.a.bound"),
    ("", "", "delay_scale = 0.0", "variants.a.delay_scale"),
    ("", "", "beta = nan", "variants.a.beta"),
    ("", "", "step = \"g_x\"", "variants.a.step"),
    ("", "", "asynchrony = \"sometimes\"", "variants.a.asynchrony"),
    ("comfortable_distance = 0.5", "", "", "swarm.comfortable_distance"),
    ("comfortable_distance = 0.4", "", "", "swarm.comfortable_distance"),
    ("comfortable_distance = inf", "", "", "swarm.comfortable_distance"),
    ("radius = 0.3\nsensor_range = 0.5\ncomfortable_distance = 0.55", "", "", "swarm.comfortable_distance"),
    ("sensor_range = 0.15", "", "", "swarm.sensor_range"),
    ("sensor_range = 0.1", "", "", "swarm.sensor_range"),
    ("radius = 0.0", "", "", "swarm.radius"),
    ("radius = nan", "", "", "swarm.radius"),
    ("tolerance = -1.0", "", "", "swarm.tolerance"),
    ("dt = 0.0", "", "", "swarm.dt"),
    ("members = 1", "", "", "swarm.members"),
    ("members = 5000", "", "", "swarm.members"),
    ("dimensions = 0", "", "", "swarm.dimensions"),
    ("radios = 0.1", "", "", "swarm.radios"),
    ("members = 3", "[topology]\nshape = \"tree\"\nparents = [1, 3]", "", "topology.parents[1]"),
    ("members = 4", "[topology]\nshape = \"tree\"\nparents = [1, 4, 3]", "", "topology.parents[1]"),
    ("members = 4", "[topology]\nshape = \"tree\"\nparents = [3, 2, 1]", "", "topology.parents[0]"),
    ("members = 4", "[topology]\nshape = \"tree\"\nparents = [1, 9, 2]", "", "topology.parents[1]"),
    ("members = 4", "[topology]\nshape = \"tree\"\nparents = [1, 0, 2]", "", "topology.parents[1]"),
    ("members = 4", "[topology]\nshape = \"tree\"\nparents = [1, 2]", "", "topology.parents"),
    ("members = 4", "[topology]\nshape = \"tree\"", "", "topology.parents"),
    ("members = 4", "[topology]\nparents = [1, 2, 3]", "", "topology.parents"),
    ("members = 4", "[topology]\nshape = \"ring\"", "", "topology.shape"),
    ("members = 4\ndimensions = 1", "[topology]\nshape = \"tree\"\nparents = [1, 1, 1]", "", "topology.parents"),
    ("members = 9\nradius = 0.45\nsensor_range = 0.48", "[topology]\nshape = \"tree\"\nparents = [1, 1, 1, 1, 1, 1, 1, 1]", "", "topology.parents"),
    ("members = 3\ndimensions = 2", "[initial]\ngenerator = \"given\"\npositions = [[0.0, 0.0], [2.0, 0.0], [2.5, 0.5]]", "", "initial.positions[2]"),
    ("members = 3\ndimensions = 2", "[initial]\ngenerator = \"given\"\npositions = [[0.0, 0.0], [2.0, 0.0]]", "", "initial.positions"),
    ("members = 2\ndimensions = 2", "[initial]\ngenerator = \"given\"\npositions = [[0.0, 0.0], [2.0]]", "", "initial.positions[1]"),
    ("members = 2\ndimensions = 2", "[initial]\ngenerator = \"given\"\npositions = [[0.0, 0.0], [nan, 1.0]]", "", "initial.positions[1]"),
    ("members = 2", "[initial]\ngenerator = \"given\"", "", "initial.positions"),
    ("", "[initial]\npositions = [[0.0, 0.0]]", "", "initial.positions"),
    ("", "[initial]\nspacing = [1.0, 2.0]", "", "initial.spacing[0]"),
    ("", "[initial]\nspacing = [2.0, 1.5]", "", "initial.spacing[1]"),
    ("", "[initial]\nspread_deg = 90.0", "", "initial.spread_deg"),
    ("", "[initial]\norigin = [0.0]", "", "initial.origin"),
    ("", "[leader]\nmotion = \"velocity\"", "", "leader.velocity"),
    ("", "[leader]\nmotion = \"velocity\"\nvelocity = [0.0, 0.0]", "", "leader.velocity"),
    ("", "[leader]\nmotion = \"velocity\"\nvelocity = [0.1, 0.0, 0.0]", "", "leader.velocity"),
    ("", "[leader]\nvelocity = [0.1, 0.0]", "", "leader.velocity"),
    ("", "[leader]\nmotion = \"waypoints\"\nwaypoints = []", "", "leader.waypoints"),
    ("", "[leader]\nmotion = \"waypoints\"\nwaypoints = [[1.0, inf]]", "", "leader.waypoints[0]"),
    ("", "[leader]\nmotion = \"waypoints\"\nwaypoints = [[1.0, 1.0]]\nspeed = 0.0", "", "leader.speed"),
    ("", "[formation]\nshape = \"v\"", "", "formation.heading"),
    ("", "[topology]\nshape = \"v\"\n[leader]\nmotion = \"velocity\"\nvelocity = [0.1, 0.0]", "", "topology.shape"),
    ("", "[formation]\nshape = \"line\"\nheading = [0.0, 0.0]", "", "formation.heading"),
    ("dimensions = 1", "[formation]\nshape = \"v\"\nheading = [1.0]", "", "formation.shape"),
    ("", "[topology]\nshape = \"v\"\n[formation]\nshape = \"line\"\nheading = [1.0, 0.0]", "", "formation"),
    ("", "[topology]\nshape = \"v\"\n[formation]\nshape = \"v\"\nheading = [1.0, 0.0]\nhalf_angle_deg = 95.0", "", "formation.half_angle_deg"),
    ("", "[formation]\nshape = \"v\"\nheading = [1.0, 0.0]\nplane = [-3.0, 0.0]", "", "formation.plane"),
    ("", "[formation]\nshape = \"line\"\nheading = [1.0, 0.0]\nbearing_deg = 90.0", "", "formation.bearing_deg"),
    ("", "[record]\nevery = 0", "", "record.every"),
];

#[test]
fn every_impossible_value_is_refused_by_its_key() {
    for (swarm, rest, variant, key) in BAD {
        let text = scenario(swarm, rest, variant);
        let e = match Scenario::load(&text, &[]) {
            Ok(_) => panic!("accepted a bad scenario (expected {key}):\n{text}"),
            Err(e) => e,
        };
        assert_eq!(e.problems[0].path, *key, "{e}\n---\n{text}");
    }
    let no_variants = "kind = \"swarm\"\nsteps = 5\n[variants]\n";
    assert_eq!(
        Scenario::load(no_variants, &[]).unwrap_err().problems[0].path,
        "variants"
    );
    let no_steps = "kind = \"swarm\"\nsteps = 0\n[variants.a]\n";
    assert_eq!(
        Scenario::load(no_steps, &[]).unwrap_err().problems[0].path,
        "steps"
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = scenario(
        "radius = 0.0\ntolerance = nan",
        "[record]\nevery = 0",
        "beta = 1.0\nbound = 0",
    );
    let e = Scenario::load(&text, &[]).unwrap_err();
    let paths: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
    for want in [
        "swarm.radius",
        "swarm.tolerance",
        "record.every",
        "variants.a.beta",
        "variants.a.bound",
    ] {
        assert!(paths.contains(&want), "{paths:?}");
    }
}

#[test]
fn coop_run_refuses_a_bad_swarm_with_exit_code_2_naming_the_key() {
    let dir = common::tempdir();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, scenario("", "", "beta = 1.0")).unwrap();
    let out = common::coop_run(&["run", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("variants.a.beta"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

proptest! {
    #![proptest_config(config(96))]

    /// Whatever one value is set to, loading either refuses it or the run
    /// completes: no panic, no hang.
    #[test]
    fn odd_values_never_panic(
        key in prop::sample::select(vec![
            "swarm.radius", "swarm.sensor_range", "swarm.comfortable_distance",
            "swarm.tolerance", "swarm.dt", "swarm.members", "swarm.dimensions",
            "variants.a.beta", "variants.a.eta", "variants.a.gain", "variants.a.bound",
            "variants.a.delay_scale", "initial.spread_deg", "initial.spacing",
            "leader.speed", "record.every", "topology.parents",
        ]),
        value in prop::sample::select(vec![
            "nan", "inf", "-inf", "0", "0.0", "-1", "1", "2", "3", "1e-300", "1e300",
            "0.5", "1000", "1000000", "[1.0, 1e9]", "[1, 2]", "\"x\"",
        ]),
        async_mode in prop::sample::select(vec!["synchronous", "partial", "total"]),
    ) {
        let text = format!(
            "kind = \"swarm\"\nsteps = 4\n[swarm]\nmembers = 3\n[topology]\nshape = \"tree\"\n\
             parents = [1, 1]\n[variants.a]\nasynchrony = \"{async_mode}\"\n"
        );
        let over = [(key.to_owned(), value.to_owned())];
        if let Ok(sc) = Scenario::load(&text, &over) {
            let r = run(&sc, &RunOptions { threads: 1, ..RunOptions::default() });
            prop_assert!(r.is_ok());
        }
    }
}
