//! The regions a move touches: the sweep rectangle between p(k) and p(k+1)
//! that the sensor visits (S1, eq. 4) and the triangular region ahead of a
//! candidate (S2, eq. 5). Cells are selected by centre.
//!
//! The sweep rectangle is half-open along the track and across it
//! (0 <= s < |p(k+1) - p(k)|, -W/2 <= t < W/2), so a straight flight tiles
//! the ground without counting any cell twice.

use crate::geom::{unit, Vec2};
use crate::map::GridGeometry;

/// Calls `f` with every cell whose centre lies in the sweep rectangle of
/// width `swath` from `p0` to `p1`.
#[inline]
pub fn for_each_sweep_cell(
    g: &GridGeometry,
    p0: Vec2,
    p1: Vec2,
    swath: f64,
    mut f: impl FnMut(usize),
) {
    let d = p1 - p0;
    let len = d.norm();
    if len == 0.0 {
        return;
    }
    let u = d / len;
    let n = Vec2::new(-u.y, u.x);
    let h = swath / 2.0;
    let corners = [p0 + n * h, p0 - n * h, p1 + n * h, p1 - n * h];
    let (lo, hi) = bounds(&corners);
    for iy in g.row_range(lo.y, hi.y) {
        let cy = (iy as f64 + 0.5) * g.cell;
        for ix in g.col_range(lo.x, hi.x) {
            let c = Vec2::new((ix as f64 + 0.5) * g.cell, cy) - p0;
            let s = c.dot(&u);
            let t = c.dot(&n);
            if s >= 0.0 && s < len && t >= -h && t < h {
                f(iy * g.cols + ix);
            }
        }
    }
}

/// Calls `f` with every cell whose centre lies in the triangle with apex
/// `apex`, axis along `heading`, length `length` and half-angle `half_angle`.
#[inline]
pub fn for_each_triangle_cell(
    g: &GridGeometry,
    apex: Vec2,
    heading: f64,
    length: f64,
    half_angle: f64,
    mut f: impl FnMut(usize),
) {
    if length <= 0.0 {
        return;
    }
    let u = unit(heading);
    let n = Vec2::new(-u.y, u.x);
    let tan = half_angle.tan();
    let far = apex + u * length;
    let corners = [apex, far + n * (length * tan), far - n * (length * tan)];
    let (lo, hi) = bounds(&corners);
    for iy in g.row_range(lo.y, hi.y) {
        let cy = (iy as f64 + 0.5) * g.cell;
        for ix in g.col_range(lo.x, hi.x) {
            let c = Vec2::new((ix as f64 + 0.5) * g.cell, cy) - apex;
            let s = c.dot(&u);
            if s >= 0.0 && s <= length && c.dot(&n).abs() <= s * tan {
                f(iy * g.cols + ix);
            }
        }
    }
}

/// The four corners of the sweep rectangle, for drawing.
pub fn sweep_corners(p0: Vec2, p1: Vec2, swath: f64) -> [Vec2; 4] {
    let d = p1 - p0;
    let len = d.norm();
    let u = if len > 0.0 {
        d / len
    } else {
        Vec2::new(1.0, 0.0)
    };
    let n = Vec2::new(-u.y, u.x) * (swath / 2.0);
    [p0 - n, p1 - n, p1 + n, p0 + n]
}

fn bounds(ps: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = ps[0];
    let mut hi = ps[0];
    for p in ps {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_flight_tiles_without_double_counting() {
        let g = GridGeometry::new(100.0, 100.0, 1.0);
        let mut counts = vec![0u32; g.len()];
        let mut p = Vec2::new(10.0, 50.0);
        for _ in 0..10 {
            let q = p + Vec2::new(2.0, 0.0);
            for_each_sweep_cell(&g, p, q, 8.0, |c| counts[c] += 1);
            p = q;
        }
        assert!(counts.iter().all(|&c| c <= 1));
        // 20 units long, 8 wide: 160 cells.
        assert_eq!(counts.iter().sum::<u32>(), 160);
    }

    #[test]
    fn triangle_area_matches_geometry() {
        let g = GridGeometry::new(200.0, 200.0, 1.0);
        let mut n = 0;
        for_each_triangle_cell(
            &g,
            Vec2::new(100.0, 100.0),
            0.3,
            20.0,
            30f64.to_radians(),
            |_| n += 1,
        );
        let area = 20.0 * 20.0 * 30f64.to_radians().tan();
        assert!((n as f64 - area).abs() < 0.1 * area, "{n} vs {area}");
    }

    #[test]
    fn regions_outside_the_grid_are_clipped() {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut n = 0;
        for_each_sweep_cell(
            &g,
            Vec2::new(-5.0, -5.0),
            Vec2::new(-3.0, -5.0),
            4.0,
            |_| n += 1,
        );
        assert_eq!(n, 0);
    }
}
