//! The ledger representation (`crate::search::window`): every sensed batch
//! once and who heard it, and each vehicle's map materialised only around
//! it, for maps whose visits commute, over any channel.

use crate::geom::Vec2;
use crate::map::{to_fixed, GridGeometry, LearningMap, SearchMap, Spans};
use crate::search::gossip::{Gossip, Heard};
use crate::search::rivaling::KnownPath;
use crate::search::window::{TileIndex, Window, TILE};

use super::{gain_sum_on, KnownMap, Slot};

/// The ledger representation: the batches and who heard them, and each
/// vehicle's map materialised around it.
#[derive(Clone, Debug)]
pub struct Ledger<M> {
    /// The a priori map every vehicle starts from.
    prior: M,
    index: TileIndex,
    gossip: Gossip,
    own: Vec<LedgerOwn>,
    /// The rivaling force's reach (mu_bar): the known plan points a vehicle
    /// looks at.
    radius: f64,
}

/// One vehicle's part of the ledger.
#[derive(Clone, Debug)]
pub struct LedgerOwn {
    window: Window,
    /// The last plan point received from each other vehicle.
    known: Vec<Option<KnownPath>>,
    /// The vehicles `known` holds a point of, in id order.
    heard_from: Vec<u32>,
    /// Cells sensed since the last message, one entry per visit.
    unsent: Vec<u32>,
}

impl<M: LearningMap> Ledger<M> {
    /// `n` vehicles starting from `prior` (whose visits must commute), each
    /// materialising its map `reach` cells around it (`reach`: how far, and
    /// how far behind its heading), looking at known plan points within
    /// `radius`. With `reach` `None` (a strategy that does not read the
    /// map) nothing is materialised.
    pub fn new(n: usize, prior: M, gossip: Gossip, reach: Option<(f64, f64)>, radius: f64) -> Self {
        debug_assert!(prior.visits_commute());
        let index = TileIndex::new(prior.geometry());
        Ledger {
            prior,
            index,
            gossip,
            own: (0..n)
                .map(|_| LedgerOwn {
                    window: reach.map_or_else(Window::none, |(r, b)| Window::new(r, b)),
                    known: vec![None; n],
                    heard_from: Vec::new(),
                    unsent: Vec::new(),
                })
                .collect(),
            radius,
        }
    }

    /// As [`super::TeamKnowledge::deliver`]: a heard batch is applied to
    /// the receiver's window where it meets it.
    pub fn deliver(&mut self, now: u64) {
        let (own, index, prior) = (&mut self.own, &self.index, &self.prior);
        self.gossip.deliver(now, |h| match h {
            Heard::Batch { receiver, id, .. } => {
                let w = &mut own[receiver].window;
                if w.meets(index.box_of(id)) {
                    w.visit_batch(prior, index, id);
                }
            }
            Heard::Path {
                receiver,
                sender,
                path,
            } => {
                let o = &mut own[receiver];
                if o.known[sender].replace(path).is_none() {
                    let at = o.heard_from.partition_point(|&j| (j as usize) < sender);
                    o.heard_from.insert(at, sender as u32);
                }
            }
        });
    }

    /// As [`super::TeamKnowledge::prepare`]: each window brought to the
    /// tiles around its vehicle's pose.
    pub fn prepare(&mut self, poses: &[(Vec2, f64)], parallel: bool) {
        use rayon::prelude::*;
        let (prior, index, gossip) = (&self.prior, &self.index, &self.gossip);
        let cell = prior.geometry().cell;
        let f = |(i, o): (usize, &mut LedgerOwn)| {
            let (p, heading) = poses[i];
            o.window.ensure(
                p.y / cell,
                p.x / cell,
                heading,
                prior,
                index,
                |b| gossip.has_heard(i, b),
                &o.unsent,
            );
        };
        if parallel {
            self.own.par_iter_mut().enumerate().for_each(f);
        } else {
            self.own.iter_mut().enumerate().for_each(f);
        }
    }

    /// As [`super::TeamKnowledge::for_each_slot`].
    pub fn for_each_slot<V, F>(&mut self, items: &mut [V], parallel: bool, f: F)
    where
        V: Send,
        F: Fn(&mut V, Slot<'_, M>) + Sync + Send,
    {
        use rayon::prelude::*;
        let (prior, index, gossip, radius) = (&self.prior, &self.index, &self.gossip, self.radius);
        let slot = |id, own| {
            Slot::Ledger(LedgerSlot {
                id,
                own,
                prior,
                index,
                gossip,
                radius,
            })
        };
        if parallel {
            items
                .par_iter_mut()
                .zip(self.own.par_iter_mut())
                .enumerate()
                .for_each(|(id, (v, o))| f(v, slot(id, o)));
        } else {
            items
                .iter_mut()
                .zip(self.own.iter_mut())
                .enumerate()
                .for_each(|(id, (v, o))| f(v, slot(id, o)));
        }
    }

    /// As [`super::TeamKnowledge::broadcast`]: each flying vehicle's unsent
    /// cells become one batch, indexed by tile.
    pub fn broadcast(&mut self, now: u64, senders: &[(Vec2, KnownPath)], flying: &[bool]) {
        let (own, index) = (&mut self.own, &mut self.index);
        self.gossip.broadcast_flying(
            now,
            senders,
            flying,
            |i| std::mem::take(&mut own[i].unsent),
            |id, cells| index.add(id, cells),
        );
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn map(&self, i: usize) -> KnownMap<'_, M> {
        KnownMap::Ledger(LedgerView {
            id: i,
            own: &self.own[i],
            prior: &self.prior,
            index: &self.index,
            gossip: &self.gossip,
        })
    }

    /// None: the ledger's windows are the vehicles' own and give no map
    /// to prefetch.
    pub fn map_of(&self, _i: usize) -> Option<&M> {
        None
    }

    /// The last plan point vehicle `i` knows of each vehicle, by id.
    pub fn known_slice(&self, i: usize) -> &[Option<KnownPath>] {
        &self.own[i].known
    }

    /// As [`super::TeamKnowledge::others`].
    pub fn others(&self, id: usize, at: Vec2, _near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        within(&self.own[id], at, self.radius, out);
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        self.gossip.message_counts()
    }

    /// Bytes the vehicles have transmitted so far.
    pub fn bytes_sent(&self) -> u64 {
        self.gossip.bytes
    }
}

/// What the ledger of `n` vehicles on `cells` cells holds after `steps`
/// steps (for the memory estimate): each vehicle's window of `reach` and
/// its known plan points (32 B each); every batch (12 B a visit, sensing
/// `visits` cells a vehicle-step) and one bit per batch per vehicle, a
/// batch each `period` steps, with its 40 B header; the tile index (8 B a
/// cell).
pub fn bytes(n: f64, cells: f64, reach: f64, visits: f64, period: f64, steps: f64) -> f64 {
    let per_step = n * visits * 12.0 + n * n / (8.0 * period) + 40.0 * n / period;
    Window::bytes(reach) * n + 32.0 * n * n + per_step * steps + 8.0 * cells
}

/// The plan points `own` knows within `radius` of `at` (condition 1's
/// test, so exactly those the rivaling force can count), in vehicle order.
fn within(own: &LedgerOwn, at: Vec2, radius: f64, out: &mut Vec<KnownPath>) {
    out.extend(
        own.heard_from
            .iter()
            .filter_map(|&j| own.known[j as usize])
            .filter(|k| {
                // Kept unless condition 1 rejects it for its distance.
                let d = (k.point - at).norm();
                d <= radius || d.is_nan()
            }),
    );
}

/// One vehicle's part of the ledger during a decision.
pub struct LedgerSlot<'a, M> {
    id: usize,
    own: &'a mut LedgerOwn,
    prior: &'a M,
    index: &'a TileIndex,
    gossip: &'a Gossip,
    radius: f64,
}

impl<M: LearningMap> LedgerSlot<'_, M> {
    /// Brings the vehicle's window to the tiles around `at` (heading
    /// `heading`).
    pub fn refresh(&mut self, at: Vec2, heading: f64) {
        let cell = self.prior.geometry().cell;
        let (id, gossip) = (self.id, self.gossip);
        self.own.window.ensure(
            at.y / cell,
            at.x / cell,
            heading,
            self.prior,
            self.index,
            |b| gossip.has_heard(id, b),
            &self.own.unsent,
        );
    }

    /// The vehicle's map.
    pub fn map(&self) -> KnownMap<'_, M> {
        KnownMap::Ledger(LedgerView {
            id: self.id,
            own: self.own,
            prior: self.prior,
            index: self.index,
            gossip: self.gossip,
        })
    }

    /// As [`Slot::others`].
    pub fn others(&self, _id: usize, at: Vec2, _near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        within(self.own, at, self.radius, out);
    }

    /// As [`Slot::sense`]: visited in the window, and kept to send.
    pub fn sense(&mut self, footprint: &Spans, sensed: &[u32]) {
        self.own
            .window
            .visit_spans(self.prior, self.index, footprint);
        self.own.unsent.extend_from_slice(sensed);
    }
}

/// A vehicle's map in the ledger representation.
#[derive(Debug)]
pub struct LedgerView<'a, M> {
    id: usize,
    own: &'a LedgerOwn,
    prior: &'a M,
    index: &'a TileIndex,
    gossip: &'a Gossip,
}

impl<M> Clone for LedgerView<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for LedgerView<'_, M> {}

impl<M: LearningMap> LedgerView<'_, M> {
    /// The visits the vehicle knows of at `cell`, and its certainty there.
    #[inline]
    fn known(&self, cell: usize) -> (usize, f64) {
        let cols = self.prior.geometry().cols;
        let (row, col) = (cell / cols, cell % cols);
        if let Some((theta, k)) = self.own.window.certainty(self.index, row, col) {
            return (k as usize, theta);
        }
        let (id, gossip) = (self.id, self.gossip);
        let k = self.index.count(cell as u32, |b| gossip.has_heard(id, b))
            + self
                .own
                .unsent
                .iter()
                .filter(|&&c| c as usize == cell)
                .count();
        (k, self.prior.certainty_after(cell, k))
    }

    /// The whole map, row-major, a tile at a time.
    pub fn whole(self) -> Vec<f64> {
        let g = self.prior.geometry();
        let mut out = vec![0.0; g.len()];
        let mut counts = Vec::new();
        let (id, gossip) = (self.id, self.gossip);
        for t in 0..self.index.nx * self.index.ny {
            let (r0, c0, rows, cols) = self.index.tile_rect(t);
            if self.own.window.tile_row(t, self.index.nx, 0).is_some() {
                for r in 0..rows {
                    let at = (r0 + r) * g.cols + c0;
                    if let Some(v) = self.own.window.tile_row(t, self.index.nx, r) {
                        out[at..at + cols].copy_from_slice(v);
                    }
                }
                continue;
            }
            counts.clear();
            counts.resize(TILE * TILE, 0u32);
            self.index
                .count_tile(t, |b| gossip.has_heard(id, b), &mut counts);
            for &c in &self.own.unsent {
                let (r, col) = (c as usize / g.cols, c as usize % g.cols);
                if (r0..r0 + rows).contains(&r) && (c0..c0 + cols).contains(&col) {
                    counts[(r - r0) * TILE + col - c0] += 1;
                }
            }
            for r in 0..rows {
                for c in 0..cols {
                    let cell = (r0 + r) * g.cols + c0 + c;
                    out[cell] = self
                        .prior
                        .certainty_after(cell, counts[r * TILE + c] as usize);
                }
            }
        }
        out
    }
}

impl<M: LearningMap> SearchMap for LedgerView<'_, M> {
    fn geometry(&self) -> &GridGeometry {
        self.prior.geometry()
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        self.known(cell).1
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        self.prior.gain_after(cell, self.known(cell).0)
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        let cols = self.prior.geometry().cols;
        let mut s = 0;
        for (r, a, b) in region.iter() {
            let (a, b) = (a as usize, b as usize);
            s += match self.own.window.row_sum(self.index, r, a, b) {
                Some(v) => v,
                None => (a..b)
                    .map(|c| to_fixed(1.0 - self.known(r * cols + c).1))
                    .sum(),
            };
        }
        s
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        gain_sum_on(self, self.prior, region)
    }
}
