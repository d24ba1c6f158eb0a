//! The chapter's random baseline (section 4.2): random search within the
//! turn limit and the boundary. The standard patterns are in
//! [`super::coverage`].
//!
//! Random search draws its move uniformly from the feasible candidates,
//! from the vehicle's own stream; with none feasible it takes the fallback
//! toward the centre.

use super::policy::{Context, Move, Policy};

/// Random search.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomSearch;

impl Policy for RandomSearch {
    fn picks_candidates(&self) -> bool {
        true
    }

    fn decide(&mut self, ctx: &mut Context<'_>) -> Move {
        let n = ctx.candidates.iter().filter(|c| c.feasible).count();
        if n == 0 {
            return Move::Pose(ctx.kin.fallback(ctx.pose, ctx.candidates).pose);
        }
        let k = ctx.rng.below(n as u64) as usize;
        let c = ctx
            .candidates
            .iter()
            .filter(|c| c.feasible)
            .nth(k)
            .expect("k < the feasible count");
        Move::Candidate(c.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vec2;
    use crate::map::{Grid, GridGeometry};
    use crate::rng::Stream;
    use crate::search::vehicle::{Kinematics, Pose};

    #[test]
    fn random_moves_are_feasible_and_seeded() {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
        let map = Grid::new(
            GridGeometry::new(200.0, 200.0, 1.0),
            vec![0.0; 40_000],
            0.5,
            0.0,
        );
        let run = |seed| {
            let mut rng = Stream::derive(seed, "r", 0);
            let mut pose = Pose {
                pos: Vec2::new(100.0, 100.0),
                heading: 0.0,
            };
            let mut path = Vec::new();
            let mut cands = Vec::new();
            for step in 0..2000 {
                kin.candidates(pose, &mut cands);
                let mut ctx = Context {
                    targets: None,
                    kin: &kin,
                    vehicle: 0,
                    step,
                    pose,
                    candidates: &cands,
                    map: &map,
                    others: &[],
                    force: Vec2::zeros(),
                    rng: &mut rng,
                };
                pose = match RandomSearch.decide(&mut ctx) {
                    Move::Candidate(i) => cands[i].pose,
                    Move::Pose(p) => p,
                };
                assert!(kin.feasible(pose));
                path.push(pose.pos);
            }
            path
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }
}
