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

    fn raw(&self, _: &TermInput<'_>, cands: &[Candidate], _: &mut TermScratch, out: &mut Vec<f64>) {
        out.clear();
        out.extend(cands.iter().map(|c| c.turn.abs()));
    }

    fn normalise(&self, x: &TermInput<'_>, raw: &[f64], out: &mut Vec<f64>) {
        let limit = x.kin.turn_limit;
        out.clear();
        out.extend(
            raw.iter()
                .map(|&t| if limit > 0.0 { -(t / limit) } else { 0.0 }),
        );
    }
}
