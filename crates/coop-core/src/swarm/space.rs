//! Points and directions in R^M as plain slices, for any M >= 1.
//!
//! Positions of a whole swarm are one flat `Vec<f64>` of N x M numbers,
//! member by member, so a step copies one buffer and history is a plain
//! append.

use crate::rng::Stream;

/// |a - b|.
pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// |a|.
pub fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// a . b.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a / |a|`, or `None` for a zero or non-finite vector.
pub fn unit(a: &[f64]) -> Option<Vec<f64>> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| a.iter().map(|x| x / n).collect())
}

/// Member `i`'s coordinates in a flat N x M buffer.
#[inline]
pub fn at(x: &[f64], m: usize, i: usize) -> &[f64] {
    &x[i * m..(i + 1) * m]
}

/// `v` minus its components along the orthonormal vectors `basis`, normalised;
/// `None` when `v` lies (numerically) in their span.
pub fn orthonormalise(v: &[f64], basis: &[&[f64]]) -> Option<Vec<f64>> {
    let mut r = v.to_vec();
    for b in basis {
        let k = dot(&r, b);
        r.iter_mut().zip(b.iter()).for_each(|(x, y)| *x -= k * y);
    }
    let n = norm(&r);
    (n > 1e-9 * norm(v).max(1e-300)).then(|| r.iter().map(|x| x / n).collect())
}

/// A uniformly random unit vector in R^m orthogonal to the orthonormal
/// `basis` (which must leave at least one dimension free).
pub fn random_unit(rng: &mut Stream, m: usize, basis: &[&[f64]]) -> Vec<f64> {
    debug_assert!(basis.len() < m);
    loop {
        let g: Vec<f64> = (0..m).map(|_| rng.normal()).collect();
        if let Some(u) = orthonormalise(&g, basis) {
            return u;
        }
    }
}

/// The first three coordinates, zero-padded (for 3-D scenes).
pub fn xyz(p: &[f64]) -> (f64, f64, f64) {
    let g = |k: usize| p.get(k).copied().unwrap_or(0.0);
    (g(0), g(1), g(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basics() {
        assert_eq!(dist(&[0.0, 3.0], &[4.0, 0.0]), 5.0);
        assert_eq!(norm(&[3.0, 4.0]), 5.0);
        assert_eq!(unit(&[0.0, 2.0]), Some(vec![0.0, 1.0]));
        assert_eq!(unit(&[0.0, 0.0]), None);
        assert_eq!(xyz(&[1.0]), (1.0, 0.0, 0.0));
        assert_eq!(xyz(&[1.0, 2.0, 3.0, 4.0]), (1.0, 2.0, 3.0));
    }

    #[test]
    fn random_units_are_orthogonal_to_the_basis() {
        let mut rng = Stream::derive(3, "t", 0);
        let a = unit(&[1.0, 1.0, 0.0]).unwrap();
        for m in [2usize, 3, 5] {
            let a = &a[..m.min(3)];
            let mut a = a.to_vec();
            a.resize(m, 0.0);
            let a = unit(&a).unwrap();
            let u = random_unit(&mut rng, m, &[&a]);
            assert!((norm(&u) - 1.0).abs() < 1e-12);
            assert!(dot(&u, &a).abs() < 1e-12);
        }
        assert_eq!(orthonormalise(&[2.0, 0.0], &[&[1.0, 0.0]]), None);
    }
}
