//! What a run produces, and where it goes: per-variant metric series and
//! final values (the `--json` summary), arrays for numpy, and log messages
//! that [`mcap`] writes as a Foxglove-ready MCAP file.

pub mod decode;
pub mod file;
pub mod foxglove;
pub mod json;
pub mod mcap;
mod summary;

use indexmap::IndexMap;
use serde::Serialize;
use serde_json::Value;

use summary::summary_from_parts;

/// One column of a metric series.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Column {
    /// Integers (the step index).
    Int(Vec<u64>),
    /// Numbers, `None` where a value does not apply (JSON null).
    Float(Vec<Option<f64>>),
    /// One row of numbers per step (e.g. every inter-neighbour distance).
    Rows(Vec<Vec<f64>>),
}

impl Column {
    /// Number of entries.
    pub fn len(&self) -> usize {
        match self {
            Column::Int(v) => v.len(),
            Column::Float(v) => v.len(),
            Column::Rows(v) => v.len(),
        }
    }

    /// Whether the column is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A dense row-major array of f64 with a shape, for numpy.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: Vec<f64>,
}

/// The topics of a variant's log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/VARIANT/agents`: foxglove.SceneUpdate of the vehicles.
    Agents,
    /// `/VARIANT/search_map`: foxglove.Grid of the team's certainty.
    SearchMap,
    /// `/VARIANT/swarm`: foxglove.SceneUpdate of the swarm.
    Swarm,
    /// `/VARIANT/metrics`: plain JSON metrics.
    Metrics,
    /// `/VARIANT/targets`: foxglove.SceneUpdate of the real targets and the
    /// engagements.
    Targets,
    /// `/VARIANT/target_map`: foxglove.Grid of the team's target map (per
    /// cell, the highest probability any vehicle holds).
    TargetMap,
    /// `/VARIANT/fix/I`: foxglove.LocationFix of vehicle I, with a
    /// `region.origin` (one topic a vehicle: Foxglove's Map panel draws a
    /// topic's fixes as one track).
    Fix(u32),
    /// `/VARIANT/outline/C`: foxglove.LocationFix of the region's corner C
    /// (0 to 3, counter-clockwise from the origin), at step 0, with a
    /// `region.origin`; in an irregular region, ring C's vertices instead
    /// (0 the boundary, then each hole).
    Outline(u8),
}

impl Topic {
    /// The topic's path after the variant's name.
    pub fn suffix(self) -> std::borrow::Cow<'static, str> {
        match self {
            Topic::Agents => "agents".into(),
            Topic::SearchMap => "search_map".into(),
            Topic::Swarm => "swarm".into(),
            Topic::Metrics => "metrics".into(),
            Topic::Targets => "targets".into(),
            Topic::TargetMap => "target_map".into(),
            Topic::Fix(i) => format!("fix/{i}").into(),
            Topic::Outline(c) => format!("outline/{c}").into(),
        }
    }

    /// The schema name of the topic's messages.
    pub fn schema(self) -> &'static str {
        match self {
            Topic::Agents | Topic::Swarm | Topic::Targets => "foxglove.SceneUpdate",
            Topic::SearchMap | Topic::TargetMap => "foxglove.Grid",
            Topic::Metrics => "coop.Metrics",
            Topic::Fix(_) | Topic::Outline(_) => "foxglove.LocationFix",
        }
    }
}

/// One JSON-encoded log message.
#[derive(Clone, Debug, PartialEq)]
pub struct LogMessage {
    /// Which of the variant's topics.
    pub topic: Topic,
    /// Simulated time, nanoseconds.
    pub log_time: u64,
    /// The JSON message.
    pub data: Vec<u8>,
}

/// Everything one variant produced.
#[derive(Clone, Debug, Default)]
pub struct VariantResult {
    /// The variant's name.
    pub name: String,
    /// Final metrics (null where a metric does not apply).
    pub final_metrics: IndexMap<String, Value>,
    /// Metric series, one entry per recorded step.
    pub series: IndexMap<String, Column>,
    /// Arrays for analysis (trajectories, maps, positions).
    pub arrays: IndexMap<String, Array>,
    /// Log messages in emission order (empty unless logging was asked for).
    pub log: Vec<LogMessage>,
    /// The box `[x_min, y_min, x_max, y_max]` the variant's scenes cover in
    /// its own frame, which places the frames side by side in a log (`None`
    /// where nothing is drawn).
    pub bounds: Option<[f64; 4]>,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Scenario name.
    pub scenario: String,
    /// `"search"` or `"swarm"`.
    pub kind: String,
    /// Master seed.
    pub seed: u64,
    /// Steps simulated.
    pub steps: u64,
    /// The scenario with every default filled in, as TOML.
    pub resolved_toml: String,
    /// One result per variant, in scenario order.
    pub variants: Vec<VariantResult>,
}

impl RunResult {
    /// The object `coop run --json` prints.
    pub fn summary(&self) -> Value {
        summary_from_parts(&self.scenario, self.seed, self.steps, &self.variants)
    }
}

/// The summary key order: `scenario`, `seed`, `steps`, `variants`.
pub(crate) fn variants_json(variants: &[VariantResult]) -> Value {
    let mut out = serde_json::Map::new();
    for v in variants {
        let mut obj = serde_json::Map::new();
        obj.insert(
            "final".into(),
            Value::Object(v.final_metrics.clone().into_iter().collect()),
        );
        obj.insert(
            "series".into(),
            serde_json::to_value(&v.series).expect("series serialise"),
        );
        out.insert(v.name.clone(), Value::Object(obj));
    }
    Value::Object(out)
}
