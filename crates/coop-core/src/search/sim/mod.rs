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
use super::options::{CoverageOptions, SearchOptions, Strategy};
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

mod build;
mod metrics;
mod representation;
mod rollout;

pub use build::{Prior, Setup};
pub use metrics::{idle_metrics, Idle, Metric, MetricDef, MetricKind, Scope, METRICS};
pub use representation::{
    knowledge_for, map_reach, shared_knowledge_applies, Knowledge, Representation, DENSE_UP_TO,
};
pub use rollout::{Horizon, RolloutKnowledge, RolloutOptions};

impl Vehicle {
    /// The cells its last move sensed (in an irregular region, only those
    /// in it).
    pub fn sensed(&self) -> &[u32] {
        &self.sensed
    }
}

/// Vehicle counts from which decisions run in parallel.
pub(crate) const PARALLEL_FROM: usize = 32;

/// One vehicle's state.
#[derive(Clone, Debug)]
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
    /// `others` and `observed_force` are this step's too (a lean
    /// observation, without the terms, leaves them to the step).
    force_observed: bool,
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
    /// Vehicle `i` at `pose`, with `q` planned poses ahead (its policy's
    /// look-ahead, or the planner's when driven), before its first step.
    #[allow(clippy::too_many_arguments)] // one vehicle's whole set-up, named at the call
    fn new(
        i: usize,
        pose: Pose,
        kin: &Kinematics,
        q: usize,
        policy: Box<dyn Policy>,
        rng: Stream,
        driven: bool,
        strategy: Strategy,
    ) -> Self {
        Vehicle {
            id: i,
            reads_force: driven || policy.needs_force(),
            pose,
            plan: initial_plan(kin, pose, q).into(),
            plan_sweeps: std::iter::repeat_with(|| None).take(q).collect(),
            spare: Vec::new(),
            force: Vec2::zeros(),
            last_move: (pose.pos, pose.pos),
            last_turn: 0.0,
            sensed: Vec::new(),
            footprint: Spans::default(),
            rng,
            policy,
            cands: Vec::new(),
            near: Vec::new(),
            others: Vec::new(),
            held: None,
            external: strategy == Strategy::External,
            observed: false,
            force_observed: false,
            observed_force: Vec2::zeros(),
            eval: Evaluation::default(),
        }
    }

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

    /// Puts the vehicle at `pos`, heading `heading`, with its planned poses
    /// (as many as it has) made afresh from there and no decision held: a
    /// rollout's view of a vehicle from the plan point it sent.
    fn place(&mut self, kin: &Kinematics, pos: Vec2, heading: f64) {
        let q = self.plan.len();
        self.pose = Pose { pos, heading };
        self.plan = initial_plan(kin, self.pose, q).into();
        self.plan_sweeps = std::iter::repeat_with(|| None).take(q).collect();
        self.held = None;
        self.last_move = (pos, pos);
        self.last_turn = 0.0;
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
    /// The patterns re-divide the region when a loss becomes known
    /// (`redivide`), `comms.delay` after the lost vehicle's next message is
    /// due on a channel that is not ideal.
    /// With `redivide`: whether a loss is known at once (an ideal channel
    /// without delay), and `comms.delay`.
    redivide: Option<(bool, u64)>,
    /// Map-aware coverage's parameters, for a vehicle set to it.
    coverage: CoverageOptions,
    /// In an irregular region, which cells lie in it: no other is sensed.
    inside: Option<std::sync::Arc<Vec<bool>>>,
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

/// A search variant in progress, generic over the map kind (by default the
/// one `map.kind` names).
#[derive(Clone, Debug)]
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
    /// Steps at which losses become known to the team (`redivide`).
    notices: Vec<u64>,
    /// `losses.hazard`, and one stream per vehicle for it.
    hazard: f64,
    hazard_streams: Vec<Stream>,
    first_visitor: FirstVisitors,
    /// The cells of the region (in an irregular one, those in it): what
    /// the uncertainty is a share of.
    cells: usize,
    step: u64,
    /// Whether this step's messages are delivered.
    begun: bool,
    visits: u64,
    overlap_visits: u64,
    gain: f64,
    /// `strategy = "rollout"`: how each step's moves are chosen by
    /// simulating the team on its base (none in the copies it simulates).
    rollout: Option<rollout::Rollout>,
}

impl SearchSim<AnyMap> {
    /// The variant `variant` of `o` under master seed `seed`, on the map
    /// kind it names, with the defaults of [`Setup`].
    pub fn new(o: &SearchOptions, variant: &str, seed: u64) -> Self {
        Self::setup(o, variant, seed).build()
    }

    /// The set-up of variant `variant` of `o` under master seed `seed`, on
    /// the map kind it names: `SearchSim::setup(o, "cooperative",
    /// 0).knowledge(Knowledge::Dense).driven(true).build()`.
    pub fn setup<'a>(o: &'a SearchOptions, variant: &'a str, seed: u64) -> Setup<'a, AnyMap> {
        Setup::new(o, variant, seed)
    }
}

impl<M: LearningMap> SearchSim<M> {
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
        vehicle.policy = strategies::build(
            strategy,
            oi,
            &spec.objective,
            &spec.kin,
            i,
            &self.params.coverage,
        );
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

    /// The irregular region (`region.boundary`, `region.holes`), where
    /// there is one.
    pub fn area(&self) -> Option<&crate::geom::Area> {
        self.params.spec(0).kin.area().map(|a| &**a)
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
        self.observe_parts_into(o, true);
    }

    /// [`SearchSim::observe_into`], with the candidates' cost terms (and
    /// the rivaling force they need) computed only when `terms`: without
    /// them `raw_terms`, `terms` and `weights` are left empty, `force` is
    /// zero, and the step computes what it needs itself (the same bits).
    pub fn observe_parts_into(&mut self, o: &mut Observation, terms: bool) {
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
        o.terms.clear();
        if terms {
            o.raw_terms.resize(n * m * t, f64::NAN);
            o.terms.resize(n * m * t, f64::NAN);
        }
        o.weights.clear();
        o.force.clear();
        let p = &self.params;
        let mut feasible = Vec::new();
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            let origin = v.origin();
            let spec = p.spec(v.id);
            let kin = &spec.kin;
            kin.candidates(origin, &mut v.cands);
            v.observed = true;
            v.eval.scratch.swept = false;
            // Without the terms the step computes its own force (the same
            // bits either way); it reuses these candidates.
            v.force_observed = terms;
            let mut force = Vec2::zeros();
            if terms {
                self.knowledge
                    .others(v.id, origin.pos, &mut v.near, &mut v.others);
                force = p.rivaling.total(origin.pos, origin.heading, &v.others);
                v.observed_force = force;
                let eval = &mut v.eval;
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
                o.weights.extend_from_slice(spec.objective.weights());
            }
            o.pose.push([origin.pos.x, origin.pos.y, origin.heading]);
            for c in &v.cands {
                o.candidates
                    .push([c.pose.pos.x, c.pose.pos.y, c.pose.heading]);
                o.turn.push(c.turn);
                o.feasible.push(c.feasible);
            }
            o.force.push([force.x, force.y]);
        }
    }

    fn advance(&mut self, actions: Option<&[i64]>) {
        if self.rollout.is_some() {
            let chosen = self.rollout_actions(actions);
            return self.advance_moves(Some(&chosen));
        }
        self.advance_moves(actions)
    }

    fn advance_moves(&mut self, actions: Option<&[i64]>) {
        self.begin();
        let k = self.step;
        // Recharges that are over: those vehicles fly on from the base,
        // their plans made afresh there.
        if let Some(t) = &mut self.objects {
            let mut resumed = Vec::new();
            t.resume(k, &mut resumed);
            for i in resumed {
                let kin = &self.params.spec(i).kin;
                let v = &mut self.vehicles[i];
                let (pos, heading) = (v.pose.pos, v.pose.heading);
                v.place(kin, pos, heading);
            }
        }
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
            v.force_observed = false;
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
                if let Some((at_once, delay)) = self.params.redivide {
                    // Known at once where every message reaches everyone
                    // at the step it is sent; else when its next message
                    // is due and has not come, `delay` later.
                    let notice = if at_once {
                        completed
                    } else {
                        let period = self.params.periods[i];
                        (completed / period + 1) * period + delay
                    };
                    self.notices.push(notice);
                }
            }
        }
        // The losses now known: the survivors divide the region anew.
        let now = completed;
        if self.notices.iter().any(|&t| t <= now) {
            self.notices.retain(|&t| t > now);
            let flying: Vec<usize> = (0..self.flying.len()).filter(|&i| self.flying[i]).collect();
            for (rank, &i) in flying.iter().enumerate() {
                self.vehicles[i].policy.regroup(rank, flying.len());
            }
        }
    }

    /// The discrete targets and the vehicles' target maps, where the
    /// scenario has `[targets]`.
    pub fn targets(&self) -> Option<&TargetWorld> {
        self.objects.as_ref()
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
    let force_observed = std::mem::take(&mut v.force_observed);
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
    // Returning to base (`engage.bases`): every strategy flies home; a
    // vehicle driven from outside is left to its driver (E1 shows it the
    // base).
    let homing = if own {
        targets.and_then(|t| t.returning_to())
    } else {
        None
    };
    let decides = own && held.is_none() && homing.is_none();
    let force = if v.reads_force && force_observed {
        v.observed_force
    } else if v.reads_force {
        slot.others(v.id, origin.pos, &mut v.near, &mut v.others);
        p.rivaling.total(origin.pos, origin.heading, &v.others)
    } else if decides && v.policy.reads_others() {
        slot.others(v.id, origin.pos, &mut v.near, &mut v.others);
        Vec2::zeros()
    } else {
        v.others.clear();
        Vec2::zeros()
    };
    let chosen = if let Some(goal) = homing {
        v.held = None;
        Move::Pose(kin.home(origin, goal, &v.cands))
    } else if let Some(m) = held {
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
    if let Some(inside) = &p.inside {
        // Cells outside an irregular region do not exist.
        sensed.retain(|&c| inside[c as usize]);
    }
    slot.sense(&v.footprint, &v.sensed);
    v.last_move = (from, next.pos);
    v.last_turn = crate::geom::wrap_angle(next.heading - v.pose.heading);
    v.pose = next;
}
