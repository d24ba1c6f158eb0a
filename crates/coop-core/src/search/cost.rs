//! The multi-objective cost J (section 4.1, eqs. 4-7).
//!
//! - J_S1 (eq. 4): the certainty gain sum over the sweep rectangle of a move.
//! - J_S2 (eq. 5): the uncertainty sum 1 - S over the triangle ahead of it.
//! - J_C1 (eqs. 3, 6): exp(gamma0 |F_i| cos(theta_i(j) / 2)), theta_i(j) the
//!   angle between the rivaling force F_i and candidate j's heading.
//!
//! Each term is normalised by its maximum over the candidates (J / max_j J).
//! A term whose maximum is zero (nothing left to gain) normalises to zero for
//! every candidate. J_C1 is normalised in log space, exp(gamma0 |F| (c_j -
//! max c)), which is the same ratio but cannot overflow for large forces.

use crate::geom::{heading_of, wrap_angle, Vec2};
use crate::map::{SearchMap, Spans};

use super::sensor::{sweep_spans, triangle_spans_axis};

/// J_S1 (eq. 4) for the move `p0` -> `p1`; `region` is scratch space and
/// holds the sweep rectangle afterwards.
pub fn j_s1(
    map: &(impl SearchMap + ?Sized),
    p0: Vec2,
    p1: Vec2,
    swath: f64,
    region: &mut Spans,
) -> f64 {
    sweep_spans(map.geometry(), p0, p1, swath, region);
    map.gain_sum(region)
}

/// J_S2 (eq. 5) for the triangle ahead of `apex` along the unit vector
/// `dir`, with `tan_half` = tan(half-angle); `region` holds the triangle
/// afterwards.
pub fn j_s2(
    map: &(impl SearchMap + ?Sized),
    apex: Vec2,
    dir: Vec2,
    length: f64,
    tan_half: f64,
    region: &mut Spans,
) -> f64 {
    triangle_spans_axis(map.geometry(), apex, dir, length, tan_half, region);
    map.uncertainty_sum(region)
}

/// cos(theta_i(j) / 2) for a candidate heading under force `force` (1 without force).
pub fn c1_cos(force: Vec2, heading: f64) -> f64 {
    c1_cos_from((force.norm() != 0.0).then(|| heading_of(force)), heading)
}

/// [`c1_cos`] given the force's bearing (`None` without force).
#[inline]
pub fn c1_cos_from(bearing: Option<f64>, heading: f64) -> f64 {
    match bearing {
        None => 1.0,
        Some(b) => (wrap_angle(heading - b) / 2.0).cos(),
    }
}

/// J_C1 (eq. 6), unnormalised: the reference the C1 term is tested against.
#[cfg(test)]
pub fn j_c1(force: Vec2, heading: f64, gamma0: f64) -> f64 {
    (gamma0 * force.norm() * c1_cos(force, heading)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Grid, GridGeometry};

    #[test]
    fn s1_sums_gain_over_the_sweep() {
        let g = GridGeometry::new(20.0, 20.0, 1.0);
        let m = Grid::new(g, vec![0.0; 400], 0.5, 0.0);
        // 2 x 8 cells, each gains 0.5.
        let mut r = Spans::default();
        let s = j_s1(&m, Vec2::new(5.0, 10.0), Vec2::new(7.0, 10.0), 8.0, &mut r);
        assert_eq!(s, 8.0);
        assert_eq!(r.cell_count(), 16);
    }

    #[test]
    fn c1_prefers_the_candidate_aligned_with_the_force() {
        use crate::search::terms::{Term, TermInput, C1};
        use crate::search::vehicle::{Kinematics, Pose};
        let force = Vec2::new(0.0, -5.0); // pushes toward -y
        let headings = [-15f64.to_radians(), 0.0, 15f64.to_radians()];
        let raw: Vec<f64> = headings.iter().map(|&h| c1_cos(force, h)).collect();
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 20.0, 20.0);
        let g = GridGeometry::new(20.0, 20.0, 1.0);
        let m = Grid::new(g, vec![0.0; 400], 0.5, 0.0);
        let x = |force| TermInput {
            targets: None,
            kin: &kin,
            map: &m,
            origin: Pose {
                pos: Vec2::new(10.0, 10.0),
                heading: 0.0,
            },
            force,
        };
        let c1 = C1::new(1.0);
        let mut j = vec![0.0; 3];
        c1.normalise(&x(force), &raw, &mut j);
        assert!(j[0] > j[1] && j[1] > j[2], "{j:?}");
        assert_eq!(j[0], 1.0);
        // The normalised value is the ratio of eq. 6 values.
        let ratio = j_c1(force, headings[1], 1.0) / j_c1(force, headings[0], 1.0);
        assert!((j[1] - ratio).abs() < 1e-12);
        // Without force every candidate scores the same.
        c1.normalise(&x(Vec2::zeros()), &[1.0, 1.0, 1.0], &mut j);
        assert_eq!(j, vec![1.0, 1.0, 1.0]);
    }

    #[test]
    fn normalisation_divides_by_the_maximum() {
        let mut j = vec![0.0; 2];
        crate::search::terms::by_max(&[2.0, 4.0], &mut j);
        assert_eq!(j, vec![0.5, 1.0]);
        crate::search::terms::by_max(&[0.0, 0.0], &mut j);
        assert_eq!(j, vec![0.0, 0.0]);
    }
}
