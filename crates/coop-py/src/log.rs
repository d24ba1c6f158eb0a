//! Results rebuilt from MCAP logs: the summary the log stores (so that it is
//! the run's exactly), the series from it, and arrays decoded from the
//! logged messages.
//!
//! Arrays from a log: search `trajectories` and `headings` (from each step's
//! `/VARIANT/agents` scene; positions exact, headings from the logged
//! quaternion), `maps` and `map_steps` (every logged `/VARIANT/search_map`
//! grid, which stores certainty as 8-bit values, so within 1/255 of the run's)
//! and `final_map` (the last of them); swarm `positions` and
//! `position_steps` (each logged `/VARIANT/swarm` scene, exact, the first
//! three coordinates where M > 3) and `distances` (from the series, exact).

use std::collections::BTreeMap;

use base64::Engine;
use coop_core::record::mcap::{LogContents, LoggedMessage};
use coop_core::record::{Array, Column, RunResult, VariantResult};
use coop_core::Scenario;
use indexmap::IndexMap;
use serde_json::Value;

use crate::conv::column_from_json;
use crate::result::RunData;

fn meta<'a>(c: &'a LogContents, key: &str) -> Result<&'a str, String> {
    c.coop(key)
        .ok_or_else(|| format!("not a coop log: no `{key}` in its coop metadata"))
}

fn parse_u64(c: &LogContents, key: &str) -> Result<u64, String> {
    let s = meta(c, key)?;
    s.parse()
        .map_err(|_| format!("not a coop log: `{key}` is not a number (got {s})"))
}

/// The variant and topic suffix of `/VARIANT/SUFFIX`.
fn split_topic(topic: &str) -> Option<(&str, &str)> {
    topic.strip_prefix('/')?.rsplit_once('/')
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    let mut cur = v;
    for p in path {
        cur = cur.get(*p)?;
    }
    cur.as_f64()
}

/// Entities of a scene whose id is `PREFIX{i}`, with i.
fn entities<'a>(scene: &'a Value, prefix: &'a str) -> impl Iterator<Item = (usize, &'a Value)> {
    scene
        .get("entities")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(move |e| {
            let id = e.get("id")?.as_str()?.strip_prefix(prefix)?;
            Some((id.parse().ok()?, e))
        })
}

fn step_of(m: &LoggedMessage, dt_ns: u64, index: usize) -> u64 {
    m.log_time.checked_div(dt_ns).unwrap_or(index as u64)
}

/// Per-variant messages by topic suffix, in log order.
type ByTopic<'a> = BTreeMap<(&'a str, &'a str), Vec<&'a LoggedMessage>>;

fn search_arrays(
    msgs: &ByTopic<'_>,
    name: &str,
    n: usize,
    dt_ns: u64,
    arrays: &mut IndexMap<String, Array>,
) -> Result<(), String> {
    if let Some(scenes) = msgs.get(&(name, "agents")) {
        let k = scenes.len();
        let mut traj = vec![f64::NAN; n * k * 2];
        let mut head = vec![f64::NAN; n * k];
        for (t, m) in scenes.iter().enumerate() {
            let scene: Value = serde_json::from_slice(&m.data)
                .map_err(|e| format!("bad /{name}/agents message: {e}"))?;
            for (i, e) in entities(&scene, "vehicle/").filter(|(i, _)| *i < n) {
                let pose = e
                    .get("arrows")
                    .and_then(|a| a.get(0))
                    .and_then(|a| a.get("pose"));
                let Some(pose) = pose else { continue };
                let at = i * k + t;
                traj[2 * at] = num(pose, &["position", "x"]).unwrap_or(f64::NAN);
                traj[2 * at + 1] = num(pose, &["position", "y"]).unwrap_or(f64::NAN);
                let qz = num(pose, &["orientation", "z"]).unwrap_or(f64::NAN);
                let qw = num(pose, &["orientation", "w"]).unwrap_or(f64::NAN);
                head[at] = coop_core::geom::wrap_angle(2.0 * qz.atan2(qw));
            }
        }
        arrays.insert(
            "trajectories".into(),
            Array {
                shape: vec![n, k, 2],
                data: traj,
            },
        );
        arrays.insert(
            "headings".into(),
            Array {
                shape: vec![n, k],
                data: head,
            },
        );
    }
    if let Some(grids) = msgs.get(&(name, "search_map")) {
        let mut maps = Vec::new();
        let mut steps = Vec::new();
        let (mut rows, mut cols) = (0, 0);
        for (idx, m) in grids.iter().enumerate() {
            let g: Value = serde_json::from_slice(&m.data)
                .map_err(|e| format!("bad /{name}/search_map message: {e}"))?;
            let c = g.get("column_count").and_then(Value::as_u64).unwrap_or(0) as usize;
            let bytes = base64::engine::general_purpose::STANDARD
                .decode(g.get("data").and_then(Value::as_str).unwrap_or(""))
                .map_err(|e| format!("bad /{name}/search_map grid data: {e}"))?;
            if c == 0 || bytes.len() % c != 0 || (cols != 0 && (c, bytes.len() / c) != (cols, rows))
            {
                return Err(format!(
                    "bad /{name}/search_map grid: {c} columns, {} cells",
                    bytes.len()
                ));
            }
            cols = c;
            rows = bytes.len() / c;
            maps.extend(bytes.iter().map(|&b| f64::from(b) / 255.0));
            steps.push(step_of(m, dt_ns, idx) as f64);
        }
        if let Some(last) = maps
            .len()
            .checked_sub(rows * cols)
            .filter(|_| rows * cols > 0)
        {
            arrays.insert(
                "final_map".into(),
                Array {
                    shape: vec![rows, cols],
                    data: maps[last..].to_vec(),
                },
            );
        }
        arrays.insert(
            "maps".into(),
            Array {
                shape: vec![steps.len(), rows, cols],
                data: maps,
            },
        );
        arrays.insert(
            "map_steps".into(),
            Array {
                shape: vec![steps.len()],
                data: steps,
            },
        );
    }
    Ok(())
}

fn swarm_arrays(
    msgs: &ByTopic<'_>,
    name: &str,
    (n, m): (usize, usize),
    dt_ns: u64,
    series: &IndexMap<String, Column>,
    arrays: &mut IndexMap<String, Array>,
) -> Result<(), String> {
    if let Some(scenes) = msgs.get(&(name, "swarm")) {
        let k = scenes.len();
        let shown = m.min(3);
        let mut pos = vec![f64::NAN; n * k * shown];
        let mut steps = Vec::with_capacity(k);
        for (t, msg) in scenes.iter().enumerate() {
            let scene: Value = serde_json::from_slice(&msg.data)
                .map_err(|e| format!("bad /{name}/swarm message: {e}"))?;
            for (i, e) in entities(&scene, "member/").filter(|(i, _)| (1..=n).contains(i)) {
                let p = e
                    .get("spheres")
                    .and_then(|s| s.get(0))
                    .and_then(|s| s.get("pose"));
                let Some(p) = p else { continue };
                let at = ((i - 1) * k + t) * shown;
                for (c, axis) in ["x", "y", "z"].iter().take(shown).enumerate() {
                    pos[at + c] = num(p, &["position", axis]).unwrap_or(f64::NAN);
                }
            }
            steps.push(step_of(msg, dt_ns, t) as f64);
        }
        arrays.insert(
            "positions".into(),
            Array {
                shape: vec![n, k, shown],
                data: pos,
            },
        );
        arrays.insert(
            "position_steps".into(),
            Array {
                shape: vec![k],
                data: steps,
            },
        );
    }
    if let Some(Column::Rows(rows)) = series.get("distances") {
        let links = n.saturating_sub(1);
        let len = rows.len();
        let mut d = vec![f64::NAN; links * len];
        for (t, r) in rows.iter().enumerate() {
            for (i, e) in r.iter().enumerate().take(links) {
                d[i * len + t] = *e;
            }
        }
        arrays.insert(
            "distances".into(),
            Array {
                shape: vec![links, len],
                data: d,
            },
        );
    }
    Ok(())
}

/// A result from a log's contents, with `log_path` recorded.
pub fn result_from_log(c: LogContents, log_path: String) -> Result<RunData, String> {
    let summary = c.summary().map_err(|e| e.to_string())?;
    let toml = meta(&c, "scenario_toml")?.to_owned();
    let scenario = Scenario::load(&toml, &[])
        .map_err(|e| format!("the log's scenario does not load with this coop: {e}"))?;
    let (dt, shape) = match &scenario {
        Scenario::Search(o) => (o.vehicles.dt, (o.vehicles.count as usize, 2)),
        Scenario::Swarm(o) => (
            o.swarm.dt,
            (o.swarm.members as usize, o.swarm.dimensions as usize),
        ),
    };
    let dt_ns = (dt * 1e9).round() as u64;
    let mut msgs: ByTopic<'_> = BTreeMap::new();
    for m in &c.messages {
        let topic = &c.channels[m.channel].topic;
        if let Some(key) = split_topic(topic) {
            msgs.entry(key).or_default().push(m);
        }
    }
    let empty = serde_json::Map::new();
    let vs = summary
        .get("variants")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let mut variants = Vec::with_capacity(vs.len());
    for (name, v) in vs {
        let final_metrics: IndexMap<String, Value> = v
            .get("final")
            .and_then(Value::as_object)
            .map(|o| o.iter().map(|(k, x)| (k.clone(), x.clone())).collect())
            .unwrap_or_default();
        let mut series = IndexMap::new();
        for (k, col) in v.get("series").and_then(Value::as_object).unwrap_or(&empty) {
            let col = column_from_json(col)
                .ok_or_else(|| format!("bad series `{k}` of variant `{name}` in the summary"))?;
            series.insert(k.clone(), col);
        }
        let mut arrays = IndexMap::new();
        match &scenario {
            Scenario::Search(_) => search_arrays(&msgs, name, shape.0, dt_ns, &mut arrays)?,
            Scenario::Swarm(_) => swarm_arrays(&msgs, name, shape, dt_ns, &series, &mut arrays)?,
        }
        variants.push(VariantResult {
            name: name.clone(),
            final_metrics,
            series,
            arrays,
            log: Vec::new(),
        });
    }
    Ok(RunData {
        run: RunResult {
            scenario: meta(&c, "scenario")?.to_owned(),
            kind: meta(&c, "kind")?.to_owned(),
            seed: parse_u64(&c, "seed")?,
            steps: parse_u64(&c, "steps")?,
            resolved_toml: toml,
            variants,
        },
        stored_summary: Some(summary),
        channels: c.channels,
        log_path: Some(log_path),
    })
}
