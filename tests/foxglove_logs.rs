//! Every shipped scenario runs with plain `coop run`, and every message of
//! its log on a `foxglove.*` schema validates against Foxglove's published
//! JSON Schema (../shared/foxglove-jsonschema, vendored unchanged in
//! crates/coop-core/schemas). Channels use schema encoding `jsonschema` and
//! message encoding `json`; log times are simulated nanoseconds.

use crate::common;

use std::collections::BTreeMap;
use std::path::PathBuf;

use coop_core::record::mcap::read_log;

fn schema_dir() -> PathBuf {
    let shared = common::root().join("../shared/foxglove-jsonschema");
    if shared.is_dir() {
        shared
    } else {
        common::root().join("crates/coop-core/schemas")
    }
}

#[test]
fn vendored_schemas_are_foxgloves_unchanged() {
    let shared = common::root().join("../shared/foxglove-jsonschema");
    if !shared.is_dir() {
        return; // outside the workspace layout; nothing to compare against
    }
    for f in ["SceneUpdate.json", "Grid.json"] {
        let a = std::fs::read(shared.join(f)).unwrap();
        let b = std::fs::read(common::root().join("crates/coop-core/schemas").join(f)).unwrap();
        assert_eq!(a, b, "{f} differs from Foxglove's");
    }
}

fn validators() -> BTreeMap<String, jsonschema::Validator> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(schema_dir()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "json") {
            let schema: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
            let name = format!("foxglove.{}", p.file_stem().unwrap().to_string_lossy());
            out.insert(name, jsonschema::validator_for(&schema).unwrap());
        }
    }
    out
}

#[test]
fn every_shipped_scenario_runs_and_its_log_validates() {
    let validators = validators();
    let dir = common::tempdir();
    let mut scenarios: Vec<PathBuf> = std::fs::read_dir(common::root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenarios.sort();
    assert!(scenarios.len() >= 3);
    for s in &scenarios {
        let out = dir.path().join("log.mcap");
        let o = common::coop_run(&["run", s.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{}: {}",
            s.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(&out).unwrap();
        let log = read_log(&bytes, true).unwrap();
        assert!(log
            .coop("scenario_toml")
            .is_some_and(|t| t.contains("kind")));
        let mut checked = 0;
        for c in &log.channels {
            assert_eq!(c.message_encoding, "json", "{}", c.topic);
            assert_eq!(c.schema_encoding, "jsonschema", "{}", c.topic);
            assert!(c.count > 0, "{} is empty", c.topic);
        }
        let mut last_time = BTreeMap::new();
        for m in &log.messages {
            let c = &log.channels[m.channel];
            let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            if c.schema.starts_with("foxglove.") {
                let v = validators
                    .get(&c.schema)
                    .unwrap_or_else(|| panic!("no Foxglove schema {}", c.schema));
                if let Err(e) = v.validate(&value) {
                    panic!(
                        "{}: {} message at {} does not validate: {e}",
                        s.display(),
                        c.topic,
                        m.log_time
                    );
                }
                checked += 1;
            }
            let prev = last_time.insert(m.channel, m.log_time);
            assert!(
                prev.is_none_or(|p| p < m.log_time),
                "{}: log times must increase",
                c.topic
            );
        }
        assert!(checked > 0, "{}: no foxglove messages", s.display());
        // The stored summary is what --json prints.
        let j = common::coop_run(&["run", s.to_str().unwrap(), "--json"]);
        let printed: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
        assert_eq!(log.summary().unwrap(), printed, "{}", s.display());
    }
}
