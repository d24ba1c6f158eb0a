//! The recursive q-step look-ahead planner (section 2.2, Fig. 1.4).
//!
//! At time k a vehicle at p(k) has already decided p(k+1), ..., p(k+q).
//! While it flies to p(k+1) it chooses p(k+q+1) among the m candidates
//! around p(k+q), maximising J (eq. 7, [`super::terms::Objective`]) on its
//! own search map as it is at time k, with the rivaling force of the other
//! vehicles' last known plans acting at p(k+q). The first q positions are
//! chosen a priori ([`initial_plan`]): straight ahead, turning only where
//! the boundary rule demands.
//!
//! J is the sum of weight x normalised term over the variant's terms in
//! order; exact ties go to the smaller |turn|, then the earlier candidate
//! ([`choose`]). With no candidate feasible, the fallback toward the centre.

use crate::map::Spans;

use super::policy::{feasible_into, Context, Move, Policy};
use super::terms::{Evaluation, Objective, TermInput};
use super::vehicle::{choose, Candidate, Kinematics, Pose};

/// The planner, as one vehicle runs it.
#[derive(Clone, Debug)]
pub struct Planner {
    objective: Objective,
    lookahead: usize,
    feasible: Vec<Candidate>,
    eval: Evaluation,
    /// Which of the evaluation's sweeps belongs to the last chosen move.
    chosen_sweep: Option<usize>,
}

impl Planner {
    /// Maximising `objective`, `lookahead` = q steps ahead.
    pub fn new(objective: Objective, lookahead: usize) -> Self {
        Self {
            objective,
            lookahead,
            feasible: Vec::new(),
            eval: Evaluation::default(),
            chosen_sweep: None,
        }
    }
}

impl Policy for Planner {
    fn picks_candidates(&self) -> bool {
        true
    }

    fn lookahead(&self) -> usize {
        self.lookahead
    }

    fn needs_force(&self) -> bool {
        true
    }

    fn decide(&mut self, ctx: &mut Context<'_>) -> Move {
        self.chosen_sweep = None;
        feasible_into(ctx.candidates, &mut self.feasible);
        if self.feasible.is_empty() {
            return Move::Pose(ctx.kin.fallback(ctx.pose, ctx.candidates).pose);
        }
        let x = TermInput {
            targets: ctx.targets,
            kin: ctx.kin,
            map: ctx.map,
            origin: ctx.pose,
            force: ctx.force,
        };
        self.objective
            .evaluate(&x, &self.feasible, false, &mut self.eval);
        let scores = &self.eval.scores;
        let feasible = &self.feasible;
        let chosen = choose(ctx.kin, ctx.pose, feasible, |c| {
            let i = feasible
                .iter()
                .position(|f| f.index == c.index)
                .expect("candidate from list");
            scores[i]
        });
        if self.eval.scratch.swept {
            self.chosen_sweep = feasible.iter().position(|f| f.index == chosen.index);
        }
        Move::Candidate(chosen.index)
    }

    fn take_sweep(&mut self, out: &mut Spans) -> bool {
        match self.chosen_sweep.take() {
            Some(i) => {
                std::mem::swap(&mut self.eval.scratch.sweeps[i], out);
                true
            }
            None => false,
        }
    }
}

/// The a priori first q positions from `start`.
pub fn initial_plan(kin: &Kinematics, start: Pose, q: usize) -> Vec<Pose> {
    let mut plan = Vec::with_capacity(q);
    let mut pose = start;
    let mut cands = Vec::new();
    for _ in 0..q {
        kin.candidates(pose, &mut cands);
        pose = choose(kin, pose, &cands, |c| -c.turn.abs()).pose;
        plan.push(pose);
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vec2;
    use crate::map::{Grid, GridGeometry};
    use crate::rng::Stream;
    use crate::search::rivaling::{KnownPath, RivalingForce};
    use crate::search::weights::Weights;

    fn planner(weights: [f64; 3]) -> Planner {
        let text = "kind = 'search'\nsteps = 1\n[region]\nwidth = 100\nheight = 100\n\
                    [vehicles]\ncount = 1\nstart = [[50, 50, 0]]\n\
                    [variants.a]\nstrategy = 'planner'\n";
        let o = match crate::Scenario::load(text, &[]).unwrap() {
            crate::Scenario::Search(o) => o,
            _ => unreachable!(),
        };
        Planner::new(Objective::new(&o, &Weights::shorthand(weights)), 3)
    }

    fn decide(
        p: &mut Planner,
        map: &Grid,
        origin: Pose,
        others: &[KnownPath],
    ) -> (Candidate, Vec2) {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 100.0, 100.0);
        let force = RivalingForce::from_options(&Default::default()).total(
            origin.pos,
            origin.heading,
            others,
        );
        let mut cands = Vec::new();
        kin.candidates(origin, &mut cands);
        let mut rng = Stream::derive(0, "test", 0);
        let mut ctx = Context {
            targets: None,
            kin: &kin,
            vehicle: 0,
            step: 0,
            pose: origin,
            candidates: &cands,
            map,
            others,
            force,
            rng: &mut rng,
        };
        match p.decide(&mut ctx) {
            Move::Candidate(i) => (cands[i], force),
            Move::Pose(p) => panic!("a candidate is feasible: {p:?}"),
        }
    }

    #[test]
    fn s2_steers_toward_uncertainty_ahead() {
        let g = GridGeometry::new(100.0, 100.0, 1.0);
        // Everything known except the half-plane y > 50.
        let theta: Vec<f64> = (0..g.len())
            .map(|i| if g.center(i).y > 51.0 { 0.0 } else { 1.0 })
            .collect();
        let map = Grid::new(g, theta, 0.5, 0.0);
        let origin = Pose {
            pos: Vec2::new(50.0, 48.0),
            heading: 0.0,
        };
        let (c, _) = decide(&mut planner([0.0, 1.0, 0.0]), &map, origin, &[]);
        assert!(c.turn > 0.0, "turns left, toward +y: {c:?}");
    }

    #[test]
    fn cooperation_steers_away_from_a_rivals_path() {
        let g = GridGeometry::new(100.0, 100.0, 1.0);
        let map = Grid::new(g, vec![0.0; 10_000], 0.5, 0.0);
        let origin = Pose {
            pos: Vec2::new(50.0, 50.0),
            heading: 0.0,
        };
        // A rival flying the same way just to the left: the force points right (-y).
        let rival = KnownPath {
            point: Vec2::new(60.0, 51.0),
            heading: 0.0,
        };
        let (c, force) = decide(
            &mut planner([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]),
            &map,
            origin,
            &[rival],
        );
        assert!(force.y < 0.0);
        assert!(c.turn < 0.0, "turns right, away from the rival: {c:?}");
    }
}
