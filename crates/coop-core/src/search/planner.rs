//! The recursive q-step look-ahead planner (section 2.2, Fig. 1.4).
//!
//! At time k a vehicle at p(k) has already decided p(k+1), ..., p(k+q).
//! While it flies to p(k+1) it chooses p(k+q+1) among the m candidates
//! around p(k+q), maximising J (eq. 7) on its own search map as it is at
//! time k, with the rivaling force of the other vehicles' last known plans
//! acting at p(k+q). The first q positions are chosen a priori: straight
//! ahead, turning only where the boundary rule demands.

use crate::geom::Vec2;
use crate::map::{SearchMap, Spans};

use super::cost::{c1_cos_from, j_s1, j_s2, weighted, Terms};
use super::rivaling::{KnownPath, RivalingForce};
use super::vehicle::{choose, Candidate, Kinematics, Pose};

/// The planner's fixed parameters (angles in radians).
#[derive(Clone, Debug)]
pub struct LookaheadPlanner {
    /// [w1, w2, w3].
    pub weights: [f64; 3],
    /// Sensor swath W.
    pub swath: f64,
    /// S2 triangle length.
    pub ahead_length: f64,
    /// S2 triangle half-angle.
    pub ahead_half_angle: f64,
    /// Extra cost per unit |turn| / theta_m.
    pub turn_penalty: f64,
    /// gamma0 (eq. 3).
    pub gamma0: f64,
    /// The rivaling force (eqs. 1-2).
    pub rivaling: RivalingForce,
}

/// Reusable buffers for one decision.
#[derive(Default, Clone, Debug)]
pub struct Scratch {
    cands: Vec<Candidate>,
    feasible: Vec<Candidate>,
    terms: Vec<Terms>,
    scores: Vec<f64>,
    region: Spans,
    /// Each feasible candidate's sweep rectangle (S1).
    sweeps: Vec<Spans>,
    /// Which of `sweeps` belongs to the last chosen move, if computed.
    chosen_sweep: Option<usize>,
}

impl Scratch {
    /// Moves the sweep rectangle of the last decision's chosen move into
    /// `out` (the cells the sensor will visit when the move is flown);
    /// false when the decision did not compute it.
    pub fn take_chosen_sweep(&mut self, out: &mut Spans) -> bool {
        match self.chosen_sweep.take() {
            Some(i) => {
                std::mem::swap(&mut self.sweeps[i], out);
                true
            }
            None => false,
        }
    }
}

/// What one decision found, for logs and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The chosen move.
    pub chosen: Candidate,
    /// F_i at the planning origin.
    pub force: Vec2,
}

impl LookaheadPlanner {
    /// Chooses the move from `origin` = (p(k+q), h(k+q)).
    pub fn decide<'a>(
        &self,
        kin: &Kinematics,
        map: &impl SearchMap,
        origin: Pose,
        others: impl IntoIterator<Item = &'a KnownPath>,
        s: &mut Scratch,
    ) -> Decision {
        let force = self.rivaling.total(origin.pos, origin.heading, others);
        s.chosen_sweep = None;
        kin.candidates(origin, &mut s.cands);
        s.feasible.clear();
        s.feasible
            .extend(s.cands.iter().filter(|c| c.feasible).copied());
        if s.feasible.is_empty() {
            return Decision {
                chosen: kin.fallback(origin, &s.cands),
                force,
            };
        }
        s.terms.clear();
        let tan_half = self.ahead_half_angle.tan();
        let bearing = (force.norm() != 0.0).then(|| crate::geom::heading_of(force));
        if s.sweeps.len() < s.feasible.len() {
            s.sweeps.resize_with(s.feasible.len(), Spans::default);
        }
        for (c, sweep) in s.feasible.iter().zip(&mut s.sweeps) {
            s.terms.push(Terms {
                s1: if self.weights[0] > 0.0 {
                    j_s1(map, origin.pos, c.pose.pos, self.swath, sweep)
                } else {
                    0.0
                },
                s2: if self.weights[1] > 0.0 {
                    j_s2(
                        map,
                        c.pose.pos,
                        c.dir,
                        self.ahead_length,
                        tan_half,
                        &mut s.region,
                    )
                } else {
                    0.0
                },
                c1_cos: c1_cos_from(bearing, c.pose.heading),
            });
        }
        weighted(
            &s.terms,
            self.weights,
            force.norm(),
            self.gamma0,
            &mut s.scores,
        );
        let limit = kin.turn_limit;
        if self.turn_penalty > 0.0 && limit > 0.0 {
            for (score, c) in s.scores.iter_mut().zip(&s.feasible) {
                *score -= self.turn_penalty * c.turn.abs() / limit;
            }
        }
        let scores = &s.scores;
        let feasible = &s.feasible;
        let chosen = choose(kin, origin, feasible, |c| {
            let i = feasible
                .iter()
                .position(|f| f.index == c.index)
                .expect("candidate from list");
            scores[i]
        });
        if self.weights[0] > 0.0 {
            s.chosen_sweep = feasible.iter().position(|f| f.index == chosen.index);
        }
        Decision { chosen, force }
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Grid, GridGeometry};

    fn planner(weights: [f64; 3]) -> LookaheadPlanner {
        LookaheadPlanner {
            weights,
            swath: 8.0,
            ahead_length: 20.0,
            ahead_half_angle: 30f64.to_radians(),
            turn_penalty: 0.0,
            gamma0: 1.0,
            rivaling: RivalingForce::from_options(&Default::default()),
        }
    }

    #[test]
    fn s2_steers_toward_uncertainty_ahead() {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 100.0, 100.0);
        let g = GridGeometry::new(100.0, 100.0, 1.0);
        // Everything known except the half-plane y > 50.
        let theta: Vec<f64> = (0..g.len())
            .map(|i| if g.center(i).y > 51.0 { 0.0 } else { 1.0 })
            .collect();
        let map = Grid::new(g, theta, 0.5, 0.0);
        let mut s = Scratch::default();
        let origin = Pose {
            pos: Vec2::new(50.0, 48.0),
            heading: 0.0,
        };
        let d = planner([0.0, 1.0, 0.0]).decide(&kin, &map, origin, [], &mut s);
        assert!(d.chosen.turn > 0.0, "turns left, toward +y: {d:?}");
    }

    #[test]
    fn cooperation_steers_away_from_a_rivals_path() {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 100.0, 100.0);
        let g = GridGeometry::new(100.0, 100.0, 1.0);
        let map = Grid::new(g, vec![0.0; 10_000], 0.5, 0.0);
        let mut s = Scratch::default();
        let origin = Pose {
            pos: Vec2::new(50.0, 50.0),
            heading: 0.0,
        };
        // A rival flying the same way just to the left: the force points right (-y).
        let rival = KnownPath {
            point: Vec2::new(60.0, 51.0),
            heading: 0.0,
        };
        let d =
            planner([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]).decide(&kin, &map, origin, [&rival], &mut s);
        assert!(d.force.y < 0.0);
        assert!(
            d.chosen.turn < 0.0,
            "turns right, away from the rival: {d:?}"
        );
    }
}
