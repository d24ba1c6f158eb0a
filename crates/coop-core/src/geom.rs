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

    #[test]
    fn segment_distance() {
        let c = closest_on_segment(Vec2::new(1.0, 5.0), Vec2::zeros(), Vec2::new(4.0, 0.0));
        assert_eq!(c, Vec2::new(1.0, 0.0));
        let c = closest_on_segment(Vec2::new(-3.0, 1.0), Vec2::zeros(), Vec2::new(4.0, 0.0));
        assert_eq!(c, Vec2::zeros());
    }
}
