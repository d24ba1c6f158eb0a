//! Inter-vehicle communication: every T_c steps each vehicle sends what it
//! sensed since its last message and its plan point (p_j(k+q), h_j(k+q)) to
//! every other vehicle. Each (sender, receiver) message may be refused by the
//! range limit, lost with probability `loss`, and delivered `delay` +
//! U{0..=delay_jitter} steps later; all draws come from one seeded stream per
//! variant, in sender-then-receiver order, whatever the outcome.

use std::collections::VecDeque;
use std::sync::Arc;

use crate::geom::Vec2;
use crate::rng::Stream;

use serde::{Deserialize, Serialize};

use super::rivaling::KnownPath;

fn d_period() -> u64 {
    5
}

/// Inter-vehicle communication (sections 2 and 4.2).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommsOptions {
    /// T_c / T_m: steps between exchanges (default: 5).
    #[serde(default = "d_period")]
    pub period: u64,
    /// Fixed delivery delay, steps (default: 0).
    #[serde(default)]
    pub delay: u64,
    /// Extra seeded delay, uniform in 0..=delay_jitter steps (default: 0).
    #[serde(default)]
    pub delay_jitter: u64,
    /// Range limit, region units; omitted means unlimited.
    #[serde(default)]
    pub range: Option<f64>,
    /// Probability that one message to one receiver is lost (default: 0).
    #[serde(default)]
    pub loss: f64,
    /// Windows of steps in which no message gets through, optionally only
    /// to or from a region: `[{ from = 600, to = 800 }, { from = 900, to =
    /// 950, region = [x0, y0, x1, y1] }]` (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub blackouts: Vec<Blackout>,
    /// Relaying: a vehicle forwards, with its next message, each map batch
    /// it hears within this many hops of the vehicle that sensed it, so
    /// information crosses a range-limited team in hops; 0 forwards
    /// nothing (default: 0).
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub relay: u32,
    /// Periodic resynchronisation: every `resync` messages, a vehicle's
    /// message also carries every map batch it learnt (sensed or heard)
    /// since its previous resynchronisation, repairing what was lost; 0
    /// never (default: 0).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub resync: u64,
    /// Whether messages carry map batches (default: true). With false they
    /// carry only the sender's plan point: each vehicle's map holds its own
    /// sensing alone, and the team cooperates through the rivaling force
    /// only (what docs/benchmark.md's C1 study measures).
    #[serde(default = "d_share_maps", skip_serializing_if = "is_true")]
    pub share_maps: bool,
}

fn d_share_maps() -> bool {
    true
}

fn is_true(v: &bool) -> bool {
    *v
}

fn is_zero_u32(v: &u32) -> bool {
    *v == 0
}

fn is_zero_u64(v: &u64) -> bool {
    *v == 0
}

/// A communication blackout: a message sent at a step in `from..=to` is
/// lost, if the blackout has no region or the sender or the receiver is in
/// it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Blackout {
    /// First step of the window (steps completed when the message is sent)
    /// (required).
    pub from: u64,
    /// Last step of the window, >= `from` (required).
    pub to: u64,
    /// The rectangle `[x0, y0, x1, y1]` it covers; omitted: everywhere.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::fixed::some_array"
    )]
    pub region: Option<[f64; 4]>,
}

impl Blackout {
    /// Whether a message sent at step `now` from `a` to `b` is lost to it.
    pub fn blocks(&self, now: u64, a: crate::geom::Vec2, b: crate::geom::Vec2) -> bool {
        let inside = |p: crate::geom::Vec2, r: &[f64; 4]| {
            (r[0]..=r[2]).contains(&p.x) && (r[1]..=r[3]).contains(&p.y)
        };
        (self.from..=self.to).contains(&now)
            && self
                .region
                .as_ref()
                .map_or(true, |r| inside(a, r) || inside(b, r))
    }
}

impl Default for CommsOptions {
    fn default() -> Self {
        Self {
            period: d_period(),
            delay: 0,
            delay_jitter: 0,
            range: None,
            loss: 0.0,
            blackouts: Vec::new(),
            relay: 0,
            resync: 0,
            share_maps: true,
        }
    }
}

/// One message from `sender` to `receiver`, carrying `P` (the sensed
/// cells by default; a vehicle's target looks for the target channel).
#[derive(Clone, Debug)]
pub struct Message<P = Arc<Vec<u32>>> {
    /// Step at whose start the message arrives.
    pub deliver_at: u64,
    /// Sending vehicle.
    pub sender: usize,
    /// Receiving vehicle.
    pub receiver: usize,
    /// What the sender gathered since its previous message: the cells it
    /// sensed, one entry per visit, by default.
    pub cells: P,
    /// The sender's plan point and heading.
    pub path: KnownPath,
}

/// Link model and in-flight messages of payload `P` (cheap to clone: one
/// copy per receiver).
#[derive(Clone, Debug)]
pub struct Comms<P = Arc<Vec<u32>>> {
    /// Steps between exchanges (T_c / T_m).
    pub period: u64,
    delay: u64,
    jitter: u64,
    range: Option<f64>,
    loss: f64,
    rng: Stream,
    blackouts: Vec<super::options::Blackout>,
    in_flight: Vec<Message<P>>,
    /// Messages sent, delivered and dropped so far.
    pub sent: u64,
    /// Messages refused by range or lost.
    pub dropped: u64,
}

impl<P: Clone> Comms<P> {
    /// Forgets every message in flight (a rollout's view of one vehicle,
    /// which cannot know what they carry).
    pub fn clear_in_flight(&mut self) {
        self.in_flight.clear();
    }

    /// A link model drawing from `rng`.
    pub fn new(
        period: u64,
        delay: u64,
        jitter: u64,
        range: Option<f64>,
        loss: f64,
        rng: Stream,
    ) -> Self {
        Self {
            period,
            delay,
            jitter,
            range,
            loss,
            rng,
            blackouts: Vec::new(),
            in_flight: Vec::new(),
            sent: 0,
            dropped: 0,
        }
    }

    /// The link model a scenario's `[comms]` describes (blackouts
    /// included), drawing from `rng`.
    pub fn from_options(c: &super::options::CommsOptions, rng: Stream) -> Self {
        Self::new(c.period, c.delay, c.delay_jitter, c.range, c.loss, rng)
            .with_blackouts(c.blackouts.clone())
    }

    /// With `blackouts`: windows in which messages are lost.
    pub fn with_blackouts(mut self, blackouts: Vec<super::options::Blackout>) -> Self {
        self.blackouts = blackouts;
        self
    }

    /// Queues the broadcast of `sender` at position `pos` to all `positions`.
    pub fn broadcast(
        &mut self,
        now: u64,
        sender: usize,
        pos: Vec2,
        cells: P,
        path: KnownPath,
        positions: &[Vec2],
    ) {
        for (receiver, other) in positions.iter().enumerate() {
            if receiver == sender {
                continue;
            }
            let lost = self.rng.chance(self.loss);
            let extra = if self.jitter > 0 {
                self.rng.below(self.jitter + 1)
            } else {
                0
            };
            let out_of_range = self.range.is_some_and(|r| (other - pos).norm() > r);
            let blacked_out = self.blackouts.iter().any(|b| b.blocks(now, pos, *other));
            self.sent += 1;
            if lost || out_of_range || blacked_out {
                self.dropped += 1;
                continue;
            }
            self.in_flight.push(Message {
                deliver_at: now + self.delay + extra,
                sender,
                receiver,
                cells: cells.clone(),
                path,
            });
        }
    }

    /// Removes and returns the messages due at the start of step `now`, in
    /// the order they were sent.
    pub fn due(&mut self, now: u64) -> Vec<Message<P>> {
        if self.in_flight.is_empty() {
            return Vec::new();
        }
        let (due, keep): (Vec<Message<P>>, Vec<Message<P>>) = std::mem::take(&mut self.in_flight)
            .into_iter()
            .partition(|m| m.deliver_at <= now);
        self.in_flight = keep;
        due
    }
}

/// An ideal channel (no loss, range limit or jitter): every broadcast
/// reaches every other vehicle `delay` steps later, so one message stands
/// for all of them. What it carries is the sender's plan point; its sensed
/// cells are the sender's pending visits (`super::knowledge`).
#[derive(Clone, Debug)]
pub struct IdealChannel {
    delay: u64,
    /// (deliver_at, sender, plan point), in sending order (which, with one
    /// delay for all, is delivery order).
    in_flight: VecDeque<(u64, usize, KnownPath)>,
    /// Messages sent, one per receiver.
    pub sent: u64,
}

impl IdealChannel {
    /// Delivering `delay` steps after sending.
    pub fn new(delay: u64) -> Self {
        Self {
            delay,
            in_flight: VecDeque::new(),
            sent: 0,
        }
    }

    /// `sender` broadcasts `path` at step `now` to the other `n - 1`
    /// vehicles; false when there is nobody to tell.
    pub fn broadcast(&mut self, now: u64, sender: usize, n: usize, path: KnownPath) -> bool {
        self.sent += n.saturating_sub(1) as u64;
        if n > 1 {
            self.in_flight.push_back((now + self.delay, sender, path));
        }
        n > 1
    }

    /// The next message due at step `now` (sender, plan point), oldest first.
    pub fn next_due(&mut self, now: u64) -> Option<(usize, KnownPath)> {
        match self.in_flight.front() {
            Some(&(at, sender, path)) if at <= now => {
                self.in_flight.pop_front();
                Some((sender, path))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> KnownPath {
        KnownPath {
            point: Vec2::zeros(),
            heading: 0.0,
        }
    }

    #[test]
    fn delay_range_and_loss() {
        let pos = [Vec2::zeros(), Vec2::new(10.0, 0.0), Vec2::new(100.0, 0.0)];
        let mut c = Comms::new(5, 3, 0, Some(50.0), 0.0, Stream::derive(0, "c", 0));
        c.broadcast(5, 0, pos[0], Arc::new(vec![1, 2]), path(), &pos);
        assert_eq!(c.sent, 2);
        assert_eq!(c.dropped, 1, "vehicle 2 is out of range");
        assert!(c.due(7).is_empty());
        let d = c.due(8);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].receiver, 1);
        let mut c = Comms::new(5, 0, 0, None, 1.0, Stream::derive(0, "c", 0));
        c.broadcast(5, 0, pos[0], Arc::new(Vec::<u32>::new()), path(), &pos);
        assert_eq!(c.dropped, 2);
        assert!(c.due(100).is_empty());
    }

    #[test]
    fn blackouts_drop_what_is_sent_inside_their_window_and_region() {
        use crate::search::options::Blackout;
        let pos = [Vec2::zeros(), Vec2::new(10.0, 0.0), Vec2::new(100.0, 0.0)];
        let windows = vec![
            Blackout {
                from: 5,
                to: 10,
                region: None,
            },
            Blackout {
                from: 20,
                to: 20,
                region: Some([90.0, -5.0, 110.0, 5.0]),
            },
        ];
        let mut c =
            Comms::new(5, 0, 0, None, 0.0, Stream::derive(0, "c", 0)).with_blackouts(windows);
        for now in [5, 10] {
            c.broadcast(now, 0, pos[0], Arc::new(vec![1u32]), path(), &pos);
        }
        assert_eq!((c.sent, c.dropped), (4, 4), "everywhere, steps 5 and 10");
        c.broadcast(11, 0, pos[0], Arc::new(vec![1u32]), path(), &pos);
        assert_eq!(c.dropped, 4, "after the window");
        assert_eq!(c.due(11).len(), 2);
        // Step 20: only what reaches vehicle 2, inside the region, is lost.
        c.broadcast(20, 0, pos[0], Arc::new(vec![1u32]), path(), &pos);
        assert_eq!(c.dropped, 5);
        let d = c.due(20);
        assert_eq!(d.iter().map(|m| m.receiver).collect::<Vec<_>>(), vec![1]);
        // From inside the region, nothing gets out.
        c.broadcast(20, 2, pos[2], Arc::new(vec![1u32]), path(), &pos);
        assert_eq!(c.dropped, 7);
    }
}
