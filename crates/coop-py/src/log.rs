//! Results rebuilt from MCAP logs: the summary the log stores (so that it is
//! the run's exactly), the series from it, and the arrays that core's
//! `record::decode` rebuilds from the logged messages in one streaming pass
//! (search `trajectories`, `headings`, `maps`, `map_steps`, `final_map`,
//! and with targets `target_tracks`, `target_priority`,
//! `target_detected_step`, `engagements`;
//! swarm `positions`, `position_steps`) plus swarm `distances` from the
//! series. The map grids stay bytes until `maps` is asked for.

use std::collections::BTreeMap;

use coop_core::record::decode::Decoded;
use coop_core::record::mcap::LogContents;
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

fn distances(series: &IndexMap<String, Column>, n: usize) -> Option<Array> {
    let Some(Column::Rows(rows)) = series.get("distances") else {
        return None;
    };
    let links = n.saturating_sub(1);
    let len = rows.len();
    let mut d = vec![f64::NAN; links * len];
    for (t, r) in rows.iter().enumerate() {
        for (i, e) in r.iter().enumerate().take(links) {
            d[i * len + t] = *e;
        }
    }
    Some(Array {
        shape: vec![links, len],
        data: d,
    })
}

/// A result from a log's contents, with `log_path` recorded.
pub fn result_from_log(
    c: LogContents,
    mut decoded: BTreeMap<String, Decoded>,
    log_path: String,
) -> Result<RunData, String> {
    let summary = c.summary().map_err(|e| e.to_string())?;
    let toml = meta(&c, "scenario_toml")?.to_owned();
    // The stored scenario names its data files by absolute path.
    let read = coop_cli::input::file_reader(std::path::Path::new("."), Vec::new());
    let scenario = Scenario::load_from(&toml, &[], &read)
        .map_err(|e| format!("the log's scenario does not load with this coop: {e}"))?;
    let (dt, shape) = match &scenario {
        Scenario::Search(o) => (o.vehicles.dt, (o.vehicles.count as usize, 2)),
        Scenario::Swarm(o) => (
            o.swarm.dt,
            (o.swarm.members as usize, o.swarm.dimensions as usize),
        ),
    };
    let dt_ns = (dt * 1e9).round() as u64;
    let start_ns = c.log_start_ns();
    let empty = serde_json::Map::new();
    let vs = summary
        .get("variants")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let mut variants = Vec::with_capacity(vs.len());
    let mut maps = Vec::with_capacity(vs.len());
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
        let d = decoded.remove(name).unwrap_or_default();
        let mut grids = None;
        match &scenario {
            Scenario::Search(o) => {
                if let Some((traj, head)) = d.trajectories(shape.0) {
                    // On the Earth: the same positions in latitude and
                    // longitude, as the run gave them.
                    let latlon = o.region.origin.map(|g| Array {
                        shape: traj.shape.clone(),
                        data: g.frame().latlon(&traj.data),
                    });
                    arrays.insert("trajectories".into(), traj);
                    if let Some(latlon) = latlon {
                        arrays.insert("trajectories_latlon".into(), latlon);
                    }
                    arrays.insert("headings".into(), head);
                }
                for (key, a) in d.target_arrays(start_ns, dt_ns) {
                    arrays.insert(key.into(), a);
                }
                if !d.grids.is_empty() {
                    if let Some(last) = d.grids.last() {
                        arrays.insert("final_map".into(), last);
                    }
                    arrays.insert("map_steps".into(), d.grids.steps(start_ns, dt_ns));
                    grids = Some(d.grids);
                }
            }
            Scenario::Swarm(_) => {
                if let Some((pos, steps)) = d.positions(shape.0, shape.1, start_ns, dt_ns) {
                    arrays.insert("positions".into(), pos);
                    arrays.insert("position_steps".into(), steps);
                }
                if let Some(dist) = distances(&series, shape.0) {
                    arrays.insert("distances".into(), dist);
                }
            }
        }
        maps.push(grids);
        variants.push(VariantResult {
            name: name.clone(),
            final_metrics,
            series,
            arrays,
            log: Vec::new(),
            bounds: None,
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
        maps,
        channels: c.channels,
        log_path: Some(log_path),
    })
}
