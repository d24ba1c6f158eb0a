//! When each member updates (the set T^i) and how old its neighbour-position
//! reading is (tau^i_j(t)), drawn from the member's own seeded stream.
//!
//! - Synchronous: every member updates at every t with tau = t.
//! - Partial asynchronism (Assumption 2) with bound B: the first update falls
//!   in {0, ..., B-1} and each gap to the next is uniform in {1, ..., B}, so
//!   every window {t, ..., t+B-1} holds an update (2a); each delay t - tau is
//!   uniform in {0, ..., B-1}, then raised to the previous tau if smaller, so
//!   t - B < tau <= t (2b) and tau never decreases.
//! - Total asynchronism (Assumption 1) with scale a: at an update at t, the
//!   delay is uniform in {0, ..., D(t)} and the gap to the next update in
//!   {1, ..., D(t)+1}, with D(t) = floor(a sqrt(t+1)). Both grow without
//!   bound, yet T^i is infinite and tau(t) >= t - a sqrt(t+1) still tends to
//!   infinity, so old information is purged.

use serde::{Deserialize, Serialize};

use crate::rng::Stream;

/// Which timing model for T^i and tau.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum AsynchronyMode {
    /// Every member updates at every t with current information.
    Synchronous,
    /// Assumption 2 with bound `bound`.
    Partial,
    /// Assumption 1, delays growing like `delay_scale` sqrt(t).
    Total,
}

/// Which of the three timing models, with its parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Asynchrony {
    /// Every member at every step, no delay.
    Synchronous,
    /// Assumption 2 with bound B >= 1.
    Partial {
        /// B.
        bound: u64,
    },
    /// Assumption 1 with delays growing like `scale` sqrt(t).
    Total {
        /// a > 0.
        scale: f64,
    },
}

impl Asynchrony {
    /// From a variant's settings.
    pub fn from_mode(mode: AsynchronyMode, bound: u64, scale: f64) -> Self {
        match mode {
            AsynchronyMode::Synchronous => Asynchrony::Synchronous,
            AsynchronyMode::Partial => Asynchrony::Partial { bound },
            AsynchronyMode::Total => Asynchrony::Total { scale },
        }
    }

    /// The B of Assumption 2 that this timing satisfies (1 when synchronous),
    /// or `None` under total asynchronism.
    pub fn partial_bound(&self) -> Option<u64> {
        match *self {
            Asynchrony::Synchronous => Some(1),
            Asynchrony::Partial { bound } => Some(bound),
            Asynchrony::Total { .. } => None,
        }
    }
}

/// One member's update times and delays, drawn as the run goes.
#[derive(Clone, Debug)]
pub struct Schedule {
    mode: Asynchrony,
    rng: Stream,
    next: u64,
    last_tau: Option<u64>,
}

impl Schedule {
    /// Member `member`'s schedule under master `seed`. The stream does not
    /// depend on the variant, so variants with the same timing settings see
    /// the same T^i and tau (common random numbers).
    pub fn new(mode: Asynchrony, seed: u64, member: usize) -> Self {
        let mut rng = Stream::derive(seed, "swarm/schedule", member as u64);
        let next = match mode {
            Asynchrony::Synchronous => 0,
            Asynchrony::Partial { bound } => rng.below(bound),
            Asynchrony::Total { scale } => rng.below(1 + max_delay(scale, 0)),
        };
        Self {
            mode,
            rng,
            next,
            last_tau: None,
        }
    }

    /// Whether t is in T^i.
    #[inline]
    pub fn updates_at(&self, t: u64) -> bool {
        t == self.next
    }

    /// The update at `t` (which must be in T^i): returns tau(t) and draws the
    /// next update time.
    pub fn update(&mut self, t: u64) -> u64 {
        debug_assert_eq!(t, self.next);
        let (delay, gap) = match self.mode {
            Asynchrony::Synchronous => (0, 1),
            Asynchrony::Partial { bound } => (self.rng.below(bound), 1 + self.rng.below(bound)),
            Asynchrony::Total { scale } => {
                let dmax = max_delay(scale, t);
                (self.rng.below(dmax + 1), 1 + self.rng.below(dmax + 1))
            }
        };
        let tau = t.saturating_sub(delay).max(self.last_tau.unwrap_or(0));
        self.last_tau = Some(tau);
        self.next = t.saturating_add(gap);
        tau
    }
}

/// D(t) = floor(a sqrt(t + 1)), capped so that D + 1 cannot overflow.
fn max_delay(scale: f64, t: u64) -> u64 {
    let d = (scale * ((t as f64) + 1.0).sqrt()).floor();
    if d.is_finite() && d > 0.0 {
        d.min(1e15) as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(mode: Asynchrony, member: usize, steps: u64) -> Vec<(u64, u64)> {
        let mut s = Schedule::new(mode, 11, member);
        let mut out = Vec::new();
        for t in 0..steps {
            if s.updates_at(t) {
                out.push((t, s.update(t)));
            }
        }
        out
    }

    #[test]
    fn partial_asynchrony_meets_assumption_2() {
        for bound in [1u64, 2, 3, 7] {
            for member in 0..20 {
                let ups = trace(Asynchrony::Partial { bound }, member, 500);
                assert!(ups[0].0 < bound);
                let mut last_tau = 0;
                for w in ups.windows(2) {
                    assert!(w[1].0 - w[0].0 <= bound, "gap over B: {w:?}");
                }
                for &(t, tau) in &ups {
                    assert!(tau <= t && t < tau + bound, "t={t} tau={tau} B={bound}");
                    assert!(tau >= last_tau);
                    last_tau = tau;
                }
                assert!(500 - ups.last().unwrap().0 <= bound);
            }
        }
    }

    #[test]
    fn partial_asynchrony_uses_the_whole_window() {
        let ups: Vec<_> = (0..30)
            .flat_map(|i| trace(Asynchrony::Partial { bound: 4 }, i, 400))
            .collect();
        let max_delay = ups.iter().map(|&(t, tau)| t - tau).max().unwrap();
        assert_eq!(max_delay, 3);
        let gaps: Vec<u64> = trace(Asynchrony::Partial { bound: 4 }, 0, 400)
            .windows(2)
            .map(|w| w[1].0 - w[0].0)
            .collect();
        assert!(gaps.contains(&1) && gaps.contains(&4));
    }

    #[test]
    fn synchronous_has_no_delay() {
        let ups = trace(Asynchrony::Synchronous, 3, 50);
        assert_eq!(ups, (0..50).map(|t| (t, t)).collect::<Vec<_>>());
    }

    #[test]
    fn total_asynchrony_has_growing_delays_and_growing_tau() {
        let ups = trace(Asynchrony::Total { scale: 1.0 }, 2, 20_000);
        let early = ups.iter().filter(|u| u.0 < 1000).map(|u| u.0 - u.1).max();
        let late = ups.iter().filter(|u| u.0 > 10_000).map(|u| u.0 - u.1).max();
        assert!(late > early, "{early:?} {late:?}");
        assert!(late.unwrap() > 40);
        let mut last = 0;
        for &(t, tau) in &ups {
            assert!(tau >= last && tau <= t);
            assert!(tau as f64 >= t as f64 - ((t + 1) as f64).sqrt() - 1.0);
            last = tau;
        }
        assert!(ups.last().unwrap().1 > 19_500);
    }

    #[test]
    fn same_seed_same_schedule() {
        let a = trace(Asynchrony::Partial { bound: 5 }, 4, 300);
        let b = trace(Asynchrony::Partial { bound: 5 }, 4, 300);
        let c = trace(Asynchrony::Partial { bound: 5 }, 5, 300);
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
