//! One search variant, step by step.
//!
//! Each step k: (1) messages due at k are delivered: receivers apply the
//! sender's sensed cells to their own maps and store its plan point;
//! (2) every vehicle's policy decides its move from the vehicle's own state
//! only (so deciding in parallel cannot change results), the vehicle moves
//! p(k) -> p(k+1) and senses the sweep rectangle into its own knowledge;
//! (3) in vehicle-id order the sensed cells update the team's combined map
//! and the metrics; (4) maps decay; (5) every T_c steps each vehicle
//! broadcasts.
//!
//! A variant may instead be *driven*: its moves come from outside
//! ([`SearchSim::observe`], then [`SearchSim::step_with`]), a Python
//! policy for instance. A driven variant plans `planner.lookahead` steps
//! ahead, as the planner does, whatever its strategy, and each vehicle
//! given no action (-1) decides by the variant's own strategy.

use std::collections::VecDeque;

use indexmap::IndexMap;
use serde_json::{json, Value};

use crate::geom::Vec2;
use crate::map::{prior, AnyMap, GridGeometry, LearningMap, MapKind, Spans};
use crate::rng::Stream;

use super::comms::Comms;
use super::gossip::Gossip;
use super::knowledge::{KnownMap, Slot, TeamKnowledge};
use super::observe::{ActionError, Observation};
use super::options::{SearchOptions, Strategy};
use super::path_index::PathIndex;
use super::planner::initial_plan;
use super::policy::{Context, Move, Policy};
use super::rivaling::{KnownPath, RivalingForce};
use super::sensor::sweep_spans;
use super::strategies;
use super::targets::{Setting, SubGoals, TargetWorld};
use super::terms::{Evaluation, Objective, TermInput};
use super::vehicle::{Candidate, Kinematics, Pose};
use super::visitors::{FirstVisitors, Visit};

/// Vehicle counts from which decisions run in parallel.
pub(crate) const PARALLEL_FROM: usize = 32;

/// One vehicle's state.
#[derive(Debug)]
pub struct Vehicle {
    /// Vehicle id (0-based).
    pub id: usize,
    /// p(k), h(k).
    pub pose: Pose,
    /// p(k+1), ..., p(k+q) for a look-ahead policy; empty otherwise.
    pub plan: VecDeque<Pose>,
    /// For each planned move, its sweep rectangle if the policy computed
    /// it (the a priori first q moves have none).
    plan_sweeps: VecDeque<Option<Spans>>,
    /// Spare region buffers, so planning and sensing do not allocate.
    spare: Vec<Spans>,
    /// F_i at the last decision (zero for policies that do not read it).
    pub force: Vec2,
    /// The last move, p(k-1) -> p(k).
    pub last_move: (Vec2, Vec2),
    /// The heading change of the last move, radians.
    pub last_turn: f64,
    sensed: Vec<u32>,
    footprint: Spans,
    rng: Stream,
    policy: Box<dyn Policy>,
    /// Whether its decisions read the rivaling force (driven, or the
    /// policy asks for it).
    reads_force: bool,
    cands: Vec<Candidate>,
    near: Vec<u32>,
    others: Vec<KnownPath>,
    /// The last decision, held between decisions (T_d > T_m).
    held: Option<Held>,
    /// Its strategy is `external`: it moves only as told.
    external: bool,
    /// `cands`, `others` and `observed_force` are this step's, as
    /// [`SearchSim::observe_into`] left them (and `eval` holds their
    /// terms): a driven step then reuses them rather than recompute them.
    observed: bool,
    observed_force: Vec2,
    /// The terms of the last observation, with its S1 rectangles.
    eval: Evaluation,
}

/// A decision a vehicle holds until its next one.
#[derive(Clone, Copy, Debug)]
enum Held {
    /// The same candidate (the same turn offset).
    Candidate(usize),
    /// The same turn, for a policy that gives poses.
    Turn(f64),
}

impl Vehicle {
    /// The plan point others learn: p(k+q) and its heading (p(k) without a plan).
    pub fn plan_point(&self) -> KnownPath {
        let p = self.plan.back().copied().unwrap_or(self.pose);
        KnownPath {
            point: p.pos,
            heading: p.heading,
        }
    }

    /// The pose its policy chooses from: the last planned one, or p(k).
    fn origin(&self) -> Pose {
        self.plan.back().copied().unwrap_or(self.pose)
    }
}

/// Shared, read-only parameters of a variant.
#[derive(Clone, Debug)]
struct Params {
    /// One per vehicle where `vehicles.speeds` or `vehicles.swaths`
    /// specialise them, else one for all; see [`Params::spec`].
    specs: Vec<Spec>,
    /// T_d / T_m: steps between decisions.
    decision_period: u64,
    rivaling: RivalingForce,
    /// Each vehicle's steps between messages.
    periods: Vec<u64>,
    /// Moves come from outside.
    driven: bool,
    /// The variant only runs driven.
    external: bool,
}

/// What a specialised vehicle has of its own.
#[derive(Clone, Debug)]
struct Spec {
    kin: Kinematics,
    swath: f64,
    /// The variant's terms and weights, built with the vehicle's swath (the
    /// names and weights are the same for every vehicle).
    objective: Objective,
}

impl Params {
    /// Vehicle `i`'s kinematics, swath and terms.
    #[inline]
    fn spec(&self, i: usize) -> &Spec {
        &self.specs[if self.specs.len() == 1 { 0 } else { i }]
    }
}

/// How many metrics [`SearchSim::metrics`] reports.
const METRICS: usize = 10;

/// One metric's value, typed as `coop run --json` writes it.
#[derive(Clone, Copy, Debug)]
enum Metric {
    /// A number.
    Value(f64),
    /// A number, or null where it does not apply.
    Maybe(Option<f64>),
    /// A count.
    Count(u64),
    /// A count (a step), or null.
    MaybeCount(Option<u64>),
}

impl Metric {
    fn json(self) -> Value {
        match self {
            Metric::Value(x) => json!(x),
            Metric::Maybe(x) => json!(x),
            Metric::Count(x) => json!(x),
            Metric::MaybeCount(x) => json!(x),
        }
    }

    /// As a float: NaN for null.
    fn value(self) -> f64 {
        match self {
            Metric::Value(x) => x,
            Metric::Maybe(x) => x.unwrap_or(f64::NAN),
            Metric::Count(x) => x as f64,
            Metric::MaybeCount(x) => x.map_or(f64::NAN, |x| x as f64),
        }
    }
}

/// The part of a variant's set-up that no seed changes: the target field
/// and the prior map (the polygons drawn, and with `planning` its planning
/// sums too).
#[derive(Clone, Debug)]
pub struct Prior<M> {
    target_p: Vec<f64>,
    map: M,
    planning: Option<M>,
}

impl<M: LearningMap> Prior<M> {
    /// The prior of `o`'s map, stopping soon after `cancel` is set.
    pub fn new(
        o: &SearchOptions,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Self, prior::Cancelled> {
        let geometry = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
        let target_p = prior::target_field(&geometry, &o.map, cancel)?;
        let theta0 = prior::initial_certainty(&geometry, &o.map, &target_p, cancel)?;
        let map = M::from_prior(geometry, theta0, &o.map);
        // Read only with a target prior: otherwise all zeros, and not kept
        // (a sim's sums over it are then 0 either way).
        let target_p = if o.map.targets.is_some() {
            target_p
        } else {
            Vec::new()
        };
        Ok(Self {
            target_p,
            map,
            planning: None,
        })
    }

    /// The same, keeping the planning map built too (for sims that read
    /// region sums: cloned, it saves their set-up the prefix sums).
    pub fn with_planning(mut self) -> Self {
        self.planning = Some(self.map.clone().for_planning());
        self
    }
}

impl Prior<AnyMap> {
    /// Whether the map is held as states ([`Prior::for_batch`]).
    pub fn is_compact(&self) -> bool {
        matches!(self.map, AnyMap::States(_))
    }

    /// The prior for many copies of one scenario whose vehicles read region
    /// sums (the learning environment's): held as [`AnyMap::compact`]
    /// makes it where it can be, each copy then a fraction of the memory
    /// with the same bits (and the map its own planning map); else with
    /// the planning map built ([`Prior::with_planning`]).
    pub fn for_batch(self) -> Self {
        match self.map.compact() {
            map @ AnyMap::States(_) => Self {
                target_p: self.target_p,
                map,
                planning: None,
            },
            map => Self { map, ..self }.with_planning(),
        }
    }
}

/// A search variant in progress, generic over the map kind (by default the
/// one `map.kind` names).
#[derive(Debug)]
pub struct SearchSim<M = AnyMap> {
    params: Params,
    geometry: GridGeometry,
    /// The vehicles, by id.
    pub vehicles: Vec<Vehicle>,
    team: M,
    knowledge: TeamKnowledge<M>,
    decay: f64,
    uncertainty_sum: f64,
    target_p: Vec<f64>,
    target_total: f64,
    has_targets: bool,
    /// Discrete targets and the vehicles' target maps (`[targets]`).
    objects: Option<TargetWorld>,
    /// Per vehicle: whether it still flies (not lost).
    flying: Vec<bool>,
    /// Per vehicle: the step at whose end it is lost (`losses.at`).
    loss_at: Vec<Option<u64>>,
    /// `losses.hazard`, and one stream per vehicle for it.
    hazard: f64,
    hazard_streams: Vec<Stream>,
    first_visitor: FirstVisitors,
    step: u64,
    /// Whether this step's messages are delivered.
    begun: bool,
    visits: u64,
    overlap_visits: u64,
    gain: f64,
}

impl SearchSim<AnyMap> {
    /// The variant `variant` of `o` under master seed `seed`, on the map kind it names.
    pub fn new(o: &SearchOptions, variant: &str, seed: u64) -> Self {
        Self::build(o, variant, seed, Knowledge::Auto, false)
    }

    /// As [`SearchSim::new`], choosing how vehicles store what they know.
    pub fn with_knowledge(
        o: &SearchOptions,
        variant: &str,
        seed: u64,
        knowledge: Knowledge,
    ) -> Self {
        Self::build(o, variant, seed, knowledge, false)
    }

    /// As [`SearchSim::new`], with moves to come from outside
    /// ([`SearchSim::step_with`]).
    pub fn driven(o: &SearchOptions, variant: &str, seed: u64) -> Self {
        Self::build(o, variant, seed, Knowledge::Auto, true)
    }
}

impl<M: LearningMap> SearchSim<M> {
    /// The variant `variant` of `o` under master seed `seed`, on maps of
    /// kind `M`; `driven` for moves from outside.
    pub fn build(
        o: &SearchOptions,
        variant: &str,
        seed: u64,
        knowledge: Knowledge,
        driven: bool,
    ) -> Self {
        Self::build_with(o, variant, seed, knowledge, driven, None).expect("no cancel flag")
    }

    /// As [`SearchSim::build`], stopping with [`prior::Cancelled`] soon
    /// after `cancel` is set: the set-up of a large map (its prior, polygons
    /// and sums) takes seconds, and Ctrl-C must not wait for it.
    pub fn build_with(
        o: &SearchOptions,
        variant: &str,
        seed: u64,
        knowledge: Knowledge,
        driven: bool,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Self, prior::Cancelled> {
        let prior = Prior::new(o, cancel)?;
        Self::build_from(o, variant, seed, knowledge, driven, cancel, prior)
    }

    /// As [`SearchSim::build_with`], from `prior` (built for `o`): many
    /// episodes of one scenario (the learning environment's) set up their
    /// map once.
    pub(crate) fn build_from(
        o: &SearchOptions,
        variant: &str,
        seed: u64,
        knowledge: Knowledge,
        driven: bool,
        cancel: Option<&std::sync::atomic::AtomicBool>,
        prior: Prior<M>,
    ) -> Result<Self, prior::Cancelled> {
        let stop = || match cancel {
            Some(c) if c.load(std::sync::atomic::Ordering::Relaxed) => Err(prior::Cancelled),
            _ => Ok(()),
        };
        let v = &o.vehicles;
        let n = v.count as usize;
        let turn_limit = v.turn_limit_deg.to_radians();
        let kin_at = |speed: f64| {
            Kinematics::new(
                speed,
                v.dt,
                turn_limit,
                v.headings as usize,
                o.region.width,
                o.region.height,
            )
        };
        // Specialised agents: vehicle i sees the scenario with its own speed
        // and swath (its kinematics, its terms, its coverage lanes).
        let own: Vec<SearchOptions> = if v.differ() {
            (0..n)
                .map(|i| {
                    let mut oi = o.clone();
                    oi.vehicles.speed = v.speed_of(i);
                    oi.vehicles.swath = v.swath_of(i);
                    oi
                })
                .collect()
        } else {
            Vec::new()
        };
        let geometry = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
        let Prior {
            target_p,
            map: prior_map,
            planning: planned,
        } = prior;
        let var = &o.variants[variant];
        let weights = var.weights.as_ref().unwrap_or(&o.planner.weights);
        let spec_of = |oi: &SearchOptions| Spec {
            kin: kin_at(oi.vehicles.speed),
            swath: oi.vehicles.swath,
            objective: Objective::new(oi, weights),
        };
        let specs: Vec<Spec> = if own.is_empty() {
            vec![spec_of(o)]
        } else {
            own.iter().map(spec_of).collect()
        };
        stop()?;
        let team = prior_map.clone();
        let representation = Representation::choose(o, knowledge, prior_map.visits_commute());
        let use_shared = representation == Representation::Shared;
        let use_ledger = representation == Representation::Ledger;
        let c = &o.comms;
        let reads_map = driven || var.strategy.reads_map();
        let knowledge = if use_ledger {
            // The ledger reads the prior itself, without planning sums.
            let comms = Comms::from_options(c, Stream::derive(seed, "comms", 0));
            TeamKnowledge::ledger(
                n,
                prior_map,
                Gossip::new(n, comms, c),
                reads_map.then(|| map_reach(o, &specs)),
                o.rivaling.max_distance,
            )
        } else {
            let planning = match (reads_map, planned) {
                (true, Some(p)) => p,
                (true, None) => prior_map.for_planning(),
                (false, _) => prior_map,
            };
            stop()?;
            if use_shared {
                TeamKnowledge::shared(
                    n,
                    planning,
                    PathIndex::new(o.region.width, o.region.height, o.rivaling.max_distance),
                    c.delay,
                )
            } else {
                let comms = Comms::from_options(c, Stream::derive(seed, "comms", 0));
                let comms = Gossip::new(n, comms, c);
                if v.priors.is_empty() {
                    TeamKnowledge::dense(n, planning, comms)
                } else {
                    // Specialised agents: a vehicle with its own polygons
                    // starts from the common prior with them drawn over it.
                    let mut maps = Vec::with_capacity(n);
                    for i in 0..n {
                        let mut own = v
                            .priors
                            .iter()
                            .filter(|p| p.vehicle as usize == i)
                            .peekable();
                        if own.peek().is_none() {
                            maps.push(planning.clone());
                            continue;
                        }
                        let mut mo = o.map.clone();
                        mo.polygons
                            .extend(own.flat_map(|p| p.polygons.iter().cloned()));
                        let theta = prior::initial_certainty(&geometry, &mo, &target_p, cancel)?;
                        let m = M::from_prior(geometry.clone(), theta, &o.map);
                        maps.push(if reads_map { m.for_planning() } else { m });
                    }
                    TeamKnowledge::dense_each(maps, comms)
                }
            }
        };
        let starts = v.starts(seed);
        let vehicles = (0..n)
            .map(|i| {
                let s = starts[i];
                let mut jitter = Stream::derive(seed, "start", i as u64);
                let (dx, dy) = jitter.in_disc(v.start_jitter);
                let dh = if v.heading_jitter_deg > 0.0 {
                    jitter.range(-v.heading_jitter_deg, v.heading_jitter_deg)
                } else {
                    0.0
                };
                let pos = Vec2::new(
                    (s[0] + dx).clamp(0.0, o.region.width),
                    (s[1] + dy).clamp(0.0, o.region.height),
                );
                let pose = Pose {
                    pos,
                    heading: crate::geom::wrap_angle((s[2] + dh).to_radians()),
                };
                let spec = &specs[if own.is_empty() { 0 } else { i }];
                let (kin, oi) = (&spec.kin, own.get(i).unwrap_or(o));
                let policy = strategies::build(var.strategy, oi, &spec.objective, kin, i);
                let q = if driven {
                    o.planner.lookahead as usize
                } else {
                    policy.lookahead()
                };
                let reads_force = driven || policy.needs_force();
                Vehicle {
                    id: i,
                    reads_force,
                    pose,
                    plan: initial_plan(kin, pose, q).into(),
                    plan_sweeps: std::iter::repeat_with(|| None).take(q).collect(),
                    spare: Vec::new(),
                    force: Vec2::zeros(),
                    last_move: (pos, pos),
                    last_turn: 0.0,
                    sensed: Vec::new(),
                    footprint: Spans::default(),
                    rng: Stream::derive(seed, &format!("random/{variant}"), i as u64),
                    policy,
                    cands: Vec::new(),
                    near: Vec::new(),
                    others: Vec::new(),
                    held: None,
                    external: var.strategy == Strategy::External,
                    observed: false,
                    observed_force: Vec2::zeros(),
                    eval: Evaluation::default(),
                }
            })
            .collect();
        stop()?;
        // The map's own values: an RBF network's fit of the prior is smooth.
        let uncertainty_sum = team.uncertainty_total();
        let target_total: f64 = target_p.iter().sum();
        let objects = o.targets.as_ref().map(|t| {
            let prior: &[f64] = if o.map.targets.is_some() {
                &target_p
            } else {
                &[]
            };
            let names = specs[0].objective.names();
            // Only a policy that follows J can follow E1's goal.
            let follows_j =
                matches!(var.strategy, Strategy::Planner | Strategy::External) || driven;
            let goals = SubGoals {
                e1: follows_j && names.contains(&"E1"),
                ec1: follows_j && names.contains(&"EC1"),
            };
            let at = Setting {
                geometry: &geometry,
                swath: v.swath,
                comms: &o.comms,
            };
            TargetWorld::new(t, o.engage.as_ref(), goals, at, prior, seed, variant, n)
        });
        Ok(Self {
            params: Params {
                specs,
                decision_period: v.decision_period,
                rivaling: RivalingForce::from_options(&o.rivaling),
                periods: v.comms_period.clone().unwrap_or_else(|| vec![c.period; n]),
                driven,
                external: var.strategy == Strategy::External,
            },
            first_visitor: FirstVisitors::new(geometry.len(), n),
            geometry,
            vehicles,
            team,
            knowledge,
            decay: o.map.decay,
            uncertainty_sum,
            target_p,
            target_total,
            has_targets: o.map.targets.is_some(),
            objects,
            flying: vec![true; n],
            loss_at: (0..n)
                .map(|i| {
                    o.losses.as_ref().and_then(|l| {
                        l.at.iter()
                            .filter(|a| a.vehicle as usize == i)
                            .map(|a| a.step)
                            .min()
                    })
                })
                .collect(),
            hazard: o.losses.as_ref().map_or(0.0, |l| l.hazard),
            hazard_streams: (0..n)
                .map(|i| Stream::derive(seed, "losses", i as u64))
                .collect(),
            step: 0,
            begun: false,
            visits: 0,
            overlap_visits: 0,
            gain: 0.0,
        })
    }

    /// Leaves vehicle `i` of this variant of `o` (built from `o`, driven,
    /// at step 0) to `strategy` wherever it is given no action (-1): a
    /// built-in opponent or team-mate among vehicles driven from outside.
    /// It keeps the variant's weighted terms and, driven, plans
    /// `planner.lookahead` steps ahead as every driven vehicle does.
    ///
    /// # Panics
    /// If the variant is not driven or has stepped, or `i` is no vehicle.
    pub fn set_strategy(&mut self, o: &SearchOptions, i: usize, strategy: Strategy) {
        assert!(
            self.params.driven && self.step == 0,
            "set_strategy on a driven variant at step 0"
        );
        let v = &o.vehicles;
        let own;
        let oi = if v.differ() {
            let mut c = o.clone();
            c.vehicles.speed = v.speed_of(i);
            c.vehicles.swath = v.swath_of(i);
            own = c;
            &own
        } else {
            o
        };
        let spec = self.params.spec(i);
        let vehicle = &mut self.vehicles[i];
        vehicle.policy = strategies::build(strategy, oi, &spec.objective, &spec.kin, i);
        vehicle.external = strategy == Strategy::External;
    }

    /// Steps completed so far.
    pub fn step_index(&self) -> u64 {
        self.step
    }

    /// The map layout.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The team's combined map: every visit by any vehicle applied at once.
    pub fn team_map(&self) -> &M {
        &self.team
    }

    /// Sensor swath width (vehicle 0's where `vehicles.swaths` gives each its own).
    pub fn swath(&self) -> f64 {
        self.params.spec(0).swath
    }

    /// Vehicle `i`'s sensor swath width.
    pub fn swath_of(&self, i: usize) -> f64 {
        self.params.spec(i).swath
    }

    /// Whether moves come from outside ([`SearchSim::step_with`]).
    pub fn is_driven(&self) -> bool {
        self.params.driven
    }

    /// Whether the variant's strategy is `external`: it runs only driven.
    pub fn is_external(&self) -> bool {
        self.params.external
    }

    /// The variant's planner terms and weights.
    pub fn objective(&self) -> &Objective {
        &self.params.spec(0).objective
    }

    /// Percentage of uncertainty over the region, on the team's combined map (section 4.2).
    pub fn uncertainty_pct(&self) -> f64 {
        100.0 * self.uncertainty_sum / self.geometry.len() as f64
    }

    /// Percentage of target search gain collected (section 4.3); `None` without targets.
    pub fn target_gain_pct(&self) -> Option<f64> {
        (self.has_targets && self.target_total > 0.0).then(|| 100.0 * self.gain / self.target_total)
    }

    /// Percentage of cell visits on cells another vehicle had sensed first.
    pub fn overlap_pct(&self) -> f64 {
        if self.visits == 0 {
            0.0
        } else {
            100.0 * self.overlap_visits as f64 / self.visits as f64
        }
    }

    /// Delivers this step's messages, once.
    fn begin(&mut self) {
        if !self.begun {
            self.knowledge.deliver(self.step);
            let poses: Vec<(Vec2, f64)> = self
                .vehicles
                .iter()
                .map(|v| {
                    let o = v.origin();
                    (o.pos, o.heading)
                })
                .collect();
            self.knowledge
                .prepare(&poses, self.vehicles.len() >= PARALLEL_FROM);
            if let Some(t) = &mut self.objects {
                t.deliver(self.step);
            }
            self.begun = true;
        }
    }

    /// Advances one step, every vehicle deciding by the variant's strategy.
    pub fn step(&mut self) {
        self.advance(None);
    }

    /// Advances one step with `actions`: one candidate index per vehicle, in
    /// id order (the vehicles of [`SearchSim::observe`]), or -1 to leave that
    /// vehicle to the variant's strategy. Nothing changes on an error.
    pub fn step_with(&mut self, actions: &[i64]) -> Result<(), ActionError> {
        self.check_actions(actions)?;
        self.advance(Some(actions));
        Ok(())
    }

    /// As [`SearchSim::step_with`] with actions already checked (the
    /// learning environment checks them against its observation).
    pub(crate) fn step_checked(&mut self, actions: &[i64]) {
        self.advance(Some(actions));
    }

    /// Checks `actions` against the candidates each vehicle chooses among.
    pub fn check_actions(&self, actions: &[i64]) -> Result<(), ActionError> {
        let step = self.step;
        let n = self.vehicles.len();
        if actions.len() != n {
            return Err(ActionError {
                step,
                vehicle: None,
                message: format!(
                    "{} actions for {n} deciding vehicles (one candidate index, or -1, per vehicle)",
                    actions.len()
                ),
            });
        }
        let m = self.params.spec(0).kin.m();
        let mut cands = Vec::new();
        for (v, &a) in self.vehicles.iter().zip(actions) {
            let fail = |message: String| ActionError {
                step,
                vehicle: Some(v.id),
                message,
            };
            if !self.moves(v.id) {
                // Lost or engaged: it does not move, whatever it is given.
                continue;
            }
            if a < -1 || a >= m as i64 {
                return Err(fail(format!(
                    "action {a} is not a candidate index in 0..{m} (or -1)"
                )));
            }
            let cands = if v.observed {
                &v.cands
            } else {
                self.params
                    .spec(v.id)
                    .kin
                    .candidates(v.origin(), &mut cands);
                &cands
            };
            let any = cands.iter().any(|c| c.feasible);
            if a >= 0 && !cands[a as usize].feasible {
                return Err(fail(format!(
                    "candidate {a} is not feasible (the boundary rule); feasible: {:?}",
                    cands
                        .iter()
                        .filter(|c| c.feasible)
                        .map(|c| c.index)
                        .collect::<Vec<_>>()
                )));
            }
            if a == -1 && v.external && any {
                return Err(fail(
                    "-1 leaves the move to the variant's strategy, but it is `external`: \
                     give a feasible candidate index (-1 only where none is feasible)"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    /// What the vehicles deciding at this step see: for each, the pose it
    /// chooses from, its candidates and which are feasible, the variant's
    /// planner terms raw and normalised, the weights and the rivaling force.
    pub fn observe(&mut self) -> Observation {
        let mut o = Observation::default();
        self.observe_into(&mut o);
        o
    }

    /// As [`SearchSim::observe`], into `o` (its buffers are reused).
    pub fn observe_into(&mut self, o: &mut Observation) {
        self.begin();
        let n = self.vehicles.len();
        let names = self.params.spec(0).objective.names();
        let t = names.len();
        let m = self.params.spec(0).kin.m();
        o.step = self.step;
        o.m = m;
        o.term_names = names;
        o.vehicles.clear();
        o.vehicles.extend(0..n);
        o.pose.clear();
        o.candidates.clear();
        o.turn.clear();
        o.feasible.clear();
        o.raw_terms.clear();
        o.raw_terms.resize(n * m * t, f64::NAN);
        o.terms.clear();
        o.terms.resize(n * m * t, f64::NAN);
        o.weights.clear();
        o.force.clear();
        let p = &self.params;
        let mut feasible = Vec::new();
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            let origin = v.origin();
            let spec = p.spec(v.id);
            let kin = &spec.kin;
            kin.candidates(origin, &mut v.cands);
            self.knowledge
                .others(v.id, origin.pos, &mut v.near, &mut v.others);
            let force = p.rivaling.total(origin.pos, origin.heading, &v.others);
            v.observed = true;
            v.observed_force = force;
            let eval = &mut v.eval;
            eval.scratch.swept = false;
            let map = self.knowledge.map(v.id);
            let targets = self.objects.as_ref().map(|t| t.vehicle(v.id));
            feasible.clear();
            feasible.extend(v.cands.iter().filter(|c| c.feasible).copied());
            if !feasible.is_empty() {
                let x = TermInput {
                    targets,
                    kin,
                    map: &map,
                    origin,
                    force,
                };
                spec.objective.evaluate(&x, &feasible, true, eval);
                for (j, c) in feasible.iter().enumerate() {
                    for k in 0..t {
                        let at = (i * m + c.index) * t + k;
                        o.raw_terms[at] = eval.raw[k * feasible.len() + j];
                        o.terms[at] = eval.norm[k * feasible.len() + j];
                    }
                }
            }
            o.pose.push([origin.pos.x, origin.pos.y, origin.heading]);
            for c in &v.cands {
                o.candidates
                    .push([c.pose.pos.x, c.pose.pos.y, c.pose.heading]);
                o.turn.push(c.turn);
                o.feasible.push(c.feasible);
            }
            o.weights.extend_from_slice(spec.objective.weights());
            o.force.push([force.x, force.y]);
        }
    }

    fn advance(&mut self, actions: Option<&[i64]>) {
        self.begin();
        let k = self.step;
        let params = &self.params;
        let geometry = &self.geometry;
        let parallel = self.vehicles.len() >= PARALLEL_FROM;
        let objects = self.objects.as_ref();
        let flying = &self.flying;
        self.knowledge
            .for_each_slot(&mut self.vehicles, parallel, |v, slot| {
                if !still_moves(flying, objects, v.id) {
                    // Engaged or lost: it stays where it stopped.
                    v.sensed.clear();
                    v.last_move = (v.pose.pos, v.pose.pos);
                    v.last_turn = 0.0;
                    return;
                }
                let action = actions.map_or(-1, |a| a[v.id]);
                let targets = objects.map(|t| t.vehicle(v.id));
                decide_and_sense(params, geometry, k, action, v, slot, targets);
            });
        for v in &mut self.vehicles {
            // An observation is of one step only (a vehicle that stopped
            // did not use its own).
            v.observed = false;
            if let Some(t) = &mut self.objects {
                if self.flying[v.id] {
                    t.look(v.id, &v.sensed, k + 1);
                    t.after_move(v.id, v.pose.pos, v.last_turn, k + 1, &self.geometry);
                }
            }
            for &c in &v.sensed {
                let c = c as usize;
                self.uncertainty_sum -= self.team.visit_gain(c);
                self.team.visit(c);
                self.visits += 1;
                match self.first_visitor.visit(c, v.id) {
                    Visit::First if self.has_targets => self.gain += self.target_p[c],
                    Visit::First | Visit::Again => {}
                    Visit::Overlap => self.overlap_visits += 1,
                }
            }
        }
        if self.decay > 0.0 {
            let n = self.geometry.len() as f64;
            self.uncertainty_sum += self.decay * (n - self.uncertainty_sum);
            self.team.decay();
            self.knowledge.decay();
        }
        if let Some(t) = &mut self.objects {
            t.end_step(&self.geometry);
        }
        self.lose_vehicles(k + 1);
        self.step += 1;
        self.begun = false;
        // Each vehicle still flying sends every `periods[i]` steps.
        let step = self.step;
        let due: Vec<bool> = (0..self.vehicles.len())
            .map(|i| self.flying[i] && step % self.params.periods[i] == 0)
            .collect();
        if due.iter().any(|&d| d) {
            let senders: Vec<(Vec2, KnownPath)> = self
                .vehicles
                .iter()
                .map(|v| (v.pose.pos, v.plan_point()))
                .collect();
            self.knowledge.broadcast(step, &senders, &due);
            if let Some(t) = &mut self.objects {
                let positions: Vec<Vec2> = senders.iter().map(|s| s.0).collect();
                t.broadcast(step, &positions, &due);
            }
        }
    }

    /// The metrics at the current step.
    pub fn metrics(&self) -> IndexMap<String, Value> {
        let all = self.metric_list();
        all[..METRICS]
            .iter()
            .map(|(k, v)| ((*k).to_owned(), v.json()))
            .collect()
    }

    /// Every metric of [`SearchSim::final_metrics`], in its order: those of
    /// [`SearchSim::metrics`] (the first [`METRICS`]), then the channel's.
    fn metric_list(&self) -> [(&'static str, Metric); METRICS + 4] {
        let (sent, dropped) = self.message_counts();
        let vehicle_steps = (self.vehicles.len() as f64 * self.step as f64).max(1.0);
        [
            ("uncertainty_pct", Metric::Value(self.uncertainty_pct())),
            ("target_gain_pct", Metric::Maybe(self.target_gain_pct())),
            ("overlap_pct", Metric::Value(self.overlap_pct())),
            ("targets_detected", Metric::Count(self.targets_detected())),
            ("false_alarms", Metric::Count(self.false_alarms())),
            (
                "first_detection_step",
                Metric::MaybeCount(self.objects.as_ref().and_then(|t| t.first_detection_step())),
            ),
            ("targets_engaged", Metric::Count(self.targets_engaged())),
            (
                "duplicate_engagements",
                Metric::Count(self.duplicate_engagements()),
            ),
            ("fuel_left_min", Metric::Maybe(self.fuel_left_min())),
            ("vehicles_lost", Metric::Count(self.vehicles_lost())),
            ("messages_sent", Metric::Count(sent)),
            ("messages_dropped", Metric::Count(dropped)),
            ("bytes_sent", Metric::Count(self.bytes_sent())),
            (
                "bytes_per_vehicle_step",
                Metric::Value(self.bytes_sent() as f64 / vehicle_steps),
            ),
        ]
    }

    /// Real targets engaged at least once (0 without targets).
    pub fn targets_engaged(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.engaged())
    }

    /// Engagements of a target already engaged (0 without targets).
    pub fn duplicate_engagements(&self) -> u64 {
        self.objects
            .as_ref()
            .map_or(0, |t| t.duplicate_engagements())
    }

    /// The least fuel a vehicle has left (`None` without `[engage]`).
    pub fn fuel_left_min(&self) -> Option<f64> {
        self.objects.as_ref().and_then(|t| t.fuel_left_min())
    }

    /// Vehicles lost: at a `losses.at` step, to `losses.hazard`, or out of
    /// fuel (`[engage]`).
    pub fn vehicles_lost(&self) -> u64 {
        self.flying.iter().filter(|f| !**f).count() as u64
    }

    /// Whether vehicle `i` still moves: it is neither lost nor stopped
    /// after engaging a target. A driven vehicle that does not move ignores
    /// its action.
    pub fn moves(&self, i: usize) -> bool {
        still_moves(&self.flying, self.objects.as_ref(), i)
    }

    /// Whether vehicle `i` still flies (it is not lost).
    pub fn is_flying(&self, i: usize) -> bool {
        self.flying[i]
    }

    /// The end of step `completed`: vehicles out of fuel, at their loss
    /// step, or drawn by the hazard are lost, in id order (each vehicle
    /// still flying draws once a step from its own stream, so the draws are
    /// the same in every variant).
    fn lose_vehicles(&mut self, completed: u64) {
        for i in 0..self.flying.len() {
            if !self.flying[i] {
                continue;
            }
            let out_of_fuel = self
                .objects
                .as_ref()
                .is_some_and(|t| t.vehicle(i).mode() == super::targets::Mode::Lost);
            let drawn = self.hazard > 0.0 && self.hazard_streams[i].chance(self.hazard);
            if out_of_fuel || drawn || self.loss_at[i] == Some(completed) {
                self.flying[i] = false;
                if let Some(t) = &mut self.objects {
                    t.lose(i);
                }
            }
        }
    }

    /// The discrete targets and the vehicles' target maps, where the
    /// scenario has `[targets]`.
    pub fn targets(&self) -> Option<&TargetWorld> {
        self.objects.as_ref()
    }

    /// How many real targets some vehicle has reported (0 without targets).
    pub fn targets_detected(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.detected())
    }

    /// Reports from cells without a target so far (0 without targets).
    pub fn false_alarms(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.false_alarms())
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn known_map(&self, i: usize) -> KnownMap<'_, M> {
        self.knowledge.map(i)
    }

    /// The plan points vehicle `i` knows of the others, in vehicle order.
    pub fn known_paths(&self, i: usize) -> Vec<KnownPath> {
        self.knowledge.known_paths(i)
    }

    /// Hints that the next step will read the map rows around vehicle `i`
    /// ([`crate::prefetch`]): its own map `ahead` units ahead of the pose it
    /// decides from, within `spread` radians of its heading, and `around`
    /// units about it; the team map and the first visits about the pose it
    /// flies from, as far as it senses. A batch of copies asks for the next
    /// copy's while it steps one. Changes nothing.
    pub fn prefetch(&self, i: usize, ahead: f64, spread: f64, around: f64) {
        let g = &self.geometry;
        let (cell, cols) = (g.cell, g.cols);
        let cells = |lo: f64, hi: f64, n: usize| {
            let a = (lo / cell).floor().clamp(0.0, n as f64) as usize;
            let b = ((hi / cell).floor() + 1.0).clamp(0.0, n as f64) as usize;
            a..b
        };
        let Some(v) = self.vehicles.get(i).filter(|v| self.flying[v.id]) else {
            return;
        };
        let o = v.origin();
        let (mut lo, mut hi) = (o.pos.add_scalar(-around), o.pos.add_scalar(around));
        for a in [-spread, 0.0, spread] {
            let tip = o.pos + crate::geom::unit(o.heading + a) * ahead;
            lo = lo.inf(&tip);
            hi = hi.sup(&tip);
        }
        if let Some(m) = self.knowledge.map_of(v.id) {
            m.prefetch(cells(lo.y, hi.y, g.rows), cells(lo.x, hi.x, cols));
        }
        let spec = self.params.spec(v.id);
        let r = spec.swath / 2.0 + spec.kin.step;
        let p = v.pose.pos;
        let (rows, cs) = (
            cells(p.y - r, p.y + r, g.rows),
            cells(p.x - r, p.x + r, cols),
        );
        self.team.prefetch(rows.clone(), cs.clone());
        if !cs.is_empty() {
            for r in rows {
                self.first_visitor
                    .prefetch(r * cols + cs.start, r * cols + cs.end);
            }
        }
    }

    /// The last plan point vehicle `i` knows of each vehicle, by id (its
    /// own entry included, `None` where it has heard nothing).
    pub fn known_plans(&self, i: usize) -> &[Option<KnownPath>] {
        self.knowledge.known_slice(i)
    }

    /// Whether the team shares one map (see [`crate::search::knowledge`]).
    pub fn shares_knowledge(&self) -> bool {
        self.knowledge.is_shared()
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        self.knowledge.message_counts()
    }

    /// The metrics `coop run` reports at the end: [`SearchSim::metrics`]
    /// and the channel's `messages_sent`, `messages_dropped`, `bytes_sent`
    /// (in all, like the message counts) and `bytes_per_vehicle_step`.
    pub fn final_metrics(&self) -> IndexMap<String, Value> {
        self.metric_list()
            .iter()
            .map(|(k, v)| ((*k).to_owned(), v.json()))
            .collect()
    }

    /// [`SearchSim::final_metrics`]' values in its order, into `out` (NaN
    /// where it has null), without building the map: the learning
    /// environment writes them every step.
    pub fn final_metric_values(&self, out: &mut [f64]) {
        for (dst, (_, v)) in out.iter_mut().zip(self.metric_list()) {
            *dst = v.value();
        }
    }

    /// Cell visits sensed so far, by every vehicle.
    pub fn visits(&self) -> u64 {
        self.visits
    }

    /// Bytes the vehicles have transmitted so far (`bytes_sent`;
    /// `bytes_per_vehicle_step` is this per vehicle-step).
    pub fn bytes_sent(&self) -> u64 {
        self.knowledge.bytes_sent()
    }

    /// How the team's knowledge is held: `"shared"` (one map, an ideal
    /// channel), `"ledger"` (the batches each vehicle heard, materialised
    /// around it) or `"dense"` (a map per vehicle).
    pub fn knowledge_representation(&self) -> &'static str {
        self.knowledge.representation()
    }
}

/// Whether vehicle `i` still moves: it flies (`flying[i]`) and has not
/// stopped after engaging a target.
fn still_moves(flying: &[bool], objects: Option<&TargetWorld>, i: usize) -> bool {
    flying[i] && objects.map_or(true, |t| t.vehicle(i).active())
}

/// Whether every vehicle's map is the shared map plus its own pending
/// visits: an ideal channel (no loss, range limit, jitter or blackout), no
/// decay, a grid map (an RBF visit changes the cells around it too) and one
/// prior for all (no `vehicles.priors`).
pub fn shared_knowledge_applies(o: &SearchOptions) -> bool {
    let c = &o.comms;
    o.map.kind == MapKind::Grid
        && o.vehicles.priors.is_empty()
        && c.loss == 0.0
        && c.range.is_none()
        && c.delay_jitter == 0
        && c.blackouts.is_empty()
        && c.relay == 0
        && c.resync == 0
        && o.map.decay == 0.0
}

/// The three ways a team's knowledge is held (`search/knowledge.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Representation {
    /// One shared map of delivered visits, plus each vehicle's pending ones.
    Shared,
    /// The ledger of sensed batches, with each vehicle's window.
    Ledger,
    /// A dense map per vehicle.
    Dense,
}

impl Representation {
    /// `shared`, `ledger` or `dense`.
    pub fn name(self) -> &'static str {
        match self {
            Representation::Shared => "shared",
            Representation::Ledger => "ledger",
            Representation::Dense => "dense",
        }
    }

    /// The one choice: under [`Knowledge::Auto`], one shared map where
    /// [`shared_knowledge_applies`] and visits commute; otherwise the ledger
    /// where visits commute (a grid map without decay), every vehicle has the
    /// same prior and dense maps would hold more than [`DENSE_UP_TO`]
    /// vehicle-cells; otherwise a dense map per vehicle. `Knowledge::Ledger`
    /// and `Knowledge::Dense` force the second and the third where they apply.
    pub fn choose(o: &SearchOptions, knowledge: Knowledge, visits_commute: bool) -> Self {
        if knowledge == Knowledge::Auto && shared_knowledge_applies(o) && visits_commute {
            return Representation::Shared;
        }
        let ledger = o.vehicles.priors.is_empty()
            && visits_commute
            && match knowledge {
                Knowledge::Auto => vehicle_cells(o) > DENSE_UP_TO,
                Knowledge::Ledger => true,
                Knowledge::Dense => false,
            };
        if ledger {
            Representation::Ledger
        } else {
            Representation::Dense
        }
    }

    /// How a run of `o` holds the team's knowledge (`Knowledge::Auto`), from
    /// its options alone: visits commute on a grid map without decay.
    pub fn of(o: &SearchOptions) -> Self {
        let commute = o.map.kind == MapKind::Grid && o.map.decay == 0.0;
        Self::choose(o, Knowledge::Auto, commute)
    }
}

/// [`Representation::of`]`(o)`, by name.
pub fn knowledge_for(o: &SearchOptions) -> &'static str {
    Representation::of(o).name()
}

/// How far around a vehicle's plan origin, in cells, its decisions read
/// its map, and how far behind it (against its heading): the planner's q
/// moves of look-ahead, then the S2 triangle's far corners and half a
/// swath, with two cells to spare; behind, half a swath and two cells (its
/// moves turn at most q theta_m, under 90 degrees, so they only go ahead).
/// The ledger materialises each vehicle's map this far (`super::window`);
/// a read beyond is exact too, only slower.
fn map_reach(o: &SearchOptions, specs: &[Spec]) -> (f64, f64) {
    let step = specs.iter().map(|s| s.kin.step).fold(0.0, f64::max);
    let swath = specs.iter().map(|s| s.swath).fold(0.0, f64::max);
    let q = f64::from(o.planner.lookahead);
    let half = o.planner.ahead_half_angle_deg.to_radians();
    let s2 = o.planner.ahead_length / half.cos().max(0.05);
    let cell = o.region.cell_size;
    (
        (q * step + s2 + swath / 2.0) / cell + 2.0,
        (swath / 2.0) / cell + 2.0,
    )
}

/// How vehicles store what they know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knowledge {
    /// A shared map plus pending visits where that is exact; else the
    /// ledger where it applies and dense maps would be large; else dense
    /// maps ([`knowledge_for`]).
    Auto,
    /// The ledger wherever it applies (visits commute, one prior), on any
    /// channel and team; else dense maps (to test it).
    Ledger,
    /// One dense map per vehicle, always (the reference for tests).
    Dense,
}

/// Vehicle-cells (vehicles x map cells) up to which [`Knowledge::Auto`]
/// keeps dense maps rather than the ledger: 2^19, at most 8 MB of maps and
/// prefix sums. Below it dense maps stay in cache and cost less than the
/// ledger's windows (5 vehicles on 200 x 200 with loss 0.2: 0.04 s against
/// 0.06 s; the two are even at about 5 x 300 x 300; docs/performance.md).
pub const DENSE_UP_TO: f64 = (1u64 << 19) as f64;

/// Vehicles x map cells of `o`.
fn vehicle_cells(o: &SearchOptions) -> f64 {
    let r = &o.region;
    f64::from(o.vehicles.count) * (r.width / r.cell_size).round() * (r.height / r.cell_size).round()
}

fn decide_and_sense<M: LearningMap>(
    p: &Params,
    geometry: &GridGeometry,
    step: u64,
    action: i64,
    v: &mut Vehicle,
    mut slot: Slot<'_, M>,
    targets: Option<&super::targets::VehicleTargets>,
) {
    let origin = v.origin();
    slot.refresh(origin.pos, origin.heading);
    let spec = p.spec(v.id);
    let kin = &spec.kin;
    // An observation of this step computed the candidates, the others and
    // the force from the same origin, with the same bits.
    let observed = std::mem::take(&mut v.observed);
    if !observed {
        kin.candidates(origin, &mut v.cands);
    }
    let own = action < 0;
    // Between decisions (T_d > T_m) the vehicle holds its last choice's
    // turn, where that is still feasible; otherwise it decides now.
    let held = if own && step % p.decision_period != 0 {
        match v.held {
            Some(Held::Candidate(i)) if v.cands[i].feasible => Some(Move::Candidate(i)),
            Some(Held::Turn(turn)) => {
                let heading = crate::geom::wrap_angle(origin.heading + turn);
                let pose = Pose {
                    pos: origin.pos + crate::geom::unit(heading) * kin.step,
                    heading,
                };
                kin.feasible(pose).then_some(Move::Pose(pose))
            }
            _ => None,
        }
    } else {
        None
    };
    let decides = own && held.is_none();
    let force = if v.reads_force && observed {
        v.observed_force
    } else if v.reads_force {
        slot.others(v.id, origin.pos, &mut v.near, &mut v.others);
        p.rivaling.total(origin.pos, origin.heading, &v.others)
    } else {
        v.others.clear();
        Vec2::zeros()
    };
    let chosen = if let Some(m) = held {
        m
    } else if own {
        let map = slot.map();
        let mut ctx = Context {
            targets,
            kin,
            vehicle: v.id,
            step,
            pose: origin,
            candidates: &v.cands,
            map: &map,
            others: &v.others,
            force,
            rng: &mut v.rng,
        };
        let m = v.policy.decide(&mut ctx);
        v.held = Some(match m {
            Move::Candidate(i) => Held::Candidate(i),
            Move::Pose(pose) => Held::Turn(crate::geom::wrap_angle(pose.heading - origin.heading)),
        });
        m
    } else {
        Move::Candidate(action as usize)
    };
    if v.reads_force {
        v.force = force;
    }
    let chosen = match chosen {
        Move::Candidate(i) => v.cands[i].pose,
        Move::Pose(pose) => pose,
    };
    let mut sweep = v.spare.pop().unwrap_or_default();
    let taken = if decides {
        v.policy.take_sweep(&mut sweep)
    } else if observed && action >= 0 && v.eval.scratch.swept {
        // The observation's S1 rectangle of the candidate given (the
        // sweeps are those of the feasible candidates, in order).
        let j = v.cands[..action as usize]
            .iter()
            .filter(|c| c.feasible)
            .count();
        v.eval.scratch.swept = false;
        match v.eval.scratch.sweeps.get_mut(j) {
            Some(s) => {
                std::mem::swap(s, &mut sweep);
                true
            }
            None => false,
        }
    } else {
        false
    };
    if taken {
        v.plan_sweeps.push_back(Some(sweep));
    } else {
        v.spare.push(sweep);
        v.plan_sweeps.push_back(None);
    }
    v.plan.push_back(chosen);
    let next = v.plan.pop_front().expect("the plan holds the chosen pose");
    let from = v.pose.pos;
    // The S1 rectangle a policy computed for this move, from the same two
    // points with the same swath, is the footprint; otherwise it is
    // computed here.
    match v.plan_sweeps.pop_front().flatten() {
        Some(s) => {
            debug_assert_eq!(s, {
                let mut check = Spans::default();
                sweep_spans(geometry, from, next.pos, spec.swath, &mut check);
                check
            });
            let old = std::mem::replace(&mut v.footprint, s);
            v.spare.push(old);
        }
        None => sweep_spans(geometry, from, next.pos, spec.swath, &mut v.footprint),
    }
    v.sensed.clear();
    let sensed = &mut v.sensed;
    v.footprint
        .for_each_cell(geometry.cols, |c| sensed.push(c as u32));
    slot.sense(&v.footprint, &v.sensed);
    v.last_move = (from, next.pos);
    v.last_turn = crate::geom::wrap_angle(next.heading - v.pose.heading);
    v.pose = next;
}
