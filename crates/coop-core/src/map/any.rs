//! A map of the kind the scenario names (`map.kind`), for code that holds
//! one simulation whatever its map: the Python `Simulation`, the tests.
//! `run_variant` is monomorphic over the kind instead, so a run pays no
//! dispatch.

use super::{
    BoxCounts, Grid, GridGeometry, LearningMap, MapKind, MapOptions, RbfMap, SearchMap, Spans,
    StateGrid,
};

/// A [`Grid`] or an [`RbfMap`].
// One per vehicle and the team's: the few hundred bytes between the
// variants' sizes are not worth a pointer chase on every cell read.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyMap {
    /// `map.kind = "grid"`.
    Grid(Grid),
    /// `map.kind = "rbf"`.
    Rbf(RbfMap),
    /// A grid held as states ([`AnyMap::compact`]).
    States(StateGrid),
}

macro_rules! each {
    ($s:expr, $m:ident => $e:expr) => {
        match $s {
            AnyMap::Grid($m) => $e,
            AnyMap::Rbf($m) => $e,
            AnyMap::States($m) => $e,
        }
    };
}

impl AnyMap {
    /// The same map held as a [`StateGrid`] where that is possible (a grid
    /// that does not decay, with few enough states): the same bits after
    /// any visits, in an eighth of a [`Grid`]'s memory and without its
    /// prefix sums. For many copies of one map; otherwise `self`.
    pub fn compact(self) -> Self {
        match &self {
            AnyMap::Grid(g) => StateGrid::from_grid(g).map_or(self, AnyMap::States),
            _ => self,
        }
    }
}

impl SearchMap for AnyMap {
    fn geometry(&self) -> &GridGeometry {
        each!(self, m => m.geometry())
    }
    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        each!(self, m => m.certainty(cell))
    }
    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        each!(self, m => m.visit_gain(cell))
    }
    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        each!(self, m => m.uncertainty_fixed(region))
    }
    fn gain_sum(&self, region: &Spans) -> f64 {
        each!(self, m => m.gain_sum(region))
    }
    fn uncertainty_sum(&self, region: &Spans) -> f64 {
        each!(self, m => m.uncertainty_sum(region))
    }
    fn certainties(&self, start: usize, out: &mut [f64]) {
        each!(self, m => m.certainties(start, out))
    }
    fn uncertainty_total(&self) -> f64 {
        each!(self, m => m.uncertainty_total())
    }
    fn values(&self) -> std::borrow::Cow<'_, [f64]> {
        each!(self, m => SearchMap::values(m))
    }
}

impl LearningMap for AnyMap {
    fn from_prior(geometry: GridGeometry, theta0: Vec<f64>, o: &MapOptions) -> Self {
        match o.kind {
            MapKind::Grid => AnyMap::Grid(Grid::from_prior(geometry, theta0, o)),
            MapKind::Rbf => AnyMap::Rbf(RbfMap::from_prior(geometry, theta0, o)),
        }
    }
    fn for_planning(self) -> Self {
        match self {
            AnyMap::Grid(m) => AnyMap::Grid(m.for_planning()),
            AnyMap::Rbf(m) => AnyMap::Rbf(m.for_planning()),
            AnyMap::States(m) => AnyMap::States(m.for_planning()),
        }
    }
    fn refresh(&mut self) {
        each!(self, m => LearningMap::refresh(m))
    }
    #[inline]
    fn visit(&mut self, cell: usize) {
        each!(self, m => m.visit(cell))
    }
    #[inline]
    fn visit_span(&mut self, row: usize, a: u32, b: u32) {
        each!(self, m => LearningMap::visit_span(m, row, a, b))
    }
    fn decay(&mut self) {
        each!(self, m => m.decay())
    }
    fn visits_commute(&self) -> bool {
        each!(self, m => m.visits_commute())
    }
    #[inline]
    fn certainty_after(&self, cell: usize, visits: usize) -> f64 {
        each!(self, m => m.certainty_after(cell, visits))
    }
    #[inline]
    fn certainty_after_next(&self, cell: usize, certainty: f64, visits: usize) -> f64 {
        each!(self, m => m.certainty_after_next(cell, certainty, visits))
    }
    fn prefetch(&self, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) {
        each!(self, m => m.prefetch(rows, cols))
    }
    fn certainties_after(
        &self,
        cells: &[[u32; 2]],
        visits: Option<BoxCounts<'_>>,
        out: &mut [f32],
    ) {
        each!(self, m => m.certainties_after(cells, visits, out))
    }
    #[inline]
    fn gain_after(&self, cell: usize, visits: usize) -> f64 {
        each!(self, m => m.gain_after(cell, visits))
    }
    fn gain_from_uncertainty(&self, uncertainty: f64) -> Option<f64> {
        each!(self, m => m.gain_from_uncertainty(uncertainty))
    }
}
