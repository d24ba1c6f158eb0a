//! What a swarm scenario's TOML says (section 5), with defaults, and its
//! validation: every impossible value is reported by its key path.
//!
//! Lengths are in one unit of the scenario's choosing (the comfortable
//! distance d is 1 by default); time is counted in time indices t.

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use super::error::Checker;
use crate::swarm::formation::{Formation, FormationError, FormationSpec};
use crate::swarm::initial;
use crate::swarm::leader::LeaderPath;
use crate::swarm::space::dist;
use crate::swarm::stepfn::{StepFnError, StepFunction};
use crate::swarm::topology::{Topology, TopologyError};

/// Most members a scenario may have.
pub const MAX_MEMBERS: u32 = 1000;
/// Most dimensions a scenario may have.
pub const MAX_DIMENSIONS: u32 = 16;
/// Largest partial-asynchronism bound B.
pub const MAX_BOUND: u64 = 1_000_000;
/// Largest length or coordinate, so that squared distances stay finite.
pub const MAX_LENGTH: f64 = 1e12;

fn d_members() -> u32 {
    10
}
fn d_dimensions() -> u32 {
    2
}
fn d_radius() -> f64 {
    0.1
}
fn d_sensor_range() -> f64 {
    0.4
}
fn d_one() -> f64 {
    1.0
}
fn d_tolerance() -> f64 {
    1e-6
}
fn d_spacing() -> [f64; 2] {
    [1.5, 3.0]
}
fn d_spread() -> f64 {
    20.0
}
fn d_speed() -> f64 {
    0.1
}
fn d_half_angle() -> f64 {
    30.0
}
fn d_beta() -> f64 {
    2.0
}
fn d_eta() -> f64 {
    0.5
}
fn d_bound() -> u64 {
    5
}

/// A whole swarm scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwarmOptions {
    /// Simulation kind: `"swarm"`.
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
    /// Number of time indices t simulated (required); `--steps` overrides it.
    pub steps: u64,
    /// The members and their sensors.
    #[serde(default)]
    pub swarm: MemberOptions,
    /// The fixed communication topology.
    #[serde(default)]
    pub topology: TopologyOptions,
    /// Initial positions.
    #[serde(default)]
    pub initial: InitialOptions,
    /// Member 1's motion.
    #[serde(default)]
    pub leader: LeaderOptions,
    /// A formation: fixed distance and bearing to each member's leader
    /// (default: none, any point at distance d).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<FormationOptions>,
    /// What the MCAP log records.
    #[serde(default)]
    pub record: RecordOptions,
    /// Named variants (step function and timing) run on the same swarm and seed.
    pub variants: IndexMap<String, VariantOptions>,
}

/// The N members: size, sensors, comfortable distance (section 5.1).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberOptions {
    /// N, members, 2 to 1000 (default: 10).
    #[serde(default = "d_members")]
    pub members: u32,
    /// M, dimensions of the space, 1 to 16 (default: 2).
    #[serde(default = "d_dimensions")]
    pub dimensions: u32,
    /// w, each member's radius, length units (default: 0.1).
    #[serde(default = "d_radius")]
    pub radius: f64,
    /// epsilon, proximity-sensor range from a member's centre, > w, length
    /// units (default: 0.4).
    #[serde(default = "d_sensor_range")]
    pub sensor_range: f64,
    /// d, comfortable distance between neighbours, > epsilon and > 2w,
    /// length units (default: 1).
    #[serde(default = "d_one")]
    pub comfortable_distance: f64,
    /// Tolerance on each member's error for the convergence step, length
    /// units (default: 1e-6).
    #[serde(default = "d_tolerance")]
    pub tolerance: f64,
    /// Physical time of one time index in the log, seconds (default: 1).
    #[serde(default = "d_one")]
    pub dt: f64,
}

impl Default for MemberOptions {
    fn default() -> Self {
        Self {
            members: d_members(),
            dimensions: d_dimensions(),
            radius: d_radius(),
            sensor_range: d_sensor_range(),
            comfortable_distance: d_one(),
            tolerance: d_tolerance(),
            dt: d_one(),
        }
    }
}

/// The shape of the communication topology.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TopologyShape {
    /// Member i+1 follows member i (eq. 15).
    #[default]
    Line,
    /// Two lines joined at member 1: members 2 and 3 follow 1, member k follows k - 2.
    V,
    /// Any tree rooted at member 1, given by `parents`.
    Tree,
}

/// The fixed communication topology: whom each member follows.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopologyOptions {
    /// `"line"`, `"v"` or `"tree"` (default: `"line"`).
    #[serde(default)]
    pub shape: TopologyShape,
    /// For `"tree"` only: the member (1-based) that each of members 2..N
    /// follows, N - 1 entries (required for a tree).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parents: Option<Vec<u64>>,
}

/// How initial positions are made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Generator {
    /// The seeded random walk along the topology (see `swarm::initial`).
    #[default]
    Walk,
    /// `positions`, as given.
    Given,
}

/// Initial positions x^i(0).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialOptions {
    /// `"walk"` or `"given"` (default: `"walk"`).
    #[serde(default)]
    pub generator: Generator,
    /// Walk: each step's length range [min, max], multiples of d, 1 < min <= max
    /// (default: [1.5, 3.0]).
    #[serde(default = "d_spacing", deserialize_with = "crate::fixed::array")]
    pub spacing: [f64; 2],
    /// Walk: largest turn of a step off its branch direction, degrees, 0 to 60
    /// (default: 20).
    #[serde(default = "d_spread")]
    pub spread_deg: f64,
    /// Walk: member 1's position, M numbers (default: the origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<Vec<f64>>,
    /// Given: every member's position, N lists of M numbers, all pairs more
    /// than d apart (required for `"given"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<Vec<Vec<f64>>>,
}

impl Default for InitialOptions {
    fn default() -> Self {
        Self {
            generator: Generator::Walk,
            spacing: d_spacing(),
            spread_deg: d_spread(),
            origin: None,
            positions: None,
        }
    }
}

/// How member 1 moves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LeaderMotion {
    /// It stays put (eq. 15).
    #[default]
    Stationary,
    /// It moves by `velocity` every time index.
    Velocity,
    /// It flies through `waypoints` at `speed` and stops at the last.
    Waypoints,
}

/// Member 1's motion (the mobile swarm).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaderOptions {
    /// `"stationary"`, `"velocity"` or `"waypoints"` (default: `"stationary"`).
    #[serde(default)]
    pub motion: LeaderMotion,
    /// Velocity: displacement per time index, M numbers, length units
    /// (required for `"velocity"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Waypoints: the path, lists of M numbers, length units (required for
    /// `"waypoints"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// Waypoints: distance flown per time index, length units (default: 0.1).
    #[serde(default = "d_speed")]
    pub speed: f64,
}

impl Default for LeaderOptions {
    fn default() -> Self {
        Self {
            motion: LeaderMotion::Stationary,
            velocity: None,
            waypoints: None,
            speed: d_speed(),
        }
    }
}

/// The formation's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FormationShape {
    /// Every follower at the same bearing behind its leader.
    Line,
    /// Two lines joined at member 1, one per follower of member 1.
    V,
}

/// A formation: each follower at distance d and a fixed bearing from its
/// leader (see `swarm::formation`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormationOptions {
    /// `"line"` or `"v"` (required).
    pub shape: FormationShape,
    /// Direction of travel the formation trails, M numbers (default: the
    /// leader's first direction of motion; required for a stationary leader).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<Vec<f64>>,
    /// A second direction, with `heading` fixing the formation's plane, M
    /// numbers (default: heading turned +90 degrees in 2-D, the axis least
    /// aligned with it in 3-D and up; none in 1-D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane: Option<Vec<f64>>,
    /// V: angle of each arm off straight behind, degrees, in (0, 90) (default: 30).
    #[serde(default = "d_half_angle")]
    pub half_angle_deg: f64,
    /// Line: bearing of each follower off straight behind, degrees, in
    /// (-90, 90) (default: 0).
    #[serde(default)]
    pub bearing_deg: f64,
}

/// What the log records.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordOptions {
    /// Time indices between logged scenes and metrics; the last step is
    /// always logged (default: 1).
    #[serde(default = "d_every")]
    pub every: u64,
}

fn d_every() -> u64 {
    1
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self { every: 1 }
    }
}

/// Which attraction-repulsion function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepKind {
    /// g_a (eqs. 9-11): asymptotic convergence (Lemma 1).
    #[serde(rename = "g_a")]
    Ga,
    /// g_f (eqs. 12-14): finite-time convergence (Lemma 2, Theorem 1).
    #[serde(rename = "g_f")]
    Gf,
}

impl StepKind {
    /// `"g_a"` or `"g_f"`.
    pub fn name(self) -> &'static str {
        match self {
            StepKind::Ga => "g_a",
            StepKind::Gf => "g_f",
        }
    }
}

/// Which timing model for T^i and tau.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AsynchronyMode {
    /// Every member updates at every t with current information.
    Synchronous,
    /// Assumption 2 with bound `bound`.
    Partial,
    /// Assumption 1, delays growing like `delay_scale` sqrt(t).
    Total,
}

/// One variant: a step function and a timing model.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantOptions {
    /// `"g_a"` or `"g_f"` (default: `"g_f"`).
    #[serde(default = "d_step")]
    pub step: StepKind,
    /// beta > 1 of eqs. 9-14 (default: 2).
    #[serde(default = "d_beta")]
    pub beta: f64,
    /// eta > 0 of eqs. 12-14, length units; read by g_f only (default: 0.5).
    #[serde(default = "d_eta")]
    pub eta: f64,
    /// The step's fraction c of the error, in (1/beta, 1)
    /// (default: (1 + 1/beta) / 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain: Option<f64>,
    /// `"synchronous"`, `"partial"` or `"total"` (default: `"partial"`).
    #[serde(default = "d_asynchrony")]
    pub asynchrony: AsynchronyMode,
    /// B of Assumption 2, time indices, 1 to 1000000; read by `"partial"` only
    /// (default: 5).
    #[serde(default = "d_bound")]
    pub bound: u64,
    /// a in the largest delay floor(a sqrt(t + 1)) of `"total"`, > 0
    /// (default: 1).
    #[serde(default = "d_one")]
    pub delay_scale: f64,
}

fn d_step() -> StepKind {
    StepKind::Gf
}
fn d_asynchrony() -> AsynchronyMode {
    AsynchronyMode::Partial
}

fn check_vector(c: &mut Checker, path: &str, v: &[f64], m: usize) -> bool {
    if v.len() != m {
        c.fail(
            path,
            format!("needs {m} numbers, one per dimension (got {})", v.len()),
        );
        return false;
    }
    if !v.iter().all(|x| x.is_finite()) {
        c.fail(path, format!("must be finite numbers (got {v:?})"));
        return false;
    }
    if v.iter().any(|x| x.abs() > MAX_LENGTH) {
        c.fail(
            path,
            format!("coordinates must be within +-{MAX_LENGTH:e} (got {v:?})"),
        );
        return false;
    }
    true
}

/// `value` must be finite, > 0 and at most [`MAX_LENGTH`]; returns whether it is.
fn length(c: &mut Checker, path: &str, value: f64) -> bool {
    if !positive(c, path, value) {
        return false;
    }
    if value > MAX_LENGTH {
        c.fail(path, format!("must be <= {MAX_LENGTH:e} (got {value})"));
        return false;
    }
    true
}

/// `value` must be finite and > 0; returns whether it is.
fn positive(c: &mut Checker, path: &str, value: f64) -> bool {
    if !c.finite(path, value) {
        return false;
    }
    if value <= 0.0 {
        c.fail(path, format!("must be > 0 (got {value})"));
        return false;
    }
    true
}

/// A key that only means something in another mode must not be given.
fn only_for(c: &mut Checker, path: &str, given: bool, applies: bool, when: &str) -> bool {
    if given && !applies {
        c.fail(path, format!("only applies to {when}"));
        return false;
    }
    true
}

impl SwarmOptions {
    /// Member 1's initial position, from checked options.
    pub fn leader_start(&self) -> Vec<f64> {
        let m = self.swarm.dimensions as usize;
        let given = match self.initial.generator {
            Generator::Given => self.initial.positions.as_ref().and_then(|p| p.first()),
            Generator::Walk => self.initial.origin.as_ref(),
        };
        given.cloned().unwrap_or_else(|| vec![0.0; m])
    }

    /// The formation's heading: the one given, or the leader's first
    /// direction of motion (`None` without a formation or a direction).
    pub fn formation_heading(&self) -> Option<Vec<f64>> {
        let f = self.formation.as_ref()?;
        f.heading
            .clone()
            .or_else(|| LeaderPath::new(&self.leader).first_direction(&self.leader_start()))
    }

    /// The topology.
    pub fn build_topology(&self) -> Result<Topology, TopologyError> {
        Topology::new(
            self.topology.shape,
            self.swarm.members as usize,
            self.topology.parents.as_deref(),
        )
    }

    /// The formation over `topo` (`None` without one).
    pub fn build_formation(&self, topo: &Topology) -> Option<Result<Formation, FormationError>> {
        let f = self.formation.as_ref()?;
        let heading = self.formation_heading().unwrap_or_default();
        let spec = FormationSpec {
            shape: f.shape,
            heading: &heading,
            plane: f.plane.as_deref(),
            half_angle_deg: f.half_angle_deg,
            bearing_deg: f.bearing_deg,
        };
        let s = &self.swarm;
        Some(Formation::new(
            &spec,
            topo,
            s.dimensions as usize,
            s.comfortable_distance,
            s.radius,
        ))
    }

    /// Checks every value; each problem names its key path.
    pub fn check(&self, c: &mut Checker) {
        if self.steps == 0 {
            c.fail("steps", "must be >= 1 (got 0)");
        } else if self.steps > super::search::MAX_STEPS {
            c.fail(
                "steps",
                format!(
                    "must be <= {} (got {})",
                    super::search::MAX_STEPS,
                    self.steps
                ),
            );
        }
        let s = &self.swarm;
        let (n, m) = (s.members as usize, s.dimensions as usize);
        let n_ok = (2..=MAX_MEMBERS).contains(&s.members);
        let m_ok = (1..=MAX_DIMENSIONS).contains(&s.dimensions);
        let body_ok = self.check_body(c);
        let topo = if n_ok {
            self.build_topology()
                .map_err(|e| {
                    let path = match e.index() {
                        Some(i) => format!("topology.parents[{i}]"),
                        None => "topology.parents".to_owned(),
                    };
                    c.fail(path, e.to_string());
                })
                .ok()
        } else {
            None
        };
        let leader_ok = m_ok && self.check_leader(c, m);
        let initial_ok = n_ok && m_ok && self.check_initial(c, n, m);
        if let (Some(topo), true, true, true) = (&topo, body_ok, leader_ok, initial_ok) {
            self.check_layout(c, topo, m);
        }
        if self.record.every == 0 {
            c.fail("record.every", "must be >= 1 (got 0)");
        }
        c.variant_names(self.variants.keys());
        for (name, v) in &self.variants {
            check_variant(c, &format!("variants.{name}"), v);
        }
    }

    /// The `[swarm]` table; whether the layout can be checked against it.
    fn check_body(&self, c: &mut Checker) -> bool {
        let s = &self.swarm;
        let mut ok = true;
        if !(2..=MAX_MEMBERS).contains(&s.members) {
            c.fail(
                "swarm.members",
                format!("N must be in 2..={MAX_MEMBERS} (got {})", s.members),
            );
            ok = false;
        }
        if !(1..=MAX_DIMENSIONS).contains(&s.dimensions) {
            c.fail(
                "swarm.dimensions",
                format!("M must be in 1..={MAX_DIMENSIONS} (got {})", s.dimensions),
            );
            ok = false;
        }
        let (w, eps, d) = (s.radius, s.sensor_range, s.comfortable_distance);
        let w_ok = length(c, "swarm.radius", w);
        let eps_ok = c.finite("swarm.sensor_range", eps);
        if eps_ok && w_ok && eps <= w {
            c.fail(
                "swarm.sensor_range",
                format!("epsilon must be > the radius w = {w} (got {eps})"),
            );
            ok = false;
        }
        let d_ok = length(c, "swarm.comfortable_distance", d);
        if d_ok && eps_ok && d <= eps {
            c.fail(
                "swarm.comfortable_distance",
                format!("d must be > the sensor range epsilon = {eps} (got {d})"),
            );
            ok = false;
        } else if d_ok && w_ok && d <= 2.0 * w {
            c.fail(
                "swarm.comfortable_distance",
                format!(
                    "d must be > 2w = {}, or members at the comfortable distance overlap (got {d})",
                    2.0 * w
                ),
            );
            ok = false;
        }
        ok &= w_ok && eps_ok && d_ok;
        ok &= length(c, "swarm.tolerance", s.tolerance);
        if positive(c, "swarm.dt", s.dt) && s.dt > 1e6 {
            c.fail("swarm.dt", format!("must be <= 1e6 seconds (got {})", s.dt));
        }
        ok
    }

    /// The `[leader]` table; whether it is usable.
    fn check_leader(&self, c: &mut Checker, m: usize) -> bool {
        let l = &self.leader;
        let mut ok = only_for(
            c,
            "leader.velocity",
            l.velocity.is_some(),
            l.motion == LeaderMotion::Velocity,
            "motion = \"velocity\"",
        );
        ok &= only_for(
            c,
            "leader.waypoints",
            l.waypoints.is_some(),
            l.motion == LeaderMotion::Waypoints,
            "motion = \"waypoints\"",
        );
        ok &= length(c, "leader.speed", l.speed);
        match l.motion {
            LeaderMotion::Stationary => {}
            LeaderMotion::Velocity => match &l.velocity {
                None => {
                    c.fail("leader.velocity", "motion = \"velocity\" needs `velocity`");
                    ok = false;
                }
                Some(v) => {
                    if !check_vector(c, "leader.velocity", v, m) {
                        ok = false;
                    } else if v.iter().all(|x| *x == 0.0) {
                        c.fail(
                            "leader.velocity",
                            "must not be zero (use motion = \"stationary\")",
                        );
                        ok = false;
                    }
                }
            },
            LeaderMotion::Waypoints => match &l.waypoints {
                None => {
                    c.fail(
                        "leader.waypoints",
                        "motion = \"waypoints\" needs `waypoints`",
                    );
                    ok = false;
                }
                Some(w) if w.is_empty() || w.len() > 100_000 => {
                    c.fail(
                        "leader.waypoints",
                        format!("needs 1 to 100000 waypoints (got {})", w.len()),
                    );
                    ok = false;
                }
                Some(w) => {
                    for (i, p) in w.iter().enumerate() {
                        ok &= check_vector(c, &format!("leader.waypoints[{i}]"), p, m);
                    }
                }
            },
        }
        ok
    }

    /// The `[initial]` table; whether it is usable.
    fn check_initial(&self, c: &mut Checker, n: usize, m: usize) -> bool {
        let i = &self.initial;
        let walk = i.generator == Generator::Walk;
        let mut ok = only_for(
            c,
            "initial.positions",
            i.positions.is_some(),
            !walk,
            "generator = \"given\"",
        );
        ok &= only_for(
            c,
            "initial.origin",
            i.origin.is_some(),
            walk,
            "generator = \"walk\"",
        );
        let [lo, hi] = i.spacing;
        if !(lo.is_finite() && hi.is_finite()) {
            c.fail(
                "initial.spacing",
                format!("must be finite numbers (got {:?})", i.spacing),
            );
            ok = false;
        } else if lo <= 1.0 {
            c.fail(
                "initial.spacing[0]",
                format!("steps must be longer than d: min must be > 1 (got {lo})"),
            );
            ok = false;
        } else if hi < lo || hi > 1e6 {
            c.fail(
                "initial.spacing[1]",
                format!("max must be in [min = {lo}, 1e6] (got {hi})"),
            );
            ok = false;
        }
        let spread = i.spread_deg;
        if !c.finite("initial.spread_deg", spread) {
            ok = false;
        } else if !(0.0..=60.0).contains(&spread) {
            c.fail(
                "initial.spread_deg",
                format!("must be in [0, 60] degrees (got {spread})"),
            );
            ok = false;
        }
        if let Some(o) = &i.origin {
            ok &= check_vector(c, "initial.origin", o, m);
        }
        if walk {
            return ok;
        }
        let Some(p) = &i.positions else {
            c.fail(
                "initial.positions",
                "generator = \"given\" needs `positions`, one per member",
            );
            return false;
        };
        if p.len() != n {
            c.fail(
                "initial.positions",
                format!(
                    "needs one position per member: {n} members, {} positions",
                    p.len()
                ),
            );
            return false;
        }
        for (k, q) in p.iter().enumerate() {
            ok &= check_vector(c, &format!("initial.positions[{k}]"), q, m);
        }
        if !ok {
            return false;
        }
        let d = self.swarm.comfortable_distance;
        for b in 1..n {
            for a in 0..b {
                let s = dist(&p[a], &p[b]);
                if s <= d {
                    c.fail(
                        format!("initial.positions[{b}]"),
                        format!(
                            "member {} starts {s} from member {}, not more than d = {d} \
                             (section 5 starts every pair more than d apart)",
                            b + 1,
                            a + 1
                        ),
                    );
                    return false;
                }
            }
        }
        true
    }

    /// The key that fixes the topology's shape: `parents` for a tree.
    fn topology_key(&self) -> &'static str {
        match self.topology.shape {
            TopologyShape::Tree => "topology.parents",
            _ => "topology.shape",
        }
    }

    /// That the formation, or the walk, can place this topology.
    fn check_layout(&self, c: &mut Checker, topo: &Topology, m: usize) {
        let s = &self.swarm;
        match self.build_formation(topo) {
            Some(Err(e)) => {
                if self.formation_heading().is_none() {
                    c.fail(
                        "formation.heading",
                        "needed when the leader does not move: there is no direction of travel to trail",
                    );
                } else if e.key().is_empty() {
                    c.fail("formation", e.to_string());
                } else {
                    c.fail(format!("formation.{}", e.key()), e.to_string());
                }
            }
            Some(Ok(_)) => {}
            None if LeaderPath::new(&self.leader).is_mobile() && topo.max_children() > 1 => {
                c.fail(
                    self.topology_key(),
                    "with a moving leader and no formation every member's followers are dragged \
                     into line behind it, where they meet: use a line topology or a [formation]",
                );
            }
            None if self.initial.generator == Generator::Walk => {
                let mobile = LeaderPath::new(&self.leader).is_mobile();
                let spread = self.initial.spread_deg.to_radians();
                let d = s.comfortable_distance;
                if let Err(e) = initial::check(topo, m, d, s.radius, spread, mobile) {
                    c.fail(self.topology_key(), e.to_string());
                }
            }
            None => {}
        }
    }
}

fn check_variant(c: &mut Checker, base: &str, v: &VariantOptions) {
    if let Err(e) = StepFunction::new(v.step, v.beta, v.eta, v.gain) {
        let key = match e {
            StepFnError::Beta(_) => "beta",
            StepFnError::Eta(_) => "eta",
            StepFnError::Gain { .. } => "gain",
            StepFnError::Inequality { .. } if v.gain.is_some() => "gain",
            StepFnError::Inequality { .. } => "beta",
        };
        c.fail(format!("{base}.{key}"), e.to_string());
    }
    if !(1..=MAX_BOUND).contains(&v.bound) {
        c.fail(
            format!("{base}.bound"),
            format!("B must be in 1..={MAX_BOUND} (got {})", v.bound),
        );
    }
    if v.eta.is_finite() && v.eta > MAX_LENGTH {
        c.fail(
            format!("{base}.eta"),
            format!("must be <= {MAX_LENGTH:e} (got {})", v.eta),
        );
    }
    let a = v.delay_scale;
    if positive(c, &format!("{base}.delay_scale"), a) && a > 1e6 {
        c.fail(
            format!("{base}.delay_scale"),
            format!("must be <= 1e6 (got {a})"),
        );
    }
}

#[cfg(test)]
mod tests {
    use crate::Scenario;

    #[test]
    fn resolved_toml_loads_back_to_the_same_scenario() {
        let text = r#"
kind = "swarm"
steps = 20
[swarm]
members = 5
dimensions = 3
[topology]
shape = "tree"
parents = [1, 1, 2, 3]
[leader]
motion = "waypoints"
waypoints = [[5.0, 0.0, 0.0]]
[formation]
shape = "v"
plane = [0.0, 0.0, 1.0]
[variants.a]
gain = 0.9
[variants.b]
step = "g_a"
asynchrony = "total"
"#;
        let a = Scenario::load(text, &[]).unwrap();
        let resolved = a.resolved_toml();
        let b = Scenario::load(&resolved, &[]).unwrap();
        assert_eq!(resolved, b.resolved_toml());
        assert!(resolved.contains("spread_deg = 20.0"), "{resolved}");
        assert!(resolved.contains("delay_scale = 1.0"), "{resolved}");
    }

    #[test]
    fn too_many_steps_are_refused_at_load_naming_the_key_and_line() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/swarm_async.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let at = text.lines().position(|l| l.starts_with("steps =")).unwrap();
        let text = text
            .lines()
            .map(|l| {
                if l.starts_with("steps =") {
                    "steps = 100000001"
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let e = Scenario::load(&text, &[]).unwrap_err();
        assert_eq!(e.problems[0].path, "steps");
        assert_eq!(e.problems[0].line, Some(at + 1));
    }

    #[test]
    fn the_shipped_swarm_scenarios_load() {
        for f in ["swarm_async.toml", "swarm_formation.toml"] {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/").to_owned() + f;
            let text = std::fs::read_to_string(&path).unwrap();
            let s = Scenario::load(&text, &[]).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(s.kind(), "swarm");
        }
    }
}
