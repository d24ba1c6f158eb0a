//! E1 (Engagement): fuel. A vehicle whose fuel falls to its reserve
//! commits to a target and flies to engage it (`crate::search::targets`
//! decides when and which); this term is the goal it then follows.

use crate::search::vehicle::Candidate;

use super::{Term, TermInput, TermScratch};

/// J_E1: raw, the distance from the candidate to the committed target's
/// cell centre (0 for every candidate while searching); normalised as
/// (d_max - d) / (d_max - d_min), 1 for the closest candidate and for all
/// when they are equally far, 0 while searching. From the commitment on,
/// J is J_E1 alone: fuel forces the change of goal ([`super::Objective`]).
#[derive(Clone, Debug)]
pub struct E1;

impl Term for E1 {
    fn name(&self) -> &'static str {
        "E1"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], _: &mut TermScratch, out: &mut [f64]) {
        match x.targets.and_then(|t| t.goal()) {
            Some(goal) => {
                for (c, o) in cands.iter().zip(out) {
                    *o = (c.pose.pos - goal).norm();
                }
            }
            None => out.fill(0.0),
        }
    }

    fn normalise(&self, x: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        if x.targets.and_then(|t| t.goal()).is_none() {
            out.fill(0.0);
            return;
        }
        let lo = raw.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = raw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for (o, &d) in out.iter_mut().zip(raw) {
            *o = if hi > lo { (hi - d) / (hi - lo) } else { 1.0 };
        }
    }
}
