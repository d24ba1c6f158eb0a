//! The search map z = S(x, y; theta) (section 2.1): the certainty, in [0, 1],
//! that a vehicle knows the environment at each point of the region.
//!
//! [`SearchMap`] is the interface the planner and the metrics read,
//! [`LearningMap`] the one sensing and communication write; [`Grid`]
//! is the chapter's piecewise-constant map with the learning update
//! theta <- (1 - lambda) theta + lambda on each visit.

mod grid;
pub mod prior;

pub use grid::{Grid, GridGeometry};

/// A search map: certainty per map cell, learnt from visits.
pub trait SearchMap {
    /// The cell layout.
    fn geometry(&self) -> &GridGeometry;
    /// Certainty S(x, y; theta) of cell `cell`, in [0, 1].
    fn certainty(&self, cell: usize) -> f64;
    /// S(theta(k+1)) - S(theta(k)) if `cell` were visited now (the S1 gain, eq. 4).
    fn visit_gain(&self, cell: usize) -> f64;
}

/// A search map that learns: the learning function L_i of section 2.
pub trait LearningMap: SearchMap {
    /// Applies one visit's learning update to `cell`.
    fn visit(&mut self, cell: usize);
    /// Applies one step of decay toward uncertainty to every cell.
    fn decay(&mut self);
}
