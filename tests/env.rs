//! The learning environment (`coop_core::run::env`): playing the
//! planner's choice reproduces the planner, copies of a batch equal single
//! environments whatever the threads, bad actions are refused naming the
//! agent, and the observations mean what the module says.

use coop_core::run::env::{Batch, Buffers, EnvConfig, EnvError, Infeasible, SearchEnv, VecEnv};
use coop_core::search::options::Strategy;
use coop_core::search::SearchSim;
use coop_core::{Control, Scenario};

use crate::common;

fn load(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let text = std::fs::read_to_string(common::scenario(name)).unwrap();
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    Scenario::load(&text, &o).unwrap()
}

fn config(sc: &Scenario, steps: u64) -> EnvConfig {
    let Scenario::Search(o) = sc else {
        panic!("a search scenario")
    };
    let mut c = EnvConfig::new(o);
    c.steps = steps;
    c
}

/// Whether two batches of outputs are the same, NaN for NaN (the metrics
/// that are null in `coop run` are NaN).
fn same(a: &[Buffers], b: &[Buffers]) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Plays `choose(buffers)` until the episode ends; returns every step's
/// buffers.
fn play(env: &mut SearchEnv, mut choose: impl FnMut(&Buffers) -> Vec<i64>) -> Vec<Buffers> {
    let mut b = Buffers::new(env.layout(), 1);
    env.write(0.0, &mut b.out());
    let mut all = vec![b.clone()];
    while !env.done() {
        let a = choose(&b);
        let r = env.step(&a).unwrap();
        env.write(r, &mut b.out());
        all.push(b.clone());
    }
    all
}

#[test]
fn playing_the_planners_choice_reproduces_the_planner() {
    for (name, steps) in [
        ("high_uncertainty_5.toml", 120),
        ("low_uncertainty.toml", 60),
    ] {
        let sc = load(name, &[]);
        let Scenario::Search(o) = &sc else { panic!() };
        let variant = "cooperative";
        let ctl = Control::quiet(false);
        let want = coop_core::run::search::run_variant(o, variant, 7, steps, &ctl).unwrap();
        let mut env = SearchEnv::new(&sc, variant, config(&sc, steps), 7).unwrap();
        let played = play(&mut env, |b| b.planner_action.clone());
        let last = played.last().unwrap();
        let names = &env.layout().metric_names;
        assert_eq!(names.len(), want.final_metrics.len());
        for (k, v) in names.iter().zip(&last.metrics) {
            let w = &want.final_metrics[k];
            match w.as_f64() {
                Some(x) => assert_eq!(*v, x, "{name}: {k}"),
                None => assert!(v.is_nan(), "{name}: {k} is null in coop run"),
            }
        }
        // The rewards add up to the run's reduction (or gain), in points.
        let total: f64 = played.iter().map(|b| b.reward[0]).sum();
        let key = if o.map.targets.is_some() {
            "target_gain_pct"
        } else {
            "uncertainty_pct"
        };
        let end = want.final_metrics[key].as_f64().unwrap();
        let expect = if o.map.targets.is_some() {
            end
        } else {
            SearchSim::new(o, variant, 7).uncertainty_pct() - end
        };
        assert!((total - expect).abs() < 1e-9, "{name}: {total} vs {expect}");
        // Every vehicle left to the built-in planner gives the same.
        let mut c = config(&sc, steps);
        c.strategies = vec![Some(Strategy::Planner); o.vehicles.count as usize];
        let mut builtin = SearchEnv::new(&sc, variant, c, 7).unwrap();
        let by_itself = play(&mut builtin, |b| vec![0; b.planner_action.len()]);
        assert!(
            same(
                &by_itself[by_itself.len() - 1..],
                &played[played.len() - 1..]
            ),
            "{name}"
        );
    }
}

#[test]
fn a_built_in_zamboni_flies_as_it_does_alone() {
    let sc = load("high_uncertainty_5.toml", &[]);
    let Scenario::Search(o) = &sc else { panic!() };
    let mut c = config(&sc, 80);
    c.strategies[2] = Some(Strategy::Zamboni);
    let mut env = SearchEnv::new(&sc, "cooperative", c, 3).unwrap();
    // The driven zamboni variant: every vehicle by its own strategy.
    let mut alone = SearchSim::setup(o, "standard", 3).driven(true).build();
    let mut rng = 1u64;
    while !env.done() {
        let mut b = Buffers::new(env.layout(), 1);
        env.write(0.0, &mut b.out());
        // The learners play some feasible candidate; vehicle 2's entry is ignored.
        let m = env.layout().m;
        let a: Vec<i64> = (0..env.layout().n)
            .map(|i| {
                rng = rng
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let feasible: Vec<usize> =
                    (0..m).filter(|&j| b.action_mask[i * m + j] == 1).collect();
                if i == 2 {
                    99
                } else {
                    feasible
                        .get((rng >> 33) as usize % feasible.len().max(1))
                        .map_or(0, |&j| j as i64)
                }
            })
            .collect();
        env.step(&a).unwrap();
        alone.step_with(&[-1; 5]).unwrap();
        assert_eq!(env.sim().vehicles[2].pose, alone.vehicles[2].pose);
    }
}

fn batch(sc: &Scenario, envs: usize, threads: usize, steps: u64) -> Vec<Buffers> {
    let batch = Batch {
        num_envs: envs,
        seed: 11,
        autoreset: true,
        threads,
        max_memory: None,
    };
    let mut v = VecEnv::new(sc, "cooperative", config(sc, steps), &batch).unwrap();
    assert_eq!(
        v.threads(),
        threads,
        "{envs} copies step on {threads} threads"
    );
    let l = v.layout().clone();
    let mut b = Buffers::new(&l, envs);
    // A fresh batch's first reset starts the first episodes; a second one
    // the next (seeds 11 + envs + i); start again from seed 11.
    let seeds = |from: u64| (from..from + envs as u64).collect::<Vec<u64>>();
    v.reset(None, b.out()).unwrap();
    assert_eq!(b.seed, seeds(11));
    v.reset(None, b.out()).unwrap();
    assert_eq!(b.seed, seeds(11 + envs as u64));
    v.reset(Some(11), b.out()).unwrap();
    let mut all = vec![b.clone()];
    // Two episodes and a bit: the autoreset steps are in.
    for _ in 0..(2 * steps + 5) {
        let a = b.planner_action.clone();
        v.step(&a, b.out()).unwrap();
        all.push(b.clone());
    }
    all
}

#[test]
fn a_batch_is_the_same_on_one_and_two_threads_and_equals_single_envs() {
    let sc = load("high_uncertainty_5.toml", &[("comms.loss", "0.3")]);
    let steps = 12;
    // Enough copies for a pool (fewer step on the calling thread), in runs
    // of uneven length.
    let envs = coop_core::run::env::POOL_FROM + 1;
    let one = batch(&sc, envs, 1, steps);
    let two = batch(&sc, envs, 2, steps);
    assert!(same(&one, &two));
    let n = 5;
    for i in [0, 1, envs / 2, envs - 1] {
        // Copy i's episodes have seeds 11 + i, then 11 + i + envs, ...
        let mut at = 0;
        for episode in 0..2u64 {
            let seed = 11 + i as u64 + envs as u64 * episode;
            let mut env = SearchEnv::new(&sc, "cooperative", config(&sc, steps), seed).unwrap();
            let single = play(&mut env, |b| b.planner_action.clone());
            for s in &single {
                let b = &one[at];
                assert_eq!(b.seed[i], seed);
                let p = env.layout().patch.pow(2);
                assert_eq!(
                    b.patch[i * n * p..(i + 1) * n * p],
                    s.patch[..],
                    "copy {i} row {at}"
                );
                assert_eq!(b.pose[i * n * 3..(i + 1) * n * 3], s.pose[..]);
                assert_eq!(b.planner_action[i * n..(i + 1) * n], s.planner_action[..]);
                assert_eq!(
                    b.reward[i * n..(i + 1) * n],
                    s.reward[..],
                    "copy {i} row {at}"
                );
                assert_eq!(b.truncated[i], s.truncated[0]);
                at += 1;
            }
            // The step after the last resets (reward 0, step 0).
            assert_eq!(one[at].step[i], 0);
        }
    }
}

#[test]
fn a_bad_batch_is_refused_naming_the_option_before_any_estimate() {
    let sc = load("high_uncertainty_5.toml", &[]);
    let refused = |config: EnvConfig, variant: &str, threads: usize| {
        let batch = Batch {
            num_envs: 4,
            seed: 0,
            autoreset: true,
            threads,
            max_memory: Some(1 << 30),
        };
        match VecEnv::new(&sc, variant, config, &batch) {
            Err(EnvError::Setup(m)) => m,
            Err(e) => panic!("a set-up error, not {e}"),
            Ok(_) => panic!("refused"),
        }
    };
    // Held for 10^18 steps it would not fit: the range is what is wrong.
    let m = refused(config(&sc, 1_000_000_000_000_000_000), "cooperative", 1);
    assert!(m.starts_with("`steps` must be in 1..="), "{m}");
    let m = refused(config(&sc, 20), "nope", 1);
    assert!(m.starts_with("unknown variant `nope`"), "{m}");
    // Four copies step on the calling thread, and the count is still checked.
    let m = refused(config(&sc, 20), "cooperative", 1 << 20);
    assert!(m.contains("`threads` must be at most"), "{m}");
}

#[test]
fn bad_actions_are_refused_naming_the_agent_and_nothing_steps() {
    let sc = load("high_uncertainty_5.toml", &[]);
    let batch = Batch {
        num_envs: 2,
        seed: 0,
        autoreset: true,
        threads: 1,
        max_memory: None,
    };
    let mut v = VecEnv::new(&sc, "cooperative", config(&sc, 20), &batch).unwrap();
    let l = v.layout().clone();
    let mut b = Buffers::new(&l, 2);
    v.reset(Some(0), b.out()).unwrap();
    let before = b.clone();
    let mut a = b.planner_action.clone();
    a[7] = 9;
    let e = v.step(&a, b.out()).unwrap_err().to_string();
    assert!(
        e.contains("env 1") && e.contains("vehicle_2") && e.contains("0..3"),
        "{e}"
    );
    let e = v.step(&a[..9], b.out()).unwrap_err().to_string();
    assert!(e.contains("(2, 5)"), "{e}");
    // Every copy is still at step 0.
    v.observe(b.out());
    assert!(same(&[b], &[before]));
    // An infeasible candidate, refused when asked: drive vehicle 0 to the
    // boundary. By default it flies the nearest feasible one instead.
    let mut strict = config(&sc, 400);
    strict.infeasible = Infeasible::Error;
    let mut env = SearchEnv::new(&sc, "cooperative", strict.clone(), 0).unwrap();
    let mut lenient = SearchEnv::new(&sc, "cooperative", config(&sc, 400), 0).unwrap();
    let mut out = Buffers::new(env.layout(), 1);
    let m = env.layout().m;
    loop {
        env.write(0.0, &mut out.out());
        if let Some(j) = (0..m).find(|&j| out.action_mask[j] == 0) {
            if out.action_mask[..m].contains(&1) {
                let mut a = out.planner_action.clone();
                a[0] = j as i64;
                match env.step(&a) {
                    Err(EnvError::Action { agent, message, .. }) => {
                        assert_eq!(agent.as_deref(), Some("vehicle_0"));
                        assert!(message.contains("not feasible"), "{message}");
                    }
                    other => panic!("expected a refusal, got {other:?}"),
                }
                // The nearest feasible turn to candidate j.
                let turn = |k: usize| (k as f64 - j as f64).abs();
                let near = (0..m)
                    .filter(|&k| out.action_mask[k] == 1)
                    .min_by(|&x, &y| turn(x).total_cmp(&turn(y)).then(x.cmp(&y)))
                    .unwrap();
                lenient.step(&a).unwrap();
                a[0] = near as i64;
                env.step(&a).unwrap();
                assert_eq!(env.sim().vehicles[0].plan, lenient.sim().vehicles[0].plan);
                return;
            }
        }
        // Straight ahead (the middle candidate) until the boundary bites.
        let mut a = out.planner_action.clone();
        a[0] = (m / 2) as i64;
        env.step(&a).unwrap();
        lenient.step(&a).unwrap();
    }
}

#[test]
fn the_patch_is_egocentric() {
    // Vehicle 0 heading north along the west edge: patch cell (r, c) lies
    // 8 - r cells north and c - 8 cells east of it; columns 0 to 4 are
    // outside.
    let starts = "[[3.5, 100.5, 90.0], [100.5, 20.5, 90.0], [150.0, 20.0, 0.0], \
                  [20.0, 150.0, 0.0], [180.0, 180.0, 180.0]]";
    let sc = load(
        "high_uncertainty_5.toml",
        &[
            ("vehicles.start", starts),
            ("vehicles.start_jitter", "0.0"),
            ("vehicles.heading_jitter_deg", "0.0"),
        ],
    );
    let mut c = config(&sc, 10);
    c.patch = 17;
    let mut env = SearchEnv::new(&sc, "cooperative", c, 0).unwrap();
    let p = 17;
    let mut b = Buffers::new(env.layout(), 1);
    for _ in 0..6 {
        env.write(0.0, &mut b.out());
        let mut a = b.planner_action.clone();
        a[0] = 1; // vehicles 0 and 1 fly straight on
        a[1] = 1;
        env.step(&a).unwrap();
    }
    env.write(0.0, &mut b.out());
    let sim = env.sim();
    let cols = sim.geometry().cols;
    // Three planned moves (q = 3) and six flown, 2 units each, northwards.
    for (i, (x, y)) in [(0usize, (3.5f64, 100.5 + 18.0)), (1, (100.5, 20.5 + 18.0))] {
        assert_eq!(b.pose[i * 3], x as f32, "vehicle {i}");
        assert!(
            (f64::from(b.pose[i * 3 + 1]) - y).abs() < 1e-4,
            "vehicle {i}"
        );
        let map = sim.known_map(i);
        for r in 0..p {
            for cc in 0..p {
                let (px, py) = (x + cc as f64 - 8.0, y + 8.0 - r as f64);
                let want = if px < 0.0 {
                    0.0
                } else {
                    use coop_core::map::SearchMap;
                    map.certainty(py as usize * cols + px as usize) as f32
                };
                assert_eq!(
                    b.patch[(i * p + r) * p + cc],
                    want,
                    "vehicle {i}, ({r}, {cc})"
                );
            }
        }
    }
    // Vehicle 1 flew north: what lies behind it (8 cells behind the pose it
    // chooses from is 2 behind where it is) has been sensed, what lies ahead
    // has not.
    let v1 = &b.patch[p * p..2 * p * p];
    let row = |r: usize| v1[r * p + 7..r * p + 10].iter().sum::<f32>();
    assert!(
        row(p - 1) > row(0),
        "behind {} vs ahead {}",
        row(p - 1),
        row(0)
    );
}

#[test]
fn the_metric_values_are_coop_runs_metrics() {
    // A target scenario, where most metrics move: every value, every step.
    let sc = load("search_engage.toml", &[]);
    let Scenario::Search(o) = &sc else { panic!() };
    let variant = o.variants.keys().next().unwrap().clone();
    let mut sim = SearchSim::new(o, &variant, 2);
    let mut values = vec![0.0; sim.final_metrics().len()];
    for _ in 0..150 {
        let want = sim.final_metrics();
        assert_eq!(want.len(), values.len());
        sim.final_metric_values(&mut values);
        for ((k, w), v) in want.iter().zip(&values) {
            match w.as_f64() {
                Some(x) => assert_eq!(x, *v, "{k} at step {}", sim.step_index()),
                None => assert!(v.is_nan(), "{k} at step {}", sim.step_index()),
            }
        }
        sim.step();
    }
    assert!(sim.targets_detected() > 0, "the run detected something");
}

#[test]
fn a_lean_observation_flies_the_same_episode_and_leaves_out_the_terms() {
    use coop_core::run::env::Observe;
    let sc = load("high_uncertainty_5.toml", &[("comms.loss", "0.2")]);
    let full = config(&sc, 25);
    let mut lean = full.clone();
    lean.observe = Observe::from_names(["map", "pose", "others", "action_mask"]).unwrap();
    let mut a = SearchEnv::new(&sc, "cooperative", full, 5).unwrap();
    let mut b = SearchEnv::new(&sc, "cooperative", lean, 5).unwrap();
    assert_eq!(b.layout().observe, lean_parts());
    // The actions depend on the step only, so both fly the same moves.
    let mut k = 0;
    let turn = |_: &Buffers| {
        k += 1;
        vec![k % 3; 5]
    };
    let xs = play(&mut a, turn);
    let mut k = 0;
    let ys = play(&mut b, |_| {
        k += 1;
        vec![k % 3; 5]
    });
    assert_eq!(xs.len(), ys.len());
    for (x, y) in xs.iter().zip(&ys) {
        assert_eq!(
            (&x.patch, &x.pose, &x.others, &x.others_mask),
            (&y.patch, &y.pose, &y.others, &y.others_mask)
        );
        assert_eq!(
            (&x.action_mask, &x.reward, &x.terminated),
            (&y.action_mask, &y.reward, &y.terminated)
        );
        assert_eq!(format!("{:?}", x.metrics), format!("{:?}", y.metrics));
        assert!(!x.terms.is_empty() && y.terms.is_empty() && y.raw_terms.is_empty());
        assert!(!x.planner_action.is_empty() && y.planner_action.is_empty());
    }
    let err = Observe::from_names(["map", "terrain"]).unwrap_err();
    assert!(
        err.contains("unknown part \"terrain\"") && err.contains("planner_action"),
        "{err}"
    );

    fn lean_parts() -> Observe {
        Observe {
            map: true,
            pose: true,
            others: true,
            terms: false,
            action_mask: true,
            planner_action: false,
        }
    }
}

#[test]
fn seeds_per_copy_and_same_step_resets_follow_the_episode_seeds() {
    let sc = load("high_uncertainty_2.toml", &[]);
    let batch = Batch {
        num_envs: 3,
        seed: 0,
        autoreset: false,
        threads: 1,
        max_memory: None,
    };
    let mut v = VecEnv::new(&sc, "cooperative", config(&sc, 2), &batch).unwrap();
    let mut b = Buffers::new(v.layout(), 3);
    v.reset_each(&[7, 3, 21], b.out()).unwrap();
    assert_eq!(b.seed, [7, 3, 21]);
    let n = v.layout().n;
    // Nothing ended yet: nothing is reset.
    v.step(&vec![0; 3 * n], b.out()).unwrap();
    let mut fresh = Buffers::new(v.layout(), 3);
    assert_eq!(v.reset_done(fresh.out()).unwrap(), [false; 3]);
    v.step(&vec![0; 3 * n], b.out()).unwrap();
    assert_eq!(b.step, [2, 2, 2]);
    // Ended at the step just taken: every copy starts its next episode
    // now, at seed + num_envs, as a single environment of that seed does.
    assert_eq!(v.reset_done(fresh.out()).unwrap(), [true; 3]);
    assert_eq!(
        (fresh.seed.clone(), fresh.step.clone()),
        (vec![10, 6, 24], vec![0, 0, 0])
    );
    let mut one = SearchEnv::new(&sc, "cooperative", config(&sc, 2), 6).unwrap();
    let mut o = Buffers::new(one.layout(), 1);
    one.write(0.0, &mut o.out());
    let p = v.layout().patch;
    assert_eq!(o.patch[..], fresh.patch[n * p * p..2 * n * p * p]);
    assert!(v.reset_each(&[1, 2], b.out()).is_err());
}
