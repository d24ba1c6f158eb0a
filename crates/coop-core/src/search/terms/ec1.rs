//! EC1 (Engagement-Cooperation): engage targets with minimum overlap.

use crate::search::vehicle::Candidate;

use super::se1::SE1;
use super::{by_max, Term, TermInput, TermScratch, Triangle};

/// J_EC1: SE1's coverage of the detected targets, without the ones another
/// vehicle has announced it is committed to (unless their priority reaches
/// `engage.shared_priority`): the others discount a claimed target. With
/// EC1 weighted, a vehicle that commits (E1) also passes over claimed
/// targets, so no two vehicles go after the same one unless its priority
/// warrants it.
#[derive(Clone, Debug)]
pub struct EC1 {
    cover: SE1,
}

impl EC1 {
    /// With SE1's regions.
    pub fn new(swath: f64, ahead: Triangle) -> Self {
        Self {
            cover: SE1::new(swath, ahead),
        }
    }
}

impl Term for EC1 {
    fn name(&self) -> &'static str {
        "EC1"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], s: &mut TermScratch, out: &mut [f64]) {
        self.cover.cover(x, cands, s, out, |known, cell, priority| {
            known.left_to_others(cell, priority)
        });
    }

    fn normalise(&self, _: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        by_max(raw, out);
    }
}
