//! Piecewise-constant search map on a regular grid (section 4.2).

use super::{to_fixed, LearningMap, MapOptions, SearchMap, Spans, MAGIC};
use crate::geom::Vec2;

/// A regular grid of square cells over [0, width] x [0, height].
#[derive(Clone, Debug, PartialEq)]
pub struct GridGeometry {
    /// Number of columns (along x).
    pub cols: usize,
    /// Number of rows (along y).
    pub rows: usize,
    /// Side of one cell, region units.
    pub cell: f64,
}

impl GridGeometry {
    /// The grid covering `width` x `height` with cells of side `cell`.
    pub fn new(width: f64, height: f64, cell: f64) -> Self {
        Self {
            cols: (width / cell).round() as usize,
            rows: (height / cell).round() as usize,
            cell,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Region width.
    pub fn width(&self) -> f64 {
        self.cols as f64 * self.cell
    }

    /// Region height.
    pub fn height(&self) -> f64 {
        self.rows as f64 * self.cell
    }

    /// The centre of cell `idx` (row-major, row 0 at y = 0).
    pub fn center(&self, idx: usize) -> Vec2 {
        let (ix, iy) = (idx % self.cols, idx / self.cols);
        Vec2::new((ix as f64 + 0.5) * self.cell, (iy as f64 + 0.5) * self.cell)
    }

    /// Column indices whose centres lie in [lo, hi], clamped to the grid.
    pub fn col_range(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        axis_range(lo, hi, self.cell, self.cols)
    }

    /// Row indices whose centres lie in [lo, hi], clamped to the grid.
    pub fn row_range(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        axis_range(lo, hi, self.cell, self.rows)
    }
}

fn axis_range(lo: f64, hi: f64, cell: f64, n: usize) -> std::ops::Range<usize> {
    let (a, b) = (lo / cell, hi / cell);
    if a.is_nan() || b.is_nan() {
        return 0..0;
    }
    centre_range(a, b, 0.0, n)
}

/// The indices `i < n` of the cell centres (at `i + 0.5` in cell units) in
/// `[lo - eps, hi + eps]`, for `lo`, `hi` in cell units and not NaN.
#[inline]
pub(crate) fn centre_range(lo: f64, hi: f64, eps: f64, n: usize) -> std::ops::Range<usize> {
    // Clamped to [-1, n], so the roundings below are exact.
    let n = n as i64;
    let top = n as f64;
    let clamp = |v: f64| {
        let v = if v > -1.0 { v } else { -1.0 };
        if v < top {
            v
        } else {
            top
        }
    };
    let (a, b) = (clamp(lo - 0.5 - eps), clamp(hi - 0.5 + eps));
    // Nearest integers, as floats and (the low mantissa bits) as integers.
    let (ma, mb) = (a + MAGIC, b + MAGIC);
    let (ra, rb) = (ma - MAGIC, mb - MAGIC);
    let base = MAGIC.to_bits() as i64;
    let start = (ma.to_bits() as i64 - base + i64::from(ra < a)).max(0);
    let end = (mb.to_bits() as i64 - base - i64::from(rb > b) + 1).min(n);
    if start < end {
        start as usize..end as usize
    } else {
        0..0
    }
}

/// The chapter's piecewise-constant map with learning rate lambda.
///
/// With [`Grid::with_prefix`] the map also keeps per-row prefix sums of the
/// fixed-point uncertainty (see [`super::FIXED_BITS`]), so a region sum over
/// row [`Spans`] costs two prefix values per row. Visits mark blocks of 8
/// to 64 cells stale; [`Grid::refresh`] recomputes only those, before the
/// next reads.
#[derive(Clone, Debug)]
pub struct Grid {
    geometry: GridGeometry,
    theta: Vec<f64>,
    lambda: f64,
    decay: f64,
    prefix: Option<RowPrefix>,
}

/// Two-level per-row prefix sums: within each block of 2^shift cells, and
/// of the blocks before it in the row. A visit changes one block and the
/// row's block prefix, not the rest of the row. Blocks are about the square
/// root of the row length (8 to 64 cells), which balances the two.
#[derive(Clone, Debug)]
struct RowPrefix {
    cols: usize,
    shift: usize,
    /// Blocks per row.
    blocks: usize,
    /// rows x (cols + 1): the sum from the start of j's block to j (exclusive).
    within: Vec<i64>,
    /// rows x blocks: each block's sum.
    block_sum: Vec<i64>,
    /// rows x (blocks + 1): the sum of the blocks before.
    before: Vec<i64>,
    /// One bit per block: stale.
    stale_block: Vec<u64>,
    stale_blocks: Vec<u32>,
    /// One bit per row: its block prefix is stale.
    stale_row: Vec<u64>,
    stale_rows: Vec<u32>,
    all_stale: bool,
}

impl RowPrefix {
    fn new(g: &GridGeometry, theta: &[f64]) -> Self {
        let mut shift = 3;
        while shift < 6 && (1usize << (2 * shift)) < g.cols {
            shift += 1;
        }
        let blocks = g.cols.div_ceil(1 << shift);
        let mut p = Self {
            cols: g.cols,
            shift,
            blocks,
            within: vec![0; g.rows * (g.cols + 1)],
            block_sum: vec![0; g.rows * blocks],
            before: vec![0; g.rows * (blocks + 1)],
            stale_block: vec![0; (g.rows * blocks).div_ceil(64)],
            stale_blocks: Vec::new(),
            stale_row: vec![0; g.rows.div_ceil(64)],
            stale_rows: Vec::new(),
            all_stale: true,
        };
        p.refresh(theta);
        p
    }

    #[inline]
    fn mark(&mut self, row: usize, a: usize, b: usize) {
        if self.all_stale || a >= b {
            return;
        }
        for blk in (a >> self.shift)..=((b - 1) >> self.shift) {
            let id = row * self.blocks + blk;
            let (w, bit) = (id / 64, 1u64 << (id % 64));
            if self.stale_block[w] & bit == 0 {
                self.stale_block[w] |= bit;
                self.stale_blocks.push(id as u32);
            }
        }
        let (w, bit) = (row / 64, 1u64 << (row % 64));
        if self.stale_row[w] & bit == 0 {
            self.stale_row[w] |= bit;
            self.stale_rows.push(row as u32);
        }
    }

    fn is_fresh(&self) -> bool {
        !self.all_stale && self.stale_rows.is_empty()
    }

    fn rebuild_block(&mut self, id: usize, theta: &[f64]) {
        let (row, blk) = (id / self.blocks, id % self.blocks);
        let block = 1usize << self.shift;
        let start = blk * block;
        let end = (start + block).min(self.cols);
        let t = &theta[row * self.cols + start..row * self.cols + end];
        let w = &mut self.within[row * (self.cols + 1) + start..row * (self.cols + 1) + end + 1];
        let mut acc = 0i64;
        w[0] = 0;
        let (last, inner) = t.split_last().expect("a block holds a cell");
        for (wj, &th) in w[1..].iter_mut().zip(inner) {
            acc += to_fixed(1.0 - th);
            *wj = acc;
        }
        acc += to_fixed(1.0 - last);
        // The entry at the next block's start belongs to that block (0); a
        // short last block's end is the row's end.
        if end % block != 0 {
            w[t.len()] = acc;
        }
        self.block_sum[id] = acc;
    }

    fn rebuild_row(&mut self, row: usize) {
        let sums = &self.block_sum[row * self.blocks..(row + 1) * self.blocks];
        let before = &mut self.before[row * (self.blocks + 1)..(row + 1) * (self.blocks + 1)];
        let mut acc = 0i64;
        before[0] = 0;
        for (b, &s) in sums.iter().enumerate() {
            acc += s;
            before[b + 1] = acc;
        }
    }

    fn refresh(&mut self, theta: &[f64]) {
        if self.all_stale {
            self.stale_blocks.clear();
            self.stale_rows.clear();
            self.stale_block.fill(0);
            self.stale_row.fill(0);
            for id in 0..self.block_sum.len() {
                self.rebuild_block(id, theta);
            }
            for row in 0..self.before.len() / (self.blocks + 1) {
                self.rebuild_row(row);
            }
            self.all_stale = false;
        } else {
            let blocks = std::mem::take(&mut self.stale_blocks);
            for &id in &blocks {
                self.rebuild_block(id as usize, theta);
                self.stale_block[id as usize / 64] = 0;
            }
            self.stale_blocks = blocks;
            self.stale_blocks.clear();
            let rows = std::mem::take(&mut self.stale_rows);
            for &row in &rows {
                self.rebuild_row(row as usize);
                self.stale_row[row as usize / 64] = 0;
            }
            self.stale_rows = rows;
            self.stale_rows.clear();
        }
    }

    #[inline]
    fn sum(&self, region: &Spans) -> i64 {
        // Empty rows are some (a, a) and add nothing.
        let (bpr, wpr) = (self.blocks + 1, self.cols + 1);
        let (mut ob, mut ow) = (region.row0 * bpr, region.row0 * wpr);
        let mut s = 0;
        for &(a, b) in &region.cols {
            let (a, b) = (a as usize, b as usize);
            s += self.before[ob + (b >> self.shift)] - self.before[ob + (a >> self.shift)]
                + self.within[ow + b]
                - self.within[ow + a];
            ob += bpr;
            ow += wpr;
        }
        s
    }
}

impl Grid {
    /// A grid with the given initial certainties (`theta.len()` must match).
    pub fn new(geometry: GridGeometry, theta: Vec<f64>, lambda: f64, decay: f64) -> Self {
        assert_eq!(theta.len(), geometry.len(), "one certainty per cell");
        Self {
            geometry,
            theta,
            lambda,
            decay,
            prefix: None,
        }
    }

    /// The same map, keeping per-row prefix sums for O(rows) region sums.
    pub fn with_prefix(mut self) -> Self {
        self.prefix = Some(RowPrefix::new(&self.geometry, &self.theta));
        self
    }

    /// Brings the prefix sums up to date with every visit so far (a no-op
    /// without them). Region sums on a stale map fall back to a cell scan.
    pub fn refresh(&mut self) {
        if let Some(p) = &mut self.prefix {
            p.refresh(&self.theta);
        }
    }

    /// All certainties, row-major.
    pub fn values(&self) -> &[f64] {
        &self.theta
    }

    /// The certainty after one more visit to a cell at `theta`: the learning
    /// update (1 - lambda) theta + lambda, the one [`LearningMap::visit`] applies.
    #[inline]
    pub fn learned(&self, theta: f64) -> f64 {
        (1.0 - self.lambda) * theta + self.lambda
    }

    /// The certainty after `k` more visits to a cell at `theta`, one
    /// [`Grid::learned`] at a time (so the same bits as `k` visits).
    #[inline]
    pub fn learned_times(&self, mut theta: f64, k: usize) -> f64 {
        for _ in 0..k {
            theta = self.learned(theta);
        }
        theta
    }

    /// The gain one more visit gives a cell at `theta`: lambda (1 - theta).
    #[inline]
    pub fn gain_at(&self, theta: f64) -> f64 {
        self.lambda * (1.0 - theta)
    }

    /// The learning rate lambda.
    pub fn learning_rate(&self) -> f64 {
        self.lambda
    }

    /// Sets the certainties from cell `start` on to `values` (the cache of
    /// a map kind that computes them, [`super::RbfMap`]).
    pub(super) fn set_span(&mut self, start: usize, values: &[f64]) {
        if values.is_empty() {
            return;
        }
        self.theta[start..start + values.len()].copy_from_slice(values);
        if let Some(p) = &mut self.prefix {
            let cols = self.geometry.cols;
            let (row, a) = (start / cols, start % cols);
            p.mark(row, a, a + values.len());
        }
    }

    /// Applies one visit to each cell `a..b` of row `row`.
    #[inline]
    pub fn visit_span(&mut self, row: usize, a: u32, b: u32) {
        let base = row * self.geometry.cols;
        let (l, k) = (self.lambda, 1.0 - self.lambda);
        for t in &mut self.theta[base + a as usize..base + b as usize] {
            *t = k * *t + l;
        }
        if let Some(p) = &mut self.prefix {
            p.mark(row, a as usize, b as usize);
        }
    }
}

impl SearchMap for Grid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        self.theta[cell]
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        self.gain_at(self.theta[cell])
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        match &self.prefix {
            Some(p) if p.is_fresh() => p.sum(region),
            _ => {
                let cols = self.geometry.cols;
                let mut s = 0;
                for (r, a, b) in region.iter() {
                    for &t in &self.theta[r * cols + a as usize..r * cols + b as usize] {
                        s += to_fixed(1.0 - t);
                    }
                }
                s
            }
        }
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        self.lambda * self.uncertainty_sum(region)
    }

    fn certainties(&self, start: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.theta[start..start + out.len()]);
    }

    fn values(&self) -> std::borrow::Cow<'_, [f64]> {
        std::borrow::Cow::Borrowed(&self.theta)
    }
}

impl LearningMap for Grid {
    fn from_prior(geometry: GridGeometry, theta0: Vec<f64>, o: &MapOptions) -> Self {
        Grid::new(geometry, theta0, o.learning_rate, o.decay)
    }

    fn for_planning(self) -> Self {
        self.with_prefix()
    }

    fn refresh(&mut self) {
        Grid::refresh(self);
    }

    #[inline]
    fn visit(&mut self, cell: usize) {
        self.theta[cell] = self.learned(self.theta[cell]);
        if let Some(p) = &mut self.prefix {
            let cols = self.geometry.cols;
            p.mark(cell / cols, cell % cols, cell % cols + 1);
        }
    }

    #[inline]
    fn visit_span(&mut self, row: usize, a: u32, b: u32) {
        Grid::visit_span(self, row, a, b);
    }

    fn decay(&mut self) {
        if self.decay > 0.0 {
            let k = 1.0 - self.decay;
            self.theta.iter_mut().for_each(|t| *t *= k);
            if let Some(p) = &mut self.prefix {
                p.all_stale = true;
            }
        }
    }

    fn visits_commute(&self) -> bool {
        self.decay == 0.0
    }

    #[inline]
    fn certainty_after(&self, cell: usize, visits: usize) -> f64 {
        self.learned_times(self.theta[cell], visits)
    }

    #[inline]
    fn certainty_after_next(&self, _cell: usize, certainty: f64, _visits: usize) -> f64 {
        // learned_times applies learned once per visit: one more is one more.
        self.learned(certainty)
    }

    #[inline]
    fn gain_after(&self, cell: usize, visits: usize) -> f64 {
        self.gain_at(self.certainty_after(cell, visits))
    }

    fn gain_from_uncertainty(&self, uncertainty: f64) -> Option<f64> {
        Some(self.lambda * uncertainty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{to_fixed, SearchMap, Spans};

    #[test]
    fn axis_ranges_hold_the_centres_inside() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for cell in [1.0, 0.5, 2.5, 0.3] {
            let g = GridGeometry::new(30.0, 20.0, cell);
            for _ in 0..2_000 {
                let (p, q) = (-10.0 + 50.0 * next(), -10.0 + 50.0 * next());
                let (lo, hi) = (p.min(q), p.max(q));
                let inside = |i: usize| (lo..=hi).contains(&((i as f64 + 0.5) * cell));
                let want: Vec<usize> = (0..g.cols).filter(|&i| inside(i)).collect();
                assert_eq!(
                    g.col_range(lo, hi).collect::<Vec<_>>(),
                    want,
                    "{lo} {hi} {cell}"
                );
                let want: Vec<usize> = (0..g.rows).filter(|&i| inside(i)).collect();
                assert_eq!(
                    g.row_range(lo, hi).collect::<Vec<_>>(),
                    want,
                    "{lo} {hi} {cell}"
                );
            }
        }
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        assert_eq!(g.col_range(f64::NAN, 5.0), 0..0);
        assert_eq!(g.col_range(f64::NEG_INFINITY, f64::INFINITY), 0..10);
        assert_eq!(g.col_range(3.0, 2.0), 0..0);
        assert_eq!(g.col_range(20.0, 30.0), 0..0);
        assert_eq!(g.col_range(-5.0, -1.0), 0..0);
    }

    #[test]
    fn learning_sequence_is_the_chapters() {
        // Section 4.2: 0 -> 0.5 -> 0.75 -> 0.875 -> 0.9375 with lambda = 0.5.
        let g = GridGeometry::new(2.0, 1.0, 1.0);
        let mut m = Grid::new(g, vec![0.0; 2], 0.5, 0.0);
        let mut seen = vec![m.certainty(0)];
        for _ in 0..4 {
            m.visit(0);
            seen.push(m.certainty(0));
        }
        assert_eq!(seen, vec![0.0, 0.5, 0.75, 0.875, 0.9375]);
        assert_eq!(m.certainty(1), 0.0);
        // After four visits, 6.25 % uncertainty remains in that block.
        assert_eq!(1.0 - m.certainty(0), 0.0625);
    }

    #[test]
    fn gain_is_the_increase_a_visit_gives() {
        let g = GridGeometry::new(1.0, 1.0, 1.0);
        let mut m = Grid::new(g, vec![0.3], 0.5, 0.0);
        let before = m.certainty(0);
        let gain = m.visit_gain(0);
        m.visit(0);
        assert!((m.certainty(0) - before - gain).abs() < 1e-15);
    }

    #[test]
    fn one_more_visit_in_one_step_has_the_bits_of_all_of_them() {
        let g = GridGeometry::new(4.0, 1.0, 1.0);
        for lambda in [0.5, 0.37, 0.01, 1.0] {
            let m = Grid::new(g.clone(), vec![0.0, 0.3, 0.77, 1.0], lambda, 0.0);
            for cell in 0..4 {
                let mut c = m.certainty(cell);
                for k in 0..80 {
                    c = m.certainty_after_next(cell, c, k);
                    assert_eq!(c.to_bits(), m.certainty_after(cell, k + 1).to_bits());
                }
            }
        }
    }

    #[test]
    fn decay_moves_toward_uncertainty() {
        let g = GridGeometry::new(1.0, 1.0, 1.0);
        let mut m = Grid::new(g, vec![1.0], 0.5, 0.1);
        m.decay();
        assert!((m.certainty(0) - 0.9).abs() < 1e-15);
    }

    /// Random row spans of a `cols`-wide grid.
    fn random_region(rng: &mut crate::rng::Stream, g: &GridGeometry) -> Spans {
        let mut r = Spans::default();
        let r0 = rng.below(g.rows as u64) as usize;
        let n = 1 + rng.below((g.rows - r0) as u64) as usize;
        r.start(r0);
        for _ in 0..n {
            let a = rng.below(g.cols as u64 + 1) as u32;
            let b = rng.below(g.cols as u64 + 1) as u32;
            r.push(a.min(b), a.max(b));
        }
        r.trim();
        r
    }

    #[test]
    fn prefix_sums_equal_a_cell_scan_as_the_map_learns() {
        let mut rng = crate::rng::Stream::derive(11, "prefix", 0);
        // Row lengths around the block sizes (8 to 64 cells).
        for cols in [1usize, 7, 8, 9, 63, 64, 65, 130, 200, 4100] {
            let rows = if cols > 1000 { 3 } else { 17 };
            let g = GridGeometry::new(cols as f64, rows as f64, 1.0);
            let theta: Vec<f64> = (0..g.len()).map(|_| rng.range(0.0, 1.0)).collect();
            let mut plain = Grid::new(g.clone(), theta.clone(), 0.3, 0.01);
            let mut fast = Grid::new(g.clone(), theta, 0.3, 0.01).with_prefix();
            for round in 0..40 {
                for _ in 0..rng.below(30) {
                    let row = rng.below(rows as u64) as usize;
                    let a = rng.below(cols as u64) as u32;
                    let b = (a + 1 + rng.below(5) as u32).min(cols as u32);
                    plain.visit_span(row, a, b);
                    fast.visit_span(row, a, b);
                    let c = rng.below(g.len() as u64) as usize;
                    plain.visit(c);
                    fast.visit(c);
                }
                if round % 13 == 12 {
                    plain.decay();
                    fast.decay();
                }
                fast.refresh();
                assert_eq!(plain.values(), fast.values());
                for _ in 0..10 {
                    let r = random_region(&mut rng, &g);
                    let scan = plain.uncertainty_fixed(&r);
                    assert_eq!(fast.uncertainty_fixed(&r), scan, "cols {cols} {r:?}");
                    let mut by_cell = 0;
                    r.for_each_cell(cols, |c| by_cell += to_fixed(1.0 - plain.certainty(c)));
                    assert_eq!(scan, by_cell);
                }
            }
        }
    }

    #[test]
    fn fixed_point_sums_of_halving_certainties_are_exact() {
        // lambda = 0.5 keeps every certainty a multiple of 2^-k: the fixed
        // sum is the exact sum, as a plain float sum of them is.
        let g = GridGeometry::new(40.0, 1.0, 1.0);
        let mut m = Grid::new(g.clone(), vec![0.0; 40], 0.5, 0.0).with_prefix();
        for c in 0..40 {
            for _ in 0..(c % 30) {
                m.visit(c);
            }
        }
        m.refresh();
        let mut r = Spans::default();
        r.start(0);
        r.push(0, 40);
        let float: f64 = m.values().iter().map(|t| 1.0 - t).sum();
        assert_eq!(m.uncertainty_sum(&r), float);
        assert_eq!(m.gain_sum(&r), 0.5 * float);
    }

    #[test]
    fn ranges_select_cells_by_centre() {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        assert_eq!(g.col_range(0.0, 1.0), 0..1);
        assert_eq!(g.col_range(0.6, 2.5), 1..3);
        assert_eq!(g.col_range(-5.0, 100.0), 0..10);
        assert_eq!(g.col_range(3.6, 4.4), 0..0);
    }
}
