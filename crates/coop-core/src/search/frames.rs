//! Log messages for a search variant: `/VARIANT/agents` (each vehicle, its
//! heading, its planned q-step path as a line strip, its swath, and its trail
//! so far), `/VARIANT/metrics` and `/VARIANT/search_map`.

use serde_json::{json, Map, Value};

use crate::record::foxglove::{self as fx, Entity};
use crate::record::{LogMessage, Topic};

use super::sensor::sweep_corners;
use super::sim::SearchSim;

/// Trail points per trail entity; older blocks stay in the scene unchanged.
const TRAIL_BLOCK: usize = 50;

/// Each vehicle's trail points since its current block began.
pub struct Trails {
    blocks: Vec<Vec<Value>>,
}

impl Trails {
    /// Empty trails for `n` vehicles.
    pub fn new(n: usize) -> Self {
        Self {
            blocks: vec![Vec::new(); n],
        }
    }
}

fn push(log: &mut Vec<LogMessage>, topic: Topic, t: u64, v: &Value) {
    log.push(LogMessage {
        topic,
        log_time: t,
        data: serde_json::to_vec(v).expect("JSON values serialise"),
    });
}

/// The foxglove.SceneUpdate of every vehicle at time `t`.
pub fn agents(sim: &SearchSim, t: u64, trails: &mut Trails, log: &mut Vec<LogMessage>) {
    let k = sim.step_index() as usize;
    let mut entities = Vec::with_capacity(2 * sim.vehicles.len());
    for v in &sim.vehicles {
        let c = fx::palette(v.id);
        let p = v.pose.pos;
        let mut plan = vec![fx::point(p.x, p.y, 0.5)];
        plan.extend(v.plan.iter().map(|q| fx::point(q.pos.x, q.pos.y, 0.5)));
        let (a, b) = v.last_move;
        let corners = sweep_corners(a, b, sim.swath());
        let swath: Vec<Value> = corners.iter().map(|q| fx::point(q.x, q.y, 0.1)).collect();
        let mut e = Entity {
            id: format!("vehicle/{}", v.id),
            ..Entity::default()
        };
        e.arrows.push(fx::arrow(
            fx::pose(p.x, p.y, 1.0, v.pose.heading),
            6.0,
            c.clone(),
        ));
        e.lines.push(fx::line(fx::LINE_STRIP, plan, 0.6, c.clone()));
        e.lines.push(fx::line(
            fx::LINE_LOOP,
            swath,
            0.3,
            fx::color(1.0, 1.0, 1.0, 0.8),
        ));
        e.texts.push(fx::text(
            fx::pose(p.x, p.y, 3.0, 0.0),
            &format!("A{}", v.id + 1),
            c.clone(),
        ));
        e.metadata
            .push(("force".into(), format!("{:.4},{:.4}", v.force.x, v.force.y)));
        entities.push(e.to_json(t));
        let block = &mut trails.blocks[v.id];
        block.push(fx::point(p.x, p.y, 0.2));
        let trail = Entity {
            id: format!("trail/{}/{}", v.id, k / TRAIL_BLOCK),
            lines: vec![fx::line(fx::LINE_STRIP, block.clone(), 0.4, c)],
            ..Entity::default()
        };
        entities.push(trail.to_json(t));
        if (k + 1) % TRAIL_BLOCK == 0 {
            // The next block starts where this one ends, so the trail is unbroken.
            let last = block.pop().expect("just pushed");
            block.clear();
            block.push(last);
        }
    }
    push(log, Topic::Agents, t, &fx::scene_update(entities));
}

/// The `/VARIANT/metrics` message at time `t`.
pub fn metrics(sim: &SearchSim, t: u64, log: &mut Vec<LogMessage>) {
    let mut m = Map::new();
    m.insert("step".into(), json!(sim.step_index()));
    for (k, v) in sim.metrics() {
        m.insert(k, v);
    }
    push(log, Topic::Metrics, t, &Value::Object(m));
}

/// The foxglove.Grid of the team's combined certainty at time `t`.
pub fn search_map(sim: &SearchSim, t: u64, log: &mut Vec<LogMessage>) {
    let g = sim.geometry();
    let v = fx::grid_u8(t, g.cols, g.cell, "certainty", sim.team_map().values());
    push(log, Topic::SearchMap, t, &v);
}
