//! JSON messages on Foxglove's well-known schemas (foxglove.SceneUpdate,
//! foxglove.Grid), built to validate against the JSON Schemas Foxglove
//! publishes, with every required field present.
//!
//! Each variant draws in its own frame, named after the variant, whose x-y
//! plane is the search region (or the swarm's first two coordinates). One
//! foxglove.FrameTransforms message on `/tf` places those frames side by
//! side in a root frame, `world`, so a 3D panel that displays `world` shows
//! the teams next to each other and one that displays a variant's frame
//! shows that team alone.

use base64::Engine;
use serde_json::{json, Value};

use crate::map::MAGIC;

/// The log time of step 0: 2000-01-01T00:00:00Z, in ns since the Unix
/// epoch. Step k of a variant with time step dt is logged at
/// `LOG_START_NS + k dt`. A fixed instant keeps logs byte-for-byte
/// reproducible, and Foxglove shows a date that is plainly not a wall clock
/// instead of 1970.
pub const LOG_START_NS: u64 = 946_684_800 * 1_000_000_000;

/// [`LOG_START_NS`] as the logs' metadata spells it.
pub const LOG_START: &str = "2000-01-01T00:00:00Z";

/// The root frame's name for variants `names`: `world`, or, where a variant
/// is itself called `world`, the first of `world_0`, `world_1`, ... that
/// none is called.
pub fn root_frame<S: AsRef<str>>(names: &[S]) -> String {
    let taken = |f: &str| names.iter().any(|n| n.as_ref() == f);
    if !taken("world") {
        return "world".to_owned();
    }
    (0..)
        .map(|i| format!("world_{i}"))
        .find(|f| !taken(f))
        .expect("finitely many names")
}

/// Where each variant's frame sits in the root frame, given the box
/// `[x_min, y_min, x_max, y_max]` its scenes occupy in its own frame (`None`:
/// a point at its origin): side by side along x, in order, each box's
/// lower-left corner on the x axis, a tenth of the widest box apart.
pub fn frame_offsets(bounds: &[Option<[f64; 4]>]) -> Vec<[f64; 2]> {
    let width = |b: &Option<[f64; 4]>| b.map_or(0.0, |[x0, _, x1, _]| (x1 - x0).max(0.0));
    let widest = bounds.iter().map(width).fold(0.0, f64::max);
    let gap = if widest > 0.0 { widest / 10.0 } else { 1.0 };
    let mut x = 0.0;
    bounds
        .iter()
        .map(|b| {
            let [x0, y0, _, _] = b.unwrap_or([0.0; 4]);
            let at = [x - x0, -y0];
            x += width(b) + gap;
            at
        })
        .collect()
}

/// The foxglove.FrameTransforms that places `children` at `offsets` in
/// `root`, stamped `ns`.
pub fn frame_transforms(ns: u64, root: &str, children: &[&str], offsets: &[[f64; 2]]) -> Value {
    let transforms: Vec<Value> = children
        .iter()
        .zip(offsets)
        .map(|(child, [x, y])| {
            json!({
                "timestamp": time(ns),
                "parent_frame_id": root,
                "child_frame_id": child,
                "translation": {"x": x, "y": y, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            })
        })
        .collect();
    json!({ "transforms": transforms })
}

/// `{sec, nsec}` for a time in nanoseconds.
pub fn time(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// A Foxglove RGBA colour.
pub fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

/// Distinct RGBA colours, one per vehicle or member index (cycled).
pub const PALETTE: [[f64; 4]; 8] = [
    [0.90, 0.10, 0.10, 1.0],
    [0.10, 0.45, 0.90, 1.0],
    [0.10, 0.70, 0.20, 1.0],
    [0.95, 0.60, 0.05, 1.0],
    [0.60, 0.20, 0.80, 1.0],
    [0.05, 0.75, 0.75, 1.0],
    [0.85, 0.30, 0.60, 1.0],
    [0.45, 0.45, 0.45, 1.0],
];

/// A distinct colour per index.
pub fn palette(i: usize) -> Value {
    let [r, g, b, a] = PALETTE[i % PALETTE.len()];
    color(r, g, b, a)
}

/// A pose at `(x, y, z)` with yaw `yaw` (radians).
pub fn pose(x: f64, y: f64, z: f64, yaw: f64) -> Value {
    json!({
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": 0.0, "y": 0.0, "z": (yaw / 2.0).sin(), "w": (yaw / 2.0).cos()},
    })
}

/// A point3.
pub fn point(x: f64, y: f64, z: f64) -> Value {
    json!({"x": x, "y": y, "z": z})
}

/// Line type constants (foxglove.LineType).
pub const LINE_STRIP: u8 = 0;
/// Closed polygon.
pub const LINE_LOOP: u8 = 1;
/// Separate segments.
pub const LINE_LIST: u8 = 2;

/// A foxglove.LinePrimitive.
pub fn line(kind: u8, points: Vec<Value>, thickness: f64, color: Value) -> Value {
    json!({
        "type": kind,
        "pose": pose(0.0, 0.0, 0.0, 0.0),
        "thickness": thickness,
        "scale_invariant": false,
        "points": points,
        "color": color,
        "colors": [],
        "indices": [],
    })
}

/// A foxglove.SpherePrimitive of diameter `d`.
pub fn sphere(pose: Value, d: f64, color: Value) -> Value {
    json!({"pose": pose, "size": {"x": d, "y": d, "z": d}, "color": color})
}

/// A foxglove.TextPrimitive.
pub fn text(pose: Value, text: &str, color: Value) -> Value {
    json!({
        "pose": pose,
        "billboard": true,
        "font_size": 14.0,
        "scale_invariant": true,
        "color": color,
        "text": text,
    })
}

/// The parts of a foxglove.SceneEntity that vary.
#[derive(Default)]
pub struct Entity {
    /// Unique id within the topic.
    pub id: String,
    /// Lifetime in ns (0: until replaced or deleted).
    pub lifetime_ns: u64,
    /// Arrow primitives.
    pub arrows: Vec<Value>,
    /// Sphere primitives.
    pub spheres: Vec<Value>,
    /// Line primitives.
    pub lines: Vec<Value>,
    /// Text primitives.
    pub texts: Vec<Value>,
    /// Key-value metadata.
    pub metadata: Vec<(String, String)>,
}

impl Entity {
    /// The entity as foxglove.SceneEntity JSON at time `ns` in `frame`.
    pub fn to_json(self, ns: u64, frame: &str) -> Value {
        let metadata: Vec<Value> = self
            .metadata
            .into_iter()
            .map(|(k, v)| json!({"key": k, "value": v}))
            .collect();
        json!({
            "timestamp": time(ns),
            "frame_id": frame,
            "id": self.id,
            "lifetime": time(self.lifetime_ns),
            "frame_locked": false,
            "metadata": metadata,
            "arrows": self.arrows,
            "cubes": [],
            "spheres": self.spheres,
            "cylinders": [],
            "lines": self.lines,
            "triangles": [],
            "texts": self.texts,
            "models": [],
        })
    }
}

/// A foxglove.SceneUpdate with `entities` and no deletions.
pub fn scene_update(entities: Vec<Value>) -> Value {
    json!({"deletions": [], "entities": entities})
}

/// A foxglove.Grid in `frame` of one UINT8 field `name` (value = 255 *
/// `values`, clamped), as JSON text. The small header goes through
/// serde_json; the base64 data, which needs no escaping, is written
/// straight after it.
pub fn grid_u8(
    ns: u64,
    frame: &str,
    cols: usize,
    cell: f64,
    name: &str,
    values: &[f64],
) -> Vec<u8> {
    let head = json!({
        "timestamp": time(ns),
        "frame_id": frame,
        "pose": pose(0.0, 0.0, 0.0, 0.0),
        "column_count": cols,
        "cell_size": {"x": cell, "y": cell},
        "row_stride": cols,
        "cell_stride": 1,
        "fields": [{"name": name, "offset": 0, "type": 1}],
        "data": "",
    });
    let mut text = head.to_string();
    // The header ends with the empty data string and the closing brace.
    debug_assert!(text.ends_with(r#""data":""}"#));
    text.truncate(text.len() - 2);
    let bytes: Vec<u8> = values.iter().map(|&v| unit_to_u8(v)).collect();
    base64::engine::general_purpose::STANDARD.encode_string(bytes, &mut text);
    text.push_str(r#""}"#);
    text.into_bytes()
}

/// round(255 * v) for v clamped to [0, 1] (NaN: 0), halves away from zero,
/// in operations a compiler vectorises: the floor t of x = 255 v from one
/// rounding (adding 1.5 * 2^52), plus one where x - t >= 1/2; the byte is
/// read from the low bits of t + 1.5 * 2^52.
#[inline]
fn unit_to_u8(v: f64) -> u8 {
    let v = if v > 0.0 { v } else { 0.0 };
    let x = if v < 1.0 { v } else { 1.0 } * 255.0;
    let r = (x + MAGIC) - MAGIC;
    let t = if r > x { r - 1.0 } else { r };
    let b = t + if x - t >= 0.5 { 1.0 } else { 0.0 };
    (b + MAGIC).to_bits() as u8
}

/// The JSON Schema of `/VARIANT/metrics` messages (schema name
/// `coop.Metrics`) in a log of a `kind` scenario: every field with its type
/// and meaning, so that Foxglove's plot panel can offer them
/// (`search/frames.rs` and `swarm/frames.rs` write them). With
/// `recharges` (a log with `engage.bases`) it declares that count too, so
/// every other log keeps its bytes.
pub fn metrics_schema(kind: &str, recharges: bool) -> String {
    use serde_json::json;
    let count = json!({"type": "integer", "minimum": 0});
    let number = json!({"type": "number"});
    let maybe = json!({"type": ["number", "null"]});
    let fields: Vec<(&str, serde_json::Value, &str)> = if kind == "swarm" {
        vec![
            (
                "distances",
                json!({"type": "array", "items": {"type": "number"}}),
                "each member's distance to its place",
            ),
            (
                "V",
                number.clone(),
                "V(t), the Lyapunov function of Theorem 1",
            ),
            ("max_error", number.clone(), "the largest |e^i|"),
            (
                "formation_error",
                number,
                "the formation's error (with a formation)",
            ),
        ]
    } else {
        use crate::search::sim::{MetricKind, Scope, METRICS};
        METRICS
            .iter()
            .filter(|d| d.scope == Scope::Series)
            .map(|d| {
                let ty = match d.kind {
                    MetricKind::Value => number.clone(),
                    MetricKind::Maybe => maybe.clone(),
                    MetricKind::Count => count.clone(),
                    MetricKind::MaybeCount => json!({"type": ["integer", "null"], "minimum": 0}),
                };
                (d.name, ty, d.doc)
            })
            .chain(recharges.then(|| {
                (
                    "recharges",
                    count.clone(),
                    "landings on a base so far (with engage.bases)",
                )
            }))
            .collect()
    };
    let mut props = serde_json::Map::new();
    let mut step = count;
    step["description"] = json!("the simulation step");
    props.insert("step".into(), step);
    for (name, mut ty, what) in fields {
        ty["description"] = json!(what);
        props.insert(name.into(), ty);
    }
    json!({
        "title": "coop.Metrics",
        "description": format!("Per-step metrics of one coop {kind} variant"),
        "type": "object",
        "properties": props,
        "required": ["step"],
        "additionalProperties": {"type": ["number", "integer", "null", "array"]},
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::unit_to_u8;

    #[test]
    fn grid_bytes_round_like_f64_round() {
        let reference = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        // Every half step of 1/255 (the ties), their neighbours, and values
        // outside [0, 1].
        let mut vs: Vec<f64> = (0..=510).map(|k| k as f64 / 510.0).collect();
        for k in 0..=510 {
            let v = k as f64 / 510.0;
            // The neighbouring floats (v >= 0).
            vs.push(f64::from_bits(v.to_bits() + 1));
            if v > 0.0 {
                vs.push(f64::from_bits(v.to_bits() - 1));
            }
        }
        vs.extend([-1.0, -0.0, 2.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            vs.push((x >> 11) as f64 / (1u64 << 53) as f64);
        }
        for v in vs {
            assert_eq!(unit_to_u8(v), reference(v), "v = {v:e}");
        }
    }
}
