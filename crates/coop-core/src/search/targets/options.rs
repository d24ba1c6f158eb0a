//! The options of discrete targets: where they are, how they move, and how
//! the sensor reports them (section 2 of the chapter: a target search map
//! beside the search map, stationary or moving targets, one-sided search).

use serde::{Deserialize, Serialize};

fn d_p_d() -> f64 {
    0.9
}
fn d_p_fa() -> f64 {
    0.001
}
fn d_initial_probability() -> f64 {
    0.01
}
fn d_confirm() -> f64 {
    0.9
}
fn d_priority() -> f64 {
    1.0
}
fn d_priority_range() -> [f64; 2] {
    [1.0, 3.0]
}

/// Discrete targets (`[targets]`): listed, or drawn with the seed.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetsOptions {
    /// Probability p_d that one look at a cell holding a target reports it
    /// (default: 0.9).
    #[serde(default = "d_p_d")]
    pub p_d: f64,
    /// Probability p_fa that one look at a cell without a target reports
    /// one anyway: a false alarm, per cell-visit (default: 0.001).
    #[serde(default = "d_p_fa")]
    pub p_fa: f64,
    /// Targets placed by hand, `[{ x = .., y = .., priority = .. }, ...]`.
    #[serde(default)]
    pub list: Vec<TargetSpec>,
    /// Targets drawn with the seed: from the target prior `map.targets`
    /// where it is set, uniformly over the region otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draw: Option<DrawOptions>,
    /// How the targets move: `{ kind = "static" }` (the default),
    /// `{ kind = "constant_velocity", speed = .. }`,
    /// `{ kind = "random_walk", sigma = .. }` or
    /// `{ kind = "drift", current = [vx, vy], diffusion = .., field = { east
    /// = { file = .. }, north = { file = .. } } }`.
    #[serde(default)]
    pub motion: MotionOptions,
    /// With drifting targets: each step every vehicle's target map is
    /// first predicted by the same model (the probability advected by the
    /// current and spread by the diffusion, mass conserved), then updated
    /// by what it sees; without, a drifting target is searched where it was
    /// seen (default: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub predict: bool,
    /// The probability of a target in a cell that every vehicle's target
    /// map starts from, before anyone looks (default: 0.01).
    #[serde(default = "d_initial_probability")]
    pub initial_probability: f64,
    /// Per step, each target-map cell moves this fraction of the way toward
    /// the mean of its four neighbours: the certainty a moving target
    /// erodes (default: 0, for static targets).
    #[serde(default)]
    pub diffusion: f64,
    /// Target-map probability from which a vehicle counts a cell as a
    /// detected target (a track) (default: 0.9).
    #[serde(default = "d_confirm")]
    pub confirm: f64,
}

/// One listed target.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Position x, region units (required).
    pub x: f64,
    /// Position y, region units (required).
    pub y: f64,
    /// Priority, > 0; higher matters more (default: 1).
    #[serde(default = "d_priority")]
    pub priority: f64,
    /// Velocity `[vx, vy]`, region units per step, for
    /// `motion.kind = "constant_velocity"` (default: a heading drawn with the
    /// seed at `motion.speed`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::fixed::some_array"
    )]
    pub velocity: Option<[f64; 2]>,
}

/// Targets drawn with the seed.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DrawOptions {
    /// How many (required).
    pub count: u32,
    /// Priorities drawn uniformly from `[lo, hi]` and rounded to whole
    /// numbers (default: [1, 3]).
    #[serde(default = "d_priority_range", deserialize_with = "crate::fixed::array")]
    pub priority: [f64; 2],
}

/// How targets move, the same for every variant of a scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionOptions {
    /// Targets stay where they are.
    #[default]
    Static,
    /// Each target keeps its velocity, reflected at the region's edges.
    ConstantVelocity {
        /// Speed of targets without a listed velocity, region units per
        /// step (required).
        speed: f64,
    },
    /// Each step a target moves by a seeded normal step in x and y,
    /// reflected at the region's edges.
    RandomWalk {
        /// Standard deviation of each step in x and in y, region units
        /// (required).
        sigma: f64,
    },
    /// Drift: each step a target moves with the current (uniform, plus a
    /// field read from rasters where `field` is given), plus a seeded
    /// normal step in x and y (diffusion), reflected at the region's
    /// edges: a person or a raft in the water.
    Drift {
        /// The current `[vx, vy]`, region units per step (required).
        #[serde(deserialize_with = "crate::fixed::array")]
        current: [f64; 2],
        /// Standard deviation of each step's random part in x and in y,
        /// region units (default: 0).
        #[serde(default)]
        diffusion: f64,
        /// A current that varies over the region, added to `current`: its
        /// east and north parts as rasters, region units per step (default:
        /// none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        field: Option<CurrentField>,
    },
}

/// A current field (`targets.motion.field`): its east (x) and north (y)
/// parts, each a raster (`.npy`, `.csv` or `.tif`, row 0 its southern
/// edge, placed by its cell size and south-west corner) of region units
/// per step, resampled onto the map's grid by area (exact where the grids
/// align) and zero where it does not reach. A target moves by the current
/// of the cell it is in; a predicted target map carries each cell's mass by
/// that cell's current.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CurrentField {
    /// The east part (required).
    pub east: crate::map::RasterOptions,
    /// The north part (required).
    pub north: crate::map::RasterOptions,
}

impl PartialEq for CurrentField {
    /// The same files, placed alike (their values are the files').
    fn eq(&self, o: &Self) -> bool {
        let same = |a: &crate::map::RasterOptions, b: &crate::map::RasterOptions| {
            a.file == b.file && a.cell_size == b.cell_size && a.origin == b.origin
        };
        same(&self.east, &o.east) && same(&self.north, &o.north)
    }
}

impl CurrentField {
    /// The current of every cell of `g` (x and y, region units per step):
    /// `uniform` plus the field; `None` before its files were read.
    pub fn on(&self, g: &crate::map::GridGeometry, uniform: [f64; 2]) -> Option<Vec<[f64; 2]>> {
        let east = self.east.on(g, 0.0)?;
        let north = self.north.on(g, 0.0)?;
        Some(
            east.iter()
                .zip(&north)
                .map(|(&x, &y)| [uniform[0] + x, uniform[1] + y])
                .collect(),
        )
    }
}

fn d_burn() -> f64 {
    1.0
}

/// Fuel and engagement (`[engage]`, needs `[targets]`): the sub-goal E1
/// (fuel forces a change of goal) and how a vehicle engages a target.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EngageOptions {
    /// Each vehicle's fuel budget at the start, fuel units (required).
    pub fuel: f64,
    /// Fuel burnt per step (default: 1).
    #[serde(default = "d_burn")]
    pub burn: f64,
    /// Extra fuel per radian of turn in a step (default: 0).
    #[serde(default)]
    pub turn_burn: f64,
    /// With E1 weighted, a vehicle whose fuel falls to this level commits
    /// to the highest-priority, most certain target it holds a track on and
    /// flies to engage it (required).
    pub reserve: f64,
    /// A committed vehicle within this distance of its target's cell
    /// centre engages it, region units (default: half the swath).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// A committed vehicle that gets a report within this distance of its
    /// goal moves the goal there: it follows a moving target, region units
    /// (default: the swath).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<f64>,
    /// With EC1 weighted, a target that another vehicle has committed to is
    /// left to it unless its priority is at least this (default: never
    /// shared).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shared_priority: Option<f64>,
    /// Recharging bases `[[x, y], ...]`, region units: a vehicle at its
    /// reserve that does not commit to a target (E1) returns to the
    /// nearest, lands within `radius` of it, recharges for
    /// `recharge_steps` and resumes with a full budget (default: none; a
    /// vehicle out of fuel is lost).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bases: Vec<[f64; 2]>,
    /// Steps a vehicle spends on a base recharging, neither moving nor
    /// sensing (required with `bases`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recharge_steps: Option<u64>,
}
