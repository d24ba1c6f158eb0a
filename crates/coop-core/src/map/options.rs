//! The search map's options (section 2.1): learning, decay and the a priori
//! knowledge, with the chapter's values as defaults.

use serde::{Deserialize, Serialize};

fn d_learning_rate() -> f64 {
    0.5
}
fn d_sigma() -> f64 {
    2.0 * std::f64::consts::PI * 1200f64.sqrt()
}

/// The search map and its a priori knowledge (section 2.1).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapOptions {
    /// lambda in theta <- (1 - lambda) theta + lambda on each visit (default: 0.5).
    #[serde(default = "d_learning_rate")]
    pub learning_rate: f64,
    /// Per-step decay toward uncertainty, theta <- (1 - decay) theta (default: 0).
    #[serde(default)]
    pub decay: f64,
    /// Certainty of every cell not covered by a polygon or target prior (default: 0).
    #[serde(default)]
    pub initial_certainty: f64,
    /// A priori knowledge: polygons with a certainty, later ones drawn over earlier ones.
    #[serde(default)]
    pub polygons: Vec<PolygonOptions>,
    /// A target prior (eq. 8): certainty 1 - p(x, y).
    #[serde(default)]
    pub targets: Option<TargetOptions>,
}

impl Default for MapOptions {
    fn default() -> Self {
        Self {
            learning_rate: d_learning_rate(),
            decay: 0.0,
            initial_certainty: 0.0,
            polygons: Vec::new(),
            targets: None,
        }
    }
}

/// A simple polygon of known certainty.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolygonOptions {
    /// Certainty inside the polygon, in [0, 1] (required).
    pub certainty: f64,
    /// Vertices `[[x, y], ...]`, region units, at least 3 (required).
    #[serde(deserialize_with = "crate::fixed::rows")]
    pub vertices: Vec<[f64; 2]>,
}

/// Gaussian target prior p(x, y) = exp(-d_c^2 / sigma) (eq. 8).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetOptions {
    /// Centres `[[x, y], ...]`, region units (required).
    #[serde(deserialize_with = "crate::fixed::rows")]
    pub centers: Vec<[f64; 2]>,
    /// sigma, squared region units (default: 2 pi sqrt(1200)).
    #[serde(default = "d_sigma")]
    pub sigma: f64,
}
