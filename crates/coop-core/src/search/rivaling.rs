//! The rivaling force between agents (section 3.1, eqs. 1-2).
//!
//! Agent A_j exerts a force on A_i only when (condition 1) A_j's last known
//! plan point lies within mu_bar of A_i and within +-phi_bar of A_i's heading,
//! and (condition 2) their headings differ by at most chi_bar, or by
//! 180 degrees within chi_bar. Then F_ij = k1 exp(-alpha rho_ij) rho_hat_ij,
//! with rho_ij the distance from A_i to A_j's path (a straight segment through
//! the plan point, `path_behind` back and `path_ahead` forward, Fig. 1.7) and
//! rho_hat_ij the unit vector from the nearest path point to A_i: the force
//! pushes A_i off the other agent's path. When A_i sits exactly on the path,
//! rho_hat is the path's left normal.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::geom::{closest_on_segment, heading_of, unit, wrap_angle, Vec2};
use serde::{Deserialize, Serialize};

/// Parameters of eqs. 1-2, angles in radians.
#[derive(Clone, Debug)]
pub struct RivalingForce {
    /// k1.
    pub k1: f64,
    /// alpha.
    pub alpha: f64,
    /// mu_bar.
    pub max_distance: f64,
    /// phi_bar.
    pub max_bearing: f64,
    /// chi_bar.
    pub max_heading_diff: f64,
    /// Path length ahead of the plan point.
    pub path_ahead: f64,
    /// Path length behind the plan point.
    pub path_behind: f64,
}

/// What an agent knows of another's plan: p_j(k+q-d) and h_j(k+q-d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnownPath {
    /// The last planned position received.
    pub point: Vec2,
    /// The heading at that position, radians.
    pub heading: f64,
}

impl RivalingForce {
    /// The force a scenario's `[rivaling]` table describes (degrees to radians).
    pub fn from_options(r: &RivalingOptions) -> Self {
        Self {
            k1: r.k1,
            alpha: r.alpha,
            max_distance: r.max_distance,
            max_bearing: r.max_bearing_deg.to_radians(),
            max_heading_diff: r.max_heading_diff_deg.to_radians(),
            path_ahead: r.path_ahead,
            path_behind: r.path_behind,
        }
    }

    /// Condition 1: `other` within mu_bar and +-phi_bar of A_i's heading.
    pub fn condition1(&self, pos: Vec2, heading: f64, other: Vec2) -> bool {
        let d = other - pos;
        let dist = d.norm();
        if dist > self.max_distance {
            return false;
        }
        dist == 0.0 || wrap_angle(heading_of(d) - heading).abs() <= self.max_bearing
    }

    /// Condition 2: headings alike or opposite within chi_bar.
    pub fn condition2(&self, heading: f64, other_heading: f64) -> bool {
        let chi = wrap_angle(other_heading - heading).abs();
        chi <= self.max_heading_diff || (PI - chi) <= self.max_heading_diff
    }

    /// F_ij (eq. 1): the force `other` exerts on an agent at `pos` heading `heading`.
    pub fn force(&self, pos: Vec2, heading: f64, other: &KnownPath) -> Vec2 {
        if !(self.condition1(pos, heading, other.point) && self.condition2(heading, other.heading))
        {
            return Vec2::zeros();
        }
        let u = unit(other.heading);
        let a = other.point - u * self.path_behind;
        let b = other.point + u * self.path_ahead;
        let near = closest_on_segment(pos, a, b);
        let off = pos - near;
        let rho = off.norm();
        let dir = if rho > 1e-12 {
            off / rho
        } else {
            unit(other.heading + FRAC_PI_2)
        };
        dir * (self.k1 * (-self.alpha * rho).exp())
    }

    /// F_i (eq. 2): the sum over every known path.
    pub fn total<'a>(
        &self,
        pos: Vec2,
        heading: f64,
        others: impl IntoIterator<Item = &'a KnownPath>,
    ) -> Vec2 {
        others
            .into_iter()
            .fold(Vec2::zeros(), |acc, o| acc + self.force(pos, heading, o))
    }
}

fn d_k1() -> f64 {
    50.0
}
fn d_one() -> f64 {
    1.0
}
fn d_mu_bar() -> f64 {
    40.0
}
fn d_phi_bar() -> f64 {
    60.0
}
fn d_chi_bar() -> f64 {
    30.0
}
fn d_path_ahead() -> f64 {
    40.0
}
fn d_path_behind() -> f64 {
    20.0
}

/// The rivaling force F_ij (eqs. 1-2) and cooperation cost (eq. 3).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RivalingOptions {
    /// k1, force at zero distance (default: 50).
    #[serde(default = "d_k1")]
    pub k1: f64,
    /// alpha, decay rate of the force with distance, per region unit (default: 1).
    #[serde(default = "d_one")]
    pub alpha: f64,
    /// gamma0 in eq. 3 (default: 1).
    #[serde(default = "d_one")]
    pub gamma0: f64,
    /// mu_bar, condition 1's maximum distance, region units (default: 40).
    #[serde(default = "d_mu_bar")]
    pub max_distance: f64,
    /// phi_bar, condition 1's maximum bearing off the heading, degrees (default: 60).
    #[serde(default = "d_phi_bar")]
    pub max_bearing_deg: f64,
    /// chi_bar, condition 2's maximum heading difference, degrees (default: 30).
    #[serde(default = "d_chi_bar")]
    pub max_heading_diff_deg: f64,
    /// Length of the other vehicle's path ahead of its last known plan point (default: 40).
    #[serde(default = "d_path_ahead")]
    pub path_ahead: f64,
    /// Length of the other vehicle's path behind its last known plan point (default: 20).
    #[serde(default = "d_path_behind")]
    pub path_behind: f64,
}

impl Default for RivalingOptions {
    fn default() -> Self {
        Self {
            k1: d_k1(),
            alpha: d_one(),
            gamma0: d_one(),
            max_distance: d_mu_bar(),
            max_bearing_deg: d_phi_bar(),
            max_heading_diff_deg: d_chi_bar(),
            path_ahead: d_path_ahead(),
            path_behind: d_path_behind(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RivalingForce {
        // The chapter's k1 = 50, alpha = 1 with coop's defaults for the rest.
        RivalingForce::from_options(&RivalingOptions::default())
    }

    /// Fig. 1.6: A1 at the origin heading +x. A2 ahead-left, heading nearly
    /// the same way (both conditions). A3 ahead, crossing at right angles
    /// (condition 1 only). A4 behind, same heading (condition 2 only).
    #[test]
    fn fig_1_6_only_a2_exerts_a_force() {
        let f = params();
        let (p1, h1) = (Vec2::zeros(), 0.0);
        let a2 = KnownPath {
            point: Vec2::new(15.0, 6.0),
            heading: 10f64.to_radians(),
        };
        let a3 = KnownPath {
            point: Vec2::new(12.0, -5.0),
            heading: 95f64.to_radians(),
        };
        let a4 = KnownPath {
            point: Vec2::new(-15.0, 3.0),
            heading: -5f64.to_radians(),
        };
        assert!(f.condition1(p1, h1, a2.point) && f.condition2(h1, a2.heading));
        assert!(f.condition1(p1, h1, a3.point) && !f.condition2(h1, a3.heading));
        assert!(!f.condition1(p1, h1, a4.point) && f.condition2(h1, a4.heading));
        assert!(f.force(p1, h1, &a2).norm() > 0.0);
        assert_eq!(f.force(p1, h1, &a3), Vec2::zeros());
        assert_eq!(f.force(p1, h1, &a4), Vec2::zeros());
        // A2's path runs to A1's left, so the force pushes A1 to the right (-y).
        let fa2 = f.force(p1, h1, &a2);
        assert!(fa2.y < 0.0);
        // Magnitude k1 exp(-alpha rho), rho the distance to A2's path line.
        let u = unit(a2.heading);
        let rho = ((p1 - a2.point).perp(&u)).abs();
        assert!((fa2.norm() - 50.0 * (-rho).exp()).abs() < 1e-12);
        // Opposite headings also satisfy condition 2.
        assert!(f.condition2(0.0, PI - 0.2));
    }

    #[test]
    fn total_is_the_sum() {
        let f = params();
        let a = KnownPath {
            point: Vec2::new(10.0, 1.0),
            heading: 0.0,
        };
        let b = KnownPath {
            point: Vec2::new(10.0, -2.0),
            heading: 0.0,
        };
        let t = f.total(Vec2::zeros(), 0.0, [&a, &b]);
        let s = f.force(Vec2::zeros(), 0.0, &a) + f.force(Vec2::zeros(), 0.0, &b);
        assert_eq!(t, s);
    }
}
