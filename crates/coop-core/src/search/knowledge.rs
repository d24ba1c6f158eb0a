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
//! On any other channel (loss, range, jitter, blackouts, relaying,
//! resynchronisation) the same fact gives the *ledger* (`super::window`):
//! a vehicle's map is the prior after the visits of the batches it heard
//! plus its own unsent ones, so the team keeps every batch once, one bit
//! per batch per vehicle, and each vehicle's map materialised only over
//! the tiles its decisions read (memory O(cells + visits + N · window), not
//! O(N · cells)), bit for bit the same values and region sums again. Where
//! dense maps would be small they are kept instead, being faster there
//! (`super::sim::DENSE_UP_TO`).
//!
//! A map whose visits do not commute (a decaying one, an RBF network) or
//! vehicles with their own priors keep one dense map per vehicle on such
//! channels. [`TeamKnowledge`] owns the team's knowledge in one of the three
//! representations, with the channel that feeds it, so no other
//! combination can be built. It is generic over the map ([`LearningMap`]).

use std::collections::VecDeque;
use std::ops::Range;

use crate::geom::Vec2;
use crate::map::{to_fixed, BoxCounts, GridGeometry, LearningMap, SearchMap, Spans};

use super::comms::IdealChannel;
use super::gossip::{message_bytes, Gossip, Heard};
use super::path_index::PathIndex;
use super::rivaling::KnownPath;
use super::window::{TileIndex, Window, TILE};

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

/// The team's knowledge of the map and of each other's plans.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per variant: boxing would buy nothing
pub enum TeamKnowledge<M> {
    /// One shared map of delivered visits plus each vehicle's pending ones,
    /// over an ideal channel.
    Shared(Shared<M>),
    /// Every vehicle's map as the batches it heard, materialised only
    /// around it, over any channel, for maps whose visits commute.
    Ledger(Ledger<M>),
    /// A dense map per vehicle, over any channel.
    Dense(Dense<M>),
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

/// The ledger representation (`super::window`): the batches and who heard
/// them, and each vehicle's map materialised around it.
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

/// The dense representation.
#[derive(Clone, Debug)]
pub struct Dense<M> {
    own: Vec<Own<M>>,
    gossip: Gossip,
}

/// One vehicle's dense knowledge.
#[derive(Clone, Debug)]
pub struct Own<M> {
    map: M,
    /// The last plan point received from each other vehicle.
    known: Vec<Option<KnownPath>>,
    /// Cells sensed since the last message.
    outbox: Vec<u32>,
}

impl<M: LearningMap> TeamKnowledge<M> {
    /// The shared representation for `n` vehicles, every vehicle starting
    /// from `prior`.
    pub fn shared(n: usize, prior: M, index: PathIndex, delay: u64) -> Self {
        TeamKnowledge::Shared(Shared {
            base: prior,
            pending: vec![Pending::default(); n],
            known: vec![None; n],
            index,
            channel: IdealChannel::new(delay),
            bytes: 0,
        })
    }

    /// The ledger representation for `n` vehicles starting from `prior`
    /// (whose visits must commute), each materialising its map `reach`
    /// cells around it (`reach`: how far, and how far behind its heading),
    /// looking at known plan points within `radius`.
    /// With `reach` `None` (a strategy that does not read the map) nothing
    /// is materialised.
    pub fn ledger(
        n: usize,
        prior: M,
        gossip: Gossip,
        reach: Option<(f64, f64)>,
        radius: f64,
    ) -> Self {
        debug_assert!(prior.visits_commute());
        let index = TileIndex::new(prior.geometry());
        TeamKnowledge::Ledger(Ledger {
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
        })
    }

    /// The dense representation for `n` vehicles, each starting from `prior`.
    pub fn dense(n: usize, prior: M, gossip: Gossip) -> Self {
        TeamKnowledge::Dense(Dense {
            own: (0..n)
                .map(|_| Own {
                    map: prior.clone(),
                    known: vec![None; n],
                    outbox: Vec::new(),
                })
                .collect(),
            gossip,
        })
    }

    /// The dense representation, vehicle i starting from `priors[i]`
    /// (specialised agents' own a priori maps).
    pub fn dense_each(priors: Vec<M>, gossip: Gossip) -> Self {
        let n = priors.len();
        TeamKnowledge::Dense(Dense {
            own: priors
                .into_iter()
                .map(|map| Own {
                    map,
                    known: vec![None; n],
                    outbox: Vec::new(),
                })
                .collect(),
            gossip,
        })
    }

    /// Whether the team shares one map.
    pub fn is_shared(&self) -> bool {
        matches!(self, TeamKnowledge::Shared(_))
    }

    /// Delivers the messages due at step `now` and brings the planning sums
    /// (and the plan index) up to date.
    pub fn deliver(&mut self, now: u64) {
        match self {
            TeamKnowledge::Shared(s) => {
                while let Some((sender, path)) = s.channel.next_due(now) {
                    s.pending[sender].deliver_oldest(&mut s.base);
                    s.known[sender] = Some(path);
                }
                s.base.refresh();
                s.index.rebuild(&s.known);
            }
            TeamKnowledge::Ledger(l) => {
                let (own, index, prior) = (&mut l.own, &l.index, &l.prior);
                l.gossip.deliver(now, |h| match h {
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
            TeamKnowledge::Dense(d) => {
                let own = &mut d.own;
                d.gossip.deliver(now, |h| match h {
                    Heard::Batch {
                        receiver, batch, ..
                    } => {
                        let map = &mut own[receiver].map;
                        for &c in &batch.cells {
                            map.visit(c as usize);
                        }
                    }
                    Heard::Path {
                        receiver,
                        sender,
                        path,
                    } => own[receiver].known[sender] = Some(path),
                });
            }
        }
    }

    /// Brings each vehicle's materialised map (the ledger's windows) to
    /// the tiles around its pose `poses[i]` (position and heading; a no-op
    /// for the other representations).
    pub fn prepare(&mut self, poses: &[(Vec2, f64)], parallel: bool) {
        use rayon::prelude::*;
        if let TeamKnowledge::Ledger(l) = self {
            let (prior, index, gossip) = (&l.prior, &l.index, &l.gossip);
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
                l.own.par_iter_mut().enumerate().for_each(f);
            } else {
                l.own.iter_mut().enumerate().for_each(f);
            }
        }
    }

    /// Each vehicle's slot, in id order, with `f` called on each (in
    /// parallel when `parallel`): what it reads of the team's knowledge and
    /// what it may change of its own.
    pub fn for_each_slot<V, F>(&mut self, items: &mut [V], parallel: bool, f: F)
    where
        V: Send,
        F: Fn(&mut V, Slot<'_, M>) + Sync + Send,
    {
        use rayon::prelude::*;
        match self {
            TeamKnowledge::Shared(s) => {
                let (base, known, index) = (&s.base, &s.known[..], &s.index);
                let slot = |p| Slot::Shared {
                    base,
                    pending: p,
                    known,
                    index,
                };
                if parallel {
                    items
                        .par_iter_mut()
                        .zip(s.pending.par_iter_mut())
                        .for_each(|(v, p)| f(v, slot(p)));
                } else {
                    items
                        .iter_mut()
                        .zip(s.pending.iter_mut())
                        .for_each(|(v, p)| f(v, slot(p)));
                }
            }
            TeamKnowledge::Ledger(l) => {
                let (prior, index, gossip, radius) = (&l.prior, &l.index, &l.gossip, l.radius);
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
                        .zip(l.own.par_iter_mut())
                        .enumerate()
                        .for_each(|(id, (v, o))| f(v, slot(id, o)));
                } else {
                    items
                        .iter_mut()
                        .zip(l.own.iter_mut())
                        .enumerate()
                        .for_each(|(id, (v, o))| f(v, slot(id, o)));
                }
            }
            TeamKnowledge::Dense(d) => {
                if parallel {
                    items
                        .par_iter_mut()
                        .zip(d.own.par_iter_mut())
                        .for_each(|(v, o)| f(v, Slot::Dense(o)));
                } else {
                    items
                        .iter_mut()
                        .zip(d.own.iter_mut())
                        .for_each(|(v, o)| f(v, Slot::Dense(o)));
                }
            }
        }
    }

    /// Applies one step of decay to every vehicle's map (the shared
    /// representation exists only for maps that do not decay).
    pub fn decay(&mut self) {
        if let TeamKnowledge::Dense(d) = self {
            for o in &mut d.own {
                o.map.decay();
            }
        }
    }

    /// Every vehicle still flying (`flying[i]`) broadcasts at step `now`:
    /// `senders` gives each one's position and plan point, in id order. A
    /// lost vehicle sends nothing: what it had not sent is lost with it.
    pub fn broadcast(&mut self, now: u64, senders: &[(Vec2, KnownPath)], flying: &[bool]) {
        let n = senders.len();
        match self {
            TeamKnowledge::Shared(s) => {
                for (i, &(_, path)) in senders.iter().enumerate() {
                    if !flying[i] {
                        continue;
                    }
                    let pending = &mut s.pending[i];
                    let visits: usize = pending
                        .steps
                        .iter()
                        .rev()
                        .take(pending.unsent)
                        .map(Spans::cell_count)
                        .sum();
                    s.bytes += message_bytes(1, visits);
                    pending.send();
                    if !s.channel.broadcast(now, i, n, path) {
                        // Nobody to tell: the lone vehicle's view is the same
                        // with its visits moved into the base map.
                        pending.deliver_oldest(&mut s.base);
                    }
                }
            }
            TeamKnowledge::Ledger(l) => {
                let positions: Vec<Vec2> = senders.iter().map(|s| s.0).collect();
                for (i, own) in l.own.iter_mut().enumerate() {
                    if !flying[i] {
                        continue;
                    }
                    let cells = std::mem::take(&mut own.unsent);
                    let id = l.gossip.broadcast(now, i, cells, senders[i].1, &positions);
                    l.index.add(id, &l.gossip.batches()[id as usize].cells);
                }
            }
            TeamKnowledge::Dense(d) => {
                let positions: Vec<Vec2> = senders.iter().map(|s| s.0).collect();
                for (i, own) in d.own.iter_mut().enumerate() {
                    if !flying[i] {
                        continue;
                    }
                    let cells = std::mem::take(&mut own.outbox);
                    d.gossip.broadcast(now, i, cells, senders[i].1, &positions);
                }
            }
        }
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn map(&self, i: usize) -> KnownMap<'_, M> {
        match self {
            TeamKnowledge::Shared(s) => KnownMap::Shared {
                base: &s.base,
                pending: &s.pending[i],
            },
            TeamKnowledge::Ledger(l) => KnownMap::Ledger(LedgerView {
                id: i,
                own: &l.own[i],
                prior: &l.prior,
                index: &l.index,
                gossip: &l.gossip,
            }),
            TeamKnowledge::Dense(d) => KnownMap::Dense(&d.own[i].map),
        }
    }

    /// The map vehicle `i`'s knowledge is held on (the shared one, or its
    /// own dense one), for [`LearningMap::prefetch`]: the ledger's windows
    /// are its own and give none.
    pub fn map_of(&self, i: usize) -> Option<&M> {
        match self {
            TeamKnowledge::Shared(s) => Some(&s.base),
            TeamKnowledge::Ledger(_) => None,
            TeamKnowledge::Dense(d) => Some(&d.own[i].map),
        }
    }

    /// The last plan point vehicle `i` knows of each vehicle, by id.
    pub fn known_slice(&self, i: usize) -> &[Option<KnownPath>] {
        match self {
            TeamKnowledge::Ledger(l) => &l.own[i].known,
            TeamKnowledge::Shared(s) => &s.known,
            TeamKnowledge::Dense(d) => &d.own[i].known,
        }
    }

    /// The plan points vehicle `i` knows of the others, in vehicle order.
    pub fn known_paths(&self, i: usize) -> Vec<KnownPath> {
        self.known_slice(i)
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .filter_map(|(_, k)| *k)
            .collect()
    }

    /// The plan points vehicle `id` knows of the others that may act on it
    /// at `at`, into `out` (`near` is scratch), as [`Slot::others`].
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        out.clear();
        match self {
            TeamKnowledge::Shared(s) => near_known(&s.known, &s.index, id, at, near, out),
            TeamKnowledge::Ledger(l) => within(&l.own[id], at, l.radius, out),
            TeamKnowledge::Dense(d) => out.extend(d.own[id].known.iter().filter_map(|k| *k)),
        }
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        match self {
            TeamKnowledge::Shared(s) => (s.channel.sent, 0),
            TeamKnowledge::Ledger(l) => l.gossip.message_counts(),
            TeamKnowledge::Dense(d) => d.gossip.message_counts(),
        }
    }

    /// Bytes the vehicles have transmitted so far (one broadcast counted
    /// once, in the wire format of [`super::gossip::message_bytes`]).
    pub fn bytes_sent(&self) -> u64 {
        match self {
            TeamKnowledge::Shared(s) => s.bytes,
            TeamKnowledge::Ledger(l) => l.gossip.bytes,
            TeamKnowledge::Dense(d) => d.gossip.bytes,
        }
    }

    /// Which representation holds the team's knowledge.
    pub fn representation(&self) -> &'static str {
        match self {
            TeamKnowledge::Shared(_) => "shared",
            TeamKnowledge::Ledger(_) => "ledger",
            TeamKnowledge::Dense(_) => "dense",
        }
    }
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

/// One vehicle's part of the team's knowledge during a decision.
pub enum Slot<'a, M> {
    /// In the shared representation.
    Shared {
        /// The shared map.
        base: &'a M,
        /// The vehicle's pending visits.
        pending: &'a mut Pending,
        /// The plan points everyone knows.
        known: &'a [Option<KnownPath>],
        /// Their index.
        index: &'a PathIndex,
    },
    /// In the ledger representation.
    Ledger(LedgerSlot<'a, M>),
    /// In the dense representation.
    Dense(&'a mut Own<M>),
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

impl<M: LearningMap> Slot<'_, M> {
    /// Brings the vehicle's own planning sums up to date, for a vehicle at
    /// `at` heading `heading`.
    pub fn refresh(&mut self, at: Vec2, heading: f64) {
        match self {
            Slot::Dense(o) => o.map.refresh(),
            Slot::Ledger(l) => {
                let cell = l.prior.geometry().cell;
                let (id, gossip) = (l.id, l.gossip);
                l.own.window.ensure(
                    at.y / cell,
                    at.x / cell,
                    heading,
                    l.prior,
                    l.index,
                    |b| gossip.has_heard(id, b),
                    &l.own.unsent,
                );
            }
            Slot::Shared { .. } => {}
        }
    }

    /// The vehicle's map.
    pub fn map(&self) -> KnownMap<'_, M> {
        match self {
            Slot::Shared { base, pending, .. } => KnownMap::Shared { base, pending },
            Slot::Ledger(l) => KnownMap::Ledger(LedgerView {
                id: l.id,
                own: l.own,
                prior: l.prior,
                index: l.index,
                gossip: l.gossip,
            }),
            Slot::Dense(o) => KnownMap::Dense(&o.map),
        }
    }

    /// The plan points vehicle `id` knows of the others that may act on it
    /// at `at`, into `out` (`near` is scratch).
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        out.clear();
        match self {
            Slot::Shared { known, index, .. } => near_known(known, index, id, at, near, out),
            Slot::Ledger(l) => within(l.own, at, l.radius, out),
            Slot::Dense(o) => out.extend(o.known.iter().filter_map(|k| *k)),
        }
    }

    /// Records the cells `sensed` (the row spans `footprint`) as visited.
    pub fn sense(&mut self, footprint: &Spans, sensed: &[u32]) {
        match self {
            Slot::Shared { pending, .. } => pending.sense(footprint),
            Slot::Ledger(l) => {
                l.own.window.visit_spans(l.prior, l.index, footprint);
                l.own.unsent.extend_from_slice(sensed);
            }
            Slot::Dense(o) => {
                for (r, a, b) in footprint.iter() {
                    o.map.visit_span(r, a, b);
                }
                o.outbox.extend_from_slice(sensed);
            }
        }
    }
}

/// Buffers for [`KnownMap::certainties_into`], reused from call to call.
#[derive(Clone, Debug, Default)]
pub struct CellScratch {
    counts: Vec<u16>,
}

/// A vehicle's map as the planner reads it.
#[derive(Debug)]
pub enum KnownMap<'a, M> {
    /// Its own dense map.
    Dense(&'a M),
    /// The batches it heard, materialised around it.
    Ledger(LedgerView<'a, M>),
    /// The shared map with its pending visits on top.
    Shared {
        /// Every delivered visit applied.
        base: &'a M,
        /// The vehicle's pending visits.
        pending: &'a Pending,
    },
}

impl<M> Clone for KnownMap<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for KnownMap<'_, M> {}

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
    fn whole(self) -> Vec<f64> {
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

impl<M: LearningMap> KnownMap<'_, M> {
    /// The certainty of each cell of `cells` (row and column; a row of
    /// `u32::MAX` for none, which gives 0) as `f32`, into `out`: the values
    /// of [`SearchMap::certainty`], with the pending visits of the shared
    /// view counted once over the cells' box rather than cell by cell.
    pub fn certainties_into(&self, cells: &[[u32; 2]], scratch: &mut CellScratch, out: &mut [f32]) {
        let cols = self.geometry().cols;
        let KnownMap::Shared { base, pending } = self else {
            for (o, &[r, c]) in out.iter_mut().zip(cells) {
                *o = if r == u32::MAX {
                    0.0
                } else {
                    self.certainty(r as usize * cols + c as usize) as f32
                };
            }
            return;
        };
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

    /// The whole map, row-major.
    pub fn to_vec(&self) -> Vec<f64> {
        if let KnownMap::Ledger(l) = self {
            return l.whole();
        }
        (0..self.geometry().len())
            .map(|c| self.certainty(c))
            .collect()
    }
}

impl<M: LearningMap> SearchMap for KnownMap<'_, M> {
    fn geometry(&self) -> &GridGeometry {
        match self {
            KnownMap::Dense(g) => g.geometry(),
            KnownMap::Ledger(l) => l.prior.geometry(),
            KnownMap::Shared { base, .. } => base.geometry(),
        }
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.certainty(cell),
            KnownMap::Ledger(l) => l.known(cell).1,
            KnownMap::Shared { base, pending } => {
                let cols = base.geometry().cols;
                base.certainty_after(cell, pending.count(cell / cols, (cell % cols) as u32))
            }
        }
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.visit_gain(cell),
            KnownMap::Ledger(l) => l.prior.gain_after(cell, l.known(cell).0),
            KnownMap::Shared { base, pending } => {
                let cols = base.geometry().cols;
                base.gain_after(cell, pending.count(cell / cols, (cell % cols) as u32))
            }
        }
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        match self {
            KnownMap::Dense(g) => g.uncertainty_fixed(region),
            KnownMap::Ledger(l) => {
                let cols = l.prior.geometry().cols;
                let mut s = 0;
                for (r, a, b) in region.iter() {
                    let (a, b) = (a as usize, b as usize);
                    s += match l.own.window.row_sum(l.index, r, a, b) {
                        Some(v) => v,
                        None => (a..b)
                            .map(|c| to_fixed(1.0 - l.known(r * cols + c).1))
                            .sum(),
                    };
                }
                s
            }
            KnownMap::Shared { base, pending } => {
                base.uncertainty_fixed(region) - pending.correction(*base, region)
            }
        }
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        let base = match self {
            KnownMap::Dense(g) => return g.gain_sum(region),
            KnownMap::Ledger(l) => l.prior,
            KnownMap::Shared { base, .. } => *base,
        };
        match base.gain_from_uncertainty(self.uncertainty_sum(region)) {
            Some(g) => g,
            None => {
                let mut s = 0.0;
                region.for_each_cell(base.geometry().cols, |c| s += self.visit_gain(c));
                s
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{unit, Vec2};
    use crate::map::Grid;
    use crate::rng::Stream;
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
            let view = KnownMap::Shared {
                base: &base,
                pending: &pending,
            };
            view.certainties_into(&cells, &mut scratch, &mut got);
            assert_eq!(got, want, "lambda {lambda}");
            if let Some(states) = &states {
                got.fill(f32::NAN);
                let view = KnownMap::Shared {
                    base: states,
                    pending: &pending,
                };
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
