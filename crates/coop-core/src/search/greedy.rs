//! Greedy search: the one-step S1 maximiser, a lower bound on planning.
//!
//! Each step the vehicle flies the feasible candidate whose sweep rectangle
//! gains the most certainty now (J_S1 raw, eq. 4), from p(k), with no look
//! ahead, no S2 and no cooperation beyond what its map has been told. Ties
//! go as the planner's do (the smaller |turn|, then the earlier candidate);
//! with none feasible, the fallback toward the centre.
//!
//! This file is the worked example of docs/extending.md.

use crate::map::Spans;

use super::cost::j_s1;
use super::options::SearchOptions;
use super::policy::{feasible_into, Context, Move, Policy};
use super::vehicle::{choose, Candidate};

/// The one-step S1 maximiser.
#[derive(Clone, Debug)]
pub struct Greedy {
    swath: f64,
    feasible: Vec<Candidate>,
    gains: Vec<f64>,
    sweeps: Vec<Spans>,
    chosen: Option<usize>,
}

impl Greedy {
    /// With the vehicles' swath.
    pub fn new(o: &SearchOptions) -> Self {
        Self {
            swath: o.vehicles.swath,
            feasible: Vec::new(),
            gains: Vec::new(),
            sweeps: Vec::new(),
            chosen: None,
        }
    }
}

impl Policy for Greedy {
    fn picks_candidates(&self) -> bool {
        true
    }

    fn decide(&mut self, ctx: &mut Context<'_>) -> Move {
        self.chosen = None;
        feasible_into(ctx.candidates, &mut self.feasible);
        if self.sweeps.len() < self.feasible.len() {
            self.sweeps.resize_with(self.feasible.len(), Spans::default);
        }
        self.gains.clear();
        for (c, sweep) in self.feasible.iter().zip(&mut self.sweeps) {
            self.gains
                .push(j_s1(ctx.map, ctx.pose.pos, c.pose.pos, self.swath, sweep));
        }
        let (feasible, gains) = (&self.feasible, &self.gains);
        // Every candidate goes to `choose`, which scores the feasible ones
        // and, when there are none, falls back over all of them.
        let best = choose(ctx.kin, ctx.pose, ctx.candidates, |c| {
            gains[feasible
                .iter()
                .position(|f| f.index == c.index)
                .expect("listed")]
        });
        match feasible.iter().position(|f| f.index == best.index) {
            Some(i) => {
                self.chosen = Some(i);
                Move::Candidate(best.index)
            }
            None => Move::Pose(best.pose),
        }
    }

    fn take_sweep(&mut self, out: &mut Spans) -> bool {
        match self.chosen.take() {
            Some(i) => {
                std::mem::swap(&mut self.sweeps[i], out);
                true
            }
            None => false,
        }
    }
}
