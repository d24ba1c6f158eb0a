//! What a search scenario's TOML says (sections 2-4 of the chapter), with the
//! chapter's values as defaults, and its validation.

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use super::error::Checker;
use crate::geom::{polygon_area2, Vec2};

fn d_cell_size() -> f64 {
    1.0
}
fn d_learning_rate() -> f64 {
    0.5
}
fn d_sigma() -> f64 {
    2.0 * std::f64::consts::PI * 1200f64.sqrt()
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
fn d_weights() -> [f64; 3] {
    [0.3125, 0.375, 0.3125]
}
fn d_ahead_length() -> f64 {
    20.0
}
fn d_ahead_half_angle() -> f64 {
    30.0
}
fn d_k1() -> f64 {
    50.0
}
fn d_one() -> f64 {
    1.0
}
fn d_mu_bar() -> f64 {
    40.0
}
fn d_phi_bar() -> f64 {
    60.0
}
fn d_chi_bar() -> f64 {
    30.0
}
fn d_path_ahead() -> f64 {
    40.0
}
fn d_path_behind() -> f64 {
    20.0
}
fn d_period() -> u64 {
    5
}
fn d_map_every() -> u64 {
    10
}

/// The most steps a run may take: every step's metrics and poses are kept.
pub const MAX_STEPS: u64 = 100_000_000;

/// The most map cells a region may have.
pub const MAX_CELLS: u64 = 1 << 26;

/// The most map values all vehicles' maps may hold together when each
/// vehicle keeps its own dense map (a lossy, ranged, jittered or decaying
/// run; an ideal channel shares one map, see `search::knowledge`). A
/// planner variant's map counts twice: it also keeps prefix sums.
pub const MAX_MAP_VALUES: u64 = 1 << 28;

/// Most vertices of an a priori polygon.
const MAX_POLYGON_VERTICES: usize = 10_000;

/// Most sensor lanes (swaths) across the region: the zamboni pattern holds
/// one per lane, and a narrower swath than this is no sensor.
const MAX_LANES: f64 = 1e6;

/// A whole search scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    pub map: MapOptions,
    /// The vehicles (section 2.2).
    pub vehicles: VehicleOptions,
    /// The recursive q-step look-ahead planner and its cost J (eqs. 4-7).
    #[serde(default)]
    pub planner: PlannerOptions,
    /// The rivaling force (section 3, eqs. 1-3).
    #[serde(default)]
    pub rivaling: RivalingOptions,
    /// Inter-vehicle communication.
    #[serde(default)]
    pub comms: CommsOptions,
    /// What the MCAP log records.
    #[serde(default)]
    pub record: RecordOptions,
    /// Named variants run side by side on the same world and seed.
    pub variants: IndexMap<String, VariantOptions>,
}

/// The rectangular search region [0, width] x [0, height].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionOptions {
    /// Width, region units (required).
    pub width: f64,
    /// Height, region units (required).
    pub height: f64,
    /// Side of one piecewise-constant map cell, region units (default: 1).
    #[serde(default = "d_cell_size")]
    pub cell_size: f64,
}

/// The search map and its a priori knowledge (section 2.1).
#[derive(Clone, Debug, Serialize, Deserialize)]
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
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonOptions {
    /// Certainty inside the polygon, in [0, 1] (required).
    pub certainty: f64,
    /// Vertices `[[x, y], ...]`, region units, at least 3 (required).
    #[serde(deserialize_with = "crate::fixed::rows")]
    pub vertices: Vec<[f64; 2]>,
}

/// Gaussian target prior p(x, y) = exp(-d_c^2 / sigma) (eq. 8).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetOptions {
    /// Centres `[[x, y], ...]`, region units (required).
    #[serde(deserialize_with = "crate::fixed::rows")]
    pub centers: Vec<[f64; 2]>,
    /// sigma, squared region units (default: 2 pi sqrt(1200)).
    #[serde(default = "d_sigma")]
    pub sigma: f64,
}

/// The vehicles' kinematics, sensor and start (section 2.2).
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Start poses `[[x, y, heading_deg], ...]`, one per vehicle (required).
    #[serde(deserialize_with = "crate::fixed::rows")]
    pub start: Vec<[f64; 3]>,
    /// Seeded start variation: each start moves uniformly within this radius (default: 0).
    #[serde(default)]
    pub start_jitter: f64,
    /// Seeded heading variation: uniform in +- this, degrees (default: 0).
    #[serde(default)]
    pub heading_jitter_deg: f64,
}

/// The recursive q-step look-ahead planner (section 2.2, eqs. 4-7).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerOptions {
    /// Look-ahead q, steps (default: 3).
    #[serde(default = "d_lookahead")]
    pub lookahead: u32,
    /// Weights [w1, w2, w3] of J_S1, J_S2, J_C1, in [0, 1], summing to 1
    /// (default: [0.3125, 0.375, 0.3125]).
    #[serde(default = "d_weights", deserialize_with = "crate::fixed::array")]
    pub weights: [f64; 3],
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
            weights: d_weights(),
            ahead_length: d_ahead_length(),
            ahead_half_angle_deg: d_ahead_half_angle(),
            turn_penalty: 0.0,
        }
    }
}

/// The rivaling force F_ij (eqs. 1-2) and cooperation cost (eq. 3).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RivalingOptions {
    /// k1, force at zero distance (default: 50).
    #[serde(default = "d_k1")]
    pub k1: f64,
    /// alpha, decay rate of the force with distance, per region unit (default: 1).
    #[serde(default = "d_one")]
    pub alpha: f64,
    /// gamma0 in eq. 3 (default: 1).
    #[serde(default = "d_one")]
    pub gamma0: f64,
    /// mu_bar, condition 1's maximum distance, region units (default: 40).
    #[serde(default = "d_mu_bar")]
    pub max_distance: f64,
    /// phi_bar, condition 1's maximum bearing off the heading, degrees (default: 60).
    #[serde(default = "d_phi_bar")]
    pub max_bearing_deg: f64,
    /// chi_bar, condition 2's maximum heading difference, degrees (default: 30).
    #[serde(default = "d_chi_bar")]
    pub max_heading_diff_deg: f64,
    /// Length of the other vehicle's path ahead of its last known plan point (default: 40).
    #[serde(default = "d_path_ahead")]
    pub path_ahead: f64,
    /// Length of the other vehicle's path behind its last known plan point (default: 20).
    #[serde(default = "d_path_behind")]
    pub path_behind: f64,
}

impl Default for RivalingOptions {
    fn default() -> Self {
        Self {
            k1: d_k1(),
            alpha: d_one(),
            gamma0: d_one(),
            max_distance: d_mu_bar(),
            max_bearing_deg: d_phi_bar(),
            max_heading_diff_deg: d_chi_bar(),
            path_ahead: d_path_ahead(),
            path_behind: d_path_behind(),
        }
    }
}

/// Inter-vehicle communication (sections 2 and 4.2).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommsOptions {
    /// T_c / T_m: steps between exchanges (default: 5).
    #[serde(default = "d_period")]
    pub period: u64,
    /// Fixed delivery delay, steps (default: 0).
    #[serde(default)]
    pub delay: u64,
    /// Extra seeded delay, uniform in 0..=delay_jitter steps (default: 0).
    #[serde(default)]
    pub delay_jitter: u64,
    /// Range limit, region units; omitted means unlimited.
    #[serde(default)]
    pub range: Option<f64>,
    /// Probability that one message to one receiver is lost (default: 0).
    #[serde(default)]
    pub loss: f64,
}

impl Default for CommsOptions {
    fn default() -> Self {
        Self {
            period: d_period(),
            delay: 0,
            delay_jitter: 0,
            range: None,
            loss: 0.0,
        }
    }
}

/// What the log records.
#[derive(Clone, Debug, Serialize, Deserialize)]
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

/// How a variant's vehicles choose their moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// The recursive q-step look-ahead planner with cost J.
    Planner,
    /// Random search within the turn limit and the boundary.
    Random,
    /// The standard zamboni coverage pattern, one sector per vehicle.
    Zamboni,
    /// The lawnmower (boustrophedon): adjacent lanes in order, one sector
    /// per vehicle.
    Lawnmower,
}

/// One variant: a strategy and, for the planner, optional weights.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantOptions {
    /// The move strategy (required).
    pub strategy: Strategy,
    /// Planner weights for this variant (default: `planner.weights`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::fixed::option"
    )]
    pub weights: Option<[f64; 3]>,
}

fn check_weights(c: &mut Checker, path: &str, w: &[f64; 3]) {
    let mut ok = true;
    for (i, &x) in w.iter().enumerate() {
        let p = format!("{path}[{i}]");
        if !c.finite(&p, x) {
            ok = false;
        } else if !(0.0..=1.0).contains(&x) {
            c.fail(&p, format!("weights must be in [0, 1] (got {x})"));
            ok = false;
        }
    }
    let s: f64 = w.iter().sum();
    if ok && (s - 1.0).abs() > 1e-9 {
        c.fail(path, format!("weights must sum to 1 (got {s})"));
    }
}

impl SearchOptions {
    /// Checks every value; each problem names its key path.
    pub fn check(&self, c: &mut Checker) {
        if self.steps == 0 {
            c.fail("steps", "must be >= 1 (got 0)");
        } else if self.steps > MAX_STEPS {
            c.fail(
                "steps",
                format!("must be <= {MAX_STEPS} (got {})", self.steps),
            );
        }
        let r = &self.region;
        c.positive("region.width", r.width);
        c.positive("region.height", r.height);
        c.positive("region.cell_size", r.cell_size);
        // Each side first; the map's size and memory only for a sound region,
        // and nothing else is checked against one that is not.
        let mut region_ok = c.is_clean();
        if region_ok {
            for (key, len) in [("region.width", r.width), ("region.height", r.height)] {
                let n = len / r.cell_size;
                if (n - n.round()).abs() > 1e-6 || n.round() < 1.0 {
                    region_ok = false;
                    c.fail(
                        key,
                        format!(
                            "must be a whole number of cells of size {} (got {len})",
                            r.cell_size
                        ),
                    );
                } else if n.round() > 1e5 {
                    region_ok = false;
                    c.fail(
                        key,
                        format!("is more than 100000 cells (got {n:.3e} cells)"),
                    );
                }
            }
        }
        if region_ok {
            let cells = (r.width / r.cell_size).round() * (r.height / r.cell_size).round();
            if cells > MAX_CELLS as f64 {
                c.fail(
                    "region.cell_size",
                    format!("gives {cells} map cells; at most {MAX_CELLS} are supported"),
                );
            } else if !crate::search::sim::shared_knowledge_applies(self) {
                // A planner's map also keeps one prefix sum per cell.
                let plans = self
                    .variants
                    .values()
                    .any(|v| v.strategy == Strategy::Planner);
                let per_map = if plans { 2.0 } else { 1.0 };
                if cells * (f64::from(self.vehicles.count) * per_map + 1.0) > MAX_MAP_VALUES as f64
                {
                    c.fail(
                        "vehicles.count",
                        format!(
                            "{} vehicles each keep their own {cells}-cell map{} (a lossy, ranged, jittered or decaying run): more than {MAX_MAP_VALUES} map values in all",
                            self.vehicles.count,
                            if plans { " and its prefix sums" } else { "" }
                        ),
                    );
                }
            }
        }
        let m = &self.map;
        if c.finite("map.learning_rate", m.learning_rate)
            && !(m.learning_rate > 0.0 && m.learning_rate <= 1.0)
        {
            c.fail(
                "map.learning_rate",
                format!("must be in (0, 1] (got {})", m.learning_rate),
            );
        }
        if c.finite("map.decay", m.decay) && !(0.0..1.0).contains(&m.decay) {
            c.fail("map.decay", format!("must be in [0, 1) (got {})", m.decay));
        }
        c.within("map.initial_certainty", m.initial_certainty, 0.0, 1.0);
        for (i, p) in m.polygons.iter().enumerate() {
            let base = format!("map.polygons[{i}]");
            c.within(&format!("{base}.certainty"), p.certainty, 0.0, 1.0);
            if p.vertices.len() < 3 {
                c.fail(
                    format!("{base}.vertices"),
                    format!(
                        "a polygon needs at least 3 vertices (got {})",
                        p.vertices.len()
                    ),
                );
                continue;
            }
            if p.vertices.len() > MAX_POLYGON_VERTICES {
                // Filling tests every cell of the box against every edge.
                c.fail(
                    format!("{base}.vertices"),
                    format!(
                        "a polygon may have at most {MAX_POLYGON_VERTICES} vertices (got {})",
                        p.vertices.len()
                    ),
                );
                continue;
            }
            let mut finite = true;
            for (j, v) in p.vertices.iter().enumerate() {
                for (k, x) in v.iter().enumerate() {
                    finite &= c.finite(&format!("{base}.vertices[{j}][{k}]"), *x);
                }
            }
            if finite {
                let poly: Vec<Vec2> = p.vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect();
                if polygon_area2(&poly).abs() < 1e-12 {
                    c.fail(format!("{base}.vertices"), "the polygon has zero area");
                }
            }
        }
        if let Some(t) = &m.targets {
            if t.centers.is_empty() {
                c.fail("map.targets.centers", "needs at least one centre");
            }
            for (j, v) in t.centers.iter().enumerate() {
                for (k, x) in v.iter().enumerate() {
                    c.finite(&format!("map.targets.centers[{j}][{k}]"), *x);
                }
            }
            c.positive("map.targets.sigma", t.sigma);
        }
        let v = &self.vehicles;
        if v.count == 0 {
            c.fail("vehicles.count", "must be >= 1 (got 0)");
        }
        c.positive("vehicles.speed", v.speed);
        c.positive("vehicles.dt", v.dt);
        if c.finite("vehicles.turn_limit_deg", v.turn_limit_deg)
            && !(0.0..180.0).contains(&v.turn_limit_deg)
        {
            c.fail(
                "vehicles.turn_limit_deg",
                format!("must be in [0, 180) (got {})", v.turn_limit_deg),
            );
        }
        if v.headings == 0 {
            c.fail("vehicles.headings", "must be >= 1 (got 0)");
        } else if v.headings > 64 {
            c.fail(
                "vehicles.headings",
                format!("must be <= 64 (got {})", v.headings),
            );
        }
        c.positive("vehicles.swath", v.swath);
        if region_ok && v.swath > 0.0 && v.swath.is_finite() {
            // The zamboni pattern keeps one lane per swath across the region.
            let least = r.width / MAX_LANES;
            if v.swath < least {
                c.fail(
                    "vehicles.swath",
                    format!(
                        "must be at least region.width / {MAX_LANES} = {least} \
                         (at most {MAX_LANES} sensor lanes across the region; got {:?})",
                        v.swath
                    ),
                );
            }
        }
        c.non_negative("vehicles.start_jitter", v.start_jitter);
        c.within(
            "vehicles.heading_jitter_deg",
            v.heading_jitter_deg,
            0.0,
            180.0,
        );
        if v.count > 0 && v.start.len() != v.count as usize {
            c.fail(
                "vehicles.start",
                format!(
                    "needs one [x, y, heading_deg] per vehicle: {} vehicles, {} starts",
                    v.count,
                    v.start.len()
                ),
            );
        }
        // Against a region that is itself wrong, every start would fail too.
        for (i, s) in v.start.iter().enumerate() {
            let p = format!("vehicles.start[{i}]");
            if s.iter().all(|x| x.is_finite()) {
                if region_ok
                    && (!(0.0..=r.width).contains(&s[0]) || !(0.0..=r.height).contains(&s[1]))
                {
                    c.fail(
                        &p,
                        format!(
                            "starts outside the region [0, {}] x [0, {}] (got ({}, {}))",
                            r.width, r.height, s[0], s[1]
                        ),
                    );
                }
            } else {
                c.fail(&p, format!("must be finite numbers (got {s:?})"));
            }
        }
        let pl = &self.planner;
        if pl.lookahead == 0 {
            c.fail("planner.lookahead", "q must be >= 1 (got 0)");
        } else if pl.lookahead > 1000 {
            c.fail(
                "planner.lookahead",
                format!("must be <= 1000 (got {})", pl.lookahead),
            );
        }
        check_weights(c, "planner.weights", &pl.weights);
        c.non_negative("planner.ahead_length", pl.ahead_length);
        if c.finite("planner.ahead_half_angle_deg", pl.ahead_half_angle_deg)
            && !(0.0..90.0).contains(&pl.ahead_half_angle_deg)
        {
            c.fail(
                "planner.ahead_half_angle_deg",
                format!("must be in [0, 90) (got {})", pl.ahead_half_angle_deg),
            );
        }
        c.non_negative("planner.turn_penalty", pl.turn_penalty);
        let rv = &self.rivaling;
        c.positive("rivaling.k1", rv.k1);
        c.positive("rivaling.alpha", rv.alpha);
        c.positive("rivaling.gamma0", rv.gamma0);
        c.non_negative("rivaling.max_distance", rv.max_distance);
        c.within("rivaling.max_bearing_deg", rv.max_bearing_deg, 0.0, 180.0);
        c.within(
            "rivaling.max_heading_diff_deg",
            rv.max_heading_diff_deg,
            0.0,
            90.0,
        );
        c.non_negative("rivaling.path_ahead", rv.path_ahead);
        c.non_negative("rivaling.path_behind", rv.path_behind);
        let cm = &self.comms;
        if cm.period == 0 {
            c.fail("comms.period", "T_c must be >= 1 step (got 0)");
        }
        c.within("comms.loss", cm.loss, 0.0, 1.0);
        if let Some(range) = cm.range {
            c.positive("comms.range", range);
        }
        for (key, steps) in [
            ("comms.delay", cm.delay),
            ("comms.delay_jitter", cm.delay_jitter),
        ] {
            if steps > 1_000_000 {
                c.fail(key, format!("must be <= 1000000 steps (got {steps})"));
            }
        }
        if self.record.map_every == 0 {
            c.fail("record.map_every", "must be >= 1 (got 0)");
        }
        c.variant_names(self.variants.keys());
        for (name, var) in &self.variants {
            if let Some(w) = &var.weights {
                check_weights(c, &format!("variants.{name}.weights"), w);
            }
        }
    }
}
