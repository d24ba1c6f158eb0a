//! A search scenario's options (sections 2-4 of the chapter), with the
//! chapter's values as defaults. `crate::scenario::search` reads and checks
//! them; the map's and the rivaling force's own options live with
//! [`crate::map`] and [`super::rivaling`].

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

pub use super::comms::{Blackout, CommsOptions};

pub use super::weights::Weights;

fn d_cell_size() -> f64 {
    1.0
}
fn d_speed() -> f64 {
    2.0
}
fn d_dt() -> f64 {
    1.0
}
fn d_turn_limit() -> f64 {
    15.0
}
fn d_headings() -> u32 {
    3
}
fn d_swath() -> f64 {
    8.0
}
fn d_lookahead() -> u32 {
    3
}
fn d_ahead_length() -> f64 {
    20.0
}
fn d_ahead_half_angle() -> f64 {
    30.0
}
fn d_map_every() -> u64 {
    10
}

/// A whole search scenario.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SearchOptions {
    /// Simulation kind: `"search"`.
    pub kind: String,
    /// Scenario name (default: the file stem, or empty).
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Default master seed (default: 0); `--seed` overrides it.
    #[serde(default)]
    pub seed: u64,
    /// Number of movement steps k (required); `--steps` overrides it.
    pub steps: u64,
    /// The search region X.
    pub region: RegionOptions,
    /// The search map S(x, y; theta) and the a priori knowledge.
    #[serde(default)]
    pub map: crate::map::MapOptions,
    /// The vehicles (section 2.2).
    pub vehicles: VehicleOptions,
    /// The recursive q-step look-ahead planner and its cost J (eqs. 4-7).
    #[serde(default)]
    pub planner: PlannerOptions,
    /// The rivaling force (section 3, eqs. 1-3).
    #[serde(default)]
    pub rivaling: crate::search::rivaling::RivalingOptions,
    /// Inter-vehicle communication.
    #[serde(default)]
    pub comms: CommsOptions,
    /// Discrete targets, their motion and the sensor's detection model
    /// (omitted: no targets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub targets: Option<crate::search::targets::TargetsOptions>,
    /// Vehicles lost during the run, at given steps or by a hazard rate
    /// (omitted: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub losses: Option<LossOptions>,
    /// Fuel and engagement: the sub-goals E1 and EC1 (needs `[targets]`;
    /// omitted: unlimited fuel, no engagement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engage: Option<crate::search::targets::EngageOptions>,
    /// What the MCAP log records.
    #[serde(default)]
    pub record: RecordOptions,
    /// Named variants run side by side on the same world and seed.
    pub variants: IndexMap<String, VariantOptions>,
}

/// The rectangular search region [0, width] x [0, height].
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RegionOptions {
    /// Width, region units (required).
    pub width: f64,
    /// Height, region units (required).
    pub height: f64,
    /// Side of one piecewise-constant map cell, region units (default: 1).
    #[serde(default = "d_cell_size")]
    pub cell_size: f64,
    /// Where the region's (0, 0) is on the Earth: `{ lat = 43.65, lon =
    /// -70.25 }` (degrees, WGS 84). Region units are then metres, x east and
    /// y north on the local tangent plane (docs/framework.md, "On a map"),
    /// and logs carry each vehicle's `foxglove.LocationFix` and the
    /// region's corners (default: none, a region off the map).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<GeoOrigin>,
    /// An irregular region: the polygon `[[x, y], ...]` (region units, at
    /// least 3 vertices, simple, inside the width x height rectangle) that
    /// bounds it. Cells whose centre lies outside do not exist for sensing
    /// or metrics, and the boundary rule keeps every vehicle inside
    /// (docs/framework.md, "Irregular regions"; default: none, the whole
    /// rectangle).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::fixed::some_rows"
    )]
    pub boundary: Option<Vec<[f64; 2]>>,
    /// No-fly zones: polygons `[[[x, y], ...], ...]` inside the region
    /// (inside `boundary` where there is one), each simple and apart from
    /// the others; their cells do not exist and no vehicle enters them
    /// (default: none).
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "crate::fixed::polygons"
    )]
    pub holes: Vec<Vec<[f64; 2]>>,
}

impl RegionOptions {
    /// The irregular region, where `boundary` or `holes` make one (the
    /// rectangle less the holes where there is no boundary).
    pub fn area(&self) -> Option<crate::geom::Area> {
        if self.boundary.is_none() && self.holes.is_empty() {
            return None;
        }
        let pts = |p: &[[f64; 2]]| -> Vec<crate::geom::Vec2> {
            p.iter()
                .map(|v| crate::geom::Vec2::new(v[0], v[1]))
                .collect()
        };
        let boundary = match &self.boundary {
            Some(b) => pts(b),
            None => pts(&[
                [0.0, 0.0],
                [self.width, 0.0],
                [self.width, self.height],
                [0.0, self.height],
            ]),
        };
        Some(crate::geom::Area::new(
            boundary,
            self.holes.iter().map(|h| pts(h)).collect(),
        ))
    }
}

/// A point on the Earth, degrees (WGS 84).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GeoOrigin {
    /// Latitude, degrees north, strictly between -90 and 90 (required).
    pub lat: f64,
    /// Longitude, degrees east, -180 to 180 (required).
    pub lon: f64,
}

impl GeoOrigin {
    /// The tangent plane at this point.
    pub fn frame(self) -> crate::geo::EnuFrame {
        crate::geo::EnuFrame::new(self.lat, self.lon)
    }
}

/// The vehicles' kinematics, sensor and start (section 2.2).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehicleOptions {
    /// Number of vehicles N (required).
    pub count: u32,
    /// Constant speed mu, region units per unit time (default: 2).
    #[serde(default = "d_speed")]
    pub speed: f64,
    /// Movement sampling time T_m, seconds (default: 1).
    #[serde(default = "d_dt")]
    pub dt: f64,
    /// Turn limit theta_m per step, degrees (default: 15).
    #[serde(default = "d_turn_limit")]
    pub turn_limit_deg: f64,
    /// Number m of candidate headings spread evenly over +-theta_m (default: 3).
    #[serde(default = "d_headings")]
    pub headings: u32,
    /// Sensor swath width W, region units (default: 8).
    #[serde(default = "d_swath")]
    pub swath: f64,
    /// Start poses `[[x, y, heading_deg], ...]`, one per vehicle (required
    /// unless `layout` generates them).
    #[serde(
        default,
        deserialize_with = "crate::fixed::rows",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub start: Vec<[f64; 3]>,
    /// Start poses generated instead of listed (`start` left out): `{ kind =
    /// "line", from = [x, y], to = [x, y], heading_deg = 90 }` (evenly
    /// along a segment), `{ kind = "grid", region = [x0, y0, x1, y1],
    /// heading_deg = 90 }` (a lattice filling a rectangle) or `{ kind =
    /// "random", polygon = [[x, y], ...] }` (uniform inside a polygon, and
    /// the heading uniform unless `heading_deg` is given, drawn from the
    /// seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<StartLayout>,
    /// Seeded start variation: each start moves uniformly within this radius (default: 0).
    #[serde(default)]
    pub start_jitter: f64,
    /// Seeded heading variation: uniform in +- this, degrees (default: 0).
    #[serde(default)]
    pub heading_jitter_deg: f64,
    /// Specialised agents: each vehicle's own T_c / T_m, steps between its
    /// messages, one per vehicle (default: `comms.period` for all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comms_period: Option<Vec<u64>>,
    /// Specialised agents: each vehicle's own speed mu, one per vehicle
    /// (default: `speed` for all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speeds: Option<Vec<f64>>,
    /// Specialised agents: each vehicle's own sensor swath W, one per
    /// vehicle (default: `swath` for all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swaths: Option<Vec<f64>>,
    /// Decision sampling time T_d / T_m, steps (section 2.2): a vehicle
    /// evaluates J and chooses every this many steps, and holds its last
    /// choice's turn in between (default: 1, T_d = T_m).
    #[serde(default = "d_decision_period", skip_serializing_if = "is_one")]
    pub decision_period: u64,
    /// Specialised agents: a vehicle's own a priori knowledge, polygons
    /// drawn over the common map for its map only (section 2.1: "agents
    /// specialized to search in certain regions").
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub priors: Vec<VehiclePrior>,
}

fn d_decision_period() -> u64 {
    1
}

fn is_one(k: &u64) -> bool {
    *k == 1
}

/// One vehicle's own a priori knowledge (`[[vehicles.priors]]`).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehiclePrior {
    /// The vehicle's index, 0-based (required).
    pub vehicle: u32,
    /// Polygons with a certainty, drawn in order over the common prior,
    /// for this vehicle's map only (required).
    pub polygons: Vec<crate::map::PolygonOptions>,
}

/// Generated start poses (`vehicles.layout`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum StartLayout {
    /// Evenly along the segment from `from` to `to`, ends included.
    Line {
        /// One end `[x, y]` (required).
        #[serde(deserialize_with = "crate::fixed::array")]
        from: [f64; 2],
        /// The other end `[x, y]` (required).
        #[serde(deserialize_with = "crate::fixed::array")]
        to: [f64; 2],
        /// Every vehicle's heading, degrees (required).
        heading_deg: f64,
    },
    /// On the most nearly square lattice of at least `count` points filling
    /// the rectangle (points at the centres of equal cells), row by row.
    Grid {
        /// The rectangle `[x0, y0, x1, y1]` (required).
        #[serde(deserialize_with = "crate::fixed::array")]
        region: [f64; 4],
        /// Every vehicle's heading, degrees (required).
        heading_deg: f64,
    },
    /// Uniformly inside a polygon, drawn from the seed.
    Random {
        /// The polygon's vertices `[[x, y], ...]`, at least 3 (required).
        #[serde(deserialize_with = "crate::fixed::rows")]
        polygon: Vec<[f64; 2]>,
        /// Every vehicle's heading, degrees; omitted: uniform.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        heading_deg: Option<f64>,
    },
}

impl StartLayout {
    /// The `n` start poses `[x, y, heading_deg]`, drawn (for `random`)
    /// from the run's `seed`; `None` where a random layout's polygon holds
    /// no point after many draws (a degenerate polygon; checked before).
    pub fn poses(&self, n: usize, seed: u64) -> Option<Vec<[f64; 3]>> {
        match self {
            StartLayout::Line {
                from,
                to,
                heading_deg,
            } => Some(
                (0..n)
                    .map(|i| {
                        let t = if n > 1 {
                            i as f64 / (n - 1) as f64
                        } else {
                            0.5
                        };
                        [
                            from[0] + t * (to[0] - from[0]),
                            from[1] + t * (to[1] - from[1]),
                            *heading_deg,
                        ]
                    })
                    .collect(),
            ),
            StartLayout::Grid {
                region: [x0, y0, x1, y1],
                heading_deg,
            } => {
                let (w, h) = (x1 - x0, y1 - y0);
                // Columns in proportion to the sides, rows to hold the rest.
                let cols =
                    ((n as f64 * w / h.max(1e-12)).sqrt().round() as usize).clamp(1, n.max(1));
                let rows = n.div_ceil(cols).max(1);
                Some(
                    (0..n)
                        .map(|i| {
                            let (c, r) = (i % cols, i / cols);
                            [
                                x0 + w * (c as f64 + 0.5) / cols as f64,
                                y0 + h * (r as f64 + 0.5) / rows as f64,
                                *heading_deg,
                            ]
                        })
                        .collect(),
                )
            }
            StartLayout::Random {
                polygon,
                heading_deg,
            } => {
                let poly: Vec<crate::geom::Vec2> = polygon
                    .iter()
                    .map(|p| crate::geom::Vec2::new(p[0], p[1]))
                    .collect();
                let (mut lo, mut hi) = (poly[0], poly[0]);
                for p in &poly {
                    lo = lo.inf(p);
                    hi = hi.sup(p);
                }
                let mut out = Vec::with_capacity(n);
                for i in 0..n {
                    let mut rng = crate::rng::Stream::derive(seed, "layout", i as u64);
                    let mut tries = 0;
                    let p = loop {
                        let p =
                            crate::geom::Vec2::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
                        if crate::geom::point_in_polygon(p, &poly) {
                            break p;
                        }
                        tries += 1;
                        if tries > 100_000 {
                            return None;
                        }
                    };
                    let h = heading_deg.unwrap_or_else(|| rng.range(-180.0, 180.0));
                    out.push([p.x, p.y, h]);
                }
                Some(out)
            }
        }
    }
}

impl VehicleOptions {
    /// The start poses for the run with master `seed`: `start`, or those
    /// `layout` generates (empty if the layout cannot place them).
    pub fn starts(&self, seed: u64) -> Vec<[f64; 3]> {
        match &self.layout {
            Some(l) => l.poses(self.count as usize, seed).unwrap_or_default(),
            None => self.start.clone(),
        }
    }

    /// Vehicle `i`'s speed.
    pub fn speed_of(&self, i: usize) -> f64 {
        self.speeds.as_ref().map_or(self.speed, |s| s[i])
    }

    /// Vehicle `i`'s swath.
    pub fn swath_of(&self, i: usize) -> f64 {
        self.swaths.as_ref().map_or(self.swath, |s| s[i])
    }

    /// Whether vehicles differ in speed or swath.
    pub fn differ(&self) -> bool {
        self.speeds.is_some() || self.swaths.is_some()
    }
}

/// The recursive q-step look-ahead planner (section 2.2, eqs. 4-7).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlannerOptions {
    /// Look-ahead q, steps (default: 3).
    #[serde(default = "d_lookahead")]
    pub lookahead: u32,
    /// Weights of the cost terms by name, `{ S1 = .., S2 = .., C1 = .. }`,
    /// or the shorthand `[w1, w2, w3]` for S1, S2, C1; the sub-goal weights
    /// are in [0, 1] and sum to 1 (default: [0.3125, 0.375, 0.3125]).
    #[serde(default)]
    pub weights: Weights,
    /// Length of the triangular S2 region ahead of a candidate, region units (default: 20).
    #[serde(default = "d_ahead_length")]
    pub ahead_length: f64,
    /// Half-angle of the S2 triangle, degrees (default: 30).
    #[serde(default = "d_ahead_half_angle")]
    pub ahead_half_angle_deg: f64,
    /// Extra cost per unit of |turn| / theta_m (section 2.2; default: 0).
    #[serde(default)]
    pub turn_penalty: f64,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        Self {
            lookahead: d_lookahead(),
            weights: Weights::default(),
            ahead_length: d_ahead_length(),
            ahead_half_angle_deg: d_ahead_half_angle(),
            turn_penalty: 0.0,
        }
    }
}

/// Vehicles lost during the run (`[losses]`). A lost vehicle stops: it
/// senses, decides and sends nothing more; the others carry on with what
/// they know.
#[derive(Clone, Debug, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LossOptions {
    /// Vehicles lost at given steps, `[{ vehicle = 1, step = 500 }, ...]`
    /// (vehicle ids from 0; lost at the end of that step).
    #[serde(default)]
    pub at: Vec<LossAt>,
    /// Probability that each vehicle still flying is lost in a step, drawn
    /// with the seed, the same in every variant (default: 0).
    #[serde(default)]
    pub hazard: f64,
}

/// One scheduled loss.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LossAt {
    /// The vehicle's id, from 0 (required).
    pub vehicle: u32,
    /// The step at whose end it is lost, from 1 (required); a step after the
    /// run's last is a loss that does not happen in that run.
    pub step: u64,
}

/// What the log records.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordOptions {
    /// Steps between search-map grids in the log (default: 10).
    #[serde(default = "d_map_every")]
    pub map_every: u64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            map_every: d_map_every(),
        }
    }
}

pub use super::strategies::Strategy;

#[cfg(test)]
mod strategy_tests {
    use super::Strategy;

    #[test]
    fn every_strategy_is_named_as_serde_spells_it() {
        for &s in Strategy::ALL {
            let spelt: Strategy = serde_json::from_value(serde_json::json!(s.name())).unwrap();
            assert_eq!(spelt, s);
            assert_eq!(Strategy::from_name(s.name()), Some(s));
        }
        assert_eq!(Strategy::from_name("wander"), None);
    }
}

/// One variant: a strategy and, for the planner, optional weights.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VariantOptions {
    /// The move strategy (required).
    pub strategy: Strategy,
    /// Planner weights for this variant, as `planner.weights` (default:
    /// `planner.weights`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Weights>,
    /// For `zamboni` and `lawnmower` (and a rollout over one): when a loss
    /// becomes known to them (at once on an ideal channel; otherwise when
    /// the lost vehicle's next message is due and does not come,
    /// `comms.delay` later), the vehicles still flying divide the region
    /// into as many sectors again, by id, and each flies the pattern over
    /// its new one (default: false, the chapter's fixed sectors).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub redivide: bool,
    /// For `strategy = "rollout"`: the base strategy, the horizon, the
    /// knowledge each simulation starts from and fortification (default:
    /// `{ base = "zamboni", horizon = "end", knowledge = "team", fortified
    /// = true }`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rollout: Option<super::sim::RolloutOptions>,
    /// For `strategy = "coverage"` (and a rollout over it): map-aware
    /// coverage's parameters (default: `{ skip_known = 0.9, stretch = 4
    /// }`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<CoverageOptions>,
}

fn d_skip_known() -> f64 {
    0.9
}
fn d_stretch() -> f64 {
    4.0
}

/// Map-aware coverage's parameters (`strategy = "coverage"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoverageOptions {
    /// A lane stretch whose mean certainty on the vehicle's own map is at
    /// least this is skipped (above 0, at most 1), until everything in its
    /// sector is known to it.
    #[serde(default = "d_skip_known")]
    pub skip_known: f64,
    /// The length of a lane stretch, the unit of work a vehicle skips or
    /// flies (metres; the lanes are cut into pieces of about this length).
    #[serde(default = "d_stretch")]
    pub stretch: f64,
}

impl Default for CoverageOptions {
    fn default() -> Self {
        Self {
            skip_known: d_skip_known(),
            stretch: d_stretch(),
        }
    }
}

impl VariantOptions {
    /// The strategy its vehicles' policies run: the rollout's base for
    /// `rollout`, else the strategy itself.
    pub fn base(&self) -> Strategy {
        match self.strategy {
            Strategy::Rollout => self.rollout.clone().unwrap_or_default().base,
            s => s,
        }
    }
}
