//! What the map messages carry, and what a vehicle does with what it hears:
//! the sensing *batches* (one vehicle's visits between two of its
//! messages), each vehicle's record of the batches it has heard, relaying
//! (a vehicle forwards what it hears, so information crosses a
//! range-limited team in hops), periodic resynchronisation (every R
//! messages a vehicle sends again everything it learnt since its last
//! resynchronisation, repairing losses), and the bytes all of it costs.
//!
//! Every (sender, receiver) message goes through [`Comms`] (range, loss,
//! delay, jitter, blackouts), with one draw per pair whatever it carries,
//! so relaying and resynchronisation change what messages hold, never
//! which get through. Without either, a message holds exactly the sender's
//! own batch: the cells it sensed since its previous message, one entry
//! per visit, in the order sensed.
//!
//! Bytes are counted per transmission (one broadcast reaches every vehicle
//! in range), with the wire format of [`message_bytes`].

use std::sync::Arc;

use crate::geom::Vec2;

use super::comms::{Comms, Message};
use super::options::CommsOptions;
use super::rivaling::KnownPath;

/// One vehicle's visits between two of its messages.
#[derive(Clone, Debug)]
pub struct Batch {
    /// The cells, one entry per visit, in the order sensed.
    pub cells: Vec<u32>,
}

/// A batch in a message: its id and how many hops it has already made
/// (0 when the sender sensed it).
pub type Entry = (u32, u8);

/// The payload of one map message.
pub type Payload = Arc<Vec<Entry>>;

/// Bytes of a message's fixed part: sender (2), batch count (2), plan
/// point and heading (3 x f32).
pub const HEADER_BYTES: u64 = 16;
/// Bytes of a batch's fixed part: origin (2), sequence number (4), visit
/// count (2).
pub const BATCH_BYTES: u64 = 8;
/// Bytes per visit: the cell index (u32).
pub const VISIT_BYTES: u64 = 4;

/// The bytes of one transmission carrying batches of `visits` visits in all.
pub fn message_bytes(batches: usize, visits: usize) -> u64 {
    HEADER_BYTES + BATCH_BYTES * batches as u64 + VISIT_BYTES * visits as u64
}

/// A growable set of batch ids.
#[derive(Clone, Debug, Default)]
pub struct IdSet(Vec<u64>);

impl IdSet {
    /// Whether `id` is in the set.
    #[inline]
    pub fn contains(&self, id: u32) -> bool {
        let id = id as usize;
        self.0
            .get(id / 64)
            .is_some_and(|w| w & (1 << (id % 64)) != 0)
    }

    /// Adds `id`; false if it was already there.
    #[inline]
    pub fn insert(&mut self, id: u32) -> bool {
        let id = id as usize;
        if self.0.len() <= id / 64 {
            self.0.resize(id / 64 + 1, 0);
        }
        let (w, bit) = (&mut self.0[id / 64], 1u64 << (id % 64));
        let new = *w & bit == 0;
        *w |= bit;
        new
    }
}

/// Something a delivery changes for its receiver.
pub enum Heard<'a> {
    /// A batch the receiver had not heard before.
    Batch {
        /// The receiving vehicle.
        receiver: usize,
        /// The batch's id.
        id: u32,
        /// The batch.
        batch: &'a Batch,
    },
    /// The sender's plan point, after the message's batches.
    Path {
        /// The receiving vehicle.
        receiver: usize,
        /// The sending vehicle.
        sender: usize,
        /// Its plan point.
        path: KnownPath,
    },
}

/// Per vehicle: what it has heard and what it will send on.
#[derive(Clone, Debug, Default)]
struct Peer {
    heard: IdSet,
    /// Batches to forward with the next message (relaying).
    forward: Vec<Entry>,
    /// Batches learnt since the last resynchronisation.
    recent: Vec<Entry>,
    /// Messages sent.
    messages: u64,
}

/// The map channel: batches, who heard them, relaying, resynchronisation.
#[derive(Clone, Debug)]
pub struct Gossip {
    comms: Comms<Payload>,
    batches: Vec<Batch>,
    peers: Vec<Peer>,
    /// A batch is forwarded by vehicles that heard it within this many hops.
    relay: u8,
    /// Every this many messages a vehicle resynchronises (0: never).
    resync: u64,
    /// Messages carry map batches (`comms.share_maps`); else plan points only.
    share_maps: bool,
    /// Bytes transmitted so far.
    pub bytes: u64,
}

impl Gossip {
    /// The map channel of `n` vehicles over `comms`, as `o` configures it.
    pub fn new(n: usize, comms: Comms<Payload>, o: &CommsOptions) -> Self {
        Self {
            comms,
            batches: Vec::new(),
            peers: vec![Peer::default(); n],
            relay: o.relay.min(u8::MAX as u32) as u8,
            resync: o.resync,
            share_maps: o.share_maps,
            bytes: 0,
        }
    }

    /// Forgets every message in flight.
    pub fn clear_in_flight(&mut self) {
        self.comms.clear_in_flight();
    }

    /// Every batch so far, by id.
    pub fn batches(&self) -> &[Batch] {
        &self.batches
    }

    /// Whether vehicle `i` has heard (or sensed) batch `id`.
    #[inline]
    pub fn has_heard(&self, i: usize, id: u32) -> bool {
        self.peers[i].heard.contains(id)
    }

    /// Messages sent (one per receiver) and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        (self.comms.sent, self.comms.dropped)
    }

    /// Delivers the messages due at step `now`: for each, in sending order,
    /// every batch new to its receiver, then the sender's plan point.
    pub fn deliver(&mut self, now: u64, mut f: impl FnMut(Heard<'_>)) {
        for m in self.comms.due(now) {
            let Message {
                sender,
                receiver,
                cells: payload,
                path,
                ..
            } = m;
            let peer = &mut self.peers[receiver];
            for &(id, hops) in payload.iter() {
                if !peer.heard.insert(id) {
                    continue;
                }
                let hops = hops.saturating_add(1);
                if hops <= self.relay {
                    peer.forward.push((id, hops));
                }
                if self.resync > 0 {
                    peer.recent.push((id, hops));
                }
                f(Heard::Batch {
                    receiver,
                    id,
                    batch: &self.batches[id as usize],
                });
            }
            f(Heard::Path {
                receiver,
                sender,
                path,
            });
        }
    }

    /// Every vehicle still flying (`flying[i]`) broadcasts at `now`, in id
    /// order: the cells `unsent(i)` hands over and its plan point
    /// (`senders[i]`, with its position); `sent(id, cells)` is told each
    /// batch made.
    pub fn broadcast_flying(
        &mut self,
        now: u64,
        senders: &[(Vec2, KnownPath)],
        flying: &[bool],
        mut unsent: impl FnMut(usize) -> Vec<u32>,
        mut sent: impl FnMut(u32, &[u32]),
    ) {
        let positions: Vec<Vec2> = senders.iter().map(|s| s.0).collect();
        for (i, &(_, path)) in senders.iter().enumerate() {
            if !flying[i] {
                continue;
            }
            let id = self.broadcast(now, i, unsent(i), path, &positions);
            sent(id, &self.batches[id as usize].cells);
        }
    }

    /// Vehicle `i` closes the cells it sensed since its last message into a
    /// batch and broadcasts it from `pos`, with what it forwards and, when
    /// due, resynchronises, to every other vehicle at `positions`. Returns
    /// the new batch's id.
    pub fn broadcast(
        &mut self,
        now: u64,
        i: usize,
        cells: Vec<u32>,
        path: KnownPath,
        positions: &[Vec2],
    ) -> u32 {
        let id = self.batches.len() as u32;
        self.batches.push(Batch { cells });
        let peer = &mut self.peers[i];
        peer.heard.insert(id);
        peer.messages += 1;
        if !self.share_maps {
            // A plan point alone: the batch stays the sender's.
            self.bytes += message_bytes(0, 0);
            self.comms
                .broadcast(now, i, positions[i], Arc::new(Vec::new()), path, positions);
            return id;
        }
        let mut payload = Vec::with_capacity(1 + peer.forward.len());
        payload.push((id, 0));
        payload.append(&mut peer.forward);
        if self.resync > 0 {
            if peer.messages % self.resync == 0 {
                // Everything learnt since the last one, not already in this
                // message (what it forwards now was learnt since then too).
                let fresh = payload.len();
                for e in peer.recent.drain(..) {
                    if !payload[..fresh].iter().any(|p| p.0 == e.0) {
                        payload.push(e);
                    }
                }
            } else {
                peer.recent.push((id, 0));
            }
        }
        let visits: usize = payload
            .iter()
            .map(|&(b, _)| self.batches[b as usize].cells.len())
            .sum();
        self.bytes += message_bytes(payload.len(), visits);
        self.comms
            .broadcast(now, i, positions[i], Arc::new(payload), path, positions);
        id
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    fn path() -> KnownPath {
        KnownPath {
            point: Vec2::zeros(),
            heading: 0.0,
        }
    }

    fn options(relay: u32, resync: u64) -> CommsOptions {
        CommsOptions {
            relay,
            resync,
            ..CommsOptions::default()
        }
    }

    /// Three vehicles in a line, each only in range of its neighbours.
    fn line(relay: u32, resync: u64, loss: f64) -> (Gossip, [Vec2; 3]) {
        let pos = [Vec2::zeros(), Vec2::new(10.0, 0.0), Vec2::new(20.0, 0.0)];
        let comms = Comms::new(5, 0, 0, Some(12.0), loss, Stream::derive(3, "g", 0));
        (Gossip::new(3, comms, &options(relay, resync)), pos)
    }

    fn heard_batches(g: &mut Gossip, now: u64) -> Vec<(usize, u32)> {
        let mut out = Vec::new();
        g.deliver(now, |h| {
            if let Heard::Batch { receiver, id, .. } = h {
                out.push((receiver, id));
            }
        });
        out
    }

    #[test]
    fn without_relaying_a_batch_reaches_only_the_senders_neighbours() {
        let (mut g, pos) = line(0, 0, 0.0);
        let id = g.broadcast(5, 0, vec![7, 8, 7], path(), &pos);
        assert_eq!(heard_batches(&mut g, 5), vec![(1, id)]);
        // Vehicle 1's next message carries only its own batch.
        let own = g.broadcast(10, 1, vec![], path(), &pos);
        assert_eq!(heard_batches(&mut g, 10), vec![(0, own), (2, own)]);
        assert!(!g.has_heard(2, id));
        assert_eq!(g.bytes, message_bytes(1, 3) + message_bytes(1, 0));
    }

    #[test]
    fn relaying_carries_a_batch_across_the_line_once() {
        let (mut g, pos) = line(1, 0, 0.0);
        let id = g.broadcast(5, 0, vec![7, 8], path(), &pos);
        assert_eq!(heard_batches(&mut g, 5), vec![(1, id)]);
        let own = g.broadcast(10, 1, vec![3], path(), &pos);
        // 0 hears 1's own batch (it already has its own), 2 hears both.
        assert_eq!(heard_batches(&mut g, 10), vec![(0, own), (2, own), (2, id)]);
        assert_eq!(g.bytes, message_bytes(1, 2) + message_bytes(2, 3));
        // One hop only: vehicle 2 does not forward what 1 forwarded.
        g.broadcast(15, 2, vec![], path(), &pos);
        assert_eq!(heard_batches(&mut g, 15).len(), 1, "only 2's own, to 1");
    }

    #[test]
    fn resynchronisation_repairs_a_lost_message() {
        // Every message is lost at first: loss 1, then the link is mended.
        let (mut g, pos) = line(0, 2, 1.0);
        let id = g.broadcast(5, 0, vec![1], path(), &pos);
        assert!(heard_batches(&mut g, 5).is_empty());
        g.comms = Comms::new(5, 0, 0, Some(12.0), 0.0, Stream::derive(3, "g", 0));
        let second = g.broadcast(10, 0, vec![2], path(), &pos);
        // The second message is a resynchronisation: both batches again.
        assert_eq!(heard_batches(&mut g, 10), vec![(1, second), (1, id)]);
        assert_eq!(g.bytes, message_bytes(1, 1) + message_bytes(2, 2));
    }
}
