//! The terms of the multi-objective cost J (section 4.1, eqs. 4-7), as a
//! list: each sub-goal is a [`Term`] with a name, a raw value per candidate
//! and the chapter's normalisation, and J is the weighted sum of the
//! normalised values over whichever terms a variant names ([`Objective`]).
//!
//! Adding a term is one file here implementing [`Term`] plus one line in
//! the `registry!` list, which declares its module and its [`REGISTRY`]
//! entry (see docs/extending.md). A term
//! takes its own parameters; its registry line is the one place that reads
//! them from the scenario.

use std::fmt;
use std::sync::Arc;

use crate::geom::Vec2;
use crate::map::{SearchMap, Spans};

use super::options::SearchOptions;
use super::targets::VehicleTargets;
use super::vehicle::{Candidate, Kinematics, Pose};
use super::weights::Weights;

pub use c1::C1;
pub use e1::E1;
pub use ec1::EC1;
pub use s1::S1;
pub use s2::S2;
pub use se1::SE1;
pub use turn::Turn;

/// The S2 triangle ahead of a candidate (S2, SE1, EC1): its length along
/// the heading and the tangent of its half-angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Length along the heading.
    pub length: f64,
    /// tan of the half-angle.
    pub tan_half: f64,
}

impl Triangle {
    /// The planner's triangle (`planner.ahead_length`,
    /// `planner.ahead_half_angle_deg`).
    pub fn of(o: &SearchOptions) -> Self {
        Self {
            length: o.planner.ahead_length,
            tan_half: o.planner.ahead_half_angle_deg.to_radians().tan(),
        }
    }
}

/// Makes a term with its parameters from the scenario.
pub type Builder = fn(&SearchOptions) -> Arc<dyn Term>;

/// Declares each term's module and [`REGISTRY`] from one list: a term is
/// its file and one line here.
macro_rules! registry {
    ($( $module:ident: $name:literal => $make:expr, )*) => {
        $( mod $module; )*

        /// The registry: every term a scenario may weight, by name, in the
        /// order J sums them, with what makes it from the scenario (a term
        /// takes its own parameters). Everything that lists terms reads it
        /// (the scenario check, the schema and docs/scenarios.md,
        /// [`Objective`]).
        pub const REGISTRY: &[(&str, Builder)] = &[ $( ($name, $make), )* ];
    };
}

registry! {
    s1: "S1" => |o| Arc::new(S1::new(o.vehicles.swath)),
    s2: "S2" => |o| Arc::new(S2::new(Triangle::of(o))),
    c1: "C1" => |o| Arc::new(C1::new(o.rivaling.gamma0)),
    se1: "SE1" => |o| Arc::new(SE1::new(o.vehicles.swath, Triangle::of(o))),
    e1: "E1" => |_| Arc::new(E1),
    ec1: "EC1" => |o| Arc::new(EC1::new(o.vehicles.swath, Triangle::of(o))),
    turn: "turn" => |_| Arc::new(Turn),
}

/// Every term a scenario may weight, in the order J sums them.
pub fn names() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|(name, _)| *name)
}

/// Terms that read the targets: a variant may weight them only where the
/// scenario has `[targets]` (and E1 only with `[engage]`).
pub const TARGET_TERMS: &[&str] = &["SE1", "E1", "EC1"];

/// Terms that penalise rather than reward: their weight is any number
/// >= 0 and does not count toward the sub-goal weights' sum of 1.
pub const PENALTIES: &[&str] = &["turn"];

/// The term named `name`, with its parameters from `o`.
pub fn build(name: &str, o: &SearchOptions) -> Option<Arc<dyn Term>> {
    REGISTRY
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, make)| make(o))
}

/// What a term sees of one decision.
pub struct TermInput<'a> {
    /// The vehicle's kinematics.
    pub kin: &'a Kinematics,
    /// Its knowledge of the search map.
    pub map: &'a dyn SearchMap,
    /// The pose it chooses from.
    pub origin: Pose,
    /// The rivaling force F_i at the origin.
    pub force: Vec2,
    /// What the vehicle knows of the targets, where the scenario has them.
    pub targets: Option<&'a VehicleTargets>,
}

/// Buffers terms reuse between decisions.
#[derive(Clone, Debug, Default)]
pub struct TermScratch {
    /// A region buffer.
    pub region: Spans,
    /// Each candidate's sweep rectangle, when S1 computed them.
    pub sweeps: Vec<Spans>,
    /// Whether `sweeps` holds the current candidates' rectangles.
    pub swept: bool,
    /// A second region buffer.
    pub extra: Spans,
}

/// One sub-goal of J.
pub trait Term: Send + Sync + fmt::Debug {
    /// The name scenarios weight it by.
    fn name(&self) -> &'static str;
    /// The raw value of each of `cands` (the feasible candidates), into
    /// `out` (as long as `cands`).
    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], s: &mut TermScratch, out: &mut [f64]);
    /// The normalised values, from the raw ones of every candidate, into
    /// `out` (as long as `raw`).
    fn normalise(&self, x: &TermInput<'_>, raw: &[f64], out: &mut [f64]);
}

/// J / max_j J (eqs. 4-5): a term whose maximum is zero (nothing left to
/// gain) normalises to zero for every candidate.
pub fn by_max(raw: &[f64], out: &mut [f64]) {
    let max = raw.iter().copied().fold(0.0, f64::max);
    for (o, &r) in out.iter_mut().zip(raw) {
        *o = if max > 0.0 { r / max } else { 0.0 };
    }
}

/// The weighted terms a variant's J sums.
#[derive(Clone, Debug)]
pub struct Objective {
    terms: Vec<Arc<dyn Term>>,
    weights: Vec<f64>,
    /// Where E1 stands among the terms, if weighted: the goal a vehicle
    /// committed to a target follows alone.
    goal: Option<usize>,
}

/// One evaluation of an [`Objective`] over the feasible candidates.
#[derive(Clone, Debug, Default)]
pub struct Evaluation {
    /// Raw values, one row of n (the candidates) per term.
    pub raw: Vec<f64>,
    /// Normalised values, one row of n per term.
    pub norm: Vec<f64>,
    /// J per candidate.
    pub scores: Vec<f64>,
    /// Term buffers.
    pub scratch: TermScratch,
}

impl Objective {
    /// The terms `weights` names, in [`REGISTRY`] order, plus the turn penalty
    /// `planner.turn_penalty` when the weights do not name `turn` and it is
    /// not zero. Unknown names are skipped (the scenario check rejects them).
    pub fn new(o: &SearchOptions, weights: &Weights) -> Self {
        let mut terms = Vec::new();
        let mut ws = Vec::new();
        for name in names() {
            let w = match weights.get(name) {
                Some(w) => w,
                None if name == "turn" && o.planner.turn_penalty > 0.0 => o.planner.turn_penalty,
                None => continue,
            };
            terms.push(build(name, o).expect("a known name"));
            ws.push(w);
        }
        let goal = terms.iter().position(|t| t.name() == "E1");
        Self {
            terms,
            weights: ws,
            goal,
        }
    }

    /// The terms' names, in the order J sums them.
    pub fn names(&self) -> Vec<&'static str> {
        self.terms.iter().map(|t| t.name()).collect()
    }

    /// The weights, in the same order.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Evaluates every term over `cands` (the feasible candidates) and J =
    /// sum of weight x normalised term, in order from 0, into `e.scores`.
    /// With `all` false a term of weight zero is not computed (its raw and
    /// normalised values are zero; its product would be zero either way).
    pub fn evaluate(&self, x: &TermInput<'_>, cands: &[Candidate], all: bool, e: &mut Evaluation) {
        let n = cands.len();
        let t = self.terms.len();
        e.raw.clear();
        e.raw.resize(t * n, 0.0);
        e.norm.clear();
        e.norm.resize(t * n, 0.0);
        e.scores.clear();
        e.scores.resize(n, 0.0);
        e.scratch.swept = false;
        let rows = e
            .raw
            .chunks_exact_mut(n.max(1))
            .zip(e.norm.chunks_exact_mut(n.max(1)));
        // A vehicle committed to a target follows E1 alone (E1: fuel
        // forces the change of goal).
        let engaging = self.goal.is_some() && x.targets.is_some_and(|t| t.goal().is_some());
        let terms = self.terms.iter().zip(&self.weights).zip(rows).enumerate();
        for (i, ((term, &w), (raw, norm))) in terms {
            let goal = self.goal == Some(i);
            if all || w != 0.0 || (engaging && goal) {
                term.raw(x, cands, &mut e.scratch, raw);
                term.normalise(x, raw, norm);
            }
            if engaging {
                if goal {
                    e.scores.copy_from_slice(norm);
                }
                continue;
            }
            // J accumulates term by term, so each candidate's sum runs over
            // the terms in order from 0: sum of w_t x norm_t, left to right.
            for (s, &v) in e.scores.iter_mut().zip(norm.iter()) {
                *s += w * v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Grid, GridGeometry};

    fn scenario(weights: &str, turn_penalty: f64) -> SearchOptions {
        let text = format!(
            "kind = 'search'\nsteps = 1\n[region]\nwidth = 50\nheight = 50\n\
             [vehicles]\ncount = 1\nstart = [[25, 25, 0]]\n\
             [planner]\nweights = {weights}\nturn_penalty = {turn_penalty}\n\
             [variants.a]\nstrategy = 'planner'\n"
        );
        match crate::Scenario::load(&text, &[]).unwrap() {
            crate::Scenario::Search(o) => o,
            _ => unreachable!(),
        }
    }

    #[test]
    fn terms_in_canonical_order_with_the_turn_penalty_as_a_term() {
        let o = scenario("{ C1 = 0.5, S1 = 0.5 }", 0.0);
        let obj = Objective::new(&o, &o.planner.weights);
        assert_eq!(obj.names(), ["S1", "C1"]);
        assert_eq!(obj.weights(), [0.5, 0.5]);
        let o = scenario("[0.25, 0.25, 0.5]", 0.3);
        let obj = Objective::new(&o, &o.planner.weights);
        assert_eq!(obj.names(), ["S1", "S2", "C1", "turn"]);
        assert_eq!(obj.weights(), [0.25, 0.25, 0.5, 0.3]);
    }

    #[test]
    fn j_is_the_weighted_sum_of_normalised_terms() {
        let o = scenario("[0.25, 0.25, 0.5]", 0.5);
        let obj = Objective::new(&o, &o.planner.weights);
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 50.0, 50.0);
        let g = GridGeometry::new(50.0, 50.0, 1.0);
        // Unknown only above y = 26: the left turn senses more.
        let theta = (0..g.len())
            .map(|c| if g.center(c).y > 26.0 { 0.0 } else { 1.0 })
            .collect();
        let map = Grid::new(g, theta, 0.5, 0.0);
        let origin = Pose {
            pos: Vec2::new(25.0, 25.0),
            heading: 0.0,
        };
        let mut cands = Vec::new();
        kin.candidates(origin, &mut cands);
        let x = TermInput {
            targets: None,
            kin: &kin,
            map: &map,
            origin,
            force: Vec2::new(0.0, -3.0),
        };
        let mut e = Evaluation::default();
        obj.evaluate(&x, &cands, true, &mut e);
        // S1 and S2 normalise by their maximum, the left turn's.
        assert_eq!(e.norm[2], 1.0);
        assert!(e.norm[0] < 1.0, "{:?}", &e.norm[..3]);
        // C1 prefers the right turn, along the force; turn costs |turn| / limit.
        assert_eq!(e.norm[2 * 3], 1.0);
        assert_eq!(e.norm[9..12], [-1.0, 0.0, -1.0]);
        for j in 0..3 {
            let want = 0.25 * e.norm[j] + 0.25 * e.norm[3 + j] + 0.5 * e.norm[6 + j]
                - 0.5 * e.raw[9 + j] / kin.turn_limit;
            assert!((e.scores[j] - want).abs() < 1e-12, "{j}: {:?}", e.scores);
        }
        // Skipping a zero-weight term gives the same J.
        let o0 = scenario("{ S1 = 1.0, S2 = 0.0 }", 0.0);
        let obj0 = Objective::new(&o0, &o0.planner.weights);
        let mut all = Evaluation::default();
        obj0.evaluate(&x, &cands, true, &mut all);
        let mut some = Evaluation::default();
        obj0.evaluate(&x, &cands, false, &mut some);
        assert_eq!(all.scores, some.scores);
        assert!(all.raw[3..6].iter().any(|&r| r > 0.0));
        assert!(some.raw[3..6].iter().all(|&r| r == 0.0));
    }
}

#[cfg(test)]
mod target_tests;
