//! The chapter's two baselines (section 4.2): random search within the turn
//! limit and the boundary, and the standard "zamboni" coverage pattern
//! (Ablavsky and Snorrason, 2000).
//!
//! Random search draws its move uniformly from the feasible candidates.
//!
//! Zamboni: the region is cut into one vertical sector per vehicle; a sector
//! holds lanes one swath apart. Because a turn of theta_m per step has a
//! diameter D larger than a swath, consecutive passes cannot use adjacent
//! lanes: the pattern flies up lane i and back down lane i + s, with
//! s = ceil(D / swath), then up lane i + 1, and so on, so every turn is at
//! least D wide; after lanes 0..2s it moves to the next block. Lanes end a
//! turn radius from the top and bottom edges so the turns fit the region.
//! The vehicle tracks its lane with pure pursuit: it takes the feasible
//! candidate whose heading points closest to a carrot one turn diameter
//! down the lane. A vehicle first flies straight to the start of its
//! sector's first lane (the end nearer to it). When the sector is done, the
//! pattern starts again.

use crate::geom::{heading_of, wrap_angle, Vec2};
use crate::rng::Stream;

use super::vehicle::{choose, Candidate, Kinematics, Pose};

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

/// One vehicle's zamboni pattern over its sector.
#[derive(Clone, Debug)]
pub struct Zamboni {
    lanes: Vec<f64>,
    current: usize,
    up: bool,
    y_lo: f64,
    y_hi: f64,
    lookahead: f64,
    approaching: bool,
}

impl Zamboni {
    /// The pattern for the sector [x0, x1] of a region `height` high.
    pub fn new(x0: f64, x1: f64, height: f64, swath: f64, turn_radius: f64) -> Self {
        let radius = if turn_radius.is_finite() {
            turn_radius
        } else {
            0.0
        };
        let count = (((x1 - x0) / swath).ceil() as usize).max(1);
        let xs: Vec<f64> = (0..count)
            .map(|i| {
                (x0 + swath * (i as f64 + 0.5))
                    .min(x1 - swath / 2.0)
                    .max(x0)
            })
            .collect();
        // Saturating: a turn far wider than the swath makes one block of
        // every lane, flown in order.
        let skip = ((2.0 * radius / swath).ceil() as usize).max(1);
        let mut order = Vec::with_capacity(count);
        let mut taken = vec![false; count];
        let mut block = 0;
        while block < count {
            // Lanes from count on are outside: i stops where block + i does.
            for i in 0..skip.min(count - block) {
                for j in [block + i, (block + i).saturating_add(skip)] {
                    if j < count && !taken[j] {
                        taken[j] = true;
                        order.push(j);
                    }
                }
            }
            block = block.saturating_add(skip.saturating_mul(2));
        }
        let lanes = order.iter().map(|&j| xs[j]).collect();
        let margin = (radius + 1e-6).min(height / 2.0);
        Self {
            lanes,
            current: 0,
            up: true,
            y_lo: margin,
            y_hi: height - margin,
            lookahead: (2.0 * radius).max(swath),
            approaching: true,
        }
    }

    /// The lane x positions in flying order (for tests and drawing).
    pub fn lane_order(&self) -> Vec<f64> {
        self.lanes.clone()
    }

    /// Chooses the next move and advances along the pattern.
    pub fn next_move(&mut self, kin: &Kinematics, pose: Pose, cands: &[Candidate]) -> Candidate {
        if self.approaching {
            // Fly the first lane in the direction that starts nearer the vehicle.
            self.up = pose.pos.y <= (self.y_lo + self.y_hi) / 2.0;
            let start = Vec2::new(self.lanes[0], if self.up { self.y_lo } else { self.y_hi });
            if (start - pose.pos).norm() > self.lookahead {
                let bearing = heading_of(start - pose.pos);
                return choose(kin, pose, cands, |c| {
                    -wrap_angle(c.pose.heading - bearing).abs()
                });
            }
            self.approaching = false;
        }
        let x = self.lanes[self.current];
        let done = if self.up {
            pose.pos.y >= self.y_hi
        } else {
            pose.pos.y <= self.y_lo
        };
        if done && (pose.pos.x - x).abs() <= kin.step {
            // Passes alternate direction, also across the restart of the pattern.
            self.current = (self.current + 1) % self.lanes.len();
            self.up = !self.up;
        }
        let x = self.lanes[self.current];
        let dir = if self.up { 1.0 } else { -1.0 };
        let y = pose.pos.y.clamp(self.y_lo, self.y_hi);
        let carrot_y = (y + dir * self.lookahead).clamp(self.y_lo, self.y_hi);
        let carrot = if (carrot_y - y).abs() < 1e-9 {
            Vec2::new(x, y + dir * self.lookahead)
        } else {
            Vec2::new(x, carrot_y)
        };
        let bearing = heading_of(carrot - pose.pos);
        choose(kin, pose, cands, |c| {
            -wrap_angle(c.pose.heading - bearing).abs()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_lanes_are_at_least_a_turn_diameter_apart_within_a_block() {
        let z = Zamboni::new(0.0, 100.0, 200.0, 8.0, 7.66);
        let xs = z.lane_order();
        // 13 lanes, all visited once.
        assert_eq!(xs.len(), 13);
        let mut sorted = xs.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        assert_eq!(sorted.len(), 13);
        // The first pass pair: up lane 0, down lane 0 + s, s = ceil(15.32 / 8) = 2.
        assert_eq!(xs[0], 4.0);
        assert_eq!(xs[1], 20.0);
        assert_eq!(xs[2], 12.0);
    }

    #[test]
    fn a_turn_far_wider_than_the_swath_makes_one_block_in_order() {
        // 2r / swath = 2e9 lanes of skip over 1 000 lanes: one block, flown
        // lane by lane, built without walking the skip (it used to hang).
        let z = Zamboni::new(0.0, 1000.0, 200.0, 1.0, 1e9);
        let xs = z.lane_order();
        assert_eq!(xs.len(), 1000);
        assert!(xs.windows(2).all(|w| w[1] - w[0] == 1.0), "in order");
        // An infinite ratio saturates instead of overflowing.
        let z = Zamboni::new(0.0, 10.0, 200.0, 1.0, f64::MAX);
        assert_eq!(z.lane_order().len(), 10);
    }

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
