//! The dense representation: a map per vehicle, over any channel. The one
//! for maps whose visits do not commute (a decaying map, an RBF network),
//! for vehicles with their own priors, and where dense maps are small.

use crate::geom::Vec2;
use crate::map::{LearningMap, Spans};
use crate::search::gossip::{Gossip, Heard};
use crate::search::rivaling::KnownPath;

use super::{KnownMap, Slot};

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

impl<M> Own<M> {
    fn new(map: M, n: usize) -> Self {
        Own {
            map,
            known: vec![None; n],
            outbox: Vec::new(),
        }
    }
}

impl<M: LearningMap> Dense<M> {
    /// `n` vehicles, each starting from its own copy of `prior`.
    pub fn new(n: usize, prior: M, gossip: Gossip) -> Self {
        Dense {
            own: (0..n).map(|_| Own::new(prior.clone(), n)).collect(),
            gossip,
        }
    }

    /// Vehicle i starting from `priors[i]` (specialised agents' own a
    /// priori maps).
    pub fn each(priors: Vec<M>, gossip: Gossip) -> Self {
        let n = priors.len();
        Dense {
            own: priors.into_iter().map(|map| Own::new(map, n)).collect(),
            gossip,
        }
    }

    /// Every vehicle knows `map` and nothing else: no sensing waits to be
    /// sent, nothing is in flight.
    pub fn assume_everywhere(&mut self, map: &M) {
        for own in &mut self.own {
            own.map = map.clone();
            own.outbox.clear();
        }
        self.gossip.clear_in_flight();
    }

    /// As [`super::TeamKnowledge::deliver`]: a heard batch is applied to
    /// the receiver's map.
    pub fn deliver(&mut self, now: u64) {
        let own = &mut self.own;
        self.gossip.deliver(now, |h| match h {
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

    /// As [`super::TeamKnowledge::for_each_slot`].
    pub fn for_each_slot<V, F>(&mut self, items: &mut [V], parallel: bool, f: F)
    where
        V: Send,
        F: Fn(&mut V, Slot<'_, M>) + Sync + Send,
    {
        use rayon::prelude::*;
        if parallel {
            items
                .par_iter_mut()
                .zip(self.own.par_iter_mut())
                .for_each(|(v, o)| f(v, Slot::Dense(o)));
        } else {
            items
                .iter_mut()
                .zip(self.own.iter_mut())
                .for_each(|(v, o)| f(v, Slot::Dense(o)));
        }
    }

    /// One step of decay on every vehicle's map.
    pub fn decay(&mut self) {
        for o in &mut self.own {
            o.map.decay();
        }
    }

    /// As [`super::TeamKnowledge::broadcast`]: each flying vehicle sends
    /// its outbox.
    pub fn broadcast(&mut self, now: u64, senders: &[(Vec2, KnownPath)], flying: &[bool]) {
        let own = &mut self.own;
        self.gossip.broadcast_flying(
            now,
            senders,
            flying,
            |i| std::mem::take(&mut own[i].outbox),
            |_, _| {},
        );
    }

    /// Vehicle `i`'s map.
    pub fn map(&self, i: usize) -> KnownMap<'_, M> {
        KnownMap::Dense(&self.own[i].map)
    }

    /// Vehicle `i`'s own map.
    pub fn map_of(&self, i: usize) -> Option<&M> {
        Some(&self.own[i].map)
    }

    /// The last plan point vehicle `i` knows of each vehicle, by id.
    pub fn known_slice(&self, i: usize) -> &[Option<KnownPath>] {
        &self.own[i].known
    }

    /// As [`super::TeamKnowledge::others`]: every plan point it knows.
    pub fn others(&self, id: usize, at: Vec2, near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        self.own[id].others(id, at, near, out);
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

/// What `n` dense maps of `cells` cells hold (for the memory estimate): 8 B
/// a cell, and as much again for the planning sums where vehicles plan.
pub fn bytes(n: f64, cells: f64, plans: bool) -> f64 {
    let per = if plans { 16.0 } else { 8.0 };
    per * cells * n
}

impl<M: LearningMap> Own<M> {
    /// Brings the map's planning sums up to date.
    pub fn refresh(&mut self, _at: Vec2, _heading: f64) {
        self.map.refresh();
    }

    /// The vehicle's map.
    pub fn map(&self) -> KnownMap<'_, M> {
        KnownMap::Dense(&self.map)
    }

    /// As [`Slot::others`]: every plan point it knows.
    pub fn others(&self, _id: usize, _at: Vec2, _near: &mut Vec<u32>, out: &mut Vec<KnownPath>) {
        out.extend(self.known.iter().filter_map(|k| *k));
    }

    /// As [`Slot::sense`]: visited on its map, and kept to send.
    pub fn sense(&mut self, footprint: &Spans, sensed: &[u32]) {
        for (r, a, b) in footprint.iter() {
            self.map.visit_span(r, a, b);
        }
        self.outbox.extend_from_slice(sensed);
    }
}
