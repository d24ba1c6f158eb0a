//! The search map's options (section 2.1): learning, decay and the a priori
//! knowledge, with the chapter's values as defaults.

use serde::{Deserialize, Serialize};

use super::RbfOptions;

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
    /// The map's kind: `"grid"`, the chapter's piecewise-constant blocks, or
    /// `"rbf"`, Gaussian radial basis functions on a lattice (`[map.rbf]`)
    /// learnt by the gradient rule (default: "grid").
    #[serde(default, skip_serializing_if = "MapKind::is_grid")]
    pub kind: MapKind,
    /// The RBF lattice, for `kind = "rbf"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rbf: Option<RbfOptions>,
    /// lambda in theta <- (1 - lambda) theta + lambda on each visit; on an RBF
    /// map, the gradient rule's step (default: 0.5).
    #[serde(default = "d_learning_rate")]
    pub learning_rate: f64,
    /// Per-step decay toward uncertainty, theta <- (1 - decay) theta (default: 0).
    #[serde(default)]
    pub decay: f64,
    /// Certainty of every cell not covered by a polygon or target prior (default: 0).
    #[serde(default)]
    pub initial_certainty: f64,
    /// A priori certainty from data: `{ file = "prior.npy", cell_size =
    /// 10.0, origin = [0, 0] }`, a raster of certainties in [0, 1]
    /// resampled onto the grid by area (where it covers the region; the
    /// rest keeps `initial_certainty`), before the polygons (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<RasterOptions>,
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
            kind: MapKind::Grid,
            rbf: None,
            learning_rate: d_learning_rate(),
            decay: 0.0,
            initial_certainty: 0.0,
            prior: None,
            polygons: Vec::new(),
            targets: None,
        }
    }
}

/// The kind of search map (section 2.1 names both).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum MapKind {
    /// Piecewise-constant blocks, one per cell (the chapter's studies).
    #[default]
    Grid,
    /// A normalised Gaussian RBF network on a lattice.
    Rbf,
}

impl MapKind {
    fn is_grid(&self) -> bool {
        *self == MapKind::Grid
    }
}

impl MapOptions {
    /// The RBF lattice's options (the defaults where `[map.rbf]` is absent).
    pub fn rbf(&self) -> RbfOptions {
        self.rbf.clone().unwrap_or_default()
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

/// A raster read from a file (`map.prior`, or `map.targets` with `file`):
/// `.npy`, `.csv` or `.tif`, row 0 its southern edge, placed by its cell
/// size and its south-west corner (docs/framework.md, "Priors from data").
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RasterOptions {
    /// The file, relative to the scenario file (required).
    pub file: String,
    /// Side of one raster cell, region units (default: `region.cell_size`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Where the raster's south-west corner is, region units (default: [0, 0]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// The values read, once the scenario was loaded from a file.
    #[serde(skip)]
    #[schemars(skip)]
    pub data: Option<std::sync::Arc<super::raster::Raster>>,
}

impl RasterOptions {
    /// The raster resampled onto `geometry`, the rest `fill`; `None` before
    /// its file was read.
    pub fn on(&self, geometry: &super::GridGeometry, fill: f64) -> Option<Vec<f64>> {
        let r = self.data.as_ref()?;
        let size = self.cell_size.unwrap_or(geometry.cell);
        Some(r.resample(
            (geometry.cols, geometry.rows, geometry.cell),
            size,
            self.origin.unwrap_or([0.0, 0.0]),
            fill,
        ))
    }
}

/// The target prior: Gaussian, p(x, y) = exp(-d_c^2 / sigma) (eq. 8), or
/// from data, `{ file = "p.npy", cell_size, origin }` (a raster of target
/// probability in [0, 1], as `map.prior` reads its certainty).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetOptions {
    /// Centres `[[x, y], ...]`, region units (required without `file`).
    #[serde(
        default,
        deserialize_with = "crate::fixed::rows",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub centers: Vec<[f64; 2]>,
    /// sigma, squared region units (default: 2 pi sqrt(1200)).
    #[serde(default = "d_sigma")]
    pub sigma: f64,
    /// A raster of target probability, relative to the scenario file, in
    /// place of `centers`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Side of one raster cell, region units (default: `region.cell_size`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Where the raster's south-west corner is, region units (default: [0, 0]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// The values read, once the scenario was loaded from a file.
    #[serde(skip)]
    #[schemars(skip)]
    pub data: Option<std::sync::Arc<super::raster::Raster>>,
}

impl TargetOptions {
    /// The raster part, where the prior is from data.
    pub fn raster(&self) -> Option<RasterOptions> {
        self.file.as_ref().map(|file| RasterOptions {
            file: file.clone(),
            cell_size: self.cell_size,
            origin: self.origin,
            data: self.data.clone(),
        })
    }
}
