//! C1 (eqs. 3, 6): cooperation, through the rivaling force of the others'
//! paths.

use crate::geom::heading_of;
use crate::search::cost::c1_cos_from;
use crate::search::vehicle::Candidate;

use super::{Term, TermInput, TermScratch};

/// J_C1 = exp(gamma0 |F_i| cos(theta_i(j) / 2)), theta_i(j) the angle
/// between F_i and candidate j's heading. Raw: the angular factor
/// cos(theta_i(j) / 2) (1 for every candidate without a force). Normalised
/// by the maximum in log space, exp(gamma0 |F_i| (c_j - max c)): the same
/// ratio, but it cannot overflow for large forces.
#[derive(Clone, Debug)]
pub struct C1 {
    gamma0: f64,
}

impl C1 {
    /// With the rivaling force's gain gamma0.
    pub fn new(gamma0: f64) -> Self {
        Self { gamma0 }
    }
}

impl Term for C1 {
    fn name(&self) -> &'static str {
        "C1"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], _: &mut TermScratch, out: &mut [f64]) {
        let bearing = (x.force.norm() != 0.0).then(|| heading_of(x.force));
        for (c, o) in cands.iter().zip(out) {
            *o = c1_cos_from(bearing, c.pose.heading);
        }
    }

    fn normalise(&self, x: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        let force_norm = x.force.norm();
        let maxc = raw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for (o, &c) in out.iter_mut().zip(raw) {
            // exp(0) = 1 exactly: the best-aligned candidate, and every one
            // without a force, skip the call.
            let e = self.gamma0 * force_norm * (c - maxc);
            *o = if e == 0.0 { 1.0 } else { e.exp() };
        }
    }
}
