//! Log messages for a swarm variant: `/VARIANT/swarm` (foxglove.SceneUpdate:
//! each member a sphere of diameter 2w, the topology's links as a line list,
//! and in formation each follower's wanted place) and `/VARIANT/metrics`
//! (the distances |e^i(t)|, V(t) and the largest error).
//!
//! Scenes are 3-D: for M = 1 members lie on the x axis, for M = 2 in the
//! x-y plane, and for M > 3 the first three coordinates are shown.

use serde_json::{json, Map, Value};

use crate::record::foxglove::{self as fx, Entity};
use crate::record::{LogMessage, Topic};

use crate::swarm::metrics::Tracker;
use crate::swarm::sim::SwarmSim;
use crate::swarm::space::xyz;

fn push(log: &mut Vec<LogMessage>, topic: Topic, t: u64, v: &Value) {
    log.push(LogMessage {
        topic,
        log_time: t,
        data: serde_json::to_vec(v).expect("JSON values serialise"),
    });
}

fn point(p: &[f64]) -> Value {
    let (x, y, z) = xyz(p);
    fx::point(x, y, z)
}

/// The foxglove.SceneUpdate of the swarm at log time `t` (ns), in `frame`.
pub fn scene(sim: &SwarmSim, radius: f64, t: u64, frame: &str, log: &mut Vec<LogMessage>) {
    let (n, m) = (sim.members(), sim.dimensions());
    let x = sim.positions();
    let topo = sim.topology();
    let mut entities = Vec::with_capacity(n + 2);
    for i in 0..n {
        let p = &x[i * m..(i + 1) * m];
        let (px, py, pz) = xyz(p);
        let mut e = Entity {
            id: format!("member/{}", i + 1),
            ..Entity::default()
        };
        e.spheres.push(fx::sphere(
            fx::pose(px, py, pz, 0.0),
            2.0 * radius,
            fx::palette(i),
        ));
        e.texts.push(fx::text(
            fx::pose(px, py, pz + 2.0 * radius, 0.0),
            &(i + 1).to_string(),
            fx::color(1.0, 1.0, 1.0, 1.0),
        ));
        if let Some(p) = topo.parent(i) {
            e.metadata.push(("follows".into(), (p + 1).to_string()));
        }
        entities.push(e.to_json(t, frame));
    }
    let mut points = Vec::with_capacity(2 * n);
    for (p, j) in topo.links() {
        points.push(point(&x[p * m..(p + 1) * m]));
        points.push(point(&x[j * m..(j + 1) * m]));
    }
    let links = Entity {
        id: "links".into(),
        lines: vec![fx::line(
            fx::LINE_LIST,
            points,
            0.4 * radius,
            fx::color(0.8, 0.8, 0.8, 0.8),
        )],
        ..Entity::default()
    };
    entities.push(links.to_json(t, frame));
    if let Some(f) = sim.formation() {
        let mut slots = Entity {
            id: "places".into(),
            ..Entity::default()
        };
        for (p, j) in topo.links() {
            let place: Vec<f64> = x[p * m..(p + 1) * m]
                .iter()
                .zip(f.link(j))
                .map(|(a, r)| a - r)
                .collect();
            let (px, py, pz) = xyz(&place);
            slots.spheres.push(fx::sphere(
                fx::pose(px, py, pz, 0.0),
                radius,
                fx::color(1.0, 1.0, 1.0, 0.3),
            ));
        }
        entities.push(slots.to_json(t, frame));
    }
    push(log, Topic::Swarm, t, &fx::scene_update(entities));
}

/// The `/VARIANT/metrics` message at log time `t` (ns).
pub fn metrics(step: u64, tr: &Tracker, t: u64, log: &mut Vec<LogMessage>) {
    let mut o = Map::new();
    o.insert("step".into(), json!(step));
    o.insert("distances".into(), json!(tr.distances));
    o.insert("V".into(), json!(tr.v));
    o.insert("max_error".into(), json!(tr.max_error));
    if let Some(f) = tr.formation_error {
        o.insert("formation_error".into(), json!(f));
    }
    push(log, Topic::Metrics, t, &Value::Object(o));
}
