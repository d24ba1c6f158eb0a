//! A priori knowledge: the initial search map (section 2.1) from polygons of
//! known certainty and a Gaussian target prior (eq. 8).

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::GridGeometry;
use super::MapOptions;
use crate::geom::{point_in_polygon, Area, Vec2};

/// p(x, y) = exp(-d_c(x, y)^2 / sigma) with d_c the distance to the nearest centre (eq. 8).
pub fn target_probability(p: Vec2, centers: &[Vec2], sigma: f64) -> f64 {
    let d2 = centers
        .iter()
        .map(|c| (p - c).norm_squared())
        .fold(f64::INFINITY, f64::min);
    (-d2 / sigma).exp()
}

/// A set-up pass stopped because its cancel flag was set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

fn check(cancel: Option<&AtomicBool>) -> Result<(), Cancelled> {
    match cancel {
        Some(c) if c.load(Ordering::Relaxed) => Err(Cancelled),
        _ => Ok(()),
    }
}

/// The target prior p per cell (all zero without targets), rows in
/// parallel; `cancel` is checked on every row.
///
/// Each cell takes the nearest centre's distance as [`target_probability`]
/// does, but visits the centres in order of their distance along y from
/// the cell's row and stops at the first one whose y distance alone is no
/// closer than the best so far: that centre, and every one after it, has
/// d^2 = dx^2 + dy^2 >= dy^2 >= best (in floating point too, as dx^2 >= 0),
/// so the minimum, and the result, are exactly the same.
pub fn target_field(
    geometry: &GridGeometry,
    options: &MapOptions,
    cancel: Option<&AtomicBool>,
) -> Result<Vec<f64>, Cancelled> {
    let mut out = vec![0.0; geometry.len()];
    let Some(t) = &options.targets else {
        return Ok(out);
    };
    if let Some(r) = t.raster() {
        // From data: the raster's probability, none where it does not reach.
        check(cancel)?;
        return Ok(r.on(geometry, 0.0).unwrap_or(out));
    }
    let centers: Vec<Vec2> = t.centers.iter().map(|c| Vec2::new(c[0], c[1])).collect();
    let cols = geometry.cols;
    out.par_chunks_mut(cols.max(1))
        .enumerate()
        .try_for_each_init(Vec::new, |order: &mut Vec<(f64, Vec2)>, (iy, row)| {
            check(cancel)?;
            let y = geometry.center(iy * cols).y;
            order.clear();
            order.extend(centers.iter().map(|&c| {
                let dy = y - c.y;
                (dy * dy, c)
            }));
            order.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (ix, v) in row.iter_mut().enumerate() {
                let p = geometry.center(iy * cols + ix);
                let mut best = f64::INFINITY;
                for &(dy2, c) in order.iter() {
                    if dy2 >= best {
                        break;
                    }
                    best = best.min((p - c).norm_squared());
                }
                *v = (-best / t.sigma).exp();
            }
            Ok(())
        })?;
    Ok(out)
}

/// The initial certainty per cell: `initial_certainty` (or the `map.prior`
/// raster resampled by area, `initial_certainty` where it does not reach),
/// then 1 - p where a target prior is given, then each polygon in order
/// (cells by centre);
/// `cancel` is checked on every polygon row.
///
/// A polygon is filled row by row: a cell centre is inside exactly when
/// [`point_in_polygon`] says so, an odd number of the polygon's edges
/// crossing its row strictly right of it. Those crossings are the same
/// for every cell of a row, so each row computes them once (with the same
/// arithmetic), sorts them, and walks the row: O(rows x vertices + cells)
/// instead of O(cells x vertices).
pub fn initial_certainty(
    geometry: &GridGeometry,
    options: &MapOptions,
    targets: &[f64],
    cancel: Option<&AtomicBool>,
) -> Result<Vec<f64>, Cancelled> {
    let mut theta = match options
        .prior
        .as_ref()
        .and_then(|r| r.on(geometry, options.initial_certainty))
    {
        Some(from_data) => from_data,
        None => vec![options.initial_certainty; geometry.len()],
    };
    if options.targets.is_some() {
        for (t, p) in theta.iter_mut().zip(targets) {
            *t = 1.0 - p;
        }
    }
    let mut xs = Vec::new();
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
        let cols = geometry.col_range(lo.x, hi.x);
        for iy in geometry.row_range(lo.y, hi.y) {
            check(cancel)?;
            let py = geometry.center(iy * geometry.cols).y;
            crossings(&vs, py, &mut xs);
            if xs.iter().any(|x| x.is_nan()) {
                // Not for finite vertices; the cell-by-cell test decides.
                for ix in cols.clone() {
                    let idx = iy * geometry.cols + ix;
                    if point_in_polygon(geometry.center(idx), &vs) {
                        theta[idx] = poly.certainty;
                    }
                }
                continue;
            }
            xs.sort_by(f64::total_cmp);
            // `right` crossings lie strictly right of the cell's centre.
            let mut passed = 0;
            for ix in cols.clone() {
                let idx = iy * geometry.cols + ix;
                let px = geometry.center(idx).x;
                while passed < xs.len() && xs[passed] <= px {
                    passed += 1;
                }
                if (xs.len() - passed) % 2 == 1 {
                    theta[idx] = poly.certainty;
                }
            }
        }
    }
    Ok(theta)
}

/// Which cells of `geometry` lie in `area`: those whose centre
/// [`Area::contains`], found row by row with the arithmetic of
/// [`point_in_polygon`] (each polygon's crossings of the row, sorted).
pub fn area_mask(geometry: &GridGeometry, area: &Area) -> Vec<bool> {
    let cols = geometry.cols;
    let mut mask = vec![false; geometry.len()];
    let (mut xs, mut hole) = (Vec::new(), vec![false; cols]);
    for (iy, row) in mask.chunks_exact_mut(cols).enumerate() {
        let py = geometry.center(iy * cols).y;
        parity_row(geometry, area.boundary(), py, &mut xs, row);
        for h in area.holes() {
            parity_row(geometry, h, py, &mut xs, &mut hole);
            for (r, &x) in row.iter_mut().zip(&hole) {
                *r &= !x;
            }
        }
    }
    mask
}

/// Per cell of the row at height `y`: whether its centre is inside `poly`
/// (an odd number of its edges crossing the row strictly right of it).
fn parity_row(geometry: &GridGeometry, poly: &[Vec2], y: f64, xs: &mut Vec<f64>, out: &mut [bool]) {
    crossings(poly, y, xs);
    xs.sort_by(f64::total_cmp);
    let mut passed = 0;
    for (ix, o) in out.iter_mut().enumerate() {
        let px = (ix as f64 + 0.5) * geometry.cell;
        while passed < xs.len() && xs[passed] <= px {
            passed += 1;
        }
        *o = (xs.len() - passed) % 2 == 1;
    }
}

/// The x of every edge of `poly` that crosses the line at `y`, in the
/// sense and with the arithmetic of [`point_in_polygon`].
fn crossings(poly: &[Vec2], y: f64, xs: &mut Vec<f64>) {
    xs.clear();
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > y) != (b.y > y) {
            xs.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
        }
        j = i;
    }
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

    /// A small xorshift stream for the tests' random shapes.
    fn stream(mut x: u64) -> impl FnMut() -> f64 {
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn options(polygons: Vec<crate::map::PolygonOptions>, centers: Vec<[f64; 2]>) -> MapOptions {
        let mut o: MapOptions = toml::from_str("").unwrap();
        o.polygons = polygons;
        if !centers.is_empty() {
            o.targets = Some(toml::from_str("centers = [[0.0, 0.0]]").unwrap());
            o.targets.as_mut().unwrap().centers = centers;
        }
        o
    }

    #[test]
    fn the_area_mask_is_the_point_test_cell_for_cell() {
        let g = GridGeometry::new(60.0, 40.0, 1.0);
        let v = |p: &[[f64; 2]]| p.iter().map(|q| Vec2::new(q[0], q[1])).collect::<Vec<_>>();
        let area = Area::new(
            v(&[
                [2.0, 1.0],
                [58.0, 3.5],
                [50.0, 39.0],
                [30.0, 20.0],
                [5.0, 38.0],
            ]),
            vec![
                v(&[[40.0, 10.0], [48.0, 10.0], [44.0, 18.5]]),
                v(&[[10.0, 10.0], [14.0, 10.0], [14.0, 14.0], [10.0, 14.0]]),
            ],
        );
        let mask = area_mask(&g, &area);
        let mut inside = 0;
        for (i, &m) in mask.iter().enumerate() {
            assert_eq!(m, area.contains(g.center(i)), "cell {i}");
            inside += usize::from(m);
        }
        assert!(inside > 500 && inside < g.len() - 500, "{inside}");
    }

    #[test]
    fn row_fill_is_the_point_test_cell_for_cell() {
        let g = GridGeometry::new(40.0, 30.0, 1.0);
        let mut r = stream(7);
        for k in 0..300 {
            // Star-shaped, self-crossing or tiny polygons, some with
            // vertices on cell centres and edges along rows (the ties).
            let n = 3 + (r() * 30.0) as usize;
            let snap = k % 3 == 0;
            let vertices: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    let (x, y) = (r() * 44.0 - 2.0, r() * 34.0 - 2.0);
                    if snap {
                        [x.floor() + 0.5, y.floor() + 0.5]
                    } else {
                        [x, y]
                    }
                })
                .collect();
            let o = options(
                vec![crate::map::PolygonOptions {
                    certainty: 0.7,
                    vertices: vertices.clone(),
                }],
                vec![],
            );
            let got = initial_certainty(&g, &o, &[], None).unwrap();
            let vs: Vec<Vec2> = vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect();
            for (i, &v) in got.iter().enumerate() {
                let want = if point_in_polygon(g.center(i), &vs) {
                    0.7
                } else {
                    0.0
                };
                assert_eq!(v, want, "polygon {k}, cell {i}");
            }
        }
    }

    #[test]
    fn the_pruned_target_field_is_the_nearest_centre_field_exactly() {
        let g = GridGeometry::new(60.0, 50.0, 0.5);
        let mut r = stream(11);
        for k in 0..20 {
            let n = 1 + k * 3;
            let centers: Vec<[f64; 2]> = (0..n)
                .map(|_| [r() * 80.0 - 10.0, (r() * 70.0 - 10.0).floor() + 0.25])
                .collect();
            let o = options(vec![], centers.clone());
            let got = target_field(&g, &o, None).unwrap();
            let cs: Vec<Vec2> = centers.iter().map(|c| Vec2::new(c[0], c[1])).collect();
            let sigma = o.targets.as_ref().unwrap().sigma;
            for (i, &v) in got.iter().enumerate() {
                let want = target_probability(g.center(i), &cs, sigma);
                assert_eq!(v.to_bits(), want.to_bits(), "{n} centres, cell {i}");
            }
        }
    }

    #[test]
    fn a_set_cancel_flag_stops_the_set_up() {
        let g = GridGeometry::new(20.0, 20.0, 1.0);
        let o = options(vec![], vec![[5.0, 5.0]]);
        let stop = AtomicBool::new(true);
        assert_eq!(target_field(&g, &o, Some(&stop)), Err(Cancelled));
    }
}
