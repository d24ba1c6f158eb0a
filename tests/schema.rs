//! The scenario JSON Schema (`coop schema`) and reference
//! (`coop schema --markdown`): the shipped copies are current. That every
//! shipped scenario and its fully resolved form validate, and that a typo,
//! a wrong type or an unknown choice fails the schema as it fails the
//! loader, is checked with the reference validator (Python's jsonschema)
//! in crates/coop-py/tests/test_schemas.py.

use crate::common;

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
            "{file} is stale: regenerate it with `bash scripts/regenerate.sh` (coop {})",
            args.join(" ")
        );
    }
}

#[test]
fn every_strategy_is_in_the_schema_and_the_reference() {
    // The names come from the core's one list; the schema and the
    // reference are generated, so a strategy added without regenerating
    // them (`bash scripts/regenerate.sh`) fails here and in the staleness
    // test above.
    let schema = std::fs::read_to_string(common::root().join("scenarios/schema.json")).unwrap();
    let reference = std::fs::read_to_string(common::root().join("docs/scenarios.md")).unwrap();
    for s in coop_core::search::options::Strategy::ALL {
        let quoted = format!("\"{}\"", s.name());
        assert!(
            schema.contains(&quoted),
            "{} not in scenarios/schema.json",
            s.name()
        );
        assert!(
            reference.contains(s.name()),
            "{} not in docs/scenarios.md",
            s.name()
        );
    }
}

#[test]
fn every_term_is_registered_and_in_the_schema_and_the_reference() {
    let o = common::search_options("search_engage.toml", &[]);
    let schema = std::fs::read_to_string(common::root().join("scenarios/schema.json")).unwrap();
    let reference = std::fs::read_to_string(common::root().join("docs/scenarios.md")).unwrap();
    for name in coop_core::search::terms::names() {
        let term = coop_core::search::terms::build(name, &o)
            .unwrap_or_else(|| panic!("{name} is named but terms::build does not make it"));
        assert_eq!(term.name(), name);
        assert!(
            schema.contains(&format!("\"{name}\"")),
            "{name} not in scenarios/schema.json"
        );
        assert!(reference.contains(name), "{name} not in docs/scenarios.md");
    }
    assert!(coop_core::search::terms::build("S4", &o).is_none());
}
