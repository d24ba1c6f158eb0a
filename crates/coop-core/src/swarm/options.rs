//! What a swarm scenario's TOML says (section 5), with defaults; its
//! validation is `scenario::swarm`.
//!
//! Lengths are in one unit of the scenario's choosing (the comfortable
//! distance d is 1 by default); time is counted in time indices t.

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use super::formation::{Formation, FormationError, FormationShape, FormationSpec};
use super::initial::Generator;
use super::leader::{LeaderOptions, LeaderPath};
use super::schedule::AsynchronyMode;
use super::stepfn::StepKind;
use super::topology::{Topology, TopologyError, TopologyShape};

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
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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

/// The fixed communication topology: whom each member follows.
#[derive(Clone, Debug, Default, Serialize, Deserialize, schemars::JsonSchema)]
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

/// Initial positions x^i(0).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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

/// A formation: each follower at distance d and a fixed bearing from its
/// leader (see `swarm::formation`).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "SwarmRecordOptions")]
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

/// One variant: a step function and a timing model.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "SwarmVariantOptions")]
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
}
