//! A multi-agent learning environment over one search variant: fixed-size
//! observations for every vehicle, actions as candidate indices, a team
//! reward, and [`VecEnv`], many copies stepped at once on a thread pool
//! (coop-py's `coop.env` wraps both in the PettingZoo and Gymnasium APIs).
//!
//! It drives the variant through [`SearchSim::observe_into`] and
//! [`SearchSim::step_with`], the same seam a Python policy uses, so an agent
//! that plays the planner's choice reproduces the planner bit for bit.
//!
//! Each step, for vehicle i (rows in id order, whether it learns or not):
//! - `patch` (P, P): its own map's certainty around the pose it chooses
//!   from, rotated into its heading: row 0 lies ahead, column 0 to its left,
//!   cells `patch_cell` apart, centred on the pose; 0 outside the region;
//! - `pose` (3): x, y, heading (radians) of that pose;
//! - `others` (K, 4): the plan points it knows of the others within
//!   `others_range`, nearest first (ties by id): ahead and left offsets in
//!   its own frame, their heading relative to its own, and the distance;
//!   `others_mask` (K) marks the rows filled;
//! - `raw_terms`, `terms` (m, T): the candidates' cost terms, raw and
//!   normalised as the planner normalises them, 0 for infeasible ones;
//! - `action_mask` (m): the candidates the boundary rule allows;
//! - `planner_action`: the planner's choice (the argmax of J with its tie
//!   rule), -1 where no candidate is feasible.
//!
//! The reward, shared by the team, is each step's reduction of the team's
//! uncertainty (percentage points of the region), or with
//! [`Reward::TargetGain`] its gain in target probability found (points).
//! An episode is truncated at `steps`; a vehicle is terminated when it
//! stops moving for good (lost, or engaged on a target).

use std::path::PathBuf;
use std::sync::Arc;

use rayon::prelude::*;

use super::{check_seed, RunError};
use crate::geom::wrap_angle;
use crate::record::{RunResult, VariantResult};
use crate::scenario::Scenario;

use crate::search::knowledge::CellScratch;
use crate::search::observe::Observation;
use crate::search::options::{SearchOptions, Strategy};
use crate::search::sim::{Prior, SearchSim};

use super::search::Recorder;
use crate::map::{AnyMap, MAGIC};

mod batch;
mod config;
mod out;

pub use batch::*;
pub use config::*;
pub use out::*;

/// One environment: a driven search variant and its episode.
#[derive(Debug)]
pub struct SearchEnv {
    scenario: Scenario,
    variant: String,
    config: EnvConfig,
    layout: Layout,
    sim: SearchSim,
    seed: u64,
    /// The score the reward differences (uncertainty or gain, points).
    score: f64,
    obs: Observation,
    /// Whether `obs` is the current step's.
    observed: bool,
    actions: Vec<i64>,
    recorder: Option<Recorder>,
    /// This episode's number, from 1 (an episode replaced before its first
    /// step is not counted), for log names.
    episode: u64,
    /// The map's set-up, shared by a batch's copies.
    prior: Arc<Prior<AnyMap>>,
    /// This copy's index in a batch (log names).
    index: usize,
    scratch: Scratch,
    /// How far a step reads the map ([`SearchSim::prefetch`]'s `ahead`,
    /// `spread` and `around`).
    reach: [f64; 3],
}

/// Buffers reused by every step's observation.
#[derive(Debug, Default)]
struct Scratch {
    /// The patch's cells (row, column; `u32::MAX` outside).
    cells: Vec<[u32; 2]>,
    /// For reading their certainties.
    cell: CellScratch,
    /// The patch's column offsets.
    offsets: Vec<[f64; 2]>,
    /// The others a vehicle knows of: distance and id.
    near: Vec<(f64, usize)>,
}

/// The cells of a `p` x `p` patch `s` apart about (x, y) heading
/// (sin, cos), into `out`: row r lies (half - r) cells ahead, column c
/// (half - c) to the left, half = (p - 1) / 2. Each is the row and column
/// of the map cell holding the point, or a row of `u32::MAX` outside the
/// region. `UNIT`: the cells are of side 1 (dividing by it, which changes
/// nothing, is skipped). `offsets` is scratch.
fn patch_cells<const UNIT: bool>(
    g: &crate::map::GridGeometry,
    [x, y, sin, cos]: [f64; 4],
    p: usize,
    s: f64,
    offsets: &mut Vec<[f64; 2]>,
    out: &mut [[u32; 2]],
) {
    let (w, h, cell) = (g.width(), g.height(), g.cell);
    let (last_col, last_row) = ((g.cols - 1) as u32, (g.rows - 1) as u32);
    let half = (p as f64 - 1.0) / 2.0;
    // Each column's offsets, the same for every row.
    offsets.clear();
    offsets.extend((0..p).map(|c| {
        let left = (half - c as f64) * s;
        [left * sin, left * cos]
    }));
    // Each point's coordinates are monotonic in its row and, apart, in its
    // column (each is one rounded product or sum of such), so when the four
    // corners lie inside the region every point does: the usual case, far
    // from the edges, needs no test and no clamp below zero.
    let ahead_of = |r: usize| (half - r as f64) * s;
    let inside_at = |r: usize, c: usize| {
        let ahead = ahead_of(r);
        let (bx, by) = (x + ahead * cos, y + ahead * sin);
        let [ls, lc] = offsets[c];
        let (px, py) = (bx - ls, by + lc);
        (px >= 0.0) & (px < w) & (py >= 0.0) & (py < h)
    };
    let corners = [(0, 0), (0, p - 1), (p - 1, 0), (p - 1, p - 1)];
    if corners.iter().all(|&(r, c)| inside_at(r, c)) {
        let (last_col, last_row) = (f64::from(last_col), f64::from(last_row));
        // floor(v) for 0 <= v < 2^51, as an integer in the low mantissa
        // bits of MAGIC + floor(v); then at most `last`.
        let floor_to = |v: f64, last: f64| {
            let m = v + MAGIC;
            let m = if m - MAGIC > v { m - 1.0 } else { m };
            let m = if m - MAGIC > last { last + MAGIC } else { m };
            m.to_bits() as u32
        };
        for (r, row) in out.chunks_exact_mut(p).enumerate() {
            let ahead = ahead_of(r);
            let (bx, by) = (x + ahead * cos, y + ahead * sin);
            for (rc, &[ls, lc]) in row.iter_mut().zip(offsets.iter()) {
                let (px, py) = (bx - ls, by + lc);
                let (cx, cy) = if UNIT {
                    (px, py)
                } else {
                    (px / cell, py / cell)
                };
                *rc = [floor_to(cy, last_row), floor_to(cx, last_col)];
            }
        }
        return;
    }
    for (r, row) in out.chunks_exact_mut(p).enumerate() {
        let ahead = ahead_of(r);
        let (bx, by) = (x + ahead * cos, y + ahead * sin);
        for (rc, &[ls, lc]) in row.iter_mut().zip(offsets.iter()) {
            let (px, py) = (bx - ls, by + lc);
            // Without branches: both sides of each test are computed.
            let inside = (px >= 0.0) & (px < w) & (py >= 0.0) & (py < h);
            let (cx, cy) = if UNIT {
                (px, py)
            } else {
                (px / cell, py / cell)
            };
            // Saturating casts: what lies outside is not used.
            let (row, col) = ((cy as u32).min(last_row), (cx as u32).min(last_col));
            *rc = [if inside { row } else { u32::MAX }, col];
        }
    }
}

/// Whether `variant` is one of `o`'s and `config` fits it: checked before
/// anything is set up or estimated, so a bad option is named as such.
fn check_setup(o: &SearchOptions, variant: &str, config: &EnvConfig) -> Result<(), EnvError> {
    if !o.variants.contains_key(variant) {
        let names: Vec<&str> = o.variants.keys().map(String::as_str).collect();
        return Err(EnvError::Setup(format!(
            "unknown variant `{variant}`, expected one of {}",
            names.join(", ")
        )));
    }
    config.check(o).map_err(EnvError::Setup)
}

/// The search options of `scenario`, or why it has none.
fn search_options(scenario: &Scenario) -> Result<&SearchOptions, EnvError> {
    match scenario {
        Scenario::Search(o) => Ok(o),
        Scenario::Swarm(_) => Err(EnvError::Setup(
            "the learning environment runs search scenarios; this one is a swarm".into(),
        )),
    }
}

/// `o`'s map set up once, for every episode of every copy, as
/// [`Prior::for_batch`] holds it.
fn prior_of(o: &SearchOptions) -> Arc<Prior<AnyMap>> {
    Arc::new(Prior::new(o, None).expect("no cancel flag").for_batch())
}

impl SearchEnv {
    /// Variant `variant` of `scenario` under `config`, at step 0 of an
    /// episode with master seed `seed`.
    pub fn new(
        scenario: &Scenario,
        variant: &str,
        config: EnvConfig,
        seed: u64,
    ) -> Result<Self, EnvError> {
        let prior = prior_of(search_options(scenario)?);
        Self::build(scenario, variant, config, seed, 0, prior)
    }

    fn build(
        scenario: &Scenario,
        variant: &str,
        config: EnvConfig,
        seed: u64,
        index: usize,
        prior: Arc<Prior<AnyMap>>,
    ) -> Result<Self, EnvError> {
        let o = search_options(scenario)?;
        check_setup(o, variant, &config)?;
        let seed = check_seed(seed)?;
        let mut sim = Self::build_sim(o, variant, &config, seed, &prior);
        let n = sim.vehicles.len();
        // Observing step 0 now changes nothing: every step begins so.
        let mut obs = Observation::default();
        sim.observe_parts_into(&mut obs, config.observe.needs_terms());
        let layout = Layout {
            n,
            m: obs.m,
            t: obs.term_count(),
            patch: config.patch,
            k: config.max_others,
            term_names: obs.term_names.clone(),
            metric_names: sim.final_metrics().keys().cloned().collect(),
            observe: config.observe,
        };
        // How far the next step reads: it decides from a pose a step on,
        // so the S2 triangles from its candidates a step further still, and
        // the patch's corners about it (a cell's width more).
        let step = o.vehicles.speed * o.vehicles.dt;
        let half_patch = (config.patch as f64 - 1.0) / 2.0 * config.patch_cell;
        // Without the terms only the patch is read.
        let terms = config.observe.needs_terms();
        let reach = [
            if terms {
                o.planner.ahead_length + 2.0 * step
            } else {
                0.0
            },
            if terms {
                (o.planner.ahead_half_angle_deg + o.vehicles.turn_limit_deg).to_radians()
            } else {
                0.0
            },
            half_patch * std::f64::consts::SQRT_2 + o.region.cell_size + step,
        ];
        let mut env = Self {
            scenario: scenario.clone(),
            variant: variant.to_owned(),
            score: 0.0,
            layout,
            sim,
            seed,
            obs,
            observed: true,
            actions: vec![-1; n],
            recorder: None,
            episode: 1,
            index,
            prior,
            config,
            scratch: Scratch::default(),
            reach,
        };
        env.begin_episode();
        Ok(env)
    }

    fn build_sim(
        o: &SearchOptions,
        variant: &str,
        config: &EnvConfig,
        seed: u64,
        prior: &Prior<AnyMap>,
    ) -> SearchSim {
        // From the prior set up once: an episode's set-up is then a copy.
        let mut sim = SearchSim::setup(o, variant, seed)
            .driven(true)
            .prior(prior.clone())
            .build();
        for (i, s) in config.strategies.iter().enumerate() {
            if let Some(s) = s {
                sim.set_strategy(o, i, *s);
            }
        }
        sim
    }

    fn begin_episode(&mut self) {
        self.score = self.score_now();
        self.recorder = self.config.log_dir.as_ref().map(|_| {
            let o = search_options(&self.scenario).expect("a search scenario");
            let mut r = Recorder::new(
                &self.sim,
                &self.variant,
                true,
                o.record.map_every,
                self.config.steps,
                o.vehicles.dt,
            )
            .on_earth(o.region.origin);
            r.record(&self.sim);
            r
        });
    }

    fn score_now(&self) -> f64 {
        match self.config.reward {
            Reward::Uncertainty => -self.sim.uncertainty_pct(),
            Reward::TargetGain => self.sim.target_gain_pct().unwrap_or(0.0),
        }
    }

    /// Starts a new episode with master seed `seed` (writing the log of the
    /// one in progress, if it logs and took a step).
    pub fn reset(&mut self, seed: u64) -> Result<(), EnvError> {
        let seed = check_seed(seed)?;
        self.write_log()?;
        let o = search_options(&self.scenario)?;
        // An episode that never stepped is replaced, not counted.
        if self.sim.step_index() > 0 {
            self.episode += 1;
        }
        self.sim = Self::build_sim(o, &self.variant, &self.config, seed, &self.prior);
        self.observed = false;
        self.seed = seed;
        self.begin_episode();
        Ok(())
    }

    /// The observation's sizes and names.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The variant it drives.
    pub fn variant(&self) -> &str {
        &self.variant
    }

    /// The simulation, at the current step.
    pub fn sim(&self) -> &SearchSim {
        &self.sim
    }

    /// The episode's master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The step reached.
    pub fn step_index(&self) -> u64 {
        self.sim.step_index()
    }

    /// Whether the episode reached its steps.
    pub fn truncated(&self) -> bool {
        self.sim.step_index() >= self.config.steps
    }

    /// Whether vehicle `i` has stopped for good (lost or engaged).
    pub fn terminated(&self, i: usize) -> bool {
        !self.sim.moves(i)
    }

    /// Whether the episode is over: truncated, or every vehicle stopped.
    pub fn done(&self) -> bool {
        self.truncated() || (0..self.layout.n).all(|i| self.terminated(i))
    }

    /// Checks `actions` (one per vehicle, id order), naming the agent at
    /// fault; the built-in vehicles' entries and those of vehicles with no
    /// feasible candidate or that stopped are ignored.
    pub fn check(&mut self, actions: &[i64]) -> Result<(), EnvError> {
        let step = self.sim.step_index();
        let fail = |agent: Option<usize>, message: String| EnvError::Action {
            env: None,
            step,
            agent: agent.map(|i| format!("vehicle_{i}")),
            message,
        };
        if self.done() {
            return Err(fail(
                None,
                "the episode is over: reset before stepping again".into(),
            ));
        }
        let n = self.layout.n;
        if actions.len() != n {
            return Err(fail(
                None,
                format!(
                    "{} actions for {n} vehicles (one per vehicle)",
                    actions.len()
                ),
            ));
        }
        self.fill_actions(actions);
        self.sim
            .check_actions(&self.actions)
            .map_err(|e| fail(e.vehicle, e.message))
    }

    /// The actions the simulation gets: -1 for built-in vehicles, stopped
    /// ones and those with nothing feasible; with [`Infeasible::Nearest`], a
    /// masked candidate becomes the feasible one nearest in turn to it
    /// (ties to the smaller turn, then the earlier index).
    fn fill_actions(&mut self, actions: &[i64]) {
        let m = self.layout.m;
        if !self.observed {
            let terms = self.config.observe.needs_terms();
            self.sim.observe_parts_into(&mut self.obs, terms);
            self.observed = true;
        }
        let nearest = self.config.infeasible == Infeasible::Nearest;
        for (i, (a, &given)) in self.actions.iter_mut().zip(actions).enumerate() {
            let feasible = &self.obs.feasible[i * m..(i + 1) * m];
            *a = if self.config.strategies[i].is_some()
                || !self.sim.moves(i)
                || !feasible.iter().any(|&f| f)
            {
                -1
            } else if nearest && (0..m as i64).contains(&given) && !feasible[given as usize] {
                let turn = &self.obs.turn[i * m..(i + 1) * m];
                let want = turn[given as usize];
                let key = |j: usize| ((turn[j] - want).abs(), turn[j].abs(), j);
                (0..m)
                    .filter(|&j| feasible[j])
                    .min_by(|&x, &y| {
                        let (a, b) = (key(x), key(y));
                        a.0.total_cmp(&b.0)
                            .then(a.1.total_cmp(&b.1))
                            .then(a.2.cmp(&b.2))
                    })
                    .expect("a feasible candidate") as i64
            } else {
                given
            };
        }
    }

    /// Steps with `actions` (checked by [`SearchEnv::check`] first) and
    /// returns the team's reward.
    pub fn step(&mut self, actions: &[i64]) -> Result<f64, EnvError> {
        self.check(actions)?;
        self.apply()
    }

    /// Steps with the actions [`SearchEnv::check`] accepted.
    fn apply(&mut self) -> Result<f64, EnvError> {
        self.observed = false;
        self.sim.step_checked(&self.actions);
        if let Some(r) = &mut self.recorder {
            r.record(&self.sim);
        }
        let now = self.score_now();
        let reward = now - self.score;
        self.score = now;
        if self.truncated() {
            self.write_log()?;
        }
        Ok(reward)
    }

    /// Writes the metrics, then the observation of the current step, into
    /// `out` (one environment's rows), with `reward` on every row.
    pub fn write(&mut self, reward: f64, out: &mut Out<'_>) {
        self.write_ahead(reward, out, None);
    }

    /// [`SearchEnv::write`], prefetching `next`'s vehicles one by one.
    fn write_ahead(&mut self, reward: f64, out: &mut Out<'_>, next: Option<&SearchEnv>) {
        // The metrics first: observing delivers the step's messages, which
        // `coop run` (whose metrics these are) never does after its last step.
        self.sim.final_metric_values(out.metrics);
        out.step[0] = self.sim.step_index();
        out.seed[0] = self.seed;
        out.truncated[0] = self.truncated();
        let parts = self.config.observe;
        if !self.observed {
            self.sim
                .observe_parts_into(&mut self.obs, parts.needs_terms());
            self.observed = true;
        }
        let (n, m, t) = (self.layout.n, self.layout.m, self.layout.t);
        for i in 0..n {
            out.reward[i] = reward;
            out.terminated[i] = !self.sim.moves(i);
            let [x, y, hd] = self.obs.pose[i];
            if parts.pose {
                out.pose[i * 3] = x as f32;
                out.pose[i * 3 + 1] = y as f32;
                out.pose[i * 3 + 2] = hd as f32;
            }
            // The patch: row r lies (half - r) cells ahead, column c
            // (half - c) cells to the left.
            let (sin, cos) = hd.sin_cos();
            if parts.map {
                self.patch(i, [x, y, sin, cos], out);
            }
            if parts.others {
                self.others(i, [x, y, hd, sin, cos], out);
            }
            let o = &self.obs;
            for j in 0..m {
                let feasible = o.feasible[i * m + j];
                if parts.action_mask {
                    out.action_mask[i * m + j] = i8::from(feasible);
                }
                if !parts.terms {
                    continue;
                }
                for q in 0..t {
                    let at = (i * m + j) * t + q;
                    let (raw, norm) = if feasible {
                        (o.raw_terms[at], o.terms[at])
                    } else {
                        (0.0, 0.0)
                    };
                    out.raw_terms[at] = raw as f32;
                    out.terms[at] = norm as f32;
                }
            }
            if parts.planner_action {
                out.planner_action[i] = o.planner_action(i);
            }
            if let Some(e) = next {
                e.prefetch(i);
            }
        }
    }

    /// Vehicle `i`'s map patch about `[x, y]`, rotated into its heading
    /// (`sin`, `cos`), into `out`.
    fn patch(&mut self, i: usize, [x, y, sin, cos]: [f64; 4], out: &mut Out<'_>) {
        let p = self.layout.patch;
        let g = self.sim.geometry();
        let s = self.config.patch_cell;
        let cells = &mut self.scratch.cells;
        cells.resize(p * p, [0, 0]);
        if g.cell == 1.0 {
            patch_cells::<true>(g, [x, y, sin, cos], p, s, &mut self.scratch.offsets, cells);
        } else {
            patch_cells::<false>(g, [x, y, sin, cos], p, s, &mut self.scratch.offsets, cells);
        }
        self.sim.known_map(i).certainties_into(
            cells,
            &mut self.scratch.cell,
            &mut out.patch[i * p * p..(i + 1) * p * p],
        );
    }

    /// The others vehicle `i` (at `[x, y]`, heading `hd`) knows of, nearest
    /// first, in its frame, into `out`.
    fn others(&mut self, i: usize, [x, y, hd, sin, cos]: [f64; 5], out: &mut Out<'_>) {
        let k = self.layout.k;
        let near = &mut self.scratch.near;
        let plans = self.sim.known_plans(i);
        near.clear();
        for (j, known) in plans.iter().enumerate() {
            if let (true, Some(kp)) = (j != i, known) {
                let d = ((kp.point.x - x).powi(2) + (kp.point.y - y).powi(2)).sqrt();
                if d <= self.config.others_range {
                    near.push((d, j));
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let rows = &mut out.others[i * k * OTHER_FEATURES..(i + 1) * k * OTHER_FEATURES];
        let mask = &mut out.others_mask[i * k..(i + 1) * k];
        rows.fill(0.0);
        mask.fill(0);
        for (slot, &(d, j)) in near.iter().take(k).enumerate() {
            let kp = plans[j].expect("a known plan");
            let (dx, dy) = (kp.point.x - x, kp.point.y - y);
            let row = &mut rows[slot * OTHER_FEATURES..(slot + 1) * OTHER_FEATURES];
            row[0] = (dx * cos + dy * sin) as f32;
            row[1] = (-dx * sin + dy * cos) as f32;
            row[2] = wrap_angle(kp.heading - hd) as f32;
            row[3] = d as f32;
            mask[slot] = 1;
        }
    }

    /// Hints that this copy will step next: vehicle `i`'s map rows are
    /// asked for ([`SearchSim::prefetch`]). Changes nothing.
    pub fn prefetch(&self, i: usize) {
        let [ahead, spread, around] = self.reach;
        self.sim.prefetch(i, ahead, spread, around);
    }

    /// Writes the episode's log, if it logs and took a step since the last.
    fn write_log(&mut self) -> Result<(), EnvError> {
        let (Some(dir), Some(rec)) = (&self.config.log_dir, self.recorder.take()) else {
            return Ok(());
        };
        let steps = self.sim.step_index();
        if steps == 0 {
            return Ok(());
        }
        let variant: VariantResult = rec.finish(&self.sim);
        let result = RunResult {
            scenario: self.scenario.name().to_owned(),
            kind: "search".into(),
            seed: self.seed,
            steps,
            resolved_toml: self.scenario.resolved_toml_for(self.seed, steps),
            variants: vec![variant],
        };
        let path = dir.join(format!(
            "episode_{:05}_env_{}_seed_{}.mcap",
            self.episode, self.index, self.seed
        ));
        let fail = |message: String| EnvError::Log {
            path: path.display().to_string(),
            message,
        };
        std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
        crate::record::file::write_log_file(&path, &result, None)
            .map(drop)
            .map_err(|e| match e {
                crate::record::file::WriteError::Failed(m) => fail(m),
                crate::record::file::WriteError::Cancelled => fail("cancelled".into()),
            })
    }

    /// Writes the log of the episode in progress (if it logs and took a
    /// step): for closing an environment mid-episode.
    pub fn flush(&mut self) -> Result<(), EnvError> {
        self.write_log()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::GridGeometry;
    use crate::rng::Stream;

    /// The patch's cells as written out: each point's cell by plain floors.
    fn reference(g: &GridGeometry, [x, y, hd]: [f64; 3], p: usize, s: f64) -> Vec<[u32; 2]> {
        let half = (p as f64 - 1.0) / 2.0;
        let (sin, cos) = hd.sin_cos();
        let mut out = Vec::new();
        for r in 0..p {
            for c in 0..p {
                let (ahead, left) = ((half - r as f64) * s, (half - c as f64) * s);
                let (px, py) = (x + ahead * cos - left * sin, y + ahead * sin + left * cos);
                if px < 0.0 || py < 0.0 || px >= g.width() || py >= g.height() {
                    out.push([u32::MAX, 0]);
                } else {
                    let row = ((py / g.cell).floor() as u32).min(g.rows as u32 - 1);
                    let col = ((px / g.cell).floor() as u32).min(g.cols as u32 - 1);
                    out.push([row, col]);
                }
            }
        }
        out
    }

    #[test]
    fn patch_cells_are_the_cells_holding_the_points() {
        let mut rng = Stream::derive(7, "patch", 0);
        for (g, s) in [
            (GridGeometry::new(200.0, 200.0, 1.0), 1.0),
            (GridGeometry::new(60.0, 45.0, 1.5), 1.25),
            (GridGeometry::new(30.0, 30.0, 1.0), 2.0),
        ] {
            let unit = g.cell == 1.0;
            let mut offsets = Vec::new();
            for _ in 0..500 {
                // Poses inside and around the region, so patches cross its edges.
                let x = rng.uniform() * (g.width() + 20.0) - 10.0;
                let y = rng.uniform() * (g.height() + 20.0) - 10.0;
                let hd = rng.uniform() * std::f64::consts::TAU - std::f64::consts::PI;
                for p in [1, 7, 11] {
                    let mut cells = vec![[0, 0]; p * p];
                    let pose = [x, y, hd.sin(), hd.cos()];
                    if unit {
                        patch_cells::<true>(&g, pose, p, s, &mut offsets, &mut cells);
                    } else {
                        patch_cells::<false>(&g, pose, p, s, &mut offsets, &mut cells);
                    }
                    let want = reference(&g, [x, y, hd], p, s);
                    for (k, (a, b)) in cells.iter().zip(&want).enumerate() {
                        // Outside the region only the row's marker counts.
                        let same = if b[0] == u32::MAX {
                            a[0] == u32::MAX
                        } else {
                            a == b
                        };
                        assert!(
                            same,
                            "pose ({x}, {y}, {hd}), p {p}, cell {k}: {a:?} vs {b:?}"
                        );
                    }
                }
            }
        }
    }
}
