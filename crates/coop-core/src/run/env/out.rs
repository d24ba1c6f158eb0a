//! The environment's output record: its sizes (`Layout`), the views a step
//! writes into (`Out`) and owned buffers of them (`Buffers`).

/// The sizes of one environment's observation, and the names along its axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Vehicles (N).
    pub n: usize,
    /// Candidates per vehicle (m).
    pub m: usize,
    /// Cost terms per candidate (T), named by `term_names`.
    pub t: usize,
    /// Patch side (P).
    pub patch: usize,
    /// Rows of `others` (K).
    pub k: usize,
    /// The terms' names, in the planner's order.
    pub term_names: Vec<&'static str>,
    /// The metrics `coop run` reports, in its order (`metrics`' columns).
    pub metric_names: Vec<String>,
}

/// Features per row of `others`.
pub const OTHER_FEATURES: usize = 4;

/// One environment's (or a batch's, stacked) outputs, flat row-major.
#[derive(Debug)]
pub struct Out<'a> {
    /// (N, P, P) certainty patches.
    pub patch: &'a mut [f32],
    /// (N, 3) poses.
    pub pose: &'a mut [f32],
    /// (N, K, 4) known others.
    pub others: &'a mut [f32],
    /// (N, K) which rows of `others` are filled.
    pub others_mask: &'a mut [i8],
    /// (N, m, T) raw terms.
    pub raw_terms: &'a mut [f32],
    /// (N, m, T) normalised terms.
    pub terms: &'a mut [f32],
    /// (N, m) feasible candidates.
    pub action_mask: &'a mut [i8],
    /// (N,) the planner's choices.
    pub planner_action: &'a mut [i64],
    /// (N,) the reward of the last step (the team's, on every row).
    pub reward: &'a mut [f64],
    /// (N,) vehicles stopped for good.
    pub terminated: &'a mut [bool],
    /// (1,) the episode reached its steps.
    pub truncated: &'a mut [bool],
    /// (metrics,) the metrics `coop run` reports (NaN where null).
    pub metrics: &'a mut [f64],
    /// (1,) the step reached.
    pub step: &'a mut [u64],
    /// (1,) the episode's seed.
    pub seed: &'a mut [u64],
}

impl<'a> Out<'a> {
    /// Splits a batch's outputs into one per environment.
    pub(super) fn split(self, l: &Layout, envs: usize) -> Vec<Out<'a>> {
        let (n, m, t, p, k) = (l.n, l.m, l.t, l.patch, l.k);
        let mut patch = self.patch.chunks_mut(n * p * p);
        let mut pose = self.pose.chunks_mut(n * 3);
        let mut others = self.others.chunks_mut((n * k * OTHER_FEATURES).max(1));
        let mut others_mask = self.others_mask.chunks_mut((n * k).max(1));
        let mut raw_terms = self.raw_terms.chunks_mut((n * m * t).max(1));
        let mut terms = self.terms.chunks_mut((n * m * t).max(1));
        let mut action_mask = self.action_mask.chunks_mut(n * m);
        let mut planner_action = self.planner_action.chunks_mut(n);
        let mut reward = self.reward.chunks_mut(n);
        let mut terminated = self.terminated.chunks_mut(n);
        let mut truncated = self.truncated.chunks_mut(1);
        let mut metrics = self.metrics.chunks_mut(l.metric_names.len().max(1));
        let mut step = self.step.chunks_mut(1);
        let mut seed = self.seed.chunks_mut(1);
        let next = |c: Option<&'a mut [f32]>| c.unwrap_or_default();
        (0..envs)
            .map(|_| Out {
                patch: next(patch.next()),
                pose: next(pose.next()),
                others: next(others.next()),
                others_mask: others_mask.next().unwrap_or_default(),
                raw_terms: next(raw_terms.next()),
                terms: next(terms.next()),
                action_mask: action_mask.next().unwrap_or_default(),
                planner_action: planner_action.next().unwrap_or_default(),
                reward: reward.next().unwrap_or_default(),
                terminated: terminated.next().unwrap_or_default(),
                truncated: truncated.next().unwrap_or_default(),
                metrics: metrics.next().unwrap_or_default(),
                step: step.next().unwrap_or_default(),
                seed: seed.next().unwrap_or_default(),
            })
            .collect()
    }
}

/// Buffers for a batch's outputs, owned (for Rust callers and tests).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Buffers {
    /// See [`Out`].
    pub patch: Vec<f32>,
    /// See [`Out`].
    pub pose: Vec<f32>,
    /// See [`Out`].
    pub others: Vec<f32>,
    /// See [`Out`].
    pub others_mask: Vec<i8>,
    /// See [`Out`].
    pub raw_terms: Vec<f32>,
    /// See [`Out`].
    pub terms: Vec<f32>,
    /// See [`Out`].
    pub action_mask: Vec<i8>,
    /// See [`Out`].
    pub planner_action: Vec<i64>,
    /// See [`Out`].
    pub reward: Vec<f64>,
    /// See [`Out`].
    pub terminated: Vec<bool>,
    /// See [`Out`].
    pub truncated: Vec<bool>,
    /// See [`Out`].
    pub metrics: Vec<f64>,
    /// See [`Out`].
    pub step: Vec<u64>,
    /// See [`Out`].
    pub seed: Vec<u64>,
}

impl Buffers {
    /// Buffers for `envs` environments of layout `l`.
    pub fn new(l: &Layout, envs: usize) -> Self {
        let (n, m, t, p, k) = (l.n, l.m, l.t, l.patch, l.k);
        Self {
            patch: vec![0.0; envs * n * p * p],
            pose: vec![0.0; envs * n * 3],
            others: vec![0.0; envs * n * k * OTHER_FEATURES],
            others_mask: vec![0; envs * n * k],
            raw_terms: vec![0.0; envs * n * m * t],
            terms: vec![0.0; envs * n * m * t],
            action_mask: vec![0; envs * n * m],
            planner_action: vec![0; envs * n],
            reward: vec![0.0; envs * n],
            terminated: vec![false; envs * n],
            truncated: vec![false; envs],
            metrics: vec![0.0; envs * l.metric_names.len()],
            step: vec![0; envs],
            seed: vec![0; envs],
        }
    }

    /// Views of all of them.
    pub fn out(&mut self) -> Out<'_> {
        Out {
            patch: &mut self.patch,
            pose: &mut self.pose,
            others: &mut self.others,
            others_mask: &mut self.others_mask,
            raw_terms: &mut self.raw_terms,
            terms: &mut self.terms,
            action_mask: &mut self.action_mask,
            planner_action: &mut self.planner_action,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            metrics: &mut self.metrics,
            step: &mut self.step,
            seed: &mut self.seed,
        }
    }
}
