//! The chapter's grid map held as one byte a cell, for many copies of one
//! scenario at once (the learning environment's batches).
//!
//! Without decay a cell's certainty depends only on its prior value and
//! the number of visits it had: theta0, L(theta0), L(L(theta0)), ... with
//! L the learning update of [`Grid::learned`]. In floating point each such
//! chain reaches a fixed point (L(theta) == theta) after a few dozen
//! visits, and chains from different priors merge (with lambda = 0.5,
//! L(0) = 0.5). The values the cells of a map can ever take are then a
//! small set of states with a successor each: [`StateGrid`] keeps one byte
//! per cell, the index of its state, and a table of the states shared by
//! every copy. A visit is one table look-up; a region's uncertainty sum
//! adds the cells' fixed-point values from the table (no prefix sums,
//! which at eight bytes a cell are what a copy of a [`Grid`] spends most of
//! its memory on).
//!
//! Every value is the same bits as the [`Grid`] it was made from would
//! hold after the same visits: the table is built with [`Grid::learned`],
//! and the fixed-point sums are exact integers, the same however they are
//! added ([`super::FIXED_BITS`]).

use std::collections::HashMap;
use std::sync::Arc;

use super::{to_fixed, BoxCounts, Grid, GridGeometry, LearningMap, MapOptions, SearchMap, Spans};

/// The most states a [`StateGrid`] holds (one byte a cell).
pub const MAX_STATES: usize = 256;

/// The states a cell can be in, and what each means.
#[derive(Debug)]
struct States {
    lambda: f64,
    /// Certainty of each state.
    theta: [f64; MAX_STATES],
    /// Its uncertainty in fixed point, `to_fixed(1 - theta)`.
    fixed: [i64; MAX_STATES],
    /// The gain one more visit gives, `lambda (1 - theta)`.
    gain: [f64; MAX_STATES],
    /// The state after one more visit.
    next: [u8; MAX_STATES],
    /// The states in use (the table's first entries).
    count: usize,
}

/// A [`Grid`] without decay, one byte a cell (see the module's docs).
#[derive(Clone, Debug)]
pub struct StateGrid {
    geometry: GridGeometry,
    states: Arc<States>,
    cell: Vec<u8>,
}

impl StateGrid {
    /// `grid` held as states: `None` when it decays (its certainties then
    /// depend on when it was visited) or its cells can reach more than
    /// [`MAX_STATES`] values.
    pub fn from_grid(grid: &Grid) -> Option<Self> {
        if !grid.visits_commute() {
            return None;
        }
        let mut states = States {
            lambda: grid.learning_rate(),
            theta: [0.0; MAX_STATES],
            fixed: [0; MAX_STATES],
            gain: [0.0; MAX_STATES],
            next: [0; MAX_STATES],
            count: 0,
        };
        let mut ids: HashMap<u64, u8> = HashMap::new();
        let mut chain = Vec::new();
        let mut cell = Vec::with_capacity(grid.geometry().len());
        // Neighbours mostly share a value (a polygon's): the last one
        // found is tried before the table.
        let mut last: Option<(u64, u8)> = None;
        for &t in grid.values().iter() {
            if let Some((_, s)) = last.filter(|l| l.0 == t.to_bits()) {
                cell.push(s);
                continue;
            }
            if let Some(&s) = ids.get(&t.to_bits()) {
                last = Some((t.to_bits(), s));
                cell.push(s);
                continue;
            }
            // A new chain: t, L(t), ... until a value already known (the
            // chain's own fixed point included).
            chain.clear();
            let mut x = t;
            while !ids.contains_key(&x.to_bits()) {
                let s = states.count;
                if s == MAX_STATES {
                    return None;
                }
                ids.insert(x.to_bits(), s as u8);
                states.theta[s] = x;
                states.fixed[s] = to_fixed(1.0 - x);
                states.gain[s] = grid.gain_at(x);
                chain.push(s as u8);
                states.count += 1;
                x = grid.learned(x);
            }
            let end = ids[&x.to_bits()];
            for w in chain.windows(2) {
                states.next[w[0] as usize] = w[1];
            }
            states.next[*chain.last().expect("a new value") as usize] = end;
            last = Some((t.to_bits(), chain[0]));
            cell.push(chain[0]);
        }
        Some(Self {
            geometry: grid.geometry().clone(),
            states: Arc::new(states),
            cell,
        })
    }

    /// The states its cells can be in (at most [`MAX_STATES`]).
    pub fn state_count(&self) -> usize {
        self.states.count
    }

    #[inline]
    fn after(&self, mut s: u8, visits: usize) -> u8 {
        for _ in 0..visits {
            s = self.states.next[s as usize];
        }
        s
    }
}

/// The sum of the fixed-point values of `cells`' states, four at a time
/// (integers: the order of the additions changes nothing).
#[inline]
fn row_sum(fixed: &[i64; MAX_STATES], cells: &[u8]) -> i64 {
    let mut acc = [0i64; 4];
    let mut quads = cells.chunks_exact(4);
    for q in &mut quads {
        for (a, &c) in acc.iter_mut().zip(q) {
            *a += fixed[c as usize];
        }
    }
    let rest: i64 = quads.remainder().iter().map(|&c| fixed[c as usize]).sum();
    acc.iter().sum::<i64>() + rest
}

impl SearchMap for StateGrid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        self.states.theta[self.cell[cell] as usize]
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        self.states.gain[self.cell[cell] as usize]
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        let cols = self.geometry.cols;
        let fixed = &self.states.fixed;
        let mut s = 0;
        let mut at = region.row0 * cols;
        for &(a, b) in &region.cols {
            s += row_sum(fixed, &self.cell[at + a as usize..at + b as usize]);
            at += cols;
        }
        s
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        // As the Grid computes it: lambda times the uncertainty sum.
        self.states.lambda * self.uncertainty_sum(region)
    }

    fn certainties(&self, start: usize, out: &mut [f64]) {
        let (theta, n) = (&self.states.theta, out.len());
        for (o, &s) in out.iter_mut().zip(&self.cell[start..start + n]) {
            *o = theta[s as usize];
        }
    }

    fn uncertainty_total(&self) -> f64 {
        // The same additions in the same order as over `values()`.
        let theta = &self.states.theta;
        self.cell.iter().map(|&s| 1.0 - theta[s as usize]).sum()
    }

    fn values(&self) -> std::borrow::Cow<'_, [f64]> {
        let theta = &self.states.theta;
        self.cell
            .iter()
            .map(|&s| theta[s as usize])
            .collect::<Vec<f64>>()
            .into()
    }
}

impl LearningMap for StateGrid {
    /// Held as states where they fit; built only through
    /// [`StateGrid::from_grid`] otherwise, so this panics when they do not
    /// (`AnyMap` builds a [`Grid`] from a prior).
    fn from_prior(geometry: GridGeometry, theta0: Vec<f64>, o: &MapOptions) -> Self {
        Self::from_grid(&Grid::from_prior(geometry, theta0, o))
            .expect("a prior whose certainties fit in MAX_STATES states")
    }

    #[inline]
    fn visit(&mut self, cell: usize) {
        let s = &mut self.cell[cell];
        *s = self.states.next[*s as usize];
    }

    #[inline]
    fn visit_span(&mut self, row: usize, a: u32, b: u32) {
        let base = row * self.geometry.cols;
        let next = &self.states.next;
        for s in &mut self.cell[base + a as usize..base + b as usize] {
            *s = next[*s as usize];
        }
    }

    fn prefetch(&self, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) {
        let w = self.geometry.cols;
        let (rows, cols) = (
            rows.start..rows.end.min(self.geometry.rows),
            cols.start..cols.end.min(w),
        );
        if cols.is_empty() {
            return;
        }
        for r in rows {
            crate::prefetch::prefetch(&self.cell[r * w + cols.start..r * w + cols.end]);
        }
    }

    fn certainties_after(
        &self,
        cells: &[[u32; 2]],
        visits: Option<BoxCounts<'_>>,
        out: &mut [f32],
    ) {
        let (cols, theta) = (self.geometry.cols, &self.states.theta);
        for (o, &[r, c]) in out.iter_mut().zip(cells) {
            *o = if r == u32::MAX {
                0.0
            } else {
                let s = self.cell[r as usize * cols + c as usize];
                let k = visits.map_or(0, |v| v.at(r, c));
                theta[self.after(s, k) as usize] as f32
            };
        }
    }

    /// Nothing: a state grid is made only of a map that does not decay.
    fn decay(&mut self) {}

    fn visits_commute(&self) -> bool {
        true
    }

    #[inline]
    fn certainty_after(&self, cell: usize, visits: usize) -> f64 {
        self.states.theta[self.after(self.cell[cell], visits) as usize]
    }

    #[inline]
    fn certainty_after_next(&self, _cell: usize, certainty: f64, _visits: usize) -> f64 {
        // The update the states were built with.
        (1.0 - self.states.lambda) * certainty + self.states.lambda
    }

    #[inline]
    fn gain_after(&self, cell: usize, visits: usize) -> f64 {
        self.states.gain[self.after(self.cell[cell], visits) as usize]
    }

    fn gain_from_uncertainty(&self, uncertainty: f64) -> Option<f64> {
        Some(self.states.lambda * uncertainty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vec2;
    use crate::rng::Stream;
    use crate::search::sensor::{sweep_spans, triangle_spans};

    fn grid(lambda: f64, decay: f64) -> Grid {
        // Three prior values, as the polygons of a scenario give, and one
        // that lies on the chain of another (0.5 = L(0) for lambda 0.5).
        let g = GridGeometry::new(40.0, 30.0, 1.0);
        let theta = (0..g.len())
            .map(|c| [0.0, 0.5, 1.0, 0.3][(c / 7 + c / 40) % 4])
            .collect();
        Grid::new(g, theta, lambda, decay)
    }

    #[test]
    fn a_state_grid_holds_the_bits_of_the_grid_after_any_visits() {
        for lambda in [0.5, 0.37, 0.9] {
            let mut dense = grid(lambda, 0.0).with_prefix();
            let mut states = StateGrid::from_grid(&dense).expect("few states");
            assert!(states.state_count() <= MAX_STATES);
            let g = dense.geometry().clone();
            let mut rng = Stream::derive(3, "states", 0);
            let mut region = Spans::default();
            for step in 0..300 {
                let p = Vec2::new(rng.range(0.0, 40.0), rng.range(0.0, 30.0));
                let q = p + Vec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
                sweep_spans(&g, p, q, 6.0, &mut region);
                for (r, a, b) in region.iter() {
                    if step % 2 == 0 {
                        dense.visit_span(r, a, b);
                        states.visit_span(r, a, b);
                    } else {
                        for c in a..b {
                            dense.visit(r * g.cols + c as usize);
                            states.visit(r * g.cols + c as usize);
                        }
                    }
                }
                dense.refresh();
                triangle_spans(&g, p, rng.range(-4.0, 4.0), 15.0, 0.5, &mut region);
                assert_eq!(
                    states.uncertainty_fixed(&region),
                    dense.uncertainty_fixed(&region)
                );
                assert_eq!(
                    states.gain_sum(&region).to_bits(),
                    dense.gain_sum(&region).to_bits()
                );
            }
            for c in 0..g.len() {
                assert_eq!(states.certainty(c).to_bits(), dense.certainty(c).to_bits());
                assert_eq!(
                    states.visit_gain(c).to_bits(),
                    dense.visit_gain(c).to_bits()
                );
                for k in [0, 1, 2, 7, 80] {
                    let want = dense.certainty_after(c, k);
                    assert_eq!(states.certainty_after(c, k).to_bits(), want.to_bits());
                    assert_eq!(
                        states.gain_after(c, k).to_bits(),
                        dense.gain_after(c, k).to_bits()
                    );
                    assert_eq!(
                        states.certainty_after_next(c, want, k).to_bits(),
                        dense.certainty_after_next(c, want, k).to_bits()
                    );
                }
            }
            assert_eq!(states.values(), dense.values());
        }
    }

    #[test]
    fn maps_that_decay_or_need_too_many_states_stay_grids() {
        assert!(StateGrid::from_grid(&grid(0.5, 0.01)).is_none());
        // A slow learning rate takes thousands of visits to its fixed point.
        assert!(StateGrid::from_grid(&grid(0.01, 0.0)).is_none());
        // lambda = 0.5 from 0: 1 - 2^-k for k = 0 to 53, then 1 (L(1 -
        // 2^-53) rounds to it), whose successor is itself.
        let g = GridGeometry::new(4.0, 3.0, 1.0);
        let zeros = Grid::new(g.clone(), vec![0.0; g.len()], 0.5, 0.0);
        let s = StateGrid::from_grid(&zeros).expect("few states");
        assert_eq!(s.state_count(), 55);
        assert_eq!(s.certainty_after(0, 54), 1.0);
        assert_eq!(s.certainty_after(0, 53), 1.0 - 2f64.powi(-53));
        // The other priors' chains add their own states, 0.5 and 1 none.
        let s = StateGrid::from_grid(&grid(0.5, 0.0)).expect("few states");
        assert!(
            (56..=MAX_STATES).contains(&s.state_count()),
            "{}",
            s.state_count()
        );
    }
}
