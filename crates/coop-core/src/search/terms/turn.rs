//! The turn penalty (section 2.2): a cost on turning.

use crate::search::vehicle::Candidate;

use super::{Term, TermInput, TermScratch};

/// Raw: |turn| in radians. Normalised: -|turn| / theta_m, so a weight w
/// subtracts w for a full-limit turn (0 for every candidate when the turn
/// limit is 0). Its weight is `planner.turn_penalty` unless the weights
/// name `turn`.
#[derive(Clone, Copy, Debug)]
pub struct Turn;

impl Term for Turn {
    fn name(&self) -> &'static str {
        "turn"
    }

    fn raw(&self, _: &TermInput<'_>, cands: &[Candidate], _: &mut TermScratch, out: &mut [f64]) {
        for (c, o) in cands.iter().zip(out) {
            *o = c.turn.abs();
        }
    }

    fn normalise(&self, x: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        let limit = x.kin.turn_limit;
        for (o, &t) in out.iter_mut().zip(raw) {
            *o = if limit > 0.0 { -(t / limit) } else { 0.0 };
        }
    }
}
