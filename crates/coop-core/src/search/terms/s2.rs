//! S2 (eq. 5): the uncertainty left in the triangle ahead of a candidate.

use crate::search::cost::j_s2;
use crate::search::vehicle::Candidate;

use super::{by_max, Term, TermInput, TermScratch, Triangle};

/// J_S2: raw, the uncertainty sum 1 - S over the triangle ahead of the
/// candidate's position along its heading; normalised by the maximum.
#[derive(Clone, Debug)]
pub struct S2 {
    length: f64,
    tan_half: f64,
}

impl S2 {
    /// With the planner's triangle length and half-angle.
    pub fn new(ahead: Triangle) -> Self {
        Self {
            length: ahead.length,
            tan_half: ahead.tan_half,
        }
    }
}

impl Term for S2 {
    fn name(&self) -> &'static str {
        "S2"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], s: &mut TermScratch, out: &mut [f64]) {
        for (c, o) in cands.iter().zip(out) {
            *o = j_s2(
                x.map,
                c.pose.pos,
                c.dir,
                self.length,
                self.tan_half,
                &mut s.region,
            );
        }
    }

    fn normalise(&self, _: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        by_max(raw, out);
    }
}
