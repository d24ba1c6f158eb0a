//! The search map z = S(x, y; theta) (section 2.1): the certainty, in [0, 1],
//! that a vehicle knows the environment at each point of the region.
//!
//! [`SearchMap`] is the interface the planner and the metrics read,
//! [`LearningMap`] the one sensing and communication write. [`Grid`]
//! is the chapter's piecewise-constant map with the learning update
//! theta <- (1 - lambda) theta + lambda on each visit; [`RbfMap`] the
//! other family the chapter names, a radial-basis-function network learnt
//! by the gradient rule. [`AnyMap`] is either, as `map.kind` says.

mod any;
mod grid;
mod options;
pub mod prior;
pub mod raster;
mod rbf;
mod spans;
mod states;

pub use any::AnyMap;
pub(crate) use grid::centre_range;
pub use grid::{Grid, GridGeometry};
pub use options::{MapKind, MapOptions, PolygonOptions, RasterOptions, TargetOptions};
pub use rbf::{RbfMap, RbfOptions};
pub use spans::Spans;
pub use states::{StateGrid, MAX_STATES};

/// Fractional bits of the fixed-point uncertainty sums.
///
/// Region sums (J_S1, J_S2) add each cell's uncertainty 1 - S rounded to a
/// multiple of 2^-36 in 64-bit integers. Integer sums are exact, so a sum
/// does not depend on the order of its terms or on how it is computed: a
/// per-row prefix-sum difference, a cell-by-cell scan, or a shared map
/// corrected for one vehicle's pending visits all give the same bits. With
/// the chapter's learning rate 0.5 every certainty is a multiple of 2^-k
/// for k up to the number of visits, so for cells visited at most 36 times
/// the rounding is exact and the sums equal the plain floating-point ones.
/// 2^26 cells (the map limit) of full uncertainty fit in 2^62.
pub const FIXED_BITS: i32 = 36;

const FIXED_ONE: f64 = (1u64 << FIXED_BITS) as f64;

/// 1.5 * 2^52: adding it rounds |f| < 2^51 to an integer held in the low
/// mantissa bits.
pub(crate) const MAGIC: f64 = 6_755_399_441_055_744.0;

/// Uncertainty `u` in [0, 1] as a fixed-point integer.
#[inline]
pub fn to_fixed(u: f64) -> i64 {
    (u * FIXED_ONE + 0.5) as i64
}

/// A fixed-point sum as a number.
#[inline]
pub fn from_fixed(s: i64) -> f64 {
    s as f64 / FIXED_ONE
}

/// Visit counts over a box of cells (row-major, `width` wide), for
/// [`LearningMap::certainties_after`].
#[derive(Clone, Copy, Debug)]
pub struct BoxCounts<'a> {
    /// The counts.
    pub counts: &'a [u16],
    /// The box's first row.
    pub row0: u32,
    /// Its first column.
    pub col0: u32,
    /// Its width.
    pub width: u32,
}

impl BoxCounts<'_> {
    /// The count of the cell at (`row`, `col`), inside the box.
    #[inline]
    pub fn at(&self, row: u32, col: u32) -> usize {
        self.counts[((row - self.row0) * self.width + col - self.col0) as usize] as usize
    }
}

/// A search map: certainty per map cell, learnt from visits.
pub trait SearchMap {
    /// The cell layout.
    fn geometry(&self) -> &GridGeometry;
    /// Certainty S(x, y; theta) of cell `cell`, in [0, 1].
    fn certainty(&self, cell: usize) -> f64;
    /// S(theta(k+1)) - S(theta(k)) if `cell` were visited now (the S1 gain, eq. 4).
    fn visit_gain(&self, cell: usize) -> f64;
    /// The sum of the uncertainty 1 - S over the cells of `region`, in fixed
    /// point ([`FIXED_BITS`]): the same integer however it is computed.
    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        let cols = self.geometry().cols;
        let mut s = 0;
        region.for_each_cell(cols, |c| s += to_fixed(1.0 - self.certainty(c)));
        s
    }
    /// The S1 gain of visiting every cell of `region` once (eq. 4).
    fn gain_sum(&self, region: &Spans) -> f64;
    /// The S2 uncertainty sum over `region` (eq. 5).
    fn uncertainty_sum(&self, region: &Spans) -> f64 {
        from_fixed(self.uncertainty_fixed(region))
    }
    /// The certainties of the cells `start..start + out.len()` (row-major),
    /// into `out`: [`SearchMap::values`]' slice, without building it.
    fn certainties(&self, start: usize, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.certainty(start + i);
        }
    }
    /// The sum of 1 - S over every cell, row-major, one addition at a time
    /// (a float sum: its order is this one).
    fn uncertainty_total(&self) -> f64 {
        self.values().iter().map(|t| 1.0 - t).sum()
    }
    /// Every cell's certainty, row-major.
    fn values(&self) -> std::borrow::Cow<'_, [f64]> {
        (0..self.geometry().len())
            .map(|c| self.certainty(c))
            .collect::<Vec<f64>>()
            .into()
    }
}

/// A search map that learns: the learning function L_i of section 2.
///
/// The simulation is generic over it: a second map kind implements this
/// trait (and [`SearchMap`]) and is built with [`LearningMap::from_prior`].
pub trait LearningMap: SearchMap + Clone + Send + Sync + std::fmt::Debug {
    /// The map of the a priori certainties `theta0` (one per cell of
    /// `geometry`), learning as `o` says.
    fn from_prior(geometry: GridGeometry, theta0: Vec<f64>, o: &MapOptions) -> Self;
    /// The same map, keeping what makes the planner's region sums fast
    /// (for [`Grid`], per-row prefix sums); brought up to date by
    /// [`LearningMap::refresh`].
    fn for_planning(self) -> Self {
        self
    }
    /// Brings the planning sums up to date with every visit so far.
    fn refresh(&mut self) {}
    /// Applies one visit's learning update to `cell`.
    fn visit(&mut self, cell: usize);
    /// Applies one visit to each cell `a..b` of row `row`.
    fn visit_span(&mut self, row: usize, a: u32, b: u32) {
        let base = row * self.geometry().cols;
        for c in a as usize..b as usize {
            self.visit(base + c);
        }
    }
    /// Applies one step of decay toward uncertainty to every cell.
    fn decay(&mut self);
    /// Whether the certainty of a cell depends only on how many visits it
    /// had, not on when (no decay, a fixed update): then the team can share
    /// one map plus each vehicle's pending visits (`search::knowledge`).
    fn visits_commute(&self) -> bool;
    /// The certainty `cell` would have after `visits` more visits, with the
    /// same bits as applying them.
    fn certainty_after(&self, cell: usize, visits: usize) -> f64;
    /// The certainty of `cell` after one more visit, where `certainty` is
    /// its certainty after `visits` more ([`LearningMap::certainty_after`]):
    /// the same bits as `certainty_after(cell, visits + 1)`, which is what
    /// it computes unless a kind can do it in one step (for [`Grid`], one
    /// learning update).
    fn certainty_after_next(&self, cell: usize, certainty: f64, visits: usize) -> f64 {
        let _ = certainty;
        self.certainty_after(cell, visits + 1)
    }
    /// [`LearningMap::certainty_after`] of each of `cells` (row and
    /// column; a row of `u32::MAX` for none, which gives 0) after the
    /// visits `visits` counts for it (none without), as `f32`, into `out`:
    /// for many cells at once, in one dispatch.
    fn certainties_after(
        &self,
        cells: &[[u32; 2]],
        visits: Option<BoxCounts<'_>>,
        out: &mut [f32],
    ) {
        let cols = self.geometry().cols;
        for (o, &[r, c]) in out.iter_mut().zip(cells) {
            *o = if r == u32::MAX {
                0.0
            } else {
                let k = visits.map_or(0, |v| v.at(r, c));
                self.certainty_after(r as usize * cols + c as usize, k) as f32
            };
        }
    }
    /// Hints that the cells of rows `rows`, columns `cols` will be read
    /// soon ([`crate::prefetch`]); changes nothing.
    fn prefetch(&self, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) {
        let _ = (rows, cols);
    }
    /// The gain one more visit would give `cell` after `visits` more.
    fn gain_after(&self, cell: usize, visits: usize) -> f64 {
        self.certainty_after(cell, visits + 1) - self.certainty_after(cell, visits)
    }
    /// The S1 gain of visiting every cell of a region once, from the
    /// region's uncertainty sum, where that is linear in it (for [`Grid`],
    /// lambda times it); `None` sums the cells' gains one by one.
    fn gain_from_uncertainty(&self, uncertainty: f64) -> Option<f64> {
        let _ = uncertainty;
        None
    }
}
