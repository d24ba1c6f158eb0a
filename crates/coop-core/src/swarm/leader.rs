//! Member 1's motion: stationary (x^1(t+1) = x^1(t), eq. 15), a constant
//! velocity, or a waypoint path flown at constant speed that ends at the
//! last waypoint. The leader moves at every time index: it follows its own
//! plan and senses nobody, so it has no T^1 and no delays.

use serde::{Deserialize, Serialize};

use super::space::{dist, unit};

fn d_speed() -> f64 {
    0.1
}

/// How member 1 moves.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum LeaderMotion {
    /// It stays put (eq. 15).
    #[default]
    Stationary,
    /// It moves by `velocity` every time index.
    Velocity,
    /// It flies through `waypoints` at `speed` and stops at the last.
    Waypoints,
}

/// Member 1's motion (the mobile swarm).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaderOptions {
    /// `"stationary"`, `"velocity"` or `"waypoints"` (default: `"stationary"`).
    #[serde(default)]
    pub motion: LeaderMotion,
    /// Velocity: displacement per time index, M numbers, length units
    /// (required for `"velocity"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Waypoints: the path, lists of M numbers, length units (required for
    /// `"waypoints"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// Waypoints: distance flown per time index, length units (default: 0.1).
    #[serde(default = "d_speed")]
    pub speed: f64,
}

impl Default for LeaderOptions {
    fn default() -> Self {
        Self {
            motion: LeaderMotion::Stationary,
            velocity: None,
            waypoints: None,
            speed: d_speed(),
        }
    }
}

/// Member 1's motion, in units per time index.
#[derive(Clone, Debug, PartialEq)]
pub enum LeaderPath {
    /// Never moves.
    Stationary,
    /// Moves by this vector at every step.
    Velocity(Vec<f64>),
    /// Flies through `points` at `speed` and stops at the last one.
    Waypoints {
        /// The path.
        points: Vec<Vec<f64>>,
        /// Distance per step.
        speed: f64,
        /// The waypoint being flown to.
        next: usize,
    },
}

impl LeaderPath {
    /// From checked options.
    pub fn new(o: &LeaderOptions) -> Self {
        match o.motion {
            LeaderMotion::Stationary => LeaderPath::Stationary,
            LeaderMotion::Velocity => LeaderPath::Velocity(o.velocity.clone().unwrap_or_default()),
            LeaderMotion::Waypoints => LeaderPath::Waypoints {
                points: o.waypoints.clone().unwrap_or_default(),
                speed: o.speed,
                next: 0,
            },
        }
    }

    /// Whether the leader is meant to move (the mobile swarm).
    pub fn is_mobile(&self) -> bool {
        !matches!(self, LeaderPath::Stationary)
    }

    /// The unit direction of the leader's first move from `start`, if it moves.
    pub fn first_direction(&self, start: &[f64]) -> Option<Vec<f64>> {
        match self {
            LeaderPath::Stationary => None,
            LeaderPath::Velocity(v) => unit(v),
            LeaderPath::Waypoints { points, .. } => points.iter().find_map(|p| {
                let d: Vec<f64> = p.iter().zip(start).map(|(a, b)| a - b).collect();
                unit(&d)
            }),
        }
    }

    /// Moves `pos` one time index along the path.
    pub fn advance(&mut self, pos: &mut [f64]) {
        match self {
            LeaderPath::Stationary => {}
            LeaderPath::Velocity(v) => pos.iter_mut().zip(v.iter()).for_each(|(x, v)| *x += v),
            LeaderPath::Waypoints {
                points,
                speed,
                next,
            } => {
                let mut left = *speed;
                while left > 0.0 && *next < points.len() {
                    let target = &points[*next];
                    let gap = dist(target, pos);
                    if gap <= left {
                        pos.copy_from_slice(target);
                        left -= gap;
                        *next += 1;
                    } else {
                        let k = left / gap;
                        pos.iter_mut()
                            .zip(target.iter())
                            .for_each(|(x, t)| *x += k * (t - *x));
                        left = 0.0;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waypoints_at_constant_speed_then_stop() {
        let mut p = LeaderPath::Waypoints {
            points: vec![vec![1.0, 0.0], vec![1.0, 1.0]],
            speed: 0.75,
            next: 0,
        };
        assert_eq!(p.first_direction(&[0.0, 0.0]), Some(vec![1.0, 0.0]));
        let mut x = vec![0.0, 0.0];
        p.advance(&mut x);
        assert_eq!(x, [0.75, 0.0]);
        p.advance(&mut x);
        assert!(
            (x[0] - 1.0).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12,
            "{x:?}"
        );
        p.advance(&mut x);
        p.advance(&mut x);
        assert_eq!(x, [1.0, 1.0]);
    }

    #[test]
    fn velocity_and_stationary() {
        let mut v = LeaderPath::Velocity(vec![0.0, 0.5, -1.0]);
        let mut x = vec![1.0, 1.0, 1.0];
        v.advance(&mut x);
        v.advance(&mut x);
        assert_eq!(x, [1.0, 2.0, -1.0]);
        assert!(v.is_mobile());
        let mut s = LeaderPath::Stationary;
        s.advance(&mut x);
        assert_eq!(x, [1.0, 2.0, -1.0]);
        assert_eq!(s.first_direction(&x), None);
    }
}
