//! Driving a variant from outside: what the deciding vehicles see
//! ([`Observation`]), the actions that answer it, and the interface of a
//! policy that answers every step ([`Decider`], a Python object in coop-py).
//!
//! Candidate indices are in turn order (0 the hardest right turn, m - 1 the
//! hardest left); -1 leaves a vehicle to the variant's own strategy, and is
//! the expected action where no candidate is feasible (the strategy's
//! fallback then applies).
//!
//! The planner's J is the sum of `weights * terms` over `term_names` in
//! order, left to right from 0; the feasible candidate with the largest J
//! wins, exact ties going to the smaller |turn|, then the earlier
//! candidate. A policy taking that argmax reproduces the planner bit for bit.

/// What the vehicles deciding at one step see, flattened row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observation {
    /// The step k being decided.
    pub step: u64,
    /// Candidates per vehicle.
    pub m: usize,
    /// The deciding vehicles' ids (k of them).
    pub vehicles: Vec<usize>,
    /// (k, 3): x, y, heading (radians) of the pose each chooses from: p(k),
    /// or p(k+q) when the variant plans q steps ahead.
    pub pose: Vec<[f64; 3]>,
    /// (k, m, 3): each candidate's pose.
    pub candidates: Vec<[f64; 3]>,
    /// (k, m): each candidate's turn angle, radians.
    pub turn: Vec<f64>,
    /// (k, m): whether the boundary rule allows the candidate.
    pub feasible: Vec<bool>,
    /// The T terms of the variant's J, in the order it sums them.
    pub term_names: Vec<&'static str>,
    /// (k, m, T): raw term values (NaN for infeasible candidates).
    pub raw_terms: Vec<f64>,
    /// (k, m, T): the terms normalised over the feasible candidates exactly
    /// as the planner normalises them (NaN for infeasible candidates).
    pub terms: Vec<f64>,
    /// (k, T): the variant's weights.
    pub weights: Vec<f64>,
    /// (k, 2): the rivaling force F_i at the pose each chooses from.
    pub force: Vec<[f64; 2]>,
}

impl Observation {
    /// Terms per candidate.
    pub fn term_count(&self) -> usize {
        self.term_names.len()
    }

    /// The planner's choice for row `i` (the argmax of J with its tie
    /// rule), or -1 where no candidate is feasible.
    pub fn planner_action(&self, i: usize) -> i64 {
        let (m, t) = (self.m, self.term_count());
        let mut best: Option<(f64, f64, usize)> = None;
        for j in 0..m {
            if !self.feasible[i * m + j] {
                continue;
            }
            let at = (i * m + j) * t;
            let score = (0..t).fold(0.0, |acc, k| {
                acc + self.weights[i * t + k] * self.terms[at + k]
            });
            let turn = self.turn[i * m + j];
            let better = match best {
                None => true,
                Some((bs, bt, _)) => super::vehicle::beats(score, turn, bs, bt),
            };
            if better {
                best = Some((score, turn, j));
            }
        }
        best.map_or(-1, |b| b.2 as i64)
    }
}

/// Why actions were refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", match vehicle { Some(v) => format!("step {step}, vehicle {v}: "), None => format!("step {step}: ") })]
pub struct ActionError {
    /// The step.
    pub step: u64,
    /// The vehicle, where one is at fault.
    pub vehicle: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// A policy that chooses for every deciding vehicle at once, each step.
pub trait Decider: Sync {
    /// One action per row of `obs` (see the module).
    fn decide(&self, obs: &Observation) -> Result<Vec<i64>, String>;
}
