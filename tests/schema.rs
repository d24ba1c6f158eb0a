//! The scenario JSON Schema (`coop schema`) and reference
//! (`coop schema --markdown`): the shipped copies are current, every
//! shipped scenario and its fully resolved form validate, and a typo, a
//! wrong type or an unknown choice fails the schema as it fails the loader.

use crate::common;

use coop_core::Scenario;
use serde_json::Value;

fn printed(args: &[&str]) -> String {
    let o = common::coop_run(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn the_shipped_schema_and_reference_are_what_coop_prints() {
    for (args, file) in [
        (&["schema"][..], "scenarios/schema.json"),
        (&["schema", "--markdown"][..], "docs/scenarios.md"),
    ] {
        let shipped = std::fs::read_to_string(common::root().join(file)).unwrap();
        assert!(
            printed(args) == shipped,
            "{file} is stale: regenerate it with coop {}",
            args.join(" ")
        );
    }
}

fn validator() -> jsonschema::Validator {
    let text = std::fs::read_to_string(common::root().join("scenarios/schema.json")).unwrap();
    jsonschema::validator_for(&serde_json::from_str(&text).unwrap()).unwrap()
}

fn as_json(toml_text: &str) -> Value {
    toml::from_str(toml_text).unwrap()
}

fn shipped() -> Vec<(String, String)> {
    let mut out: Vec<_> = std::fs::read_dir(common::root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.display().to_string(), text)
        })
        .collect();
    out.sort();
    assert!(out.len() >= 5);
    out
}

#[test]
fn every_shipped_scenario_and_its_resolved_form_validate() {
    let v = validator();
    for (path, text) in shipped() {
        assert!(text.starts_with("#:schema ./schema.json\n"), "{path}");
        let resolved = Scenario::load(&text, &[]).unwrap().resolved_toml();
        for (what, t) in [("file", &text), ("resolved", &resolved)] {
            let errors: Vec<String> = v.iter_errors(&as_json(t)).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{path} ({what}): {errors:?}");
        }
    }
}

#[test]
fn what_the_loader_refuses_key_by_key_the_schema_refuses() {
    let v = validator();
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml")).unwrap();
    let search = as_json(&text);
    let swarm = as_json(&std::fs::read_to_string(common::scenario("swarm_async.toml")).unwrap());
    type Change = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Value, Change)> = vec![
        (
            "a typo",
            search.clone(),
            Box::new(|s| s["vehicles"]["sped"] = 2.0.into()),
        ),
        (
            "a wrong type",
            search.clone(),
            Box::new(|s| s["vehicles"]["count"] = "five".into()),
        ),
        (
            "an unknown strategy",
            search.clone(),
            Box::new(|s| s["variants"]["cooperative"]["strategy"] = "planer".into()),
        ),
        (
            "a missing key",
            search.clone(),
            Box::new(|s| {
                s.as_object_mut().unwrap().remove("steps");
            }),
        ),
        (
            "an unknown kind",
            search.clone(),
            Box::new(|s| s["kind"] = "serch".into()),
        ),
        (
            "search keys in a swarm",
            swarm.clone(),
            Box::new(|s| {
                s["region"] = serde_json::json!({"width": 10.0, "height": 10.0});
            }),
        ),
        (
            "a three-weight shorthand of two",
            search,
            Box::new(|s| {
                s["planner"]["weights"] = serde_json::json!([0.5, 0.5]);
            }),
        ),
        (
            "an unknown step function",
            swarm,
            Box::new(|s| {
                s["variants"]["partial_gf"]["step"] = "g_x".into();
            }),
        ),
    ];
    for (what, mut s, change) in cases {
        change(&mut s);
        assert!(!v.is_valid(&s), "the schema accepts {what}");
        let text = toml::to_string(&s).unwrap();
        assert!(
            Scenario::load(&text, &[]).is_err(),
            "the loader accepts {what}"
        );
    }
}
