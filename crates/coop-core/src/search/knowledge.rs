//! What each vehicle knows of the search map.
//!
//! With a fixed learning rate and no decay a cell's certainty depends only
//! on how many visits have been applied to it, not on their order: the
//! update is the same function each time. So when every message reaches
//! every vehicle at the same step (no loss, no range limit, no delay
//! jitter), vehicle i's map is exactly the *shared* map of every delivered
//! visit with i's own not-yet-delivered visits applied on top, and the
//! team needs one map plus a few pending cells per vehicle instead of one
//! map per vehicle (memory O(cells + N · pending), not O(N · cells)), and a
//! broadcast is applied once, not once per receiver. The values are
//! bit-for-bit those of per-vehicle maps (tests/knowledge.rs), and so are
//! the planner's region sums: they are exact fixed-point integers
//! ([`crate::map::FIXED_BITS`]), the shared map's prefix sums less the
//! vehicle's pending visits inside the region.
//!
//! Any other channel, or a decaying map, keeps one dense map per vehicle.

use std::collections::VecDeque;

use crate::map::{to_fixed, Grid, GridGeometry, SearchMap, Spans};

/// A vehicle's own knowledge.
#[derive(Clone, Debug)]
pub enum OwnMap {
    /// A dense map of everything the vehicle knows.
    Dense(Grid),
    /// The vehicle's visits not yet delivered to the others.
    Pending(Pending),
}

/// One vehicle's visits not yet delivered to the others: the footprint of
/// each step (its row spans), oldest first. A footprint is usually a few
/// dozen cells and a vehicle holds at most a few messages' worth, so this
/// is small; a message delivers the oldest footprints it covers at once.
#[derive(Clone, Debug, Default)]
pub struct Pending {
    steps: VecDeque<Spans>,
    /// Footprints in each message sent but not yet delivered, oldest first.
    sent: VecDeque<usize>,
    /// Footprints sensed since the last message.
    unsent: usize,
    spare: Vec<Spans>,
    /// The box around every pending footprint: rows, then columns.
    rows: (usize, usize),
    cols: (u32, u32),
}

impl Pending {
    /// Records one step's sensed footprint.
    pub fn sense(&mut self, footprint: &Spans) {
        if footprint.is_empty() {
            return;
        }
        let mut s = self.spare.pop().unwrap_or_default();
        s.clone_from(footprint);
        self.steps.push_back(s);
        self.unsent += 1;
        if self.steps.len() == 1 {
            self.update_box();
        } else {
            self.rows = (
                self.rows.0.min(footprint.rows().start),
                self.rows.1.max(footprint.rows().end),
            );
            self.cols = (
                self.cols.0.min(footprint.col_lo),
                self.cols.1.max(footprint.col_hi),
            );
        }
    }

    /// Recomputes the box around the pending footprints.
    fn update_box(&mut self) {
        self.rows = (usize::MAX, 0);
        self.cols = (u32::MAX, 0);
        for s in &self.steps {
            self.rows = (
                self.rows.0.min(s.rows().start),
                self.rows.1.max(s.rows().end),
            );
            self.cols = (self.cols.0.min(s.col_lo), self.cols.1.max(s.col_hi));
        }
    }

    /// Whether `region`'s box meets the box of the pending footprints.
    #[inline]
    fn box_meets(&self, region: &Spans) -> bool {
        let r = region.rows();
        r.start < self.rows.1
            && self.rows.0 < r.end
            && region.col_lo < self.cols.1
            && self.cols.0 < region.col_hi
    }

    /// Closes the footprints since the last message into one message.
    pub fn send(&mut self) {
        self.sent.push_back(self.unsent);
        self.unsent = 0;
    }

    /// Applies the oldest sent message's visits to the shared `base`.
    pub fn deliver_oldest(&mut self, base: &mut Grid) {
        let k = self.sent.pop_front().expect("a message was sent");
        for _ in 0..k {
            let s = self.steps.pop_front().expect("its footprints are pending");
            for (r, a, b) in s.iter() {
                base.visit_span(r, a, b);
            }
            self.spare.push(s);
        }
        self.update_box();
    }

    /// Pending visits of the cell at (`row`, `col`).
    pub fn count(&self, row: usize, col: u32) -> usize {
        self.steps.iter().filter(|s| s.contains(row, col)).count()
    }

    /// Pending visits in all.
    pub fn visits(&self) -> usize {
        self.steps.iter().map(Spans::cell_count).sum()
    }

    /// How much less uncertainty `region` holds on the vehicle's map than
    /// on `base` (fixed point): for each pending visit inside the region,
    /// the fall in its cell's uncertainty, the visits of a cell taken in
    /// the order they were sensed. Only footprints whose box meets the
    /// region are looked at, and within them only the rows in common.
    pub fn correction(&self, base: &Grid, region: &Spans) -> i64 {
        if !self.box_meets(region) {
            return 0;
        }
        let cols = base.geometry().cols;
        let mut corr = 0;
        for (j, step) in self.steps.iter().enumerate() {
            if !step.boxes_meet(region) {
                continue;
            }
            let (r0, r1) = (
                step.rows().start.max(region.rows().start),
                step.rows().end.min(region.rows().end),
            );
            for r in r0..r1 {
                let (a, b) = region.span(r);
                let (c, d) = step.span(r);
                for col in a.max(c)..b.min(d) {
                    let earlier = self
                        .steps
                        .iter()
                        .take(j)
                        .filter(|s| s.contains(r, col))
                        .count();
                    let t = base.learned_times(base.certainty(r * cols + col as usize), earlier);
                    corr += to_fixed(1.0 - t) - to_fixed(1.0 - base.learned(t));
                }
            }
        }
        corr
    }
}

/// A vehicle's map as the planner reads it.
#[derive(Clone, Copy)]
pub enum KnownMap<'a> {
    /// Its own dense map.
    Dense(&'a Grid),
    /// The shared map with its pending visits on top.
    Shared {
        /// Every delivered visit applied.
        base: &'a Grid,
        /// The vehicle's pending visits.
        pending: &'a Pending,
    },
}

impl<'a> KnownMap<'a> {
    /// The view of `own` (with the shared map `base` in shared mode).
    pub fn of(own: &'a OwnMap, base: Option<&'a Grid>) -> Self {
        match (own, base) {
            (OwnMap::Dense(g), _) => KnownMap::Dense(g),
            (OwnMap::Pending(p), Some(base)) => KnownMap::Shared { base, pending: p },
            (OwnMap::Pending(_), None) => unreachable!("pending visits need the shared map"),
        }
    }

    /// The whole map, row-major.
    pub fn to_vec(&self) -> Vec<f64> {
        (0..self.geometry().len())
            .map(|c| self.certainty(c))
            .collect()
    }
}

impl SearchMap for KnownMap<'_> {
    fn geometry(&self) -> &GridGeometry {
        match self {
            KnownMap::Dense(g) => g.geometry(),
            KnownMap::Shared { base, .. } => base.geometry(),
        }
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.certainty(cell),
            KnownMap::Shared { base, pending } => {
                let cols = base.geometry().cols;
                let k = pending.count(cell / cols, (cell % cols) as u32);
                base.learned_times(base.certainty(cell), k)
            }
        }
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.visit_gain(cell),
            KnownMap::Shared { base, .. } => base.gain_at(self.certainty(cell)),
        }
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        match self {
            KnownMap::Dense(g) => g.uncertainty_fixed(region),
            KnownMap::Shared { base, pending } => {
                base.uncertainty_fixed(region) - pending.correction(base, region)
            }
        }
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        let lambda = match self {
            KnownMap::Dense(g) => g.learning_rate(),
            KnownMap::Shared { base, .. } => base.learning_rate(),
        };
        lambda * self.uncertainty_sum(region)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{unit, Vec2};
    use crate::rng::Stream;
    use crate::search::sensor::{sweep_spans, triangle_spans};

    #[test]
    fn region_sums_of_the_shared_view_equal_those_of_a_dense_map() {
        let g = GridGeometry::new(60.0, 50.0, 1.0);
        let mut rng = Stream::derive(5, "pending", 0);
        for lambda in [0.5, 0.37, 1.0] {
            let theta: Vec<f64> = (0..g.len()).map(|_| rng.range(0.0, 1.0)).collect();
            let mut base = Grid::new(g.clone(), theta.clone(), lambda, 0.0).with_prefix();
            let mut dense = Grid::new(g.clone(), theta, lambda, 0.0).with_prefix();
            let mut pending = Pending::default();
            // A vehicle turning in a tight circle revisits its own cells.
            let mut p = Vec2::new(30.0, 25.0);
            let mut h = 0.3f64;
            let mut foot = Spans::default();
            for step in 0..40 {
                h += 0.9;
                let q = p + unit(h) * 2.0;
                sweep_spans(&g, p, q, 8.0, &mut foot);
                pending.sense(&foot);
                for (r, a, b) in foot.iter() {
                    dense.visit_span(r, a, b);
                }
                p = q;
                if step % 6 == 5 {
                    pending.send();
                }
                if step % 12 == 11 {
                    pending.deliver_oldest(&mut base);
                }
                base.refresh();
                dense.refresh();
                let view = KnownMap::Shared {
                    base: &base,
                    pending: &pending,
                };
                let mut region = Spans::default();
                for _ in 0..8 {
                    let apex = Vec2::new(rng.range(10.0, 50.0), rng.range(10.0, 40.0));
                    triangle_spans(&g, apex, rng.range(-4.0, 4.0), 20.0, 0.5, &mut region);
                    let want = KnownMap::Dense(&dense).uncertainty_fixed(&region);
                    assert_eq!(view.uncertainty_fixed(&region), want, "lambda {lambda}");
                    let mut by_cell = 0;
                    region.for_each_cell(g.cols, |c| by_cell += to_fixed(1.0 - view.certainty(c)));
                    assert_eq!(by_cell, want);
                }
            }
            assert!(pending.visits() > 0, "some visits still pending");
            for c in 0..g.len() {
                let view = KnownMap::Shared {
                    base: &base,
                    pending: &pending,
                };
                assert_eq!(view.certainty(c), dense.certainty(c));
            }
            // Delivering the rest leaves nothing pending and the same map.
            pending.send();
            while !pending.sent.is_empty() {
                pending.deliver_oldest(&mut base);
            }
            assert_eq!(pending.visits(), 0);
            assert_eq!(base.values(), dense.values());
        }
    }
}
