//! Piecewise-constant search map on a regular grid (section 4.2).

use super::{LearningMap, SearchMap};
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
    let a = (lo / cell - 0.5).ceil().max(0.0);
    let b = (hi / cell - 0.5).floor() + 1.0;
    let b = b.min(n as f64);
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
        return 0..0;
    }
    a as usize..b as usize
}

/// The chapter's piecewise-constant map with learning rate lambda.
#[derive(Clone, Debug)]
pub struct Grid {
    geometry: GridGeometry,
    theta: Vec<f64>,
    lambda: f64,
    decay: f64,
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
        }
    }

    /// All certainties, row-major.
    pub fn values(&self) -> &[f64] {
        &self.theta
    }

    /// The certainty after one more visit to a cell at `theta`: the learning
    /// update (1 - lambda) theta + lambda, the one [`SearchMap::visit`] applies.
    #[inline]
    pub fn learned(&self, theta: f64) -> f64 {
        (1.0 - self.lambda) * theta + self.lambda
    }

    /// The gain one more visit gives a cell at `theta`: lambda (1 - theta).
    #[inline]
    pub fn gain_at(&self, theta: f64) -> f64 {
        self.lambda * (1.0 - theta)
    }

    /// Mean uncertainty 1 - S over the region, in [0, 1].
    pub fn mean_uncertainty(&self) -> f64 {
        let s: f64 = self.theta.iter().map(|t| 1.0 - t).sum();
        s / self.theta.len() as f64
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
}

impl LearningMap for Grid {
    #[inline]
    fn visit(&mut self, cell: usize) {
        self.theta[cell] = self.learned(self.theta[cell]);
    }

    fn decay(&mut self) {
        if self.decay > 0.0 {
            let k = 1.0 - self.decay;
            self.theta.iter_mut().for_each(|t| *t *= k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn decay_moves_toward_uncertainty() {
        let g = GridGeometry::new(1.0, 1.0, 1.0);
        let mut m = Grid::new(g, vec![1.0], 0.5, 0.1);
        m.decay();
        assert!((m.certainty(0) - 0.9).abs() < 1e-15);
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
