//! The shared representation: one map of every delivered visit, plus each
//! vehicle's visits not yet delivered ([`Pending`]), over an ideal channel
//! (see the module above for why that is exact).

use std::collections::VecDeque;
use std::ops::Range;

use crate::geom::Vec2;
use crate::map::{to_fixed, BoxCounts, GridGeometry, LearningMap, SearchMap, Spans};
use crate::search::comms::IdealChannel;
use crate::search::gossip::message_bytes;
use crate::search::path_index::PathIndex;
use crate::search::rivaling::KnownPath;

use super::{gain_sum_on, CellScratch, KnownMap, Slot};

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
    pub fn deliver_oldest<M: LearningMap>(&mut self, base: &mut M) {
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
        // Outside the box of every pending footprint: none (and no look
        // at each footprint).
        if row < self.rows.0 || row >= self.rows.1 || col < self.cols.0 || col >= self.cols.1 {
            return 0;
        }
        self.steps.iter().filter(|s| s.contains(row, col)).count()
    }

    /// Whether any visit is pending.
    pub fn any(&self) -> bool {
        !self.steps.is_empty()
    }

    /// Adds the pending visits of each cell of the box `rows` x `cols` to
    /// `counts` (row-major over the box, `cols.len()` wide).
    pub fn add_counts(&self, rows: Range<usize>, cols: Range<u32>, counts: &mut [u16]) {
        if rows.start >= self.rows.1
            || self.rows.0 >= rows.end
            || cols.start >= self.cols.1
            || self.cols.0 >= cols.end
        {
            return;
        }
        let width = (cols.end - cols.start) as usize;
        for step in &self.steps {
            let (r0, r1) = (
                step.rows().start.max(rows.start),
                step.rows().end.min(rows.end),
            );
            for r in r0..r1 {
                let (a, b) = step.span(r);
                let (a, b) = (a.max(cols.start), b.min(cols.end));
                if a < b {
                    let at = (r - rows.start) * width;
                    let row =
                        &mut counts[at + (a - cols.start) as usize..at + (b - cols.start) as usize];
                    row.iter_mut().for_each(|k| *k += 1);
                }
            }
        }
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
    pub fn correction<M: LearningMap>(&self, base: &M, region: &Spans) -> i64 {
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
                    let cell = r * cols + col as usize;
                    corr += to_fixed(1.0 - base.certainty_after(cell, earlier))
                        - to_fixed(1.0 - base.certainty_after(cell, earlier + 1));
                }
            }
        }
        corr
    }
}

/// The shared representation.
#[derive(Clone, Debug)]
pub struct Shared<M> {
    /// Every delivered visit applied.
    base: M,
    /// Each vehicle's visits not yet delivered.
    pending: Vec<Pending>,
    /// The last plan point everyone has received from each vehicle.
    known: Vec<Option<KnownPath>>,
    /// The index of `known`, so a vehicle looks only at near ones.
    index: PathIndex,
    channel: IdealChannel,
    /// Bytes transmitted so far.
    bytes: u64,
}

impl<M: LearningMap> Shared<M> {
    /// `n` vehicles, every one starting from `prior`.
    pub fn new(n: usize, prior: M, index: PathIndex, delay: u64) -> Self {
        Shared {
            base: prior,
            pending: vec![Pending::default(); n],
            known: vec![None; n],
            index,
            channel: IdealChannel::new(delay),
            bytes: 0,
        }
    }

    /// As [`super::TeamKnowledge::deliver`].
    pub fn deliver(&mut self, now: u64) {
        while let Some((sender, path)) = self.channel.next_due(now) {
            self.pending[sender].deliver_oldest(&mut self.base);
            self.known[sender] = Some(path);
        }
        self.base.refresh();
        self.index.rebuild(&self.known);
    }

    /// As [`super::TeamKnowledge::for_each_slot`].
    pub fn for_each_slot<V, F>(&mut self, items: &mut [V], parallel: bool, f: F)
    where
        V: Send,
        F: Fn(&mut V, Slot<'_, M>) + Sync + Send,
    {
        use rayon::prelude::*;
        let (base, known, index) = (&self.base, &self.known[..], &self.index);
        let slot = |pending| {
            Slot::Shared(SharedSlot {
                base,
                pending,
                known,
                index,
            })
        };
        if parallel {
            items
                .par_iter_mut()
                .zip(self.pending.par_iter_mut())
                .for_each(|(v, p)| f(v, slot(p)));
        } else {
            items
                .iter_mut()
                .zip(self.pending.iter_mut())
                .for_each(|(v, p)| f(v, slot(p)));
        }
    }

    /// As [`super::TeamKnowledge::broadcast`].
    pub fn broadcast(&mut self, now: u64, senders: &[(Vec2, KnownPath)], flying: &[bool]) {
        let n = senders.len();
        for (i, &(_, path)) in senders.iter().enumerate() {
            if !flying[i] {
                continue;
            }
            let pending = &mut self.pending[i];
            let visits: usize = pending
                .steps
                .iter()
                .rev()
                .take(pending.unsent)
                .map(Spans::cell_count)
                .sum();
            self.bytes += message_bytes(1, visits);
            pending.send();
            if !self.channel.broadcast(now, i, n, path) {
                // Nobody to tell: the lone vehicle's view is the same
                // with its visits moved into the base map.
                pending.deliver_oldest(&mut self.base);
            }
        }
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn map(&self, i: usize) -> KnownMap<'_, M> {
        KnownMap::Shared(SharedView {
            base: &self.base,
            pending: &self.pending[i],
        })
    }

    /// The shared map (every vehicle's knowledge is held on it).
    pub fn map_of(&self, _i: usize) -> Option<&M> {
        Some(&self.base)
    }

    /// The last plan point everyone knows of each vehicle, by id.
    pub fn known_slice(&self, _i: usize) -> &[Option<KnownPath>] {
        &self.known
    }

    /// As [`super::TeamKnowledge::others`].
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        near_known(&self.known, &self.index, id, at, near, out);
    }

    /// Messages sent and dropped so far (an ideal channel drops none).
    pub fn message_counts(&self) -> (u64, u64) {
        (self.channel.sent, 0)
    }

    /// Bytes the vehicles have transmitted so far.
    pub fn bytes_sent(&self) -> u64 {
        self.bytes
    }
}

/// The known plan points near `at` (all of them for a small team), in
/// the index's order, into `out`.
fn near_known(
    known: &[Option<KnownPath>],
    index: &PathIndex,
    id: usize,
    at: Vec2,
    near: &mut Vec<u32>,
    out: &mut Vec<KnownPath>,
) {
    index.near(at, id, near);
    out.extend(near.iter().filter_map(|&j| known[j as usize]));
}

/// One vehicle's part of the shared representation during a decision.
pub struct SharedSlot<'a, M> {
    /// The shared map.
    base: &'a M,
    /// The vehicle's pending visits.
    pending: &'a mut Pending,
    /// The plan points everyone knows.
    known: &'a [Option<KnownPath>],
    /// Their index.
    index: &'a PathIndex,
}

impl<M: LearningMap> SharedSlot<'_, M> {
    /// Nothing to bring up to date: the shared map's sums are refreshed
    /// on delivery.
    pub fn refresh(&mut self, _at: Vec2, _heading: f64) {}

    /// The vehicle's map.
    pub fn map(&self) -> KnownMap<'_, M> {
        KnownMap::Shared(SharedView {
            base: self.base,
            pending: self.pending,
        })
    }

    /// As [`Slot::others`].
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        near_known(self.known, self.index, id, at, near, out);
    }

    /// As [`Slot::sense`].
    pub fn sense(&mut self, footprint: &Spans, _sensed: &[u32]) {
        self.pending.sense(footprint);
    }
}

/// A vehicle's map in the shared representation: the shared map with its
/// pending visits on top.
#[derive(Debug)]
pub struct SharedView<'a, M> {
    /// Every delivered visit applied.
    pub base: &'a M,
    /// The vehicle's pending visits.
    pub pending: &'a Pending,
}

impl<M> Clone for SharedView<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for SharedView<'_, M> {}

impl<M: LearningMap> SharedView<'_, M> {
    /// As [`KnownMap::certainties_into`], with the pending visits counted
    /// once over the cells' box rather than cell by cell.
    pub fn certainties_into(&self, cells: &[[u32; 2]], scratch: &mut CellScratch, out: &mut [f32]) {
        let (base, pending) = (self.base, self.pending);
        let mut visits = None;
        if pending.any() {
            let (mut r0, mut r1, mut c0, mut c1) = (u32::MAX, 0, u32::MAX, 0);
            for &[r, c] in cells {
                let inside = r != u32::MAX;
                r0 = if inside { r0.min(r) } else { r0 };
                r1 = if inside { r1.max(r + 1) } else { r1 };
                c0 = if inside { c0.min(c) } else { c0 };
                c1 = if inside { c1.max(c + 1) } else { c1 };
            }
            if r0 < r1 {
                let counts = &mut scratch.counts;
                counts.clear();
                counts.resize(((r1 - r0) * (c1 - c0)) as usize, 0);
                pending.add_counts(r0 as usize..r1 as usize, c0..c1, counts);
                visits = Some(BoxCounts {
                    counts,
                    row0: r0,
                    col0: c0,
                    width: c1 - c0,
                });
            }
        }
        base.certainties_after(cells, visits, out);
    }
}

impl<M: LearningMap> SearchMap for SharedView<'_, M> {
    fn geometry(&self) -> &GridGeometry {
        self.base.geometry()
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        let cols = self.base.geometry().cols;
        let k = self.pending.count(cell / cols, (cell % cols) as u32);
        self.base.certainty_after(cell, k)
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        let cols = self.base.geometry().cols;
        let k = self.pending.count(cell / cols, (cell % cols) as u32);
        self.base.gain_after(cell, k)
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        self.base.uncertainty_fixed(region) - self.pending.correction(self.base, region)
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        gain_sum_on(self, self.base, region)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{unit, Vec2};
    use crate::map::Grid;
    use crate::map::{to_fixed, GridGeometry, SearchMap};
    use crate::rng::Stream;
    use crate::search::knowledge::{CellScratch, KnownMap};
    use crate::search::sensor::{sweep_spans, triangle_spans};

    #[test]
    fn region_sums_of_the_shared_view_equal_those_of_a_dense_map() {
        let g = GridGeometry::new(60.0, 50.0, 1.0);
        let mut rng = Stream::derive(5, "pending", 0);
        // The last prior takes three values, as polygons give: it can be
        // held as states.
        for (lambda, few) in [(0.5, false), (0.37, false), (1.0, false), (0.5, true)] {
            let theta: Vec<f64> = (0..g.len())
                .map(|_| match few {
                    true => [0.0, 0.5, 1.0][rng.below(3) as usize],
                    false => rng.range(0.0, 1.0),
                })
                .collect();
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
                let view = KnownMap::Shared(SharedView {
                    base: &base,
                    pending: &pending,
                });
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
                let view = KnownMap::Shared(SharedView {
                    base: &base,
                    pending: &pending,
                });
                assert_eq!(view.certainty(c), dense.certainty(c));
            }
            // Many cells at once (some outside: 0), on the grid and on the
            // same map held as states.
            let cells: Vec<[u32; 2]> = (0..400)
                .map(|i| match i % 37 {
                    0 => [u32::MAX, 0],
                    _ => [
                        rng.below(g.rows as u64) as u32,
                        rng.below(g.cols as u64) as u32,
                    ],
                })
                .collect();
            let want: Vec<f32> = cells
                .iter()
                .map(|&[r, c]| match r {
                    u32::MAX => 0.0,
                    _ => dense.certainty(r as usize * g.cols + c as usize) as f32,
                })
                .collect();
            let states = crate::map::StateGrid::from_grid(&base);
            assert_eq!(states.is_some(), few);
            let mut scratch = CellScratch::default();
            let mut got = vec![f32::NAN; cells.len()];
            let view = KnownMap::Shared(SharedView {
                base: &base,
                pending: &pending,
            });
            view.certainties_into(&cells, &mut scratch, &mut got);
            assert_eq!(got, want, "lambda {lambda}");
            if let Some(states) = &states {
                got.fill(f32::NAN);
                let view = KnownMap::Shared(SharedView {
                    base: states,
                    pending: &pending,
                });
                view.certainties_into(&cells, &mut scratch, &mut got);
                assert_eq!(got, want, "lambda {lambda}, states");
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
