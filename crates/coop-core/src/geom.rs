//! Planar geometry: headings, polygons, distances to segments.
//!
//! Positions are `nalgebra::Vector2<f64>` in region units; headings are radians
//! measured counter-clockwise from the +x axis.

pub use nalgebra::Vector2;

/// A point or vector in the plane.
pub type Vec2 = Vector2<f64>;

/// The unit vector of heading `h` (radians).
#[inline]
pub fn unit(h: f64) -> Vec2 {
    Vec2::new(h.cos(), h.sin())
}

/// The heading of vector `v` (radians, in (-pi, pi]).
#[inline]
pub fn heading_of(v: Vec2) -> f64 {
    v.y.atan2(v.x)
}

/// `a` wrapped into (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    // a.rem_euclid(t) without the fmod call where a is within one turn:
    // a % t is exactly a there, and rem_euclid adds t to a negative rest.
    let mut r = if (0.0..t).contains(&a) {
        a
    } else if -t < a && a < 0.0 {
        a + t
    } else {
        a.rem_euclid(t)
    };
    if r > std::f64::consts::PI {
        r -= t;
    }
    r
}

/// The closest point to `p` on the segment `a`-`b`.
pub fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

/// Whether `p` lies inside the simple polygon `poly` (even-odd rule).
pub fn point_in_polygon(p: Vec2, poly: &[Vec2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Twice the signed area of a polygon (positive when counter-clockwise).
pub fn polygon_area2(poly: &[Vec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}

/// An irregular region (`region.boundary`, `region.holes`): a simple
/// polygon with simple polygons (no-fly zones) cut out of it. A point is
/// in it when it is inside the boundary and in no hole (the even-odd rule
/// of [`point_in_polygon`] for each).
#[derive(Clone, Debug, PartialEq)]
pub struct Area {
    boundary: Vec<Vec2>,
    holes: Vec<Vec<Vec2>>,
    /// Every edge of the boundary and the holes.
    edges: Vec<(Vec2, Vec2)>,
    /// A point well inside (the free point farthest from every edge on a
    /// 64 x 64 lattice over the boundary's box, the first of equals): what
    /// the boundary rule's fallback turns toward.
    centre: Vec2,
}

impl Area {
    /// The area inside `boundary` and outside every hole.
    pub fn new(boundary: Vec<Vec2>, holes: Vec<Vec<Vec2>>) -> Self {
        let mut a = Self {
            boundary,
            holes,
            edges: Vec::new(),
            centre: Vec2::zeros(),
        };
        let mut edges = Vec::new();
        for ring in a.rings() {
            let n = ring.len();
            for i in 0..n {
                edges.push((ring[i], ring[(i + 1) % n]));
            }
        }
        a.edges = edges;
        let (lo, hi) = a.bounds();
        const SIDE: usize = 64;
        let mut best = (f64::NEG_INFINITY, (lo + hi) / 2.0);
        for j in 0..SIDE {
            for i in 0..SIDE {
                let p = Vec2::new(
                    lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / SIDE as f64,
                    lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / SIDE as f64,
                );
                if a.contains(p) {
                    let d = a.clearance(p);
                    if d > best.0 {
                        best = (d, p);
                    }
                }
            }
        }
        a.centre = best.1;
        a
    }

    /// The boundary's vertices.
    pub fn boundary(&self) -> &[Vec2] {
        &self.boundary
    }

    /// The holes' vertices.
    pub fn holes(&self) -> &[Vec<Vec2>] {
        &self.holes
    }

    /// The boundary, then each hole.
    pub fn rings(&self) -> impl Iterator<Item = &[Vec2]> {
        std::iter::once(self.boundary.as_slice()).chain(self.holes.iter().map(Vec::as_slice))
    }

    /// A point well inside the area.
    pub fn centre(&self) -> Vec2 {
        self.centre
    }

    /// The boundary's bounding box (lower left, upper right).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let mut lo = self.boundary[0];
        let mut hi = lo;
        for v in &self.boundary {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// Whether `p` lies in the area.
    pub fn contains(&self, p: Vec2) -> bool {
        point_in_polygon(p, &self.boundary) && !self.holes.iter().any(|h| point_in_polygon(p, h))
    }

    /// The distance from `p` to the nearest edge of the boundary or a hole.
    pub fn clearance(&self, p: Vec2) -> f64 {
        self.edges
            .iter()
            .map(|&(a, b)| (closest_on_segment(p, a, b) - p).norm_squared())
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }

    /// Whether the circle of radius `r` around `c` lies in the area: its
    /// centre in it and no edge nearer than `r` (so a hole wholly inside
    /// the circle also rules it out: the rule errs on the safe side).
    pub fn circle_inside(&self, c: Vec2, r: f64) -> bool {
        self.contains(c) && self.clearance(c) >= r
    }

    /// `p` where it is in the area; else the point of the edge nearest
    /// it, moved toward [`Area::centre`] by the least of 10^-9, 10^-6,
    /// 10^-3 and all of the way that lands inside.
    pub fn clamp(&self, p: Vec2) -> Vec2 {
        if self.contains(p) {
            return p;
        }
        let mut q = self.centre;
        let mut best = f64::INFINITY;
        for &(a, b) in &self.edges {
            let c = closest_on_segment(p, a, b);
            let d = (c - p).norm_squared();
            if d < best {
                best = d;
                q = c;
            }
        }
        for t in [1e-9, 1e-6, 1e-3] {
            let x = q + (self.centre - q) * t;
            if self.contains(x) {
                return x;
            }
        }
        self.centre
    }

    /// The stretches of the vertical line at `x` inside the area, bottom
    /// to top, as (lower, upper) heights.
    pub fn column(&self, x: f64, out: &mut Vec<(f64, f64)>) {
        out.clear();
        let mut ys = Vec::new();
        for &(a, b) in &self.edges {
            // The half-open rule of `point_in_polygon`, on the other axis.
            if (a.x > x) != (b.x > x) {
                ys.push(a.y + (x - a.x) * (b.y - a.y) / (b.x - a.x));
            }
        }
        ys.sort_by(f64::total_cmp);
        for w in ys.chunks_exact(2) {
            if w[1] > w[0] {
                out.push((w[0], w[1]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_angle_is_the_rem_euclid_rule() {
        let reference = |a: f64| {
            let t = std::f64::consts::TAU;
            let mut r = a.rem_euclid(t);
            if r > std::f64::consts::PI {
                r -= t;
            }
            r
        };
        let mut rng = crate::rng::Stream::derive(1, "wrap", 0);
        let mut cases: Vec<f64> = (0..100_000).map(|_| rng.range(-20.0, 20.0)).collect();
        let t = std::f64::consts::TAU;
        cases.extend([
            0.0,
            -0.0,
            t,
            -t,
            std::f64::consts::PI,
            -std::f64::consts::PI,
            1e-300,
            -1e-300,
        ]);
        cases.extend([t.next_down(), (-t).next_up(), 3.0 * t, -1e6]);
        for a in cases {
            assert_eq!(wrap_angle(a).to_bits(), reference(a).to_bits(), "{a}");
        }
    }

    #[test]
    fn wrap_and_heading() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
        assert!((heading_of(Vec2::new(0.0, 2.0)) - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn polygon_membership_and_area() {
        let sq = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(0.0, 2.0),
        ];
        assert!(point_in_polygon(Vec2::new(1.0, 1.0), &sq));
        assert!(!point_in_polygon(Vec2::new(3.0, 1.0), &sq));
        assert_eq!(polygon_area2(&sq), 8.0);
    }

    fn square(x0: f64, y0: f64, side: f64) -> Vec<Vec2> {
        vec![
            Vec2::new(x0, y0),
            Vec2::new(x0 + side, y0),
            Vec2::new(x0 + side, y0 + side),
            Vec2::new(x0, y0 + side),
        ]
    }

    #[test]
    fn an_area_is_its_boundary_less_its_holes() {
        let a = Area::new(square(0.0, 0.0, 10.0), vec![square(4.0, 4.0, 2.0)]);
        assert!(a.contains(Vec2::new(1.0, 1.0)));
        assert!(!a.contains(Vec2::new(5.0, 5.0)), "in the hole");
        assert!(!a.contains(Vec2::new(11.0, 5.0)), "outside");
        assert!((a.clearance(Vec2::new(1.0, 2.0)) - 1.0).abs() < 1e-12);
        assert!(
            (a.clearance(Vec2::new(3.0, 5.0)) - 1.0).abs() < 1e-12,
            "to the hole"
        );
        assert!(a.circle_inside(Vec2::new(2.0, 2.0), 1.5));
        assert!(
            !a.circle_inside(Vec2::new(2.0, 5.0), 2.5),
            "reaches the hole"
        );
        assert!(a.contains(a.centre()));
        assert!(a.clearance(a.centre()) > 1.5);
        for p in [
            Vec2::new(-3.0, 5.0),
            Vec2::new(5.0, 5.0),
            Vec2::new(20.0, 20.0),
        ] {
            let q = a.clamp(p);
            assert!(a.contains(q), "{p:?} -> {q:?}");
        }
        let mut col = Vec::new();
        a.column(5.0, &mut col);
        assert_eq!(col, vec![(0.0, 4.0), (6.0, 10.0)]);
        a.column(1.0, &mut col);
        assert_eq!(col, vec![(0.0, 10.0)]);
    }

    #[test]
    fn segment_distance() {
        let c = closest_on_segment(Vec2::new(1.0, 5.0), Vec2::zeros(), Vec2::new(4.0, 0.0));
        assert_eq!(c, Vec2::new(1.0, 0.0));
        let c = closest_on_segment(Vec2::new(-3.0, 1.0), Vec2::zeros(), Vec2::new(4.0, 0.0));
        assert_eq!(c, Vec2::zeros());
    }
}
