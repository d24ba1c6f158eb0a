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
//! (`crate::search::sim::DENSE_UP_TO`).
//!
//! A map whose visits do not commute (a decaying one, an RBF network) or
//! vehicles with their own priors keep one dense map per vehicle on such
//! channels. [`TeamKnowledge`] owns the team's knowledge in one of the three
//! representations, with the channel that feeds it, so no other
//! combination can be built. It is generic over the map ([`LearningMap`]).

//!
//! Each representation is a file of its own ([`shared`], [`ledger`],
//! [`dense`]) with the same methods; [`TeamKnowledge`], [`Slot`] and
//! [`KnownMap`] each dispatch to them in one place (their `each!` macros),
//! so a fourth representation is a file and a variant of each enum.

pub mod dense;
pub mod ledger;
pub mod shared;

use crate::geom::Vec2;
use crate::map::{GridGeometry, LearningMap, SearchMap, Spans};

use super::gossip::Gossip;
use super::path_index::PathIndex;
use super::rivaling::KnownPath;

pub use dense::{Dense, Own};
pub use ledger::{Ledger, LedgerOwn, LedgerSlot, LedgerView};
pub use shared::{Pending, Shared, SharedSlot, SharedView};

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

/// `$body` with `$k` bound to the representation `$e` holds (the one
/// dispatch point of [`TeamKnowledge`]).
macro_rules! each {
    ($e:expr, $k:ident => $body:expr) => {
        match $e {
            TeamKnowledge::Shared($k) => $body,
            TeamKnowledge::Ledger($k) => $body,
            TeamKnowledge::Dense($k) => $body,
        }
    };
}

impl<M: LearningMap> TeamKnowledge<M> {
    /// The shared representation for `n` vehicles, every vehicle starting
    /// from `prior`.
    pub fn shared(n: usize, prior: M, index: PathIndex, delay: u64) -> Self {
        TeamKnowledge::Shared(Shared::new(n, prior, index, delay))
    }

    /// The ledger representation ([`Ledger::new`]).
    pub fn ledger(
        n: usize,
        prior: M,
        gossip: Gossip,
        reach: Option<(f64, f64)>,
        radius: f64,
    ) -> Self {
        TeamKnowledge::Ledger(Ledger::new(n, prior, gossip, reach, radius))
    }

    /// The dense representation for `n` vehicles, each starting from `prior`.
    pub fn dense(n: usize, prior: M, gossip: Gossip) -> Self {
        TeamKnowledge::Dense(Dense::new(n, prior, gossip))
    }

    /// The dense representation, vehicle i starting from `priors[i]`
    /// (specialised agents' own a priori maps).
    pub fn dense_each(priors: Vec<M>, gossip: Gossip) -> Self {
        TeamKnowledge::Dense(Dense::each(priors, gossip))
    }

    /// Whether the team shares one map.
    pub fn is_shared(&self) -> bool {
        matches!(self, TeamKnowledge::Shared(_))
    }

    /// Delivers the messages due at step `now` and brings the planning sums
    /// (and the plan index) up to date.
    pub fn deliver(&mut self, now: u64) {
        each!(self, k => k.deliver(now))
    }

    /// Brings each vehicle's materialised map (the ledger's windows) to
    /// the tiles around its pose `poses[i]` (position and heading; a no-op
    /// for the other representations).
    pub fn prepare(&mut self, poses: &[(Vec2, f64)], parallel: bool) {
        if let TeamKnowledge::Ledger(l) = self {
            l.prepare(poses, parallel);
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
        each!(self, k => k.for_each_slot(items, parallel, f))
    }

    /// Applies one step of decay to every vehicle's map (only dense maps
    /// can decay).
    pub fn decay(&mut self) {
        if let TeamKnowledge::Dense(d) = self {
            d.decay();
        }
    }

    /// Every vehicle still flying (`flying[i]`) broadcasts at step `now`:
    /// `senders` gives each one's position and plan point, in id order. A
    /// lost vehicle sends nothing: what it had not sent is lost with it.
    pub fn broadcast(&mut self, now: u64, senders: &[(Vec2, KnownPath)], flying: &[bool]) {
        each!(self, k => k.broadcast(now, senders, flying))
    }

    /// Vehicle `i`'s map as it plans on it.
    pub fn map(&self, i: usize) -> KnownMap<'_, M> {
        each!(self, k => k.map(i))
    }

    /// The map vehicle `i`'s knowledge is held on (the shared one, or its
    /// own dense one), for [`LearningMap::prefetch`]: the ledger's windows
    /// are its own and give none.
    pub fn map_of(&self, i: usize) -> Option<&M> {
        each!(self, k => k.map_of(i))
    }

    /// With a map per vehicle (the dense representation, which a rollout
    /// with `knowledge = "own"` runs on): every vehicle knows `map` and
    /// nothing else. The other representations hold no map per vehicle to
    /// replace, and are left as they are.
    pub fn assume_everywhere(&mut self, map: &M) {
        if let TeamKnowledge::Dense(d) = self {
            d.assume_everywhere(map);
        }
    }

    /// The last plan point vehicle `i` knows of each vehicle, by id.
    pub fn known_slice(&self, i: usize) -> &[Option<KnownPath>] {
        each!(self, k => k.known_slice(i))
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
        each!(self, k => k.others(id, at, near, out))
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        each!(self, k => k.message_counts())
    }

    /// Bytes the vehicles have transmitted so far (one broadcast counted
    /// once, in the wire format of [`super::gossip::message_bytes`]).
    pub fn bytes_sent(&self) -> u64 {
        each!(self, k => k.bytes_sent())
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

/// One vehicle's part of the team's knowledge during a decision.
pub enum Slot<'a, M> {
    /// In the shared representation.
    Shared(SharedSlot<'a, M>),
    /// In the ledger representation.
    Ledger(LedgerSlot<'a, M>),
    /// In the dense representation.
    Dense(&'a mut Own<M>),
}

/// `$body` with `$k` bound to the slot `$e` holds.
macro_rules! each_slot {
    ($e:expr, $k:ident => $body:expr) => {
        match $e {
            Slot::Shared($k) => $body,
            Slot::Ledger($k) => $body,
            Slot::Dense($k) => $body,
        }
    };
}

impl<M: LearningMap> Slot<'_, M> {
    /// Brings the vehicle's own planning sums up to date, for a vehicle at
    /// `at` heading `heading`.
    pub fn refresh(&mut self, at: Vec2, heading: f64) {
        each_slot!(self, k => k.refresh(at, heading))
    }

    /// The vehicle's map.
    pub fn map(&self) -> KnownMap<'_, M> {
        each_slot!(self, k => k.map())
    }

    /// The plan points vehicle `id` knows of the others that may act on it
    /// at `at`, into `out` (`near` is scratch).
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        out.clear();
        each_slot!(self, k => k.others(id, at, near, out))
    }

    /// Records the cells `sensed` (the row spans `footprint`) as visited.
    pub fn sense(&mut self, footprint: &Spans, sensed: &[u32]) {
        each_slot!(self, k => k.sense(footprint, sensed))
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
    Shared(SharedView<'a, M>),
}

impl<M> Clone for KnownMap<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for KnownMap<'_, M> {}

/// `$body` with `$k` bound to the view `$e` holds.
macro_rules! each_view {
    ($e:expr, $k:ident => $body:expr) => {
        match $e {
            KnownMap::Dense($k) => $body,
            KnownMap::Ledger($k) => $body,
            KnownMap::Shared($k) => $body,
        }
    };
}

impl<M: LearningMap> KnownMap<'_, M> {
    /// The certainty of each cell of `cells` (row and column; a row of
    /// `u32::MAX` for none, which gives 0) as `f32`, into `out`: the values
    /// of [`SearchMap::certainty`] (the shared view counts its pending
    /// visits once over the cells' box, [`SharedView::certainties_into`]).
    pub fn certainties_into(&self, cells: &[[u32; 2]], scratch: &mut CellScratch, out: &mut [f32]) {
        if let KnownMap::Shared(v) = self {
            return v.certainties_into(cells, scratch, out);
        }
        let cols = self.geometry().cols;
        for (o, &[r, c]) in out.iter_mut().zip(cells) {
            *o = if r == u32::MAX {
                0.0
            } else {
                self.certainty(r as usize * cols + c as usize) as f32
            };
        }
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
        each_view!(self, k => k.geometry())
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        each_view!(self, k => k.certainty(cell))
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        each_view!(self, k => k.visit_gain(cell))
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        each_view!(self, k => k.uncertainty_fixed(region))
    }

    fn gain_sum(&self, region: &Spans) -> f64 {
        each_view!(self, k => k.gain_sum(region))
    }
}

/// The S1 gain of `region` on `view`, a view over `base`'s learning rule:
/// from the region's uncertainty where the rule gives it in closed form,
/// else cell by cell.
#[inline]
fn gain_sum_on<V: SearchMap, M: LearningMap>(view: &V, base: &M, region: &Spans) -> f64 {
    match base.gain_from_uncertainty(view.uncertainty_sum(region)) {
        Some(g) => g,
        None => {
            let mut s = 0.0;
            region.for_each_cell(base.geometry().cols, |c| s += view.visit_gain(c));
            s
        }
    }
}
