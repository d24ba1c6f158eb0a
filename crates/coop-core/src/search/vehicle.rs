//! Vehicle kinematics (section 2.2): constant speed mu, movement sampling
//! time T_m, turn limit theta_m and m candidate headings spread evenly over
//! +-theta_m; and the boundary rule every strategy obeys.
//!
//! Boundary rule: a candidate next position is *feasible* when it lies in the
//! region and at least one of its two full-turn circles (the circle a vehicle
//! traces turning theta_m every step, left or right) lies in the region too.
//! A vehicle that only takes feasible moves can always keep turning on such
//! a circle, so it never has to leave the region. If no candidate is feasible
//! (a start too close to the edge) the vehicle takes the candidate heading
//! closest to the bearing of the region centre, its position clamped inside.
//!
//! In an irregular region (`region.boundary`, `region.holes`) "the region"
//! is the [`Area`]: a position must lie in it, and a full-turn circle has
//! its centre in it and no edge of the boundary or a hole nearer than the
//! turn radius; the fallback turns toward [`Area::centre`].

use std::sync::Arc;

use crate::geom::{heading_of, unit, wrap_angle, Area, Vec2};

/// A vehicle's position and heading (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position, region units.
    pub pos: Vec2,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

/// One candidate move from a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Index j in 0..m, from the hardest right turn to the hardest left turn.
    pub index: usize,
    /// Turn from the current heading, radians.
    pub turn: f64,
    /// The pose after the move.
    pub pose: Pose,
    /// unit(pose.heading), the direction of the move.
    pub dir: Vec2,
    /// Whether the move obeys the boundary rule.
    pub feasible: bool,
}

/// Kinematic limits shared by all vehicles of a scenario.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Distance per step, mu * T_m.
    pub step: f64,
    /// theta_m, radians.
    pub turn_limit: f64,
    /// The m turn offsets, right to left.
    pub turns: Vec<f64>,
    /// Radius of the full-turn circle (infinite without turning).
    pub turn_radius: f64,
    /// Region width.
    pub width: f64,
    /// Region height.
    pub height: f64,
    /// cos and sin of the offset from a heading to its left full-turn
    /// circle's centre, theta_m / 2 + pi / 2 (the right one is the mirror).
    circle_offset: (f64, f64),
    /// The irregular region inside the rectangle, where there is one.
    area: Option<Arc<Area>>,
}

impl Kinematics {
    /// Limits for speed `mu`, sampling time `dt`, `turn_limit` (radians), `m` headings.
    pub fn new(mu: f64, dt: f64, turn_limit: f64, m: usize, width: f64, height: f64) -> Self {
        let step = mu * dt;
        let turns = if m == 1 {
            vec![0.0]
        } else {
            (0..m)
                .map(|j| -turn_limit + 2.0 * turn_limit * j as f64 / (m - 1) as f64)
                .collect()
        };
        let turn_radius = if m >= 2 && turn_limit > 0.0 {
            step / (2.0 * (turn_limit / 2.0).sin())
        } else {
            f64::INFINITY
        };
        let off = turn_limit / 2.0 + std::f64::consts::FRAC_PI_2;
        Self {
            step,
            turn_limit,
            turns,
            turn_radius,
            width,
            height,
            circle_offset: (off.cos(), off.sin()),
            area: None,
        }
    }

    /// The same limits in the irregular region `area` (inside the
    /// rectangle), or in the whole rectangle with `None`.
    pub fn with_area(mut self, area: Option<Arc<Area>>) -> Self {
        self.area = area;
        self
    }

    /// The irregular region, where there is one (shared: clone it for a
    /// policy that keeps it).
    pub fn area(&self) -> Option<&Arc<Area>> {
        self.area.as_ref()
    }

    /// Number of candidate headings m.
    pub fn m(&self) -> usize {
        self.turns.len()
    }

    fn inside(&self, p: Vec2) -> bool {
        p.x >= 0.0
            && p.x <= self.width
            && p.y >= 0.0
            && p.y <= self.height
            && self.area.as_ref().map_or(true, |a| a.contains(p))
    }

    fn circle_inside(&self, c: Vec2) -> bool {
        let r = self.turn_radius;
        c.x - r >= 0.0
            && c.x + r <= self.width
            && c.y - r >= 0.0
            && c.y + r <= self.height
            && self.area.as_ref().map_or(true, |a| a.circle_inside(c, r))
    }

    /// Whether a vehicle at `pose` (heading = direction of the move that
    /// brought it there) satisfies the boundary rule.
    pub fn feasible(&self, pose: Pose) -> bool {
        if !self.inside(pose.pos) {
            return false;
        }
        if !self.turn_radius.is_finite() {
            return true;
        }
        let half = self.turn_limit / 2.0;
        let r = self.turn_radius;
        let left = pose.pos + unit(pose.heading + half + std::f64::consts::FRAC_PI_2) * r;
        let right = pose.pos + unit(pose.heading - half - std::f64::consts::FRAC_PI_2) * r;
        self.circle_inside(left) || self.circle_inside(right)
    }

    /// [`Kinematics::feasible`] for a pose whose unit heading `dir` is known.
    ///
    /// The circle centres are first placed by rotating `dir` (no sine or
    /// cosine); only when a centre lands within a tiny margin of where the
    /// rule flips is it recomputed exactly as [`Kinematics::feasible`] does,
    /// so the answer is the same.
    pub fn feasible_dir(&self, pose: Pose, dir: Vec2) -> bool {
        if self.area.is_some() {
            // The polygon's edges decide: the exact rule.
            return self.feasible(pose);
        }
        if !self.inside(pose.pos) {
            return false;
        }
        if !self.turn_radius.is_finite() {
            return true;
        }
        let r = self.turn_radius;
        let margin = 1e-9 * (1.0 + r + self.width + self.height);
        // More than 2r (and the margin) from every edge, both circles lie
        // inside whatever the heading: the rule holds without placing them.
        let (p, d) = (pose.pos, 2.0 * r + margin);
        if p.x > d && p.y > d && self.width - p.x > d && self.height - p.y > d {
            return true;
        }
        let (c, s) = self.circle_offset;
        let left = pose.pos + Vec2::new(c * dir.x - s * dir.y, s * dir.x + c * dir.y) * r;
        let right = pose.pos + Vec2::new(c * dir.x + s * dir.y, -s * dir.x + c * dir.y) * r;
        match (
            self.circle_clearance(left, margin),
            self.circle_clearance(right, margin),
        ) {
            (Some(true), _) | (_, Some(true)) => true,
            (Some(false), Some(false)) => false,
            _ => self.feasible(pose),
        }
    }

    /// Whether the full-turn circle at `c` lies in the region, when that
    /// holds or fails by more than `margin`.
    #[inline]
    fn circle_clearance(&self, c: Vec2, margin: f64) -> Option<bool> {
        let r = self.turn_radius;
        let gap = (c.x - r)
            .min(self.width - (c.x + r))
            .min(c.y - r)
            .min(self.height - (c.y + r));
        if gap > margin {
            Some(true)
        } else if gap < -margin {
            Some(false)
        } else {
            None
        }
    }

    /// The m candidate moves from `pose`, right to left.
    pub fn candidates(&self, pose: Pose, out: &mut Vec<Candidate>) {
        out.clear();
        for (index, &turn) in self.turns.iter().enumerate() {
            let heading = wrap_angle(pose.heading + turn);
            let dir = unit(heading);
            let next = Pose {
                pos: pose.pos + dir * self.step,
                heading,
            };
            out.push(Candidate {
                index,
                turn,
                pose: next,
                dir,
                feasible: self.feasible_dir(next, dir),
            });
        }
    }

    /// The move from `pose` turning by `want` radians (clamped to the turn
    /// limit; no turn without one): that one where the boundary rule
    /// allows it, else the feasible turn nearest it on a fine grid, else
    /// the fallback over `cands`.
    pub fn turn_toward(&self, pose: Pose, want: f64, cands: &[Candidate]) -> Pose {
        let limit = if self.turn_radius.is_finite() {
            self.turn_limit
        } else {
            0.0
        };
        let want = want.clamp(-limit, limit);
        let go = |turn: f64| {
            let heading = wrap_angle(pose.heading + turn);
            Pose {
                pos: pose.pos + unit(heading) * self.step,
                heading,
            }
        };
        let next = go(want);
        if self.feasible(next) {
            return next;
        }
        // The feasible turn nearest the wanted one, on a fine grid.
        const FINE: i32 = 16;
        let mut best: Option<(f64, Pose)> = None;
        for j in -FINE..=FINE {
            let t = limit * f64::from(j) / f64::from(FINE);
            let p = go(t);
            let err = (t - want).abs();
            if self.feasible(p) && best.as_ref().map_or(true, |(e, _)| err < *e) {
                best = Some((err, p));
            }
        }
        match best {
            Some((_, p)) => p,
            None => self.fallback(pose, cands).pose,
        }
    }

    /// The move from `pose` toward the point `goal` (a vehicle returning to
    /// base): the turn toward its bearing, except that a goal inside the
    /// circle a full turn on that side flies is flown away from, straight,
    /// until it is not (turning toward it would circle it for ever). The
    /// steps of a full turn are chords of a circle of radius
    /// [`Kinematics::turn_radius`] whose centre lies at half the turn limit
    /// past the side: while the goal is outside it, turning on keeps it
    /// there, so the rule does not flicker.
    pub fn home(&self, pose: Pose, goal: Vec2, cands: &[Candidate]) -> Pose {
        let want = wrap_angle(heading_of(goal - pose.pos) - pose.heading);
        let r = self.turn_radius;
        let circled = r.is_finite() && {
            let side = if want >= 0.0 { 1.0 } else { -1.0 };
            let towards =
                pose.heading + side * (self.turn_limit / 2.0 + std::f64::consts::FRAC_PI_2);
            (goal - (pose.pos + unit(towards) * r)).norm() < r
        };
        self.turn_toward(pose, if circled { 0.0 } else { want }, cands)
    }

    /// The fallback move when no candidate is feasible: the heading closest
    /// to the bearing of the region centre, clamped into the region.
    /// Given no candidates at all, it makes the m candidates of `pose` and
    /// falls back over them.
    pub fn fallback(&self, pose: Pose, cands: &[Candidate]) -> Candidate {
        if cands.is_empty() {
            let mut all = Vec::with_capacity(self.turns.len());
            self.candidates(pose, &mut all);
            assert!(!all.is_empty(), "the scenario check keeps m >= 1");
            return self.fallback(pose, &all);
        }
        let centre = match &self.area {
            Some(a) => a.centre(),
            None => Vec2::new(self.width / 2.0, self.height / 2.0),
        };
        let bearing = heading_of(centre - pose.pos);
        let mut best = cands[0];
        let mut best_err = f64::INFINITY;
        for c in cands {
            let err = wrap_angle(c.pose.heading - bearing).abs();
            if err < best_err {
                best = *c;
                best_err = err;
            }
        }
        best.pose.pos = Vec2::new(
            best.pose.pos.x.clamp(0.0, self.width),
            best.pose.pos.y.clamp(0.0, self.height),
        );
        if let Some(a) = &self.area {
            // Into the area: where the move would leave it, the vehicle
            // turns where it is.
            if !a.contains(best.pose.pos) {
                best.pose.pos = a.clamp(pose.pos);
            }
        }
        best
    }
}

/// The planner's tie rule, the one every argmax over candidates keeps:
/// whether a candidate of `score` and `turn` beats the best so far, of
/// `best_score` and `best_turn`. The larger score wins; an exact tie goes to
/// the smaller |turn|; a tie in that too to the candidate tried first (so
/// candidates are tried in index order).
#[inline]
pub fn beats(score: f64, turn: f64, best_score: f64, best_turn: f64) -> bool {
    match score.total_cmp(&best_score) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => turn.abs() < best_turn.abs(),
    }
}

/// Picks the best feasible candidate by `score` with the tie rule of
/// [`beats`]. Falls back as the module says.
pub fn choose(
    kin: &Kinematics,
    pose: Pose,
    cands: &[Candidate],
    score: impl Fn(&Candidate) -> f64,
) -> Candidate {
    let mut best: Option<(f64, &Candidate)> = None;
    for c in cands.iter().filter(|c| c.feasible) {
        let s = score(c);
        best = match best {
            None => Some((s, c)),
            Some((bs, bc)) => {
                if beats(s, c.turn, bs, bc.turn) {
                    Some((s, c))
                } else {
                    Some((bs, bc))
                }
            }
        };
    }
    match best {
        Some((_, c)) => *c,
        None => kin.fallback(pose, cands),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn homing_reaches_its_goal_from_anywhere() {
        // The chapter's vehicles (2 a step, 15 degrees: turn radius 7.66),
        // a goal within 4: from 2000 poses on a lattice of positions and
        // headings, each within 200 steps, never leaving the region.
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
        let goal = Vec2::new(100.0, 100.0);
        let mut cands = Vec::new();
        let mut worst = 0;
        for k in 0..2000u32 {
            let x = 10.0 + f64::from(k % 20) * 9.0 + f64::from(k % 7) * 0.37;
            let y = 10.0 + f64::from((k / 20) % 10) * 18.0 + f64::from(k % 5) * 0.61;
            let mut pose = Pose {
                pos: Vec2::new(x, y),
                heading: f64::from(k) * 0.7,
            };
            let mut steps = 0;
            while (pose.pos - goal).norm() > 4.0 {
                kin.candidates(pose, &mut cands);
                let next = kin.home(pose, goal, &cands);
                assert!(wrap_angle(next.heading - pose.heading).abs() <= kin.turn_limit + 1e-12);
                assert!(kin.feasible(next));
                pose = next;
                steps += 1;
                assert!(
                    steps <= 200,
                    "from ({x}, {y}): still {} away",
                    (pose.pos - goal).norm()
                );
            }
            worst = worst.max(steps);
        }
        // The farthest start is 127 away: 64 steps straight, plus turns.
        assert!(worst < 120, "{worst} steps");
    }

    fn kin() -> Kinematics {
        Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0)
    }

    #[test]
    fn feasibility_from_the_direction_is_the_boundary_rule() {
        let mut rng = crate::rng::Stream::derive(9, "feasible", 0);
        for (limit, m) in [(15.0, 3), (5.0, 5), (45.0, 2), (0.0, 3)] {
            let k = Kinematics::new(2.0, 1.0, f64::to_radians(limit), m, 200.0, 150.0);
            for i in 0..20_000 {
                // Near the edges, where the circles touch the boundary.
                let r = k.turn_radius.min(100.0);
                let x = if i % 2 == 0 {
                    rng.range(-1.0, 2.0 * r + 3.0)
                } else {
                    rng.range(0.0, 200.0)
                };
                let y = rng.range(-1.0, 151.0);
                let heading = rng.range(-4.0, 4.0);
                let heading = if rng.chance(0.1) {
                    (heading * 2.0).round() * FRAC_PI_2 / 2.0
                } else {
                    heading
                };
                let pose = Pose {
                    pos: Vec2::new(x, y),
                    heading,
                };
                assert_eq!(
                    k.feasible_dir(pose, unit(heading)),
                    k.feasible(pose),
                    "{pose:?}"
                );
            }
        }
    }

    #[test]
    fn candidates_spread_over_the_turn_limit() {
        let k = kin();
        let mut c = Vec::new();
        k.candidates(
            Pose {
                pos: Vec2::new(100.0, 100.0),
                heading: 0.0,
            },
            &mut c,
        );
        assert_eq!(c.len(), 3);
        assert!((c[0].turn + 15f64.to_radians()).abs() < 1e-12);
        assert_eq!(c[1].turn, 0.0);
        for x in &c {
            assert!(((x.pose.pos - Vec2::new(100.0, 100.0)).norm() - 2.0).abs() < 1e-12);
            assert!(x.feasible);
        }
    }

    #[test]
    fn boundary_rule_refuses_moves_that_cannot_turn_back() {
        let k = kin();
        // Heading straight at the top wall, 3 units away: no full turn fits.
        let p = Pose {
            pos: Vec2::new(100.0, 197.0),
            heading: FRAC_PI_2,
        };
        assert!(!k.feasible(p));
        // Parallel to the wall at the same distance: the turn away fits.
        let p = Pose {
            pos: Vec2::new(100.0, 197.0),
            heading: 0.0,
        };
        assert!(k.feasible(p));
    }

    #[test]
    fn a_vehicle_that_always_turns_left_stays_inside() {
        let k = kin();
        let mut pose = Pose {
            pos: Vec2::new(10.0, 100.0),
            heading: FRAC_PI_2,
        };
        let mut c = Vec::new();
        for _ in 0..500 {
            k.candidates(pose, &mut c);
            pose = choose(&k, pose, &c, |x| x.pose.pos.y).pose;
            assert!(
                pose.pos.x >= 0.0
                    && pose.pos.x <= 200.0
                    && pose.pos.y >= 0.0
                    && pose.pos.y <= 200.0
            );
        }
    }
}
