//! Log messages for a search variant: `/VARIANT/agents` (each vehicle, its
//! heading, its planned q-step path as a line strip, its swath, and its trail
//! so far), `/VARIANT/metrics` and `/VARIANT/search_map`.
//!
//! The per-step messages are written straight to JSON text ([`JsonOut`]):
//! they are the bulk of a log, and building `serde_json::Value` trees for
//! them dominated logged runs.

use crate::record::foxglove::{self as fx, LINE_LOOP, LINE_STRIP, PALETTE};
use crate::record::json::JsonOut;
use crate::record::{LogMessage, Topic};

use super::sensor::sweep_corners;
use super::sim::SearchSim;

/// Trail points per trail entity; finished blocks stay in the scene unchanged.
const TRAIL_BLOCK: usize = 25;

const SWATH_COLOR: [f64; 4] = [1.0, 1.0, 1.0, 0.8];

/// Each vehicle's trail points since its current block began.
pub struct Trails {
    blocks: Vec<Vec<(f64, f64)>>,
}

impl Trails {
    /// Empty trails for `n` vehicles.
    pub fn new(n: usize) -> Self {
        Self {
            blocks: vec![Vec::new(); n],
        }
    }
}

/// The foxglove.SceneUpdate of every vehicle at time `t`.
pub fn agents(sim: &SearchSim, t: u64, trails: &mut Trails, log: &mut Vec<LogMessage>) {
    let k = sim.step_index() as usize;
    let mut j = JsonOut::with_capacity(2048 * sim.vehicles.len());
    j.raw(r#"{"deletions":[],"entities":["#);
    for (n, v) in sim.vehicles.iter().enumerate() {
        if n > 0 {
            j.raw(",");
        }
        let c = PALETTE[v.id % PALETTE.len()];
        let p = v.pose.pos;
        let force = format!("{:.4},{:.4}", v.force.x, v.force.y);
        j.entity_start(t, &format!("vehicle/{}", v.id), &[("force", &force)]);
        j.raw(r#"[{"pose":"#).pose(p.x, p.y, 1.0, v.pose.heading);
        j.raw(r#","shaft_length":4.2,"shaft_diameter":0.9,"head_length":1.8,"head_diameter":2.1,"color":"#);
        j.color(c)
            .raw(r#"}],"cubes":[],"spheres":[],"cylinders":[],"lines":["#);
        let plan = std::iter::once((p.x, p.y)).chain(v.plan.iter().map(|q| (q.pos.x, q.pos.y)));
        j.line(LINE_STRIP, plan, 0.5, 0.6, c).raw(",");
        let (a, b) = v.last_move;
        let corners = sweep_corners(a, b, sim.swath());
        j.line(
            LINE_LOOP,
            corners.iter().map(|q| (q.x, q.y)),
            0.1,
            0.3,
            SWATH_COLOR,
        );
        j.raw(r#"],"triangles":[],"texts":[{"pose":"#)
            .pose(p.x, p.y, 3.0, 0.0);
        j.raw(r#","billboard":true,"font_size":14,"scale_invariant":true,"color":"#)
            .color(c);
        j.raw(r#","text":"#)
            .string(&format!("A{}", v.id + 1))
            .raw(r#"}],"models":[]}"#);
        let block = &mut trails.blocks[v.id];
        block.push((p.x, p.y));
        j.raw(",")
            .entity_start(t, &format!("trail/{}/{}", v.id, k / TRAIL_BLOCK), &[]);
        j.raw(r#"[],"cubes":[],"spheres":[],"cylinders":[],"lines":["#);
        j.line(LINE_STRIP, block.iter().copied(), 0.2, 0.4, c);
        j.raw(r#"],"triangles":[],"texts":[],"models":[]}"#);
        if (k + 1) % TRAIL_BLOCK == 0 {
            // The next block starts where this one ends, so the trail is unbroken.
            let last = *block.last().expect("just pushed");
            block.clear();
            block.push(last);
        }
    }
    j.raw("]}");
    log.push(LogMessage {
        topic: Topic::Agents,
        log_time: t,
        data: j.buf.into_bytes(),
    });
}

/// The `/VARIANT/metrics` message at time `t`.
pub fn metrics(sim: &SearchSim, t: u64, log: &mut Vec<LogMessage>) {
    let mut j = JsonOut::with_capacity(128);
    j.raw(r#"{"step":"#).int(sim.step_index());
    j.raw(r#","uncertainty_pct":"#).num(sim.uncertainty_pct());
    j.raw(r#","target_gain_pct":"#);
    match sim.target_gain_pct() {
        Some(g) => j.num(g),
        None => j.raw("null"),
    };
    j.raw(r#","overlap_pct":"#).num(sim.overlap_pct()).raw("}");
    log.push(LogMessage {
        topic: Topic::Metrics,
        log_time: t,
        data: j.buf.into_bytes(),
    });
}

/// The foxglove.Grid of the team's combined certainty at time `t`.
pub fn search_map(sim: &SearchSim, t: u64, log: &mut Vec<LogMessage>) {
    let g = sim.geometry();
    let v = fx::grid_u8(t, g.cols, g.cell, "certainty", sim.team_map().values());
    log.push(LogMessage {
        topic: Topic::SearchMap,
        log_time: t,
        data: serde_json::to_vec(&v).expect("JSON values serialise"),
    });
}
