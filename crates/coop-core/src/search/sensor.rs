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
    let corners = [p0 + n * h, p1 + n * h, p1 - n * h, p0 - n * h];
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

    /// Every cell of the grid, tested with the same predicates.
    fn brute_sweep(g: &GridGeometry, p0: Vec2, p1: Vec2, swath: f64) -> Vec<usize> {
        let d = p1 - p0;
        let len = d.norm();
        let u = d / len;
        let n = Vec2::new(-u.y, u.x);
        (0..g.len())
            .filter(|&i| {
                let c = g.center(i) - p0;
                let (s, t) = (c.dot(&u), c.dot(&n));
                s >= 0.0 && s < len && t >= -swath / 2.0 && t < swath / 2.0
            })
            .collect()
    }

    fn brute_triangle(g: &GridGeometry, apex: Vec2, h: f64, len: f64, half: f64) -> Vec<usize> {
        let u = unit(h);
        let n = Vec2::new(-u.y, u.x);
        (0..g.len())
            .filter(|&i| {
                let c = g.center(i) - apex;
                let s = c.dot(&u);
                s >= 0.0 && s <= len && c.dot(&n).abs() <= s * half.tan()
            })
            .collect()
    }

    #[test]
    fn regions_find_exactly_the_cells_of_a_full_scan() {
        let g = GridGeometry::new(60.0, 40.0, 1.0);
        let mut rng = crate::rng::Stream::derive(3, "spans", 0);
        for _ in 0..3000 {
            let p0 = Vec2::new(rng.range(-5.0, 65.0), rng.range(-5.0, 45.0));
            let h = rng.range(-4.0, 4.0);
            // Include axis-aligned and integer-aligned cases.
            let h = if rng.chance(0.2) {
                (h * 2.0 / std::f64::consts::PI).round() * std::f64::consts::FRAC_PI_2
            } else {
                h
            };
            let p0 = if rng.chance(0.2) {
                p0.map(f64::round)
            } else {
                p0
            };
            let len = rng.range(0.5, 25.0);
            let swath = rng.range(0.5, 12.0);
            let p1 = p0 + unit(h) * len;
            let mut got = Vec::new();
            for_each_sweep_cell(&g, p0, p1, swath, |c| got.push(c));
            assert_eq!(got, brute_sweep(&g, p0, p1, swath));
            let half = rng.range(0.0, 1.4);
            let mut got = Vec::new();
            for_each_triangle_cell(&g, p0, h, len, half, |c| got.push(c));
            assert_eq!(got, brute_triangle(&g, p0, h, len, half));
        }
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
