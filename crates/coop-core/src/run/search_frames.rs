//! Log messages for a search variant: `/VARIANT/agents` (each vehicle, its
//! heading, its planned q-step path as a line strip, its swath, and its trail
//! so far), `/VARIANT/metrics` and `/VARIANT/search_map`; with targets,
//! `/VARIANT/targets` (the real targets and the engagements) and
//! `/VARIANT/target_map`.
//!
//! The per-step messages are written straight to JSON text ([`JsonOut`]):
//! they are the bulk of a log, and building `serde_json::Value` trees for
//! them dominated logged runs.

use crate::map::LearningMap;
use crate::record::foxglove::{self as fx, LINE_LOOP, LINE_STRIP, PALETTE};
use crate::record::json::{push_point, JsonOut};
use crate::record::{LogMessage, Topic};

use crate::search::sensor::sweep_corners;
use crate::search::sim::{Metric, MetricDef, SearchSim};

/// Trail points per trail entity; finished blocks stay in the scene unchanged.
const TRAIL_BLOCK: usize = 25;

const SWATH_COLOR: [f64; 4] = [1.0, 1.0, 1.0, 0.8];

/// What the agents messages carry over from step to step: each vehicle's
/// trail points since its current block began, as JSON, and the colours'
/// and the frame's JSON. Each point is formatted once, not once per step it
/// stays in view.
#[derive(Debug)]
pub struct Trails {
    /// The variant's frame name, and the same as a JSON string.
    frame: String,
    frame_json: String,
    /// Per vehicle: the block's points (Point3 JSON, comma-separated) and
    /// where the last one starts.
    blocks: Vec<(String, usize)>,
    /// Per vehicle: its colour.
    colors: Vec<String>,
    swath_color: String,
}

impl Trails {
    /// Empty trails for `n` vehicles drawn in `frame`.
    pub fn new(n: usize, frame: &str) -> Self {
        let color = |c: [f64; 4]| {
            let mut j = JsonOut::default();
            j.color(c);
            j.buf
        };
        let mut frame_json = JsonOut::default();
        frame_json.string(frame);
        Self {
            frame: frame.to_owned(),
            frame_json: frame_json.buf,
            blocks: vec![(String::new(), 0); n],
            colors: (0..n).map(|i| color(PALETTE[i % PALETTE.len()])).collect(),
            swath_color: color(SWATH_COLOR),
        }
    }
}

/// The trail's height, as text.
const TRAIL_Z: &str = "0.2";

/// The foxglove.SceneUpdate of every vehicle at time `t`.
pub fn agents<M: LearningMap>(
    sim: &SearchSim<M>,
    t: u64,
    trails: &mut Trails,
    log: &mut Vec<LogMessage>,
) {
    let k = sim.step_index() as usize;
    let mut j = JsonOut::with_capacity(2048 * sim.vehicles.len());
    j.raw(r#"{"deletions":[],"entities":["#);
    for (n, v) in sim.vehicles.iter().enumerate() {
        if n > 0 {
            j.raw(",");
        }
        let color = &trails.colors[v.id];
        let p = v.pose.pos;
        let force = format!("{:.4},{:.4}", v.force.x, v.force.y);
        j.entity_start(
            t,
            &trails.frame_json,
            &format!("vehicle/{}", v.id),
            &[("force", &force)],
        );
        j.raw(r#"[{"pose":"#).pose(p.x, p.y, 1.0, v.pose.heading);
        j.raw(r#","shaft_length":4.2,"shaft_diameter":0.9,"head_length":1.8,"head_diameter":2.1,"color":"#);
        j.raw(color)
            .raw(r#"}],"cubes":[],"spheres":[],"cylinders":[],"lines":["#);
        let plan = std::iter::once((p.x, p.y)).chain(v.plan.iter().map(|q| (q.pos.x, q.pos.y)));
        j.line(LINE_STRIP, plan, 0.5, 0.6, color).raw(",");
        let (a, b) = v.last_move;
        let corners = sweep_corners(a, b, sim.swath_of(v.id));
        j.line(
            LINE_LOOP,
            corners.iter().map(|q| (q.x, q.y)),
            0.1,
            0.3,
            &trails.swath_color,
        );
        j.raw(r#"],"triangles":[],"texts":[{"pose":"#)
            .pose(p.x, p.y, 3.0, 0.0);
        j.raw(r#","billboard":true,"font_size":14,"scale_invariant":true,"color":"#)
            .raw(color);
        j.raw(r#","text":"#)
            .string(&format!("A{}", v.id + 1))
            .raw(r#"}],"models":[]}"#);
        let (block, last) = &mut trails.blocks[v.id];
        if !block.is_empty() {
            block.push(',');
        }
        *last = block.len();
        push_point(block, p.x, p.y, TRAIL_Z);
        j.raw(",").entity_start(
            t,
            &trails.frame_json,
            &format!("trail/{}/{}", v.id, k / TRAIL_BLOCK),
            &[],
        );
        j.raw(r#"[],"cubes":[],"spheres":[],"cylinders":[],"lines":["#);
        j.line_json(LINE_STRIP, block, 0.4, color);
        j.raw(r#"],"triangles":[],"texts":[],"models":[]}"#);
        if (k + 1) % TRAIL_BLOCK == 0 {
            // The next block starts where this one ends, so the trail is unbroken.
            block.drain(..*last);
            *last = 0;
        }
    }
    if let Some(area) = sim.area() {
        // The irregular region's outline and holes, drawn for good (every
        // trail block again, so a seek finds it).
        if k % TRAIL_BLOCK == 0 {
            j.raw(",").entity_start(t, &trails.frame_json, "area", &[]);
            j.raw(r#"[],"cubes":[],"spheres":[],"cylinders":[],"lines":["#);
            for (n, ring) in area.rings().enumerate() {
                if n > 0 {
                    j.raw(",");
                }
                j.line(
                    LINE_LOOP,
                    ring.iter().map(|q| (q.x, q.y)),
                    0.2,
                    0.8,
                    &trails.swath_color,
                );
            }
            j.raw(r#"],"triangles":[],"texts":[],"models":[]}"#);
        }
    }
    j.raw("]}");
    log.push(LogMessage {
        topic: Topic::Agents,
        log_time: t,
        data: j.buf.into_bytes(),
    });
}

/// The `/VARIANT/metrics` message at time `t`: the step, then the series
/// metrics `now` (`SearchSim::series_metrics`), those logged only with
/// targets left out without them.
pub fn metrics<M: LearningMap>(
    sim: &SearchSim<M>,
    t: u64,
    now: &[(&'static MetricDef, Metric)],
    log: &mut Vec<LogMessage>,
) {
    let mut j = JsonOut::with_capacity(128);
    j.raw(r#"{"step":"#).int(sim.step_index());
    let targets = sim.targets().is_some();
    for (d, v) in now {
        if !(d.logged_always || targets) {
            continue;
        }
        j.raw(",\"").raw(d.name).raw("\":");
        match *v {
            Metric::Value(x) | Metric::Maybe(Some(x)) => j.num(x),
            Metric::Count(x) | Metric::MaybeCount(Some(x)) => j.int(x),
            Metric::Maybe(None) | Metric::MaybeCount(None) => j.raw("null"),
        };
    }
    // With `engage.bases` only, so a log without bases keeps its bytes.
    if let Some(n) = sim.recharges() {
        j.raw(",\"recharges\":").int(n);
    }
    j.raw("}");
    log.push(LogMessage {
        topic: Topic::Metrics,
        log_time: t,
        data: j.buf.into_bytes(),
    });
}

/// The foxglove.Grid of the team's combined certainty at time `t`.
pub fn search_map<M: LearningMap>(
    sim: &SearchSim<M>,
    t: u64,
    trails: &Trails,
    log: &mut Vec<LogMessage>,
) {
    let g = sim.geometry();
    log.push(LogMessage {
        topic: Topic::SearchMap,
        log_time: t,
        data: fx::grid_u8(
            t,
            &trails.frame,
            g.cols,
            g.cell,
            "certainty",
            &sim.team_map().values(),
        ),
    });
}

/// How red a target of priority `p` is drawn, among priorities up to `top`.
fn priority_color(p: f64, top: f64) -> serde_json::Value {
    let f = if top > 0.0 {
        (p / top).clamp(0.0, 1.0)
    } else {
        1.0
    };
    fx::color(0.55 + 0.45 * f, 0.45 * (1.0 - f), 0.1, 1.0)
}

/// The foxglove.SceneUpdate of the real targets at time `t` (each a sphere
/// coloured by priority, with its priority, whether it has been reported,
/// and who engaged it) and of the engagements (a ring where each
/// happened), when the scenario has targets: all of them, or with `only =
/// (targets, from)` those targets and the engagements from index `from` on
/// (an update of the scene, whose other entities stay).
pub fn targets<M: LearningMap>(
    sim: &SearchSim<M>,
    t: u64,
    trails: &Trails,
    only: Option<(&[usize], usize)>,
    log: &mut Vec<LogMessage>,
) {
    let Some(w) = sim.targets() else { return };
    let top = w
        .truth()
        .targets
        .iter()
        .map(|x| x.priority)
        .fold(0.0, f64::max);
    let mut engaged_by = vec![Vec::new(); w.truth().targets.len()];
    for e in w.engagements() {
        if let Some(j) = e.target {
            engaged_by[j].push(e.vehicle);
        }
    }
    let mut entities = Vec::new();
    let all: Vec<usize>;
    let (which, from) = match only {
        Some((js, from)) => (js, from),
        None => {
            all = (0..w.truth().targets.len()).collect();
            (&all[..], 0)
        }
    };
    for &j in which {
        let x = &w.truth().targets[j];
        let reported = w.detected_at()[j];
        let by: Vec<String> = engaged_by[j]
            .iter()
            .map(|v| format!("A{}", v + 1))
            .collect();
        let mut label = format!("T{} p{}", j + 1, x.priority);
        if !by.is_empty() {
            label.push_str(&format!(" engaged by {}", by.join(", ")));
        }
        entities.push(
            fx::Entity {
                id: format!("target/{j}"),
                spheres: vec![fx::sphere(
                    fx::pose(x.pos.x, x.pos.y, 0.5, 0.0),
                    2.5,
                    priority_color(x.priority, top),
                )],
                texts: vec![fx::text(
                    fx::pose(x.pos.x, x.pos.y, 2.5, 0.0),
                    &label,
                    fx::color(1.0, 1.0, 1.0, 1.0),
                )],
                metadata: vec![
                    ("priority".into(), x.priority.to_string()),
                    (
                        "reported_at".into(),
                        reported.map_or("never".into(), |k| k.to_string()),
                    ),
                    ("engaged_by".into(), by.join(",")),
                ],
                ..Default::default()
            }
            .to_json(t, &trails.frame),
        );
    }
    let g = sim.geometry();
    for (i, e) in w.engagements().iter().enumerate().skip(from) {
        let c = g.center(e.cell as usize);
        let ring: Vec<serde_json::Value> = (0..=16)
            .map(|s| {
                let a = std::f64::consts::TAU * f64::from(s) / 16.0;
                fx::point(c.x + 3.0 * a.cos(), c.y + 3.0 * a.sin(), 0.3)
            })
            .collect();
        entities.push(
            fx::Entity {
                id: format!("engagement/{i}"),
                lines: vec![fx::line(LINE_STRIP, ring, 0.4, fx::palette(e.vehicle))],
                metadata: vec![
                    ("step".into(), e.step.to_string()),
                    ("vehicle".into(), e.vehicle.to_string()),
                    ("cell".into(), e.cell.to_string()),
                    (
                        "target".into(),
                        e.target.map_or("none".into(), |j| j.to_string()),
                    ),
                    ("duplicate".into(), e.duplicate.to_string()),
                ],
                ..Default::default()
            }
            .to_json(t, &trails.frame),
        );
    }
    let msg = serde_json::json!({"deletions": [], "entities": entities});
    log.push(LogMessage {
        topic: Topic::Targets,
        log_time: t,
        data: msg.to_string().into_bytes(),
    });
}

/// The foxglove.Grid of the team's target map at time `t`: per cell the
/// highest probability any vehicle holds, when the scenario has targets.
pub fn target_map<M: LearningMap>(
    sim: &SearchSim<M>,
    t: u64,
    trails: &Trails,
    log: &mut Vec<LogMessage>,
) {
    let Some(w) = sim.targets() else { return };
    let g = sim.geometry();
    let mut team = vec![0.0f64; g.len()];
    for i in 0..sim.vehicles.len() {
        for (m, &p) in team.iter_mut().zip(w.map(i).values()) {
            *m = m.max(p);
        }
    }
    log.push(LogMessage {
        topic: Topic::TargetMap,
        log_time: t,
        data: fx::grid_u8(
            t,
            &trails.frame,
            g.cols,
            g.cell,
            "target_probability",
            &team,
        ),
    });
}

/// A foxglove.LocationFix at time `t` (nanoseconds) of the plane's point
/// (x, y) heading `heading` (radians counter-clockwise from east), in
/// `frame`, with `metadata`.
fn location_fix(
    geo: &crate::geo::EnuFrame,
    t: u64,
    frame: &str,
    (x, y, heading): (f64, f64, f64),
    color: &str,
    metadata: &[(&str, String)],
) -> Vec<u8> {
    let g = geo.to_geodetic(x, y);
    // Foxglove's heading is clockwise from north.
    let north = (std::f64::consts::FRAC_PI_2 - heading).rem_euclid(std::f64::consts::TAU);
    let m = serde_json::json!({
        "timestamp": {"sec": t / 1_000_000_000, "nsec": t % 1_000_000_000},
        "frame_id": frame,
        "latitude": g.lat,
        "longitude": g.lon,
        "altitude": g.alt,
        "position_covariance": vec![0.0f64; 9],
        "position_covariance_type": 0,
        "heading": north,
        "metadata": metadata
            .iter()
            .map(|(k, v)| serde_json::json!({"key": k, "value": v}))
            .collect::<Vec<_>>(),
    });
    // The colour is already JSON (the trails' own): written as it is.
    let mut out = m.to_string();
    out.pop();
    out.push_str(r#","color":"#);
    out.push_str(color);
    out.push('}');
    out.into_bytes()
}

/// Each vehicle's foxglove.LocationFix at time `t` (`/VARIANT/fix/I`), and
/// at step 0 the region's four corners (`/VARIANT/outline/C`), for a
/// region placed on the Earth.
pub fn fixes<M: LearningMap>(
    sim: &SearchSim<M>,
    geo: &crate::geo::EnuFrame,
    t: u64,
    trails: &Trails,
    log: &mut Vec<LogMessage>,
) {
    for v in &sim.vehicles {
        let p = v.pose;
        let data = location_fix(
            geo,
            t,
            &trails.frame,
            (p.pos.x, p.pos.y, p.heading),
            &trails.colors[v.id],
            &[("vehicle", format!("A{}", v.id + 1))],
        );
        log.push(LogMessage {
            topic: Topic::Fix(v.id as u32),
            log_time: t,
            data,
        });
    }
    if sim.step_index() == 0 {
        if let Some(area) = sim.area() {
            // An irregular region's rings: the boundary on outline/0, each
            // hole on the next, one fix a vertex, a nanosecond apart.
            for (r, ring) in area.rings().enumerate() {
                let name = if r == 0 {
                    "boundary".to_string()
                } else {
                    format!("hole {}", r - 1)
                };
                for (i, q) in ring.iter().enumerate() {
                    // A topic's times increase: vertex i at t + i ns.
                    let at = t + i as u64;
                    let data = location_fix(
                        geo,
                        at,
                        &trails.frame,
                        (q.x, q.y, 0.0),
                        &trails.swath_color,
                        &[(
                            "vertex",
                            format!("{name}, {i} of {}: ({}, {})", ring.len(), q.x, q.y),
                        )],
                    );
                    log.push(LogMessage {
                        topic: Topic::Outline(r as u8),
                        log_time: at,
                        data,
                    });
                }
            }
            return;
        }
        let g = sim.geometry();
        let (w, h) = (g.cols as f64 * g.cell, g.rows as f64 * g.cell);
        for (c, (x, y)) in [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
            .into_iter()
            .enumerate()
        {
            let data = location_fix(
                geo,
                t,
                &trails.frame,
                (x, y, 0.0),
                &trails.swath_color,
                &[("corner", format!("{c} of 4: ({x}, {y})"))],
            );
            log.push(LogMessage {
                topic: Topic::Outline(c as u8),
                log_time: t,
                data,
            });
        }
    }
}
