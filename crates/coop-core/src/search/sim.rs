//! One search variant, step by step.
//!
//! Each step k: (1) messages due at k are delivered: receivers apply the
//! sender's sensed cells to their own maps and store its plan point;
//! (2) every vehicle decides its move from its own state only (so deciding
//! in parallel cannot change results), moves p(k) -> p(k+1) and senses the
//! sweep rectangle into its own map; (3) in vehicle-id order the sensed cells
//! update the team's combined map and the metrics; (4) maps decay; (5) every
//! T_c steps each vehicle broadcasts.

use std::collections::VecDeque;
use std::sync::Arc;

use indexmap::IndexMap;
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::geom::Vec2;
use crate::map::{prior, Grid, GridGeometry, LearningMap, SearchMap, Spans};
use crate::record::{Array, Column, VariantResult};
use crate::rng::Stream;
use crate::scenario::search::{SearchOptions, Strategy};
use crate::Control;

use super::baseline::random_move;
use super::comms::{Comms, EVERYONE};
use super::coverage::{Coverage, LaneOrder};
use super::frames;
use super::knowledge::{KnownMap, OwnMap, Pending};
use super::path_index::PathIndex;
use super::planner::{LookaheadPlanner, Scratch};
use super::rivaling::{KnownPath, RivalingForce};
use super::sensor::sweep_spans;
use super::vehicle::{Candidate, Kinematics, Pose};

/// Vehicle counts from which decisions run in parallel.
const PARALLEL_FROM: usize = 32;

const NOBODY: u32 = u32::MAX;

/// One vehicle's state.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// Vehicle id (0-based).
    pub id: usize,
    /// p(k), h(k).
    pub pose: Pose,
    /// p(k+1), ..., p(k+q) for the planner; empty for the baselines.
    pub plan: VecDeque<Pose>,
    /// For each planned move, its sweep rectangle if the planner computed
    /// it (the a priori first q moves have none).
    plan_sweeps: VecDeque<Option<Spans>>,
    /// Spare region buffers, so planning and sensing do not allocate.
    spare: Vec<Spans>,
    /// The vehicle's own knowledge (see [`SearchSim::known_map`]).
    own: OwnMap,
    /// The last plan point received from each other vehicle (dense mode;
    /// in shared mode every vehicle knows the same, see [`SearchSim::known_paths`]).
    known: Vec<Option<KnownPath>>,
    /// F_i at the last decision.
    pub force: Vec2,
    /// The last move, p(k-1) -> p(k).
    pub last_move: (Vec2, Vec2),
    outbox: Vec<u32>,
    sensed: Vec<u32>,
    footprint: Spans,
    rng: Stream,
    pattern: Option<Coverage>,
    scratch: Scratch,
    cands: Vec<Candidate>,
    near: Vec<u32>,
}

impl Vehicle {
    /// The plan point others learn: p(k+q) and its heading (p(k) for baselines).
    pub fn plan_point(&self) -> KnownPath {
        let p = self.plan.back().copied().unwrap_or(self.pose);
        KnownPath {
            point: p.pos,
            heading: p.heading,
        }
    }
}

/// Shared, read-only parameters of a variant.
#[derive(Clone, Debug)]
struct Params {
    kin: Kinematics,
    strategy: Strategy,
    planner: LookaheadPlanner,
    swath: f64,
}

/// A search variant in progress.
#[derive(Clone, Debug)]
pub struct SearchSim {
    params: Params,
    geometry: GridGeometry,
    /// The vehicles, by id.
    pub vehicles: Vec<Vehicle>,
    team: Grid,
    /// In shared mode: every delivered visit applied (with prefix sums).
    shared: Option<Grid>,
    known_shared: Vec<Option<KnownPath>>,
    path_index: PathIndex,
    decay: f64,
    uncertainty_sum: f64,
    target_p: Vec<f64>,
    target_total: f64,
    has_targets: bool,
    first_visitor: Vec<u32>,
    comms: Comms,
    step: u64,
    visits: u64,
    overlap_visits: u64,
    gain: f64,
}

impl SearchSim {
    /// The variant `variant` of `o` under master seed `seed`.
    pub fn new(o: &SearchOptions, variant: &str, seed: u64) -> Self {
        Self::with_knowledge(o, variant, seed, Knowledge::Auto)
    }

    /// As [`SearchSim::new`], choosing how vehicles store what they know.
    pub fn with_knowledge(
        o: &SearchOptions,
        variant: &str,
        seed: u64,
        knowledge: Knowledge,
    ) -> Self {
        let v = &o.vehicles;
        let turn_limit = v.turn_limit_deg.to_radians();
        let kin = Kinematics::new(
            v.speed,
            v.dt,
            turn_limit,
            v.headings as usize,
            o.region.width,
            o.region.height,
        );
        let geometry = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
        let target_p = prior::target_field(&geometry, &o.map);
        let theta0 = prior::initial_certainty(&geometry, &o.map, &target_p);
        let var = &o.variants[variant];
        let weights = var.weights.unwrap_or(o.planner.weights);
        let r = &o.rivaling;
        let planner = LookaheadPlanner {
            weights,
            swath: v.swath,
            ahead_length: o.planner.ahead_length,
            ahead_half_angle: o.planner.ahead_half_angle_deg.to_radians(),
            turn_penalty: o.planner.turn_penalty,
            gamma0: r.gamma0,
            rivaling: RivalingForce::from_options(r),
        };
        let team = Grid::new(
            geometry.clone(),
            theta0.clone(),
            o.map.learning_rate,
            o.map.decay,
        );
        let n = v.count as usize;
        let q = o.planner.lookahead as usize;
        let c = &o.comms;
        let comms = Comms::new(
            c.period,
            c.delay,
            c.delay_jitter,
            c.range,
            c.loss,
            Stream::derive(seed, "comms", 0),
        );
        let use_shared = knowledge == Knowledge::Auto && shared_knowledge_applies(o);
        let plans = var.strategy == Strategy::Planner;
        let planning_map = |g: Grid| if plans { g.with_prefix() } else { g };
        let shared = use_shared.then(|| {
            planning_map(Grid::new(
                geometry.clone(),
                theta0.clone(),
                o.map.learning_rate,
                o.map.decay,
            ))
        });
        let sector = o.region.width / n as f64;
        let vehicles = (0..n)
            .map(|i| {
                let s = v.start[i];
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
                let plan = match var.strategy {
                    Strategy::Planner => LookaheadPlanner::initial_plan(&kin, pose, q).into(),
                    _ => VecDeque::new(),
                };
                let order = match var.strategy {
                    Strategy::Zamboni => Some(LaneOrder::Zamboni),
                    Strategy::Lawnmower => Some(LaneOrder::Lawnmower),
                    Strategy::Planner | Strategy::Random => None,
                };
                let pattern = order.map(|order| {
                    Coverage::new(
                        order,
                        sector * i as f64,
                        sector * (i + 1) as f64,
                        o.region.height,
                        v.swath,
                        kin.turn_radius,
                        kin.step,
                    )
                });
                Vehicle {
                    id: i,
                    pose,
                    plan,
                    own: if use_shared {
                        OwnMap::Pending(Pending::default())
                    } else {
                        OwnMap::Dense(planning_map(Grid::new(
                            geometry.clone(),
                            theta0.clone(),
                            o.map.learning_rate,
                            o.map.decay,
                        )))
                    },
                    known: if use_shared {
                        Vec::new()
                    } else {
                        vec![None; n]
                    },
                    force: Vec2::zeros(),
                    last_move: (pos, pos),
                    outbox: Vec::new(),
                    sensed: Vec::new(),
                    footprint: Spans::default(),
                    plan_sweeps: std::iter::repeat_with(|| None).take(q).collect(),
                    spare: Vec::new(),
                    rng: Stream::derive(seed, &format!("random/{variant}"), i as u64),
                    pattern,
                    scratch: Scratch::default(),
                    cands: Vec::new(),
                    near: Vec::new(),
                }
            })
            .collect();
        let uncertainty_sum = theta0.iter().map(|t| 1.0 - t).sum();
        let target_total: f64 = target_p.iter().sum();
        Self {
            params: Params {
                kin,
                strategy: var.strategy,
                planner,
                swath: v.swath,
            },
            first_visitor: vec![NOBODY; geometry.len()],
            geometry,
            vehicles,
            team,
            path_index: PathIndex::new(o.region.width, o.region.height, o.rivaling.max_distance),
            known_shared: if use_shared {
                vec![None; n]
            } else {
                Vec::new()
            },
            shared,
            decay: o.map.decay,
            uncertainty_sum,
            target_p,
            target_total,
            has_targets: o.map.targets.is_some(),
            comms,
            step: 0,
            visits: 0,
            overlap_visits: 0,
            gain: 0.0,
        }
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
    pub fn team_map(&self) -> &Grid {
        &self.team
    }

    /// Sensor swath width.
    pub fn swath(&self) -> f64 {
        self.params.swath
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

    /// Advances one step.
    pub fn step(&mut self) {
        let k = self.step;
        for m in self.comms.due(k) {
            if m.receiver == EVERYONE {
                let base = self
                    .shared
                    .as_mut()
                    .expect("broadcasts to all only in shared mode");
                let OwnMap::Pending(pending) = &mut self.vehicles[m.sender].own else {
                    unreachable!("shared mode keeps pending visits")
                };
                pending.deliver_oldest(base);
                self.known_shared[m.sender] = Some(m.path);
            } else {
                let v = &mut self.vehicles[m.receiver];
                let OwnMap::Dense(map) = &mut v.own else {
                    unreachable!("per-receiver messages only in dense mode")
                };
                for &c in m.cells.iter() {
                    map.visit(c as usize);
                }
                v.known[m.sender] = Some(m.path);
            }
        }
        if let Some(base) = &mut self.shared {
            base.refresh();
            self.path_index.rebuild(&self.known_shared);
        }
        let params = &self.params;
        let geometry = &self.geometry;
        let shared = self
            .shared
            .as_ref()
            .map(|s| (s, &self.known_shared[..], &self.path_index));
        if self.vehicles.len() >= PARALLEL_FROM {
            self.vehicles
                .par_iter_mut()
                .for_each(|v| decide_and_sense(params, geometry, shared, v));
        } else {
            self.vehicles
                .iter_mut()
                .for_each(|v| decide_and_sense(params, geometry, shared, v));
        }
        for v in &mut self.vehicles {
            let id = v.id as u32;
            for &c in &v.sensed {
                let c = c as usize;
                self.uncertainty_sum -= self.team.visit_gain(c);
                self.team.visit(c);
                self.visits += 1;
                let f = &mut self.first_visitor[c];
                if *f == NOBODY {
                    *f = id;
                    if self.has_targets {
                        self.gain += self.target_p[c];
                    }
                } else if *f != id {
                    self.overlap_visits += 1;
                }
            }
        }
        if self.decay > 0.0 {
            let n = self.geometry.len() as f64;
            self.uncertainty_sum += self.decay * (n - self.uncertainty_sum);
            self.team.decay();
            for v in &mut self.vehicles {
                if let OwnMap::Dense(map) = &mut v.own {
                    map.decay();
                }
            }
        }
        self.step += 1;
        if self.comms.exchange_after(self.step) {
            let positions: Vec<Vec2> = self.vehicles.iter().map(|v| v.pose.pos).collect();
            let n = self.vehicles.len();
            for v in &mut self.vehicles {
                if let Some(base) = &mut self.shared {
                    let path = v.plan_point();
                    let OwnMap::Pending(pending) = &mut v.own else {
                        unreachable!("shared mode keeps pending visits")
                    };
                    pending.send();
                    if !self.comms.broadcast_to_all(self.step, v.id, n, path) {
                        // Nobody to tell: the lone vehicle's view is the same
                        // with its visits moved into the base map.
                        pending.deliver_oldest(base);
                    }
                } else {
                    let cells = Arc::new(std::mem::take(&mut v.outbox));
                    self.comms.broadcast(
                        self.step,
                        v.id,
                        v.pose.pos,
                        cells,
                        v.plan_point(),
                        &positions,
                    );
                }
            }
        }
    }

    /// The metrics at the current step.
    pub fn metrics(&self) -> IndexMap<String, Value> {
        let mut m = IndexMap::new();
        m.insert("uncertainty_pct".into(), json!(self.uncertainty_pct()));
        m.insert("target_gain_pct".into(), json!(self.target_gain_pct()));
        m.insert("overlap_pct".into(), json!(self.overlap_pct()));
        m
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn known_map(&self, i: usize) -> KnownMap<'_> {
        KnownMap::of(&self.vehicles[i].own, self.shared.as_ref())
    }

    /// The plan points vehicle `i` knows of the others, in vehicle order.
    pub fn known_paths(&self, i: usize) -> Vec<KnownPath> {
        match &self.shared {
            Some(_) => known_iter(&self.known_shared, Some(i)).copied().collect(),
            None => known_iter(&self.vehicles[i].known, None).copied().collect(),
        }
    }

    /// Whether the team shares one map (see [`crate::search::knowledge`]).
    pub fn shares_knowledge(&self) -> bool {
        self.shared.is_some()
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        (self.comms.sent, self.comms.dropped)
    }
}

/// The known plan points of `known`, skipping vehicle `skip`.
fn known_iter(
    known: &[Option<KnownPath>],
    skip: Option<usize>,
) -> impl Iterator<Item = &KnownPath> {
    known
        .iter()
        .enumerate()
        .filter(move |(j, _)| Some(*j) != skip)
        .filter_map(|(_, k)| k.as_ref())
}

/// Whether every vehicle's map is the shared map plus its own pending
/// visits: an ideal channel (no loss, range limit or jitter) and no decay.
pub fn shared_knowledge_applies(o: &SearchOptions) -> bool {
    let c = &o.comms;
    c.loss == 0.0 && c.range.is_none() && c.delay_jitter == 0 && o.map.decay == 0.0
}

/// How vehicles store what they know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knowledge {
    /// A shared map plus pending visits where that is exact, else dense maps.
    Auto,
    /// One dense map per vehicle, always (the reference for tests).
    Dense,
}

/// The shared map, the plan points everyone knows and their index.
type Shared<'a> = (&'a Grid, &'a [Option<KnownPath>], &'a PathIndex);

fn decide_and_sense(
    p: &Params,
    geometry: &GridGeometry,
    shared: Option<Shared<'_>>,
    v: &mut Vehicle,
) {
    if let OwnMap::Dense(map) = &mut v.own {
        map.refresh();
    }
    let next = match p.strategy {
        Strategy::Planner => {
            let origin = *v.plan.back().expect("q >= 1 keeps the plan non-empty");
            let d = match shared {
                Some((map, known, index)) => {
                    index.near(origin.pos, v.id, &mut v.near);
                    let others = v.near.iter().filter_map(|&j| known[j as usize].as_ref());
                    let map = KnownMap::of(&v.own, Some(map));
                    p.planner
                        .decide(&p.kin, &map, origin, others, &mut v.scratch)
                }
                None => {
                    let map = KnownMap::of(&v.own, None);
                    p.planner.decide(
                        &p.kin,
                        &map,
                        origin,
                        known_iter(&v.known, None),
                        &mut v.scratch,
                    )
                }
            };
            v.force = d.force;
            v.plan.push_back(d.chosen.pose);
            let mut sweep = v.spare.pop().unwrap_or_default();
            if v.scratch.take_chosen_sweep(&mut sweep) {
                v.plan_sweeps.push_back(Some(sweep));
            } else {
                v.spare.push(sweep);
                v.plan_sweeps.push_back(None);
            }
            v.plan.pop_front().expect("plan holds q + 1 poses")
        }
        Strategy::Random => {
            p.kin.candidates(v.pose, &mut v.cands);
            random_move(&p.kin, v.pose, &v.cands, &mut v.rng).pose
        }
        Strategy::Zamboni | Strategy::Lawnmower => {
            p.kin.candidates(v.pose, &mut v.cands);
            let z = v
                .pattern
                .as_mut()
                .expect("coverage vehicles have a pattern");
            z.next_move(&p.kin, v.pose, &v.cands)
        }
    };
    let from = v.pose.pos;
    // The planner's S1 rectangle for this move, from the same two points
    // with the same swath, is the footprint; otherwise it is computed here.
    let planned = if p.strategy == Strategy::Planner {
        v.plan_sweeps.pop_front().flatten()
    } else {
        None
    };
    match planned {
        Some(s) => {
            debug_assert_eq!(s, {
                let mut check = Spans::default();
                sweep_spans(geometry, from, next.pos, p.swath, &mut check);
                check
            });
            let old = std::mem::replace(&mut v.footprint, s);
            v.spare.push(old);
        }
        None => sweep_spans(geometry, from, next.pos, p.swath, &mut v.footprint),
    }
    v.sensed.clear();
    let sensed = &mut v.sensed;
    v.footprint
        .for_each_cell(geometry.cols, |c| sensed.push(c as u32));
    match &mut v.own {
        OwnMap::Dense(map) => {
            for (r, a, b) in v.footprint.iter() {
                map.visit_span(r, a, b);
            }
            v.outbox.extend_from_slice(&v.sensed);
        }
        OwnMap::Pending(pending) => pending.sense(&v.footprint),
    }
    v.last_move = (from, next.pos);
    v.pose = next;
}

/// Runs variant `variant` of `o` for `steps` steps.
pub fn run_variant(
    o: &SearchOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
) -> Result<VariantResult, crate::RunError> {
    let mut sim = SearchSim::new(o, variant, seed);
    let n = sim.vehicles.len();
    // Buffers grow with the steps actually run (no up-front allocation for
    // the full step count: an interrupted long run holds only what it did).
    let mut step_col = Vec::new();
    let mut unc = Vec::new();
    let mut gain = Vec::new();
    let mut overlap = Vec::new();
    // Step-major while running; transposed to vehicle-major at the end.
    let mut poses: Vec<[f64; 3]> = Vec::new();
    let dt_ns = (o.vehicles.dt * 1e9).round() as u64;
    let mut log = Vec::new();
    let mut trails = frames::Trails::new(n);
    let mut record = |sim: &SearchSim, log: &mut Vec<_>, trails: &mut frames::Trails| {
        let k = sim.step_index();
        step_col.push(k);
        unc.push(Some(sim.uncertainty_pct()));
        gain.push(sim.target_gain_pct());
        overlap.push(Some(sim.overlap_pct()));
        poses.extend(
            sim.vehicles
                .iter()
                .map(|v| [v.pose.pos.x, v.pose.pos.y, v.pose.heading]),
        );
        if ctl.log {
            let t = k * dt_ns;
            frames::agents(sim, t, trails, log);
            frames::metrics(sim, t, log);
            if k % o.record.map_every == 0 || k == steps {
                frames::search_map(sim, t, log);
            }
        }
    };
    record(&sim, &mut log, &mut trails);
    for _ in 0..steps {
        ctl.tick()?;
        sim.step();
        record(&sim, &mut log, &mut trails);
    }
    let len = step_col.len();
    let mut series = IndexMap::new();
    series.insert("step".into(), Column::Int(step_col));
    series.insert("uncertainty_pct".into(), Column::Float(unc));
    series.insert("target_gain_pct".into(), Column::Float(gain));
    series.insert("overlap_pct".into(), Column::Float(overlap));
    let mut final_metrics = sim.metrics();
    let (sent, dropped) = sim.message_counts();
    final_metrics.insert("messages_sent".into(), json!(sent));
    final_metrics.insert("messages_dropped".into(), json!(dropped));
    let mut traj = vec![0.0; n * len * 2];
    let mut headings = vec![0.0; n * len];
    for (at, p) in poses.iter().enumerate() {
        let (k, i) = (at / n, at % n);
        let dst = i * len + k;
        traj[2 * dst] = p[0];
        traj[2 * dst + 1] = p[1];
        headings[dst] = p[2];
    }
    let g = sim.geometry().clone();
    let mut arrays = IndexMap::new();
    arrays.insert(
        "trajectories".into(),
        Array {
            shape: vec![n, len, 2],
            data: traj,
        },
    );
    arrays.insert(
        "headings".into(),
        Array {
            shape: vec![n, len],
            data: headings,
        },
    );
    arrays.insert(
        "final_map".into(),
        Array {
            shape: vec![g.rows, g.cols],
            data: sim.team_map().values().to_vec(),
        },
    );
    Ok(VariantResult {
        name: variant.to_owned(),
        final_metrics,
        series,
        arrays,
        log,
    })
}
