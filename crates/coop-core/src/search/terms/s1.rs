//! S1 (eq. 4): the certainty gained over a move's sweep rectangle.

use crate::map::Spans;
use crate::search::cost::j_s1;
use crate::search::vehicle::Candidate;

use super::{by_max, Term, TermInput, TermScratch};

/// J_S1: raw, the certainty gain sum over the rectangle the sensor sweeps
/// from the origin to the candidate; normalised by the maximum.
#[derive(Clone, Debug)]
pub struct S1 {
    swath: f64,
}

impl S1 {
    /// With the vehicles' swath W.
    pub fn new(swath: f64) -> Self {
        Self { swath }
    }
}

impl Term for S1 {
    fn name(&self) -> &'static str {
        "S1"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], s: &mut TermScratch, out: &mut [f64]) {
        if s.sweeps.len() < cands.len() {
            s.sweeps.resize_with(cands.len(), Spans::default);
        }
        for ((c, sweep), o) in cands.iter().zip(&mut s.sweeps).zip(out) {
            *o = j_s1(x.map, x.origin.pos, c.pose.pos, self.swath, sweep);
        }
        // Kept: the chosen move's rectangle is the footprint it will sense.
        s.swept = true;
    }

    fn normalise(&self, _: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        by_max(raw, out);
    }
}
