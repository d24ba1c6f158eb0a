//! Every shipped scenario runs with plain `coop run`, and its log is ready
//! for Foxglove: the schemas it embeds are Foxglove's published JSON Schemas
//! (../shared/foxglove-jsonschema, vendored unchanged in
//! crates/coop-core/schemas), against which every message validates
//! (crates/coop-py/tests/test_schemas.py, with the reference validator,
//! Python's jsonschema). Channels use schema encoding `jsonschema` and
//! message encoding `json`; log times are simulated nanoseconds from a fixed
//! start; each variant draws in its own frame, placed by `/tf`; and the
//! shipped Foxglove layouts are what `coop layout` prints and name only
//! topics and fields the logs have.

use crate::common;

use std::collections::BTreeMap;
use std::path::PathBuf;

use coop_core::record::foxglove::LOG_START_NS;
use coop_core::record::mcap::{read_log, LogContents};
use serde_json::Value;

#[test]
fn vendored_schemas_are_foxgloves_unchanged() {
    let shared = common::root().join("../shared/foxglove-jsonschema");
    if !shared.is_dir() {
        return; // outside the workspace layout; nothing to compare against
    }
    for f in [
        "SceneUpdate.json",
        "Grid.json",
        "FrameTransforms.json",
        "LocationFix.json",
    ] {
        let a = std::fs::read(shared.join(f)).unwrap();
        let b = std::fs::read(common::root().join("crates/coop-core/schemas").join(f)).unwrap();
        assert_eq!(a, b, "{f} differs from Foxglove's");
    }
}

#[test]
fn every_shipped_scenario_runs_and_its_log_is_foxglove_ready() {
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
        // A team of hundreds (large_team.toml) runs its first 40 steps
        // here (its whole run is a benchmark, docs/performance.md), every
        // other scenario in full.
        let text = std::fs::read_to_string(s).unwrap();
        let big = text
            .parse::<toml::Table>()
            .unwrap()
            .get("vehicles")
            .and_then(|v| v.get("count"))
            .and_then(|c| c.as_integer())
            .is_some_and(|n| n >= 100);
        let steps: &[&str] = if big { &["--steps", "40"] } else { &[] };
        let run = |extra: &[&str]| {
            let mut args = vec!["run", s.to_str().unwrap()];
            args.extend_from_slice(steps);
            args.extend_from_slice(extra);
            common::coop_run(&args)
        };
        let o = run(&["-o", out.to_str().unwrap()]);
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
        for c in &log.channels {
            assert_eq!(c.message_encoding, "json", "{}", c.topic);
            assert_eq!(c.schema_encoding, "jsonschema", "{}", c.topic);
            assert!(c.count > 0, "{} is empty", c.topic);
        }
        let mut last_time = BTreeMap::new();
        for m in &log.messages {
            let c = &log.channels[m.channel];
            let _: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let prev = last_time.insert(m.channel, m.log_time);
            assert!(
                prev.is_none_or(|p| p < m.log_time),
                "{}: log times must increase",
                c.topic
            );
        }
        frames_are_per_variant(&log, s);
        layout_fits(&log, s);
        metrics_are_declared(&log, s);
        // The stored summary is what --json prints.
        let j = run(&["--json"]);
        let printed: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
        assert_eq!(log.summary().unwrap(), printed, "{}", s.display());
    }
}

/// Every field of every `/VARIANT/metrics` message is declared in the log's
/// `coop.Metrics` schema, with the type it has (the schema declared only
/// `step`, so Foxglove's plot panel could offer nothing else).
fn metrics_are_declared(log: &LogContents, s: &std::path::Path) {
    let (_, schema) = &log.schemas["coop.Metrics"];
    let schema: Value = serde_json::from_slice(schema).unwrap();
    let props = schema["properties"].as_object().unwrap();
    let fits = |ty: &Value, v: &Value| {
        let types: Vec<&str> = match ty {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().map(|t| t.as_str().unwrap()).collect(),
            _ => panic!("a type is a name or a list"),
        };
        types.iter().any(|t| match *t {
            "integer" => v.is_u64() || v.is_i64(),
            "number" => v.is_number(),
            "null" => v.is_null(),
            "array" => v.is_array(),
            _ => false,
        })
    };
    let mut seen = 0;
    for m in &log.messages {
        if !log.channels[m.channel].topic.ends_with("/metrics") {
            continue;
        }
        let msg: Value = serde_json::from_slice(&m.data).unwrap();
        for (k, v) in msg.as_object().unwrap() {
            let p = props
                .get(k)
                .unwrap_or_else(|| panic!("{}: metric {k} is not in coop.Metrics", s.display()));
            assert!(p["description"].is_string(), "{k}");
            assert!(
                fits(&p["type"], v),
                "{}: {k} = {v} is not {}",
                s.display(),
                p["type"]
            );
        }
        seen += 1;
    }
    assert!(seen > 0, "{}: no metrics", s.display());
}

/// The frame ids of a scene's entities, or a grid's.
fn frame_ids(message: &Value) -> Vec<&str> {
    match message.get("entities") {
        Some(es) => es
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["frame_id"].as_str().unwrap())
            .collect(),
        None => vec![message["frame_id"].as_str().unwrap()],
    }
}

/// Each variant's scenes and grids are in the frame named after it, one
/// `/tf` message at the log's start places every variant's frame in
/// `world` with the boxes apart, and every message is stamped at or after
/// the start.
fn frames_are_per_variant(log: &LogContents, s: &std::path::Path) {
    assert_eq!(log.log_start_ns(), LOG_START_NS);
    assert_eq!(log.coop("log_start"), Some("2000-01-01T00:00:00Z"));
    let tf: Vec<_> = log
        .messages
        .iter()
        .filter(|m| log.channels[m.channel].topic == "/tf")
        .collect();
    assert_eq!(tf.len(), 1, "{}: one /tf message", s.display());
    assert_eq!(
        log.channels[tf[0].channel].schema,
        "foxglove.FrameTransforms"
    );
    assert_eq!(tf[0].log_time, LOG_START_NS);
    let tf: Value = serde_json::from_slice(&tf[0].data).unwrap();
    let mut placed = Vec::new();
    for t in tf["transforms"].as_array().unwrap() {
        assert_eq!(t["parent_frame_id"], "world");
        placed.push((
            t["child_frame_id"].as_str().unwrap().to_owned(),
            t["translation"]["x"].as_f64().unwrap(),
        ));
    }
    let mut variants = Vec::new();
    for m in &log.messages {
        assert!(
            m.log_time >= LOG_START_NS,
            "{}: a message before the start",
            s.display()
        );
        let topic = &log.channels[m.channel].topic;
        let Some((variant, suffix)) = topic[1..].split_once('/') else {
            continue;
        };
        if suffix == "metrics" {
            continue;
        }
        let value: Value = serde_json::from_slice(&m.data).unwrap();
        for f in frame_ids(&value) {
            assert_eq!(f, variant, "{}: {topic} draws in {f}", s.display());
        }
        if !variants.iter().any(|v| v == variant) {
            variants.push(variant.to_owned());
        }
    }
    let names: Vec<&String> = placed.iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        variants.iter().collect::<Vec<_>>(),
        "{}",
        s.display()
    );
    // Side by side, in order: each frame starts right of the one before.
    assert!(
        placed.windows(2).all(|w| w[1].1 > w[0].1),
        "{}: frames overlap: {placed:?}",
        s.display()
    );
}

/// The layout shipped for scenario `s` is what `coop layout` prints for it,
/// and every topic and metric field it names is in `log`.
fn layout_fits(log: &LogContents, s: &std::path::Path) {
    let stem = s.file_stem().unwrap().to_str().unwrap();
    let shipped = common::root().join(format!("scenarios/foxglove/{stem}.json"));
    let shipped = std::fs::read_to_string(&shipped).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (coop layout {} > it)",
            shipped.display(),
            s.display()
        )
    });
    let o = common::coop_run(&["layout", s.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8(o.stdout).unwrap(),
        shipped,
        "scenarios/foxglove/{stem}.json is stale: regenerate it with `bash scripts/regenerate.sh`"
    );
    let layout: Value = serde_json::from_str(&shipped).unwrap();
    let topics: Vec<&str> = log.channels.iter().map(|c| c.topic.as_str()).collect();
    let config = layout["configById"].as_object().unwrap();
    for t in config["3D!scene"]["topics"].as_object().unwrap().keys() {
        assert!(
            topics.contains(&t.as_str()),
            "{stem}: the layout shows {t}, not in the log"
        );
    }
    let metrics: Vec<Value> = log
        .messages
        .iter()
        .filter(|m| log.channels[m.channel].topic.ends_with("/metrics"))
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    for (id, panel) in config.iter().filter(|(id, _)| id.starts_with("Plot!")) {
        for p in panel["paths"].as_array().unwrap() {
            let path = p["value"].as_str().unwrap();
            let (topic, field) = path.rsplit_once('.').unwrap();
            assert!(
                topics.contains(&topic),
                "{stem} {id}: {topic} is not in the log"
            );
            assert!(
                metrics
                    .iter()
                    .any(|m| m.get(field).is_some_and(|v| !v.is_null())),
                "{stem} {id}: no metrics message has a value for {field}"
            );
        }
    }
}
