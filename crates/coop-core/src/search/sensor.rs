//! The regions a move touches: the sweep rectangle between p(k) and p(k+1)
//! that the sensor visits (S1, eq. 4) and the triangular region ahead of a
//! candidate (S2, eq. 5). Cells are selected by centre.
//!
//! The sweep rectangle is half-open along the track and across it
//! (0 <= s < |p(k+1) - p(k)|, -W/2 <= t < W/2), so a straight flight tiles
//! the ground without counting any cell twice.
//!
//! Both regions are convex, so they are built as row [`Spans`]: per row the
//! interval of columns follows from the region's edges in closed form. The
//! per-cell predicates ([`sweep_contains`], [`triangle_contains`]) stay the
//! definition: a row whose computed edge falls within a tiny margin of a
//! cell centre (where rounding could decide) is rebuilt by testing its cells
//! with them, so the spans hold exactly the cells a scan of every cell would
//! find (tested against such a scan below).

use crate::geom::{unit, Vec2};
use crate::map::{centre_range, GridGeometry, Spans, MAGIC};

/// Relative margin, in cell units per unit of coordinate magnitude, within
/// which a row is decided cell by cell. Rounding in the predicates is about
/// 1e-15 of the magnitude, so this leaves a factor of a million to spare.
const MARGIN: f64 = 1e-9;

/// The sweep rectangle from `p0` to `p1`: its unit track `u`, normal `n`,
/// length and half-width.
#[derive(Clone, Copy, Debug)]
struct Sweep {
    p0: Vec2,
    u: Vec2,
    n: Vec2,
    len: f64,
    h: f64,
}

impl Sweep {
    fn new(p0: Vec2, p1: Vec2, swath: f64) -> Option<Self> {
        let d = p1 - p0;
        let len = d.norm();
        if len == 0.0 {
            return None;
        }
        let u = d / len;
        Some(Self {
            p0,
            u,
            n: Vec2::new(-u.y, u.x),
            len,
            h: swath / 2.0,
        })
    }

    #[inline]
    fn contains(&self, g: &GridGeometry, ix: usize, iy: usize) -> bool {
        let cy = (iy as f64 + 0.5) * g.cell;
        let c = Vec2::new((ix as f64 + 0.5) * g.cell, cy) - self.p0;
        let s = c.dot(&self.u);
        let t = c.dot(&self.n);
        s >= 0.0 && s < self.len && t >= -self.h && t < self.h
    }
}

/// The triangle with apex `apex`, axis `u`, length and tan(half-angle).
#[derive(Clone, Copy, Debug)]
struct Triangle {
    apex: Vec2,
    u: Vec2,
    n: Vec2,
    len: f64,
    tan: f64,
}

impl Triangle {
    fn new(apex: Vec2, heading: f64, length: f64, half_angle: f64) -> Self {
        Self::with_axis(apex, unit(heading), length, half_angle.tan())
    }

    fn with_axis(apex: Vec2, u: Vec2, len: f64, tan: f64) -> Self {
        Self {
            apex,
            u,
            n: Vec2::new(-u.y, u.x),
            len,
            tan,
        }
    }

    #[inline]
    fn contains(&self, g: &GridGeometry, ix: usize, iy: usize) -> bool {
        let cy = (iy as f64 + 0.5) * g.cell;
        let c = Vec2::new((ix as f64 + 0.5) * g.cell, cy) - self.apex;
        let s = c.dot(&self.u);
        s >= 0.0 && s <= self.len && c.dot(&self.n).abs() <= s * self.tan
    }

    fn corners(&self) -> [Vec2; 3] {
        let far = self.apex + self.u * self.len;
        let w = self.n * (self.len * self.tan);
        [self.apex, far + w, far - w]
    }
}

/// Whether the centre of cell (`ix`, `iy`) lies in the sweep rectangle of
/// width `swath` from `p0` to `p1` (the definition the spans reproduce).
pub fn sweep_contains(
    g: &GridGeometry,
    p0: Vec2,
    p1: Vec2,
    swath: f64,
    ix: usize,
    iy: usize,
) -> bool {
    Sweep::new(p0, p1, swath).is_some_and(|s| s.contains(g, ix, iy))
}

/// Whether the centre of cell (`ix`, `iy`) lies in the triangle with apex
/// `apex`, axis `heading`, length `length` and half-angle `half_angle`.
pub fn triangle_contains(
    g: &GridGeometry,
    apex: Vec2,
    heading: f64,
    length: f64,
    half_angle: f64,
    ix: usize,
    iy: usize,
) -> bool {
    length > 0.0 && Triangle::new(apex, heading, length, half_angle).contains(g, ix, iy)
}

/// An edge nearly parallel to the rows: lo - m <= dy * wy <= hi + m,
/// rows within `m` of either bound decided cell by cell.
#[derive(Clone, Copy, Debug)]
struct Flat {
    wy: f64,
    lo: f64,
    hi: f64,
    m: f64,
}

/// Most edge pairs (bands) a region has; each gives at most one bound per side.
const MAX_BOUNDS: usize = 4;

/// Fills `out` with the rows of the convex region `lo_j <= (c - o) . w_j <=
/// hi_j` (`raw`, world units) inside the bounding box of `corners`,
/// deciding rows near a cell centre with `exact`. `scale` multiplies the
/// rounding margin (for predicates that scale a coordinate).
fn fill(
    g: &GridGeometry,
    o: Vec2,
    raw: &[(Vec2, f64, f64)],
    corners: &[Vec2],
    scale: f64,
    exact: impl Fn(usize, usize) -> bool,
    out: &mut Spans,
) {
    // Non-finite input (which validation keeps out) makes an empty region.
    let mut total = o.x + o.y;
    for c in corners {
        total += c.x + c.y;
    }
    if !total.is_finite() {
        out.clear();
        return;
    }
    let (lo, hi) = bounds(corners);
    // Rounding in the predicates, in cell units.
    let mut mag = fmax(o.x.abs(), o.y.abs());
    for c in corners {
        mag = fmax(mag, fmax(c.x.abs(), c.y.abs()));
    }
    let inv_cell = 1.0 / g.cell;
    let eps_l = MARGIN * (1.0 + mag * inv_cell) * scale;
    // The box of the corners, widened by the rounding margin: a centre that
    // close to its edge is left to the predicate.
    let axis = |lo: f64, hi: f64, n: usize| centre_range(lo * inv_cell, hi * inv_cell, eps_l, n);
    let rows = axis(lo.y, hi.y, g.rows);
    let cols = axis(lo.x, hi.x, g.cols);
    if cols.is_empty() || rows.is_empty() {
        out.clear();
        return;
    }
    let (c0, c1) = (cols.start as f64, cols.end as f64);
    let ox = o.x * inv_cell;
    let oy = o.y * inv_cell;
    let maxdx = fmax((c0 - ox).abs(), (c1 - ox).abs()) + 1.0;
    // Per row, with dy the row centre's offset from o: the x bounds are
    // (in the column coordinate f = x - 0.5, so column ix is inside when
    // ceil(f_lo) <= ix <= floor(f_hi)) f = alpha + beta * dy.
    let mut lower = [(f64::NEG_INFINITY, 0.0); MAX_BOUNDS];
    let mut upper = [(f64::INFINITY, 0.0); MAX_BOUNDS];
    let (mut nl, mut nu) = (0, 0);
    let mut flats = [Flat {
        wy: 0.0,
        lo: 0.0,
        hi: 0.0,
        m: 0.0,
    }; MAX_BOUNDS];
    let mut nf = 0;
    let mut eps_x: f64 = 0.0;
    for &(w, l, h) in raw {
        let (l, h) = (l * inv_cell, h * inv_cell);
        if w.x.abs() * 1e-3 <= eps_l {
            flats[nf] = Flat {
                wy: w.y,
                lo: l,
                hi: h,
                m: eps_l + w.x.abs() * maxdx,
            };
            nf += 1;
            continue;
        }
        // (x - ox) w.x + dy w.y in [l, h]  <=>  x in [ox + (l - dy w.y) / w.x, ...].
        let inv = 1.0 / w.x;
        eps_x = fmax(eps_x, eps_l * inv.abs());
        let beta = -w.y * inv;
        let at = |bound: f64| (ox - 0.5 + bound * inv, beta);
        let (from, to) = if inv > 0.0 { (l, h) } else { (h, l) };
        if from.is_finite() {
            lower[nl] = at(from);
            nl += 1;
        }
        if to.is_finite() {
            upper[nu] = at(to);
            nu += 1;
        }
    }
    let flats = &flats[..nf];
    // Bounds are clamped to half-integers just outside the box: never near a
    // centre, and their ceil / floor land on the box's first / last column.
    let (b_lo, b_hi) = (c0 - 0.5, c1 - 0.5);
    let pass = RowPass {
        oy,
        b_lo,
        b_hi,
        eps_x,
        flats,
        cols,
    };
    // The usual bound counts fixed at compile time, so the passes unroll.
    // Unused bounds are the box's own edges (the clamps apply them anyway).
    let l = |i: usize| if i < nl { lower[i] } else { (b_lo, 0.0) };
    let u = |i: usize| if i < nu { upper[i] } else { (b_hi, 0.0) };
    match (nl, nu) {
        (2, 2) => pass.run([l(0), l(1)], [u(0), u(1)], rows, exact, out),
        (1, 3) => pass.run([l(0)], [u(0), u(1), u(2)], rows, exact, out),
        (3, 1) => pass.run([l(0), l(1), l(2)], [u(0)], rows, exact, out),
        _ => pass.run(
            [l(0), l(1), l(2), l(3)],
            [u(0), u(1), u(2), u(3)],
            rows,
            exact,
            out,
        ),
    }
}

/// The row pass of [`fill`].
struct RowPass<'a> {
    /// The origin's row coordinate (cell units).
    oy: f64,
    /// The box's bounds in the column coordinate.
    b_lo: f64,
    b_hi: f64,
    /// Rows with an end within this of a centre are decided cell by cell.
    eps_x: f64,
    flats: &'a [Flat],
    /// The box's columns.
    cols: std::ops::Range<usize>,
}

impl RowPass<'_> {
    /// Fills `out` with the rows `rows` of the region whose column bounds
    /// are the largest of `lower` and the smallest of `upper` (each
    /// `alpha + beta * dy`); `exact(ix, iy)` decides the rows near a centre.
    #[inline(always)]
    fn run<const NL: usize, const NU: usize>(
        &self,
        lower: [(f64, f64); NL],
        upper: [(f64, f64); NU],
        rows: std::ops::Range<usize>,
        exact: impl Fn(usize, usize) -> bool,
        out: &mut Spans,
    ) {
        let (oy, b_lo, b_hi, eps_x, flats) =
            (self.oy, self.b_lo, self.b_hi, self.eps_x, self.flats);
        let cols = &self.cols;
        let row0 = rows.start;
        // Every row's slot is written below, so a longer buffer is only cut.
        let n = rows.len();
        if out.cols.len() >= n {
            out.cols.truncate(n);
        } else {
            out.cols.resize(n, (0, 0));
        }
        // Bounds on the columns inside: per lane as MAGIC + column over the
        // blocks without a near row, and as integers over the others.
        let mut lo_f = [f64::INFINITY; LANES];
        let mut hi_f = [MAGIC; LANES];
        let (mut lo, mut hi) = (u32::MAX, 0u32);
        // Rows in blocks of LANES, bound by bound, so each pass over a block is
        // independent per row and the compiler vectorises it. Every row's value
        // is computed with the same operations as a row-at-a-time loop.
        for (k, block) in out.cols.chunks_mut(LANES).enumerate() {
            let base = (row0 + k * LANES) as f64;
            let mut dy = [0.0; LANES];
            for (d, i) in dy.iter_mut().zip(LANE_INDEX) {
                // Integers below 2^53 add exactly: base + i is the row index.
                *d = (base + i) + 0.5 - oy;
            }
            let mut fl = [b_lo; LANES];
            for (a, b) in lower {
                for (f, d) in fl.iter_mut().zip(dy) {
                    let v = a + b * d;
                    *f = if v > *f { v } else { *f };
                }
            }
            let mut fh = [b_hi; LANES];
            for (a, b) in upper {
                for (f, d) in fh.iter_mut().zip(dy) {
                    let v = a + b * d;
                    *f = if v < *f { v } else { *f };
                }
            }
            // ceil(l) and floor(h) + 1 from the rounding, as integers in the low
            // mantissa bits of MAGIC + value (exact: the values are whole numbers
            // in [0, 2^32)), and whether either end is near a centre.
            let mut ca = [0.0f64; LANES];
            let mut cb = [0.0f64; LANES];
            let mut near = [false; LANES];
            for i in 0..LANES {
                let l = if fl[i] < b_hi { fl[i] } else { b_hi };
                let h = if fh[i] > b_lo { fh[i] } else { b_lo };
                let (ml, mh) = (l + MAGIC, h + MAGIC);
                let (dl, dh) = (l - (ml - MAGIC), h - (mh - MAGIC));
                near[i] = (dl.abs() <= eps_x) | (dh.abs() <= eps_x);
                let a = ml + if dl > 0.0 { 1.0 } else { 0.0 };
                let b = mh + if dh < 0.0 { 0.0 } else { 1.0 };
                // An empty row is stored as (a, a), a within the box.
                ca[i] = a;
                cb[i] = if b > a { b } else { a };
            }
            let any_near = near.iter().fold(false, |acc, &n| acc | n);
            if !any_near && flats.is_empty() {
                // The column bounds take every lane's ends, those of empty
                // rows and of the lanes past the last row too: all lie within
                // the box, so the bounds still hold every column inside.
                for i in 0..LANES {
                    lo_f[i] = if ca[i] < lo_f[i] { ca[i] } else { lo_f[i] };
                    hi_f[i] = if cb[i] > hi_f[i] { cb[i] } else { hi_f[i] };
                }
                for (i, slot) in block.iter_mut().enumerate() {
                    *slot = (ca[i].to_bits() as u32, cb[i].to_bits() as u32);
                }
                continue;
            }
            for (i, slot) in block.iter_mut().enumerate() {
                let iy = row0 + k * LANES + i;
                let mut near = near[i];
                let mut empty = false;
                let dy = dy[i];
                for f in flats {
                    let t = dy * f.wy;
                    if t < f.lo - f.m || t > f.hi + f.m {
                        empty = true;
                    } else if (t - f.lo).abs() <= f.m || (t - f.hi).abs() <= f.m {
                        near = true;
                    }
                }
                *slot = if empty {
                    (0, 0)
                } else if near {
                    exact_span(cols.clone(), |ix| exact(ix, iy))
                } else {
                    (ca[i].to_bits() as u32, cb[i].to_bits() as u32)
                };
                if slot.0 < slot.1 {
                    lo = lo.min(slot.0);
                    hi = hi.max(slot.1);
                }
            }
        }
        for i in 0..LANES {
            if lo_f[i] < f64::INFINITY {
                lo = lo.min(lo_f[i].to_bits() as u32);
            }
            hi = hi.max(hi_f[i].to_bits() as u32);
        }
        out.finish(row0, lo, hi);
    }
}

/// Rows per block of the row pass.
const LANES: usize = 4;

/// 0, 1, ..., LANES - 1 as floats.
const LANE_INDEX: [f64; LANES] = [0.0, 1.0, 2.0, 3.0];

/// The first and one past the last column of `cols` for which `inside` holds.
#[cold]
#[inline(never)]
fn exact_span(cols: std::ops::Range<usize>, inside: impl Fn(usize) -> bool) -> (u32, u32) {
    match cols.clone().find(|&ix| inside(ix)) {
        Some(a) => {
            let b = cols.rev().find(|&ix| inside(ix)).expect("a is inside");
            debug_assert!((a..=b).all(&inside), "a convex region's row is one run");
            (a as u32, b as u32 + 1)
        }
        None => (0, 0),
    }
}

/// The sweep rectangle of width `swath` from `p0` to `p1` as row spans.
pub fn sweep_spans(g: &GridGeometry, p0: Vec2, p1: Vec2, swath: f64, out: &mut Spans) {
    let Some(s) = Sweep::new(p0, p1, swath) else {
        out.clear();
        return;
    };
    // As sweep_corners, from the unit track already found.
    let w = s.n * s.h;
    let corners = [p0 - w, p1 - w, p1 + w, p0 + w];
    let bands = [(s.u, 0.0, s.len), (s.n, -s.h, s.h)];
    fill(
        g,
        p0,
        &bands,
        &corners,
        1.0,
        |ix, iy| s.contains(g, ix, iy),
        out,
    );
}

/// The triangle with apex `apex`, axis along `heading`, length `length` and
/// half-angle `half_angle` as row spans.
pub fn triangle_spans(
    g: &GridGeometry,
    apex: Vec2,
    heading: f64,
    length: f64,
    half_angle: f64,
    out: &mut Spans,
) {
    triangle_spans_axis(g, apex, unit(heading), length, half_angle.tan(), out);
}

/// As [`triangle_spans`], with the axis `u` = unit(heading) and tan(half-angle) given.
pub fn triangle_spans_axis(
    g: &GridGeometry,
    apex: Vec2,
    u: Vec2,
    length: f64,
    tan: f64,
    out: &mut Spans,
) {
    if length <= 0.0 {
        out.clear();
        return;
    }
    let t = Triangle::with_axis(apex, u, length, tan);
    let inf = f64::INFINITY;
    // |t| <= s tan as two edges: (n - tan u) . c <= 0 and (-n - tan u) . c <= 0.
    let bands = [
        (t.u, 0.0, t.len),
        (t.n - t.u * t.tan, -inf, 0.0),
        (-t.n - t.u * t.tan, -inf, 0.0),
    ];
    let corners = t.corners();
    fill(
        g,
        apex,
        &bands,
        &corners,
        1.0 + tan,
        |ix, iy| t.contains(g, ix, iy),
        out,
    );
}

/// Calls `f` with every cell whose centre lies in the sweep rectangle of
/// width `swath` from `p0` to `p1`, in row-major order (the tests' view of
/// the footprints).
#[cfg(test)]
pub fn for_each_sweep_cell(g: &GridGeometry, p0: Vec2, p1: Vec2, swath: f64, f: impl FnMut(usize)) {
    let mut s = Spans::default();
    sweep_spans(g, p0, p1, swath, &mut s);
    s.for_each_cell(g.cols, f);
}

/// Calls `f` with every cell whose centre lies in the triangle with apex
/// `apex`, axis along `heading`, length `length` and half-angle
/// `half_angle`, in row-major order.
#[cfg(test)]
pub fn for_each_triangle_cell(
    g: &GridGeometry,
    apex: Vec2,
    heading: f64,
    length: f64,
    half_angle: f64,
    f: impl FnMut(usize),
) {
    let mut s = Spans::default();
    triangle_spans(g, apex, heading, length, half_angle, &mut s);
    s.for_each_cell(g.cols, f);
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

/// The bounding box of finite points.
fn bounds(ps: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = ps[0];
    let mut hi = ps[0];
    for p in ps {
        lo = Vec2::new(fmin(lo.x, p.x), fmin(lo.y, p.y));
        hi = Vec2::new(fmax(hi.x, p.x), fmax(hi.y, p.y));
    }
    (lo, hi)
}

/// The larger of two numbers (a plain compare: the callers' are not NaN).
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// The smaller of two numbers (a plain compare).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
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

    /// Every cell of the grid, tested with the defining predicate.
    fn brute_sweep(g: &GridGeometry, p0: Vec2, p1: Vec2, swath: f64) -> Vec<usize> {
        (0..g.len())
            .filter(|&i| sweep_contains(g, p0, p1, swath, i % g.cols, i / g.cols))
            .collect()
    }

    fn brute_triangle(g: &GridGeometry, apex: Vec2, h: f64, len: f64, half: f64) -> Vec<usize> {
        (0..g.len())
            .filter(|&i| triangle_contains(g, apex, h, len, half, i % g.cols, i / g.cols))
            .collect()
    }

    #[test]
    fn regions_find_exactly_the_cells_of_a_full_scan() {
        let mut rng = crate::rng::Stream::derive(3, "spans", 0);
        for i in 0..4000 {
            // Unit cells, and cells whose size does not divide evenly.
            let cell = [1.0, 0.5, 2.5, 0.3][i % 4];
            let g = GridGeometry::new(60.0, 40.0, cell);
            let p0 = Vec2::new(rng.range(-5.0, 65.0), rng.range(-5.0, 45.0));
            // Positions on cell centres and edges, where rounding decides.
            let p0 = if rng.chance(0.2) {
                (p0 / cell).map(|v| v.round() + 0.5 * rng.below(2) as f64) * cell
            } else {
                p0
            };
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
            let (len, swath) = if rng.chance(0.2) {
                (rng.below(25) as f64 + 1.0, rng.below(12) as f64 + 1.0)
            } else {
                (rng.range(0.5, 25.0), rng.range(0.5, 12.0))
            };
            let p1 = p0 + unit(h) * len;
            let mut got = Vec::new();
            for_each_sweep_cell(&g, p0, p1, swath, |c| got.push(c));
            assert_eq!(
                got,
                brute_sweep(&g, p0, p1, swath),
                "sweep {cell} {p0:?} {h} {len} {swath}"
            );
            let half = rng.range(0.0, 1.4);
            let mut got = Vec::new();
            for_each_triangle_cell(&g, p0, h, len, half, |c| got.push(c));
            assert_eq!(
                got,
                brute_triangle(&g, p0, h, len, half),
                "triangle {cell} {p0:?} {h} {len} {half}"
            );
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
