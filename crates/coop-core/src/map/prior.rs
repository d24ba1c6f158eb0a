//! A priori knowledge: the initial search map (section 2.1) from polygons of
//! known certainty and a Gaussian target prior (eq. 8).

use super::GridGeometry;
use super::MapOptions;
use crate::geom::{point_in_polygon, Vec2};

/// p(x, y) = exp(-d_c(x, y)^2 / sigma) with d_c the distance to the nearest centre (eq. 8).
pub fn target_probability(p: Vec2, centers: &[Vec2], sigma: f64) -> f64 {
    let d2 = centers
        .iter()
        .map(|c| (p - c).norm_squared())
        .fold(f64::INFINITY, f64::min);
    (-d2 / sigma).exp()
}

/// The target prior p per cell (all zero without targets).
pub fn target_field(geometry: &GridGeometry, options: &MapOptions) -> Vec<f64> {
    let Some(t) = &options.targets else {
        return vec![0.0; geometry.len()];
    };
    let centers: Vec<Vec2> = t.centers.iter().map(|c| Vec2::new(c[0], c[1])).collect();
    (0..geometry.len())
        .map(|i| target_probability(geometry.center(i), &centers, t.sigma))
        .collect()
}

/// The initial certainty per cell: `initial_certainty`, then 1 - p where a
/// target prior is given, then each polygon in order (cells by centre).
pub fn initial_certainty(
    geometry: &GridGeometry,
    options: &MapOptions,
    targets: &[f64],
) -> Vec<f64> {
    let mut theta = vec![options.initial_certainty; geometry.len()];
    if options.targets.is_some() {
        for (t, p) in theta.iter_mut().zip(targets) {
            *t = 1.0 - p;
        }
    }
    for poly in &options.polygons {
        let vs: Vec<Vec2> = poly
            .vertices
            .iter()
            .map(|v| Vec2::new(v[0], v[1]))
            .collect();
        let (mut lo, mut hi) = (vs[0], vs[0]);
        for v in &vs {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        for iy in geometry.row_range(lo.y, hi.y) {
            for ix in geometry.col_range(lo.x, hi.x) {
                let idx = iy * geometry.cols + ix;
                if point_in_polygon(geometry.center(idx), &vs) {
                    theta[idx] = poly.certainty;
                }
            }
        }
    }
    theta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_prior_is_eq_8() {
        let c = [Vec2::new(50.0, 50.0), Vec2::new(100.0, 150.0)];
        let sigma = 2.0 * std::f64::consts::PI * 1200f64.sqrt();
        assert_eq!(target_probability(Vec2::new(50.0, 50.0), &c, sigma), 1.0);
        let p = target_probability(Vec2::new(60.0, 50.0), &c, sigma);
        assert!((p - (-100.0 / sigma).exp()).abs() < 1e-15);
        // The nearest centre decides.
        let q = target_probability(Vec2::new(100.0, 140.0), &c, sigma);
        assert!((q - p).abs() < 1e-15);
    }
}
