//! The chapter's random baseline (section 4.2): random search within the
//! turn limit and the boundary. The standard patterns are in
//! [`super::coverage`].
//!
//! Random search draws its move uniformly from the feasible candidates.

use crate::rng::Stream;

use super::vehicle::{Candidate, Kinematics, Pose};

/// A uniformly random feasible candidate.
pub fn random_move(
    kin: &Kinematics,
    pose: Pose,
    cands: &[Candidate],
    rng: &mut Stream,
) -> Candidate {
    let feasible: Vec<&Candidate> = cands.iter().filter(|c| c.feasible).collect();
    if feasible.is_empty() {
        return kin.fallback(pose, cands);
    }
    *feasible[rng.below(feasible.len() as u64) as usize]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vec2;

    #[test]
    fn random_moves_are_feasible_and_seeded() {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
        let run = |seed| {
            let mut rng = Stream::derive(seed, "r", 0);
            let mut pose = Pose {
                pos: Vec2::new(100.0, 100.0),
                heading: 0.0,
            };
            let mut path = Vec::new();
            let mut cands = Vec::new();
            for _ in 0..2000 {
                kin.candidates(pose, &mut cands);
                pose = random_move(&kin, pose, &cands, &mut rng).pose;
                assert!(kin.feasible(pose));
                path.push(pose.pos);
            }
            path
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }
}
