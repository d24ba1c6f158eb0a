//! Discrete targets (section 2 of the chapter): targets placed by hand or
//! drawn with the seed, each with a priority, standing still or moving; a
//! sensor that reports a target inside its footprint with probability p_d
//! and a false alarm with probability p_fa per cell-visit; and each
//! vehicle's target map, the probability of a target per cell, updated by
//! Bayes' rule from its own looks.
//!
//! A variant without `[targets]` builds none of this and draws no random
//! number for it, so its results are those of a scenario that never heard
//! of targets.

pub mod options;
pub mod target_map;
pub mod truth;

pub use options::{
    CurrentField, DrawOptions, EngageOptions, MotionOptions, TargetSpec, TargetsOptions,
};
pub use target_map::{Sensor, TargetMap};
pub use truth::{Target, Truth};

use std::sync::Arc;

use crate::geom::Vec2;
use crate::map::GridGeometry;
use crate::rng::Stream;

use super::comms::Comms;
use super::options::CommsOptions;
use super::rivaling::KnownPath;

/// The priority a false alarm reports: the lowest a target has by default.
pub const FALSE_ALARM_PRIORITY: f64 = 1.0;

/// One look at one cell: whether it gave a report, and the priority the
/// report gave (the real target's, or [`FALSE_ALARM_PRIORITY`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Look {
    /// The cell looked at.
    pub cell: u32,
    /// The reported priority, where the look gave a report.
    pub report: Option<f64>,
}

/// Where a vehicle stands in its mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Searching (and, with SE1 or EC1, covering the targets it knows).
    Search,
    /// Committed to the target in `cell`, flying to engage it (E1).
    Engaging {
        /// The committed cell.
        cell: u32,
    },
    /// It engaged a target and stopped.
    Engaged,
    /// Out of fuel: it stopped, lost.
    Lost,
    /// At its reserve, flying back to base `base` (`engage.bases`).
    Returning {
        /// The base, by index.
        base: usize,
    },
    /// On base `base`, recharging until the end of step `until`: it
    /// neither moves nor senses.
    Recharging {
        /// The base, by index.
        base: usize,
        /// The step it resumes at.
        until: u64,
    },
}

/// One recharge: who landed where and when, and when it resumed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recharge {
    /// The step it landed at (completed).
    pub landed: u64,
    /// The vehicle.
    pub vehicle: usize,
    /// The base, by index.
    pub base: usize,
    /// The step it resumed at, once it has.
    pub resumed: Option<u64>,
}

/// How far a predicted target map's mass moves a step, in cells.
#[derive(Clone, Debug)]
enum Shift {
    /// The same for every cell (a uniform current).
    Uniform([f64; 2]),
    /// Each cell's own (a current field), row-major.
    Field(Arc<Vec<[f64; 2]>>),
}

/// One engagement: who engaged what, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Engagement {
    /// The step it completed.
    pub step: u64,
    /// The engaging vehicle.
    pub vehicle: usize,
    /// The cell it had committed to.
    pub cell: u32,
    /// The real target within the radius (the nearest), if any.
    pub target: Option<usize>,
    /// Whether another vehicle had engaged that target before.
    pub duplicate: bool,
}

/// What a target message carries: the sender's looks since its last
/// message, and the cell it committed to, once.
#[derive(Clone, Debug, Default)]
pub struct TargetMessage {
    /// Looks, in the order made.
    pub looks: Vec<Look>,
    /// A new commitment: the cell, and the step it was made at.
    pub commit: Option<(u32, u64)>,
}

/// What one vehicle knows of the targets: its target map and the cells it
/// has had reports from, its own looks and those it heard of; the
/// commitments of others it heard of; its fuel and its mode.
#[derive(Clone, Debug)]
pub struct VehicleTargets {
    map: TargetMap,
    /// (cell, highest priority reported there), sorted by cell.
    reported: Vec<(u32, f64)>,
    /// Its own looks since its last message.
    pending: Vec<Look>,
    /// (cell, vehicle) commitments of others, sorted.
    claims: Vec<(u32, usize)>,
    /// A commitment not yet announced: the cell and the step.
    announce: Option<(u32, u64)>,
    /// The step it committed at, while engaging.
    committed_at: u64,
    fuel: Option<f64>,
    mode: Mode,
    /// The committed cell's centre, while engaging.
    goal: Option<Vec2>,
    shared_priority: f64,
}

impl VehicleTargets {
    /// Its target map.
    pub fn map(&self) -> &TargetMap {
        &self.map
    }

    /// The cells it has had reports from, with the highest priority
    /// reported in each, sorted by cell.
    pub fn reported(&self) -> &[(u32, f64)] {
        &self.reported
    }

    /// Its mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Whether it moves and senses now (not engaged, lost or recharging).
    pub fn active(&self) -> bool {
        matches!(
            self.mode,
            Mode::Search | Mode::Engaging { .. } | Mode::Returning { .. }
        )
    }

    /// The base it flies back to, while returning.
    pub fn returning_to(&self) -> Option<Vec2> {
        match self.mode {
            Mode::Returning { .. } => self.goal,
            _ => None,
        }
    }

    /// Fuel left, where the scenario sets a budget.
    pub fn fuel(&self) -> Option<f64> {
        self.fuel
    }

    /// The centre of the cell it committed to, while engaging; its base,
    /// while returning (E1's goal either way).
    pub fn goal(&self) -> Option<Vec2> {
        self.goal
    }

    /// Whether another vehicle has committed to `cell` (as far as this one
    /// has heard) and its priority `priority` does not warrant a second.
    pub fn left_to_others(&self, cell: u32, priority: f64) -> bool {
        priority < self.shared_priority && self.claims.binary_search_by_key(&cell, |c| c.0).is_ok()
    }

    fn reported_priority(&self, cell: u32) -> f64 {
        self.reported
            .binary_search_by_key(&cell, |r| r.0)
            .map_or(0.0, |at| self.reported[at].1)
    }

    fn claim(&mut self, cell: u32, vehicle: usize) {
        if let Err(at) = self.claims.binary_search(&(cell, vehicle)) {
            self.claims.insert(at, (cell, vehicle));
        }
    }

    fn apply(&mut self, sensor: Sensor, look: Look) {
        self.map
            .look(sensor, look.cell as usize, look.report.is_some());
        if let Some(priority) = look.report {
            match self.reported.binary_search_by_key(&look.cell, |r| r.0) {
                Ok(at) => self.reported[at].1 = self.reported[at].1.max(priority),
                Err(at) => self.reported.insert(at, (look.cell, priority)),
            }
        }
    }
}

/// The targets of one variant in progress and what each vehicle knows of
/// them. Vehicles share their looks through the scenario's comms model
/// (T_c, delay, jitter, range, loss) on a channel of their own, with its
/// own stream: what the target messages meet does not change what the map
/// messages meet, so a scenario's search results are the same with or
/// without targets.
#[derive(Clone, Debug)]
pub struct TargetWorld {
    truth: Truth,
    sensor: Sensor,
    diffusion: f64,
    /// `targets.predict`: each step's shift of the target maps (cells, x
    /// and y: one for every cell, or each cell's with a current field) and
    /// the diffusion rate of the drift's random part.
    predict: Option<(Shift, f64)>,
    confirm: f64,
    vehicles: Vec<VehicleTargets>,
    /// One detection stream per vehicle, so the draws do not depend on the
    /// order or the threads vehicles decide on.
    streams: Vec<Stream>,
    comms: Comms<Arc<TargetMessage>>,
    geometry: GridGeometry,
    /// Engagement and fuel, where the scenario has `[engage]`.
    engage: Option<Engage>,
    /// Per target, the vehicles that engaged it, in order.
    engaged_by: Vec<Vec<usize>>,
    engagements: Vec<Engagement>,
    /// Every recharge so far, in order (`engage.bases`).
    recharges: Vec<Recharge>,
    /// (cell, target) for every target, sorted: which targets a look sees.
    by_cell: Vec<(usize, usize)>,
    /// Per target, the step at which a vehicle first reported it.
    detected_at: Vec<Option<u64>>,
    false_alarms: u64,
    scratch: Vec<f64>,
}

/// The fuel and engagement rules of a variant.
#[derive(Clone, Debug)]
struct Engage {
    burn: f64,
    turn_burn: f64,
    reserve: f64,
    radius: f64,
    /// A report this close to the goal moves the goal to it.
    track: f64,
    /// E1 is weighted: fuel switches the goal to engagement.
    e1: bool,
    /// EC1 is weighted: commitments avoid targets others committed to.
    ec1: bool,
    /// The full budget, restored by a recharge.
    fuel: f64,
    /// `engage.bases` and `engage.recharge_steps`.
    bases: Vec<Vec2>,
    recharge_steps: u64,
}

/// Which engagement sub-goals a variant weights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SubGoals {
    /// E1: fuel switches the goal to engaging a target.
    pub e1: bool,
    /// EC1: engage with minimum overlap.
    pub ec1: bool,
}

/// The world a variant's targets live in: the map layout, the swath (the
/// default engagement radius is half of it) and the comms model.
#[derive(Clone, Copy, Debug)]
pub struct Setting<'a> {
    /// The map layout.
    pub geometry: &'a GridGeometry,
    /// The sensor swath W.
    pub swath: f64,
    /// The comms model the target messages use.
    pub comms: &'a CommsOptions,
    /// In an irregular region, which cells lie in it (a target map holds
    /// no probability outside it at the start).
    pub inside: Option<&'a [bool]>,
}

impl TargetWorld {
    /// The targets of `o` for `vehicles` vehicles of variant `variant` under
    /// `seed`, with fuel and engagement by `engage` and the variant's
    /// `goals`; `prior` weighs where drawn targets fall (empty: uniformly).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        o: &TargetsOptions,
        engage: Option<&EngageOptions>,
        goals: SubGoals,
        at: Setting<'_>,
        prior: &[f64],
        seed: u64,
        variant: &str,
        vehicles: usize,
    ) -> Self {
        let (g, comms) = (at.geometry, at.comms);
        let truth = Truth::new(o, g, prior, seed);
        let detected_at = vec![None; truth.targets.len()];
        let mut map = TargetMap::uniform(g.len(), o.initial_probability);
        if let Some(inside) = at.inside {
            map.clear_outside(inside);
        }
        let own = VehicleTargets {
            map,
            reported: Vec::new(),
            pending: Vec::new(),
            claims: Vec::new(),
            announce: None,
            committed_at: 0,
            fuel: engage.map(|e| e.fuel),
            mode: Mode::Search,
            goal: None,
            shared_priority: engage
                .and_then(|e| e.shared_priority)
                .unwrap_or(f64::INFINITY),
        };
        let engaged_by = vec![Vec::new(); truth.targets.len()];
        let mut w = Self {
            truth,
            sensor: Sensor {
                p_d: o.p_d,
                p_fa: o.p_fa,
            },
            diffusion: o.diffusion,
            predict: match &o.motion {
                // A normal step of sd s per axis adds s^2 of variance a
                // step; diffusing at rate r adds r / 2 cell^2 per axis.
                &MotionOptions::Drift {
                    current,
                    diffusion,
                    ref field,
                } if o.predict => {
                    let cell = g.cell;
                    let shift = match field.as_ref().and_then(|f| f.on(g, current)) {
                        Some(v) => Shift::Field(Arc::new(
                            v.iter().map(|c| [c[0] / cell, c[1] / cell]).collect(),
                        )),
                        None => Shift::Uniform([current[0] / cell, current[1] / cell]),
                    };
                    Some((
                        shift,
                        (2.0 * diffusion * diffusion / (cell * cell)).min(1.0),
                    ))
                }
                _ => None,
            },
            confirm: o.confirm,
            vehicles: vec![own; vehicles],
            streams: (0..vehicles)
                .map(|i| Stream::derive(seed, &format!("detect/{variant}"), i as u64))
                .collect(),
            comms: Comms::from_options(comms, Stream::derive(seed, "comms/targets", 0)),
            engage: engage.map(|e| Engage {
                burn: e.burn,
                turn_burn: e.turn_burn,
                reserve: e.reserve,
                radius: e.radius.unwrap_or(at.swath / 2.0),
                track: e.track.unwrap_or(at.swath),
                e1: goals.e1,
                ec1: goals.ec1,
                fuel: e.fuel,
                bases: e.bases.iter().map(|b| Vec2::new(b[0], b[1])).collect(),
                recharge_steps: e.recharge_steps.unwrap_or(0),
            }),
            recharges: Vec::new(),
            engaged_by,
            engagements: Vec::new(),
            geometry: g.clone(),
            by_cell: Vec::new(),
            detected_at,
            false_alarms: 0,
            scratch: Vec::new(),
        };
        w.index(g);
        w
    }

    fn index(&mut self, g: &GridGeometry) {
        let mut cells = Vec::new();
        self.truth.cells(g, &mut cells);
        self.by_cell.clear();
        self.by_cell
            .extend(cells.into_iter().enumerate().map(|(t, c)| (c, t)));
        self.by_cell.sort_unstable();
    }

    /// Delivers the target messages due at the start of step `now`: each
    /// receiver applies the sender's looks to its own target map.
    pub fn deliver(&mut self, now: u64) {
        let ec1 = self.engage.as_ref().is_some_and(|e| e.ec1);
        for m in self.comms.due(now) {
            let v = &mut self.vehicles[m.receiver];
            for &look in &m.cells.looks {
                v.apply(self.sensor, look);
            }
            if let Some((cell, at)) = m.cells.commit {
                v.claim(cell, m.sender);
                // EC1: of two vehicles after one target, the one that
                // committed later (or, at the same step, the higher id)
                // gives it up and chooses again.
                let mine = v.mode == Mode::Engaging { cell };
                if ec1 && mine && (at, m.sender) < (v.committed_at, m.receiver) {
                    let priority = v.reported_priority(cell);
                    if v.left_to_others(cell, priority) {
                        v.mode = Mode::Search;
                        v.goal = None;
                    }
                }
            }
        }
    }

    /// Vehicle `i` looks at the cells it sensed (each once) during the
    /// step that completes step `step`: each target in a sensed cell is
    /// reported with probability p_d, each sensed cell without a target
    /// gives a false alarm with probability p_fa, and the vehicle's target
    /// map takes every look by Bayes' rule.
    pub fn look(&mut self, i: usize, sensed: &[u32], step: u64) {
        let share = self.streams.len() > 1;
        let rng = &mut self.streams[i];
        let v = &mut self.vehicles[i];
        for &c in sensed {
            let cell = c as usize;
            let from = self.by_cell.partition_point(|&(x, _)| x < cell);
            let mut report = None;
            let mut any = false;
            for &(x, t) in &self.by_cell[from..] {
                if x != cell {
                    break;
                }
                any = true;
                if rng.chance(self.sensor.p_d) {
                    let p = self.truth.targets[t].priority;
                    report = Some(report.map_or(p, |r: f64| r.max(p)));
                    self.detected_at[t].get_or_insert(step);
                }
            }
            if !any && rng.chance(self.sensor.p_fa) {
                report = Some(FALSE_ALARM_PRIORITY);
                self.false_alarms += 1;
            }
            let look = Look { cell: c, report };
            v.apply(self.sensor, look);
            if share {
                v.pending.push(look);
            }
            // A committed vehicle follows its target: a report near the
            // goal is the target where it is now.
            if let (Some(e), Some(goal), Some(_), Mode::Engaging { .. }) =
                (&self.engage, v.goal, report, v.mode)
            {
                let at = self.geometry.center(cell);
                if (at - goal).norm() <= e.track {
                    v.goal = Some(at);
                    v.mode = Mode::Engaging { cell: c };
                }
            }
        }
    }

    /// After step `now` (steps completed): each vehicle due to send
    /// (`due[i]`: still flying, and at its T_c), at `positions[i]`, sends
    /// its looks since its last message to the others.
    pub fn broadcast(&mut self, now: u64, positions: &[Vec2], due: &[bool]) {
        if self.vehicles.len() < 2 {
            return;
        }
        let nowhere = KnownPath {
            point: Vec2::zeros(),
            heading: 0.0,
        };
        for (i, pos) in positions.iter().enumerate() {
            if !due[i] {
                continue;
            }
            let v = &mut self.vehicles[i];
            let m = Arc::new(TargetMessage {
                looks: std::mem::take(&mut v.pending),
                commit: v.announce.take(),
            });
            self.comms.broadcast(now, i, *pos, m, nowhere, positions);
        }
    }

    /// Vehicle `i` has moved to `pos`, turning by `turn` radians, in the
    /// step that completes step `step`: it burns fuel; a committed vehicle
    /// within the radius of its target engages it and stops; one out of
    /// fuel stops, lost; with E1, one at its reserve commits to the
    /// highest-priority, most certain target it holds a track on (with EC1,
    /// not one another has committed to, unless its priority warrants it).
    pub fn after_move(&mut self, i: usize, pos: Vec2, turn: f64, step: u64, g: &GridGeometry) {
        let Some(e) = &self.engage else { return };
        let v = &mut self.vehicles[i];
        if !v.active() {
            return;
        }
        if let Some(f) = &mut v.fuel {
            *f = (*f - e.burn - e.turn_burn * turn.abs()).max(0.0);
        }
        if let (Mode::Engaging { cell }, Some(goal)) = (v.mode, v.goal) {
            if (pos - goal).norm() <= e.radius {
                let target = self
                    .truth
                    .targets
                    .iter()
                    .enumerate()
                    .map(|(t, x)| (t, (x.pos - pos).norm()))
                    .filter(|&(_, d)| d <= e.radius)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(t, _)| t);
                let duplicate = target.is_some_and(|t| !self.engaged_by[t].is_empty());
                if let Some(t) = target {
                    self.engaged_by[t].push(i);
                }
                self.engagements.push(Engagement {
                    step,
                    vehicle: i,
                    cell,
                    target,
                    duplicate,
                });
                v.mode = Mode::Engaged;
                v.goal = None;
                return;
            }
        }
        if let (Mode::Returning { base }, Some(goal)) = (v.mode, v.goal) {
            if (pos - goal).norm() <= e.radius {
                v.mode = Mode::Recharging {
                    base,
                    until: step + e.recharge_steps,
                };
                v.goal = None;
                self.recharges.push(Recharge {
                    landed: step,
                    vehicle: i,
                    base,
                    resumed: None,
                });
                return;
            }
        }
        if v.fuel.is_some_and(|f| f <= 0.0) {
            v.mode = Mode::Lost;
            v.goal = None;
            return;
        }
        if e.e1 && v.mode == Mode::Search && v.fuel.is_some_and(|f| f <= e.reserve) {
            let confirm = self.confirm;
            let best = v
                .reported
                .iter()
                .filter(|&&(c, _)| v.map.get(c as usize) >= confirm)
                .filter(|&&(c, pr)| !(e.ec1 && v.left_to_others(c, pr)))
                .map(|&(c, pr)| (c, pr, v.map.get(c as usize)))
                // Highest priority, then most certain, then the lowest cell.
                .max_by(|a, b| {
                    a.1.total_cmp(&b.1)
                        .then(a.2.total_cmp(&b.2))
                        .then(b.0.cmp(&a.0))
                });
            if let Some((cell, _, _)) = best {
                v.mode = Mode::Engaging { cell };
                v.goal = Some(g.center(cell as usize));
                v.announce = Some((cell, step));
                v.committed_at = step;
            }
        }
        // Not committed to a target: back to the nearest base (the lowest
        // index of those as near), to recharge.
        if !e.bases.is_empty() && v.mode == Mode::Search && v.fuel.is_some_and(|f| f <= e.reserve) {
            let (base, at) = e
                .bases
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - pos).norm().total_cmp(&(b.1 - pos).norm()))
                .map(|(k, b)| (k, *b))
                .expect("bases is not empty");
            v.mode = Mode::Returning { base };
            v.goal = Some(at);
        }
    }

    /// Every recharge so far, in order of landing.
    pub fn recharges(&self) -> &[Recharge] {
        &self.recharges
    }

    /// Whether the variant has recharging bases (`engage.bases`).
    pub fn has_bases(&self) -> bool {
        self.engage.as_ref().is_some_and(|e| !e.bases.is_empty())
    }

    /// The start of step `step`: vehicles whose recharge is over resume
    /// searching with a full budget; their ids, into `out` (cleared).
    pub fn resume(&mut self, step: u64, out: &mut Vec<usize>) {
        out.clear();
        let Some(e) = &self.engage else { return };
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            if let Mode::Recharging { until, .. } = v.mode {
                if until <= step {
                    v.mode = Mode::Search;
                    v.fuel = Some(e.fuel);
                    out.push(i);
                    if let Some(r) = self
                        .recharges
                        .iter_mut()
                        .rev()
                        .find(|r| r.vehicle == i && r.resumed.is_none())
                    {
                        r.resumed = Some(step);
                    }
                }
            }
        }
    }

    /// Every engagement so far, in order.
    pub fn engagements(&self) -> &[Engagement] {
        &self.engagements
    }

    /// Real targets engaged at least once.
    pub fn engaged(&self) -> u64 {
        self.engaged_by.iter().filter(|b| !b.is_empty()).count() as u64
    }

    /// Engagements of a target some vehicle had engaged before.
    pub fn duplicate_engagements(&self) -> u64 {
        self.engagements.iter().filter(|e| e.duplicate).count() as u64
    }

    /// Vehicles lost (out of fuel, or lost by [`TargetWorld::lose`]).
    pub fn lost(&self) -> u64 {
        self.vehicles
            .iter()
            .filter(|v| v.mode == Mode::Lost)
            .count() as u64
    }

    /// Vehicle `i` is lost to something else (a scheduled loss, the
    /// hazard): it stops, whatever it was doing.
    pub fn lose(&mut self, i: usize) {
        let v = &mut self.vehicles[i];
        if v.active() || matches!(v.mode, Mode::Recharging { .. }) {
            v.mode = Mode::Lost;
            v.goal = None;
        }
    }

    /// The least fuel any vehicle has left, where fuel is set.
    pub fn fuel_left_min(&self) -> Option<f64> {
        self.vehicles.iter().filter_map(|v| v.fuel).reduce(f64::min)
    }

    /// The end of a step: the targets move and, where they can, every
    /// target map diffuses.
    pub fn end_step(&mut self, g: &GridGeometry) {
        if !self.truth.moves() {
            return;
        }
        self.truth.step();
        self.index(g);
        for v in &mut self.vehicles {
            // Predicted: carried and spread as the drift moves targets,
            // before the next looks update it.
            if let Some((shift, spread)) = &self.predict {
                match shift {
                    Shift::Uniform(s) => v.map.advect(g, *s, &mut self.scratch),
                    Shift::Field(s) => v.map.advect_field(g, s, &mut self.scratch),
                }
                v.map.diffuse(g, *spread, &mut self.scratch);
            }
            v.map.diffuse(g, self.diffusion, &mut self.scratch);
        }
    }

    /// The real targets.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// What vehicle `i` knows of the targets.
    pub fn vehicle(&self, i: usize) -> &VehicleTargets {
        &self.vehicles[i]
    }

    /// Vehicle `i`'s target map.
    pub fn map(&self, i: usize) -> &TargetMap {
        &self.vehicles[i].map
    }

    /// How many targets some vehicle has reported.
    pub fn detected(&self) -> u64 {
        self.detected_at.iter().filter(|d| d.is_some()).count() as u64
    }

    /// Per target, the step it was first reported at.
    pub fn detected_at(&self) -> &[Option<u64>] {
        &self.detected_at
    }

    /// Reports from cells without a target, so far.
    pub fn false_alarms(&self) -> u64 {
        self.false_alarms
    }

    /// The step of the first report of a real target.
    pub fn first_detection_step(&self) -> Option<u64> {
        self.detected_at.iter().flatten().min().copied()
    }

    /// Target messages sent and dropped so far (one per receiver).
    pub fn message_counts(&self) -> (u64, u64) {
        (self.comms.sent, self.comms.dropped)
    }

    /// The cells vehicle `i` holds a target in with probability at least
    /// `confirm`: its tracks.
    pub fn tracks(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let confirm = self.confirm;
        self.vehicles[i]
            .map
            .values()
            .iter()
            .enumerate()
            .filter(move |(_, &p)| p >= confirm)
            .map(|(c, _)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world_of(
        o: &TargetsOptions,
        comms: &CommsOptions,
        g: &GridGeometry,
        n: usize,
    ) -> TargetWorld {
        let at = Setting {
            geometry: g,
            swath: 8.0,
            comms,
            inside: None,
        };
        TargetWorld::new(o, None, SubGoals::default(), at, &[], 0, "v", n)
    }

    fn world(p_d: f64, p_fa: f64, list: &[(f64, f64)]) -> (TargetWorld, GridGeometry) {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut o: TargetsOptions = toml::from_str("").unwrap();
        o.p_d = p_d;
        o.p_fa = p_fa;
        o.initial_probability = 0.5;
        o.list = list
            .iter()
            .map(|&(x, y)| TargetSpec {
                x,
                y,
                priority: 1.0,
                velocity: None,
            })
            .collect();
        let comms = CommsOptions::default();
        (world_of(&o, &comms, &g, 2), g)
    }

    #[test]
    fn a_perfect_sensor_finds_what_it_looks_at_and_nothing_else() {
        let (mut w, _) = world(1.0, 0.0, &[(2.5, 3.5), (7.5, 7.5)]);
        // Cell (2, 3) = 32 holds the first target; 33 and 34 are empty.
        w.look(0, &[32, 33, 34], 4);
        assert_eq!(w.detected(), 1);
        assert_eq!(w.detected_at(), &[Some(4), None]);
        assert_eq!(w.first_detection_step(), Some(4));
        assert_eq!(w.false_alarms(), 0);
        assert_eq!(w.map(0).get(32), 1.0);
        assert_eq!(w.map(0).get(33), 0.0);
        assert_eq!(w.tracks(0).collect::<Vec<_>>(), vec![32]);
        // Vehicle 1 looked nowhere: its map is the prior.
        assert_eq!(w.map(1).get(32), 0.5);
        // A later report keeps the first step.
        w.look(1, &[32], 9);
        assert_eq!(w.detected_at()[0], Some(4));
    }

    #[test]
    fn every_look_at_an_empty_cell_is_a_false_alarm_when_p_fa_is_one() {
        let (mut w, _) = world(0.5, 1.0, &[]);
        w.look(0, &[1, 2, 3], 1);
        w.look(1, &[1], 2);
        assert_eq!(w.false_alarms(), 4);
        assert_eq!(w.detected(), 0);
        assert_eq!(w.first_detection_step(), None);
        // p_fa = 1: a report says nothing, p = 0.5 * 0.5 / (0.25 + 0.5).
        assert!((w.map(0).get(1) - 0.25 / 0.75).abs() < 1e-15);
    }

    #[test]
    fn looks_reach_the_others_through_the_comms_model() {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut o: TargetsOptions =
            toml::from_str("list = [{ x = 2.5, y = 3.5, priority = 3 }]").unwrap();
        o.p_d = 1.0;
        o.p_fa = 0.0;
        let mut comms = CommsOptions {
            delay: 2,
            ..CommsOptions::default()
        };
        let positions = [Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(50.0, 0.0)];
        comms.range = Some(10.0);
        let mut w = world_of(&o, &comms, &g, 3);
        w.look(0, &[32, 33], 3);
        assert_eq!(w.vehicle(0).reported(), &[(32, 3.0)]);
        // Nobody due: nothing sent.
        w.broadcast(4, &positions, &[false; 3]);
        assert_eq!(w.message_counts(), (0, 0));
        // Step 5 ends with an exchange; vehicle 2 is out of range.
        w.broadcast(5, &positions, &[true; 3]);
        assert_eq!(w.message_counts(), (6, 4), "2 -> 0, 2 -> 1, 0 -> 2, 1 -> 2");
        w.deliver(6);
        assert_eq!(w.map(1).get(32), 0.01, "delivered 2 steps later, not 1");
        w.deliver(7);
        assert_eq!(w.map(1).get(32), 1.0);
        assert_eq!(w.map(1).get(33), 0.0);
        assert_eq!(w.vehicle(1).reported(), &[(32, 3.0)]);
        assert_eq!(w.map(2).get(32), 0.01);
        assert!(w.vehicle(2).reported().is_empty());
        // Each look is sent once: the next exchange carries nothing old.
        w.broadcast(10, &positions, &[true; 3]);
        w.deliver(12);
        assert_eq!(w.vehicle(1).reported(), &[(32, 3.0)]);
        // Everything lost: nothing arrives.
        comms.loss = 1.0;
        let mut w = world_of(&o, &comms, &g, 3);
        w.look(0, &[32], 1);
        w.broadcast(5, &positions, &[true; 3]);
        w.deliver(100);
        assert_eq!(w.map(1).get(32), 0.01);
    }

    fn engaging_world(ec1: bool) -> (TargetWorld, GridGeometry) {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut o: TargetsOptions = toml::from_str(
            "list = [{ x = 2.5, y = 3.5, priority = 3 }, { x = 7.5, y = 7.5, priority = 1 }]",
        )
        .unwrap();
        o.p_d = 1.0;
        o.p_fa = 0.0;
        let e: EngageOptions = toml::from_str("fuel = 4\nreserve = 3\nradius = 1").unwrap();
        let comms = CommsOptions {
            period: 1,
            ..CommsOptions::default()
        };
        let at = Setting {
            geometry: &g,
            swath: 8.0,
            comms: &comms,
            inside: None,
        };
        let goals = SubGoals { e1: true, ec1 };
        (TargetWorld::new(&o, Some(&e), goals, at, &[], 0, "v", 3), g)
    }

    #[test]
    fn fuel_commitment_engagement_duplicates_and_losses() {
        let (mut w, g) = engaging_world(false);
        let far = Vec2::new(9.0, 0.0);
        // Vehicles 0 and 1 see both targets; vehicle 2 sees nothing.
        w.look(0, &[32, 77], 1);
        w.look(1, &[32, 77], 1);
        w.after_move(0, far, 0.0, 1, &g);
        assert_eq!(w.vehicle(0).fuel(), Some(3.0));
        // At the reserve: committed to the priority-3 target in cell 32.
        assert_eq!(w.vehicle(0).mode(), Mode::Engaging { cell: 32 });
        assert_eq!(w.vehicle(0).goal(), Some(Vec2::new(2.5, 3.5)));
        w.after_move(1, far, 0.0, 1, &g);
        assert_eq!(w.vehicle(1).mode(), Mode::Engaging { cell: 32 });
        // Within the radius of the cell centre: engaged, stopped.
        w.after_move(0, Vec2::new(2.0, 3.0), 0.0, 2, &g);
        assert_eq!(w.vehicle(0).mode(), Mode::Engaged);
        assert!(!w.vehicle(0).active());
        w.after_move(1, Vec2::new(3.0, 4.0), 0.0, 3, &g);
        assert_eq!(
            w.engagements(),
            &[
                Engagement {
                    step: 2,
                    vehicle: 0,
                    cell: 32,
                    target: Some(0),
                    duplicate: false
                },
                Engagement {
                    step: 3,
                    vehicle: 1,
                    cell: 32,
                    target: Some(0),
                    duplicate: true
                },
            ]
        );
        assert_eq!((w.engaged(), w.duplicate_engagements()), (1, 1));
        // Vehicle 2 holds no track: it searches on until its fuel is gone.
        for k in 1..=3 {
            w.after_move(2, far, 0.0, k, &g);
            assert_eq!(w.vehicle(2).mode(), Mode::Search);
        }
        w.after_move(2, far, 0.0, 4, &g);
        assert_eq!(w.vehicle(2).mode(), Mode::Lost);
        assert_eq!(w.lost(), 1);
        assert_eq!(w.fuel_left_min(), Some(0.0));
        // A stopped vehicle burns nothing more.
        w.after_move(0, far, 1.0, 5, &g);
        assert_eq!(w.vehicle(0).fuel(), Some(2.0));
    }

    #[test]
    fn with_ec1_the_later_commitment_yields_and_takes_the_next_target() {
        let (mut w, g) = engaging_world(true);
        let far = [Vec2::new(9.0, 0.0); 3];
        w.look(0, &[32, 77], 1);
        w.look(1, &[32, 77], 1);
        // Both reach the reserve at step 1 and commit to cell 32 before
        // either hears of the other.
        w.after_move(0, far[0], 0.0, 1, &g);
        w.after_move(1, far[1], 0.0, 1, &g);
        assert_eq!(w.vehicle(1).mode(), Mode::Engaging { cell: 32 });
        w.broadcast(1, &far, &[true; 3]);
        w.deliver(1);
        // Same step: the higher id yields, then commits to what is left.
        assert_eq!(w.vehicle(0).mode(), Mode::Engaging { cell: 32 });
        assert_eq!(w.vehicle(1).mode(), Mode::Search);
        w.after_move(1, far[1], 0.0, 2, &g);
        assert_eq!(w.vehicle(1).mode(), Mode::Engaging { cell: 77 });
    }
}
