//! `strategy = "rollout"`: multiagent rollout over a base strategy. With
//! the team's knowledge, fortification and the horizon at the run's end,
//! its final metric is never worse than its base's (the cost-improvement
//! property of rollout, exact because the simulation is the engine's own
//! step on a copy of the variant); it is the same on 1 and 2 threads; and a
//! rollout over a rollout, or over `external`, is refused.

use rayon::prelude::*;

use crate::common;
use coop_core::search::SearchSim;
use coop_core::Scenario;

/// `scenarios/NAME.toml` with its variants replaced by one, `v`, given by
/// `variant` (the body of `[variants.v]`).
fn shipped_with(name: &str, variant: &str) -> Scenario {
    let text = std::fs::read_to_string(common::scenario(&format!("{name}.toml")))
        .expect("shipped scenario");
    let head = &text[..text.find("[variants.").expect("variants")];
    Scenario::load(&format!("{head}[variants.v]\n{variant}\n"), &[]).expect("valid")
}

/// The final uncertainty (%) of variant `v` after `steps` steps.
fn final_uncertainty(s: &Scenario, seed: u64, steps: u64) -> f64 {
    let Scenario::Search(o) = s else {
        unreachable!()
    };
    let mut sim = SearchSim::setup(o, "v", seed).steps(steps).build();
    for _ in 0..steps {
        sim.step();
    }
    sim.uncertainty_pct()
}

fn improves_on(base: &str) {
    for name in ["high_uncertainty_2", "high_uncertainty_5"] {
        let plain = shipped_with(name, &format!("strategy = \"{base}\""));
        let rollout = shipped_with(
            name,
            &format!(
                "strategy = \"rollout\"\nrollout = {{ base = \"{base}\", horizon = \"end\", \
                 knowledge = \"team\", fortified = true }}"
            ),
        );
        let pairs: Vec<(u64, f64, f64)> = (0..10u64)
            .into_par_iter()
            .map(|seed| {
                (
                    seed,
                    final_uncertainty(&plain, seed, 300),
                    final_uncertainty(&rollout, seed, 300),
                )
            })
            .collect();
        for (seed, b, r) in &pairs {
            assert!(
                r <= b,
                "{name} seed {seed}: rollout over {base} ends at {r} %, its base at {b} %"
            );
        }
        // And it does improve somewhere: a rollout that only ever flies its
        // base would pass the line above.
        assert!(
            pairs.iter().any(|(_, b, r)| r < b),
            "{name}: rollout over {base} never beat its base: {pairs:?}"
        );
    }
}

#[test]
fn a_team_rollout_to_the_end_is_never_worse_than_its_zamboni() {
    improves_on("zamboni");
}

#[test]
fn a_team_rollout_to_the_end_is_never_worse_than_its_map_aware_coverage() {
    improves_on("coverage");
}

#[test]
fn a_rollout_is_the_same_on_one_and_two_threads() {
    for knowledge in ["team", "own"] {
        let s = shipped_with(
            "high_uncertainty_5",
            &format!(
                "strategy = \"rollout\"\nrollout = {{ base = \"zamboni\", horizon = 40, \
                 knowledge = \"{knowledge}\" }}"
            ),
        );
        let one = common::log_and_summary(&s, 3, Some(60), 1);
        let two = common::log_and_summary(&s, 3, Some(60), 2);
        assert!(one.0 == two.0, "{knowledge}: the logs differ");
        assert_eq!(one.1, two.1, "{knowledge}");
    }
}

#[test]
fn a_rollout_over_a_rollout_or_external_is_refused_naming_the_key() {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_2.toml")).unwrap();
    let head = &text[..text.find("[variants.").unwrap()];
    for base in ["rollout", "external"] {
        let bad = format!(
            "{head}[variants.r]\nstrategy = \"rollout\"\nrollout = {{ base = \"{base}\" }}\n"
        );
        let e = Scenario::load(&bad, &[]).expect_err(base).to_string();
        assert!(e.contains("variants.r.rollout.base"), "{e}");
        assert!(e.contains(&format!("not `{base}`")), "{e}");
    }
    for (value, says) in [
        ("0", "at least 1"),
        ("\"forever\"", "unknown horizon"),
        ("2.5", "a number of steps"),
    ] {
        let bad = format!(
            "{head}[variants.r]\nstrategy = \"rollout\"\nrollout = {{ horizon = {value} }}\n"
        );
        let e = Scenario::load(&bad, &[]).expect_err(value).to_string();
        assert!(e.contains("horizon") && e.contains(says), "{value}: {e}");
    }
    let stray = format!("{head}[variants.z]\nstrategy = \"zamboni\"\nrollout = {{ }}\n");
    let e = Scenario::load(&stray, &[]).expect_err("stray").to_string();
    assert!(
        e.contains("variants.z.rollout") && e.contains("not `rollout`"),
        "{e}"
    );
}

#[test]
fn a_short_horizon_or_own_knowledge_rollout_runs_and_differs_from_its_base() {
    let base = shipped_with("high_uncertainty_2", "strategy = \"zamboni\"");
    let b = final_uncertainty(&base, 1, 120);
    for options in [
        "base = \"zamboni\", horizon = 30",
        "base = \"zamboni\", knowledge = \"own\"",
        "base = \"random\", horizon = 20",
    ] {
        let s = shipped_with(
            "high_uncertainty_2",
            &format!("strategy = \"rollout\"\nrollout = {{ {options} }}"),
        );
        let r = final_uncertainty(&s, 1, 120);
        assert!(r.is_finite() && r > 0.0 && r < 100.0, "{options}: {r}");
        assert_ne!(r, b, "{options}: the rollout flew exactly its base");
    }
}

#[test]
fn a_rollout_over_a_pattern_can_redivide_and_one_over_the_planner_cannot() {
    let variant = |base: &str, redivide: bool| {
        format!(
            "strategy = \"rollout\"\nredivide = {redivide}\nrollout = {{ base = \"{base}\", horizon = 30 }}"
        )
    };
    let text = std::fs::read_to_string(common::scenario("robustness.toml")).unwrap();
    let head = &text[..text.find("[variants.").unwrap()];
    let bad = format!("{head}[variants.v]\n{}\n", variant("planner", true));
    let e = Scenario::load(&bad, &[]).expect_err("planner").to_string();
    assert!(e.contains("variants.v.redivide"), "{e}");
    // Vehicle 1 lost at step 20: re-divided, the survivors' sectors change.
    let set = [(
        "losses.at".to_owned(),
        "[{ vehicle = 1, step = 20 }]".to_owned(),
    )];
    let load = |redivide: bool| {
        let s = format!("{head}[variants.v]\n{}\n", variant("zamboni", redivide));
        Scenario::load(&s, &set).expect("a rollout over the zamboni re-divides")
    };
    let (fixed, fair) = (load(false), load(true));
    assert_ne!(
        final_uncertainty(&fixed, 0, 80),
        final_uncertainty(&fair, 0, 80)
    );
}
