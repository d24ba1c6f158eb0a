//! The search map z = S(x, y; theta) (section 2.1): the certainty, in [0, 1],
//! that a vehicle knows the environment at each point of the region.
//!
//! [`SearchMap`] is the interface the planner and the metrics read,
//! [`LearningMap`] the one sensing and communication write; [`Grid`]
//! is the chapter's piecewise-constant map with the learning update
//! theta <- (1 - lambda) theta + lambda on each visit.

mod grid;
pub mod prior;
mod spans;

pub(crate) use grid::centre_range;
pub use grid::{Grid, GridGeometry};
pub use spans::Spans;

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
}

/// A search map that learns: the learning function L_i of section 2.
pub trait LearningMap: SearchMap {
    /// Applies one visit's learning update to `cell`.
    fn visit(&mut self, cell: usize);
    /// Applies one step of decay toward uncertainty to every cell.
    fn decay(&mut self);
}
