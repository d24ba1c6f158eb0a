//! What is measured: the inter-neighbour distances |e^i(t)|, their errors,
//! the Lyapunov-like V(t) = sum_i ||e^i(t)| - d|, the first step from which
//! every error stays within a tolerance, the smallest distance between any
//! two members and the collisions (centres closer than 2w); and the bounds
//! of Lemma 2 and Theorem 1 to hold them against.

use std::collections::BTreeSet;

use super::formation::Formation;
use super::sim::SwarmSim;
use super::space::dist;
use super::topology::Topology;

/// Theorem 1's bound on the convergence time,
/// B [beta / eta (sum_i (|e^i(0)| - d) - eta) + 2], for the initial
/// distances `e0`. When the sum is at most eta every member needs at most
/// one more update, and the bracket is taken as 2 (the formula would
/// otherwise go below one window, or negative). For N = 2 this is Lemma 2's
/// bound.
pub fn theorem1_bound(bound: u64, beta: f64, eta: f64, d: f64, e0: &[f64]) -> f64 {
    let excess: f64 = e0.iter().map(|e| e - d).sum();
    bound as f64 * (beta / eta * (excess - eta).max(0.0) + 2.0)
}

/// The smallest distance between two of the `n` members at `x` (flat N x M),
/// calling `close(a, b)` for every pair (a < b) closer than `within`. Sweeps
/// along the first coordinate, so it touches few pairs once members spread.
pub fn sweep_pairs(
    x: &[f64],
    n: usize,
    m: usize,
    within: f64,
    order: &mut Vec<usize>,
    mut close: impl FnMut(usize, usize),
) -> f64 {
    order.clear();
    order.extend(0..n);
    order.sort_by(|&a, &b| x[a * m].total_cmp(&x[b * m]).then(a.cmp(&b)));
    let mut best = f64::INFINITY;
    for (k, &a) in order.iter().enumerate() {
        let pa = &x[a * m..(a + 1) * m];
        for &b in &order[k + 1..] {
            if x[b * m] - pa[0] >= best.max(within) {
                break;
            }
            let s = dist(pa, &x[b * m..(b + 1) * m]);
            best = best.min(s);
            if s < within {
                close(a.min(b), a.max(b));
            }
        }
    }
    best
}

/// Running measurements over a variant.
#[derive(Clone, Debug)]
pub struct Tracker {
    d: f64,
    two_w: f64,
    tolerance: f64,
    /// |e^j(t)| for each follower, updated by [`Tracker::observe`].
    pub distances: Vec<f64>,
    /// Each follower's error at t: ||e^j| - d|, or |e^j - r^j| in formation.
    pub errors: Vec<f64>,
    /// V(t).
    pub v: f64,
    /// max_j ||e^j(t)| - d|.
    pub max_error: f64,
    /// max_j |e^j(t) - r^j| in formation.
    pub formation_error: Option<f64>,
    last_outside: Option<u64>,
    steps_seen: u64,
    /// The smallest distance between any two members so far.
    pub min_pair: f64,
    /// Times a pair came closer than 2w.
    pub collisions: u64,
    colliding: BTreeSet<(usize, usize)>,
    now: BTreeSet<(usize, usize)>,
    scratch: Vec<usize>,
    prev_v: Option<f64>,
    /// Steps at which V(t) rose above V(t-1).
    pub v_rises: u64,
    initial: Option<Vec<f64>>,
}

impl Tracker {
    /// A tracker for N - 1 links.
    pub fn new(links: usize, d: f64, w: f64, tolerance: f64, formation: bool) -> Self {
        Self {
            d,
            two_w: 2.0 * w,
            tolerance,
            distances: vec![0.0; links],
            errors: vec![0.0; links],
            v: 0.0,
            max_error: 0.0,
            formation_error: formation.then_some(0.0),
            last_outside: None,
            steps_seen: 0,
            min_pair: f64::INFINITY,
            collisions: 0,
            colliding: BTreeSet::new(),
            now: BTreeSet::new(),
            scratch: Vec::new(),
            prev_v: None,
            v_rises: 0,
            initial: None,
        }
    }

    /// A tracker for `sim`'s swarm with radius `w` and `tolerance`.
    pub fn for_sim(sim: &SwarmSim, w: f64, tolerance: f64) -> Self {
        let links = sim.members() - 1;
        Self::new(
            links,
            sim.comfortable_distance(),
            w,
            tolerance,
            sim.formation().is_some(),
        )
    }

    /// Measures `sim` at its current step.
    pub fn observe_sim(&mut self, sim: &SwarmSim) {
        self.observe(
            sim.step_index(),
            sim.positions(),
            sim.dimensions(),
            sim.topology(),
            sim.formation(),
        );
    }

    /// d.
    pub fn comfortable_distance(&self) -> f64 {
        self.d
    }

    /// |e^j| at the first step observed (empty before any).
    pub fn initial_distances(&self) -> &[f64] {
        self.initial.as_deref().unwrap_or(&[])
    }

    /// Measures the swarm at step `t` (steps come in order from 0), against
    /// the formation's wanted links r^j if there is one.
    pub fn observe(
        &mut self,
        t: u64,
        x: &[f64],
        m: usize,
        topo: &Topology,
        formation: Option<&Formation>,
    ) {
        let n = topo.len();
        self.v = 0.0;
        self.max_error = 0.0;
        let mut fmax = 0.0f64;
        for (k, (p, j)) in topo.links().enumerate() {
            let (xp, xj) = (&x[p * m..(p + 1) * m], &x[j * m..(j + 1) * m]);
            let e = dist(xp, xj);
            let de = (e - self.d).abs();
            self.distances[k] = e;
            self.v += de;
            self.max_error = self.max_error.max(de);
            self.errors[k] = match formation {
                Some(f) => {
                    let z = (0..m)
                        .zip(f.link(j))
                        .map(|(c, r)| (xp[c] - xj[c] - r).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    fmax = fmax.max(z);
                    z
                }
                None => de,
            };
        }
        if self.formation_error.is_some() {
            self.formation_error = Some(fmax);
        }
        if self.initial.is_none() {
            self.initial = Some(self.distances.clone());
        }
        if self
            .errors
            .iter()
            .any(|&e| e.is_nan() || e > self.tolerance)
        {
            self.last_outside = Some(t);
        }
        self.steps_seen = t;
        if let Some(prev) = self.prev_v {
            if self.v > prev {
                self.v_rises += 1;
            }
        }
        self.prev_v = Some(self.v);
        let now = &mut self.now;
        now.clear();
        let closest = sweep_pairs(x, n, m, self.two_w, &mut self.scratch, |a, b| {
            now.insert((a, b));
        });
        self.min_pair = self.min_pair.min(closest);
        self.collisions += self.now.difference(&self.colliding).count() as u64;
        std::mem::swap(&mut self.colliding, &mut self.now);
    }

    /// The first step from which every error has stayed within the
    /// tolerance up to the last step observed, if the last step is within it.
    pub fn convergence_step(&self) -> Option<u64> {
        match self.last_outside {
            None => Some(0),
            Some(t) if t < self.steps_seen => Some(t + 1),
            Some(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::topology::TopologyShape;

    #[test]
    fn bound_matches_the_formula() {
        // B = 3, beta = 2, eta = 0.5: 3 [4 (1.5 + 0.5 - 0.5) + 2] = 24.
        assert_eq!(theorem1_bound(3, 2.0, 0.5, 1.0, &[2.5, 1.5]), 24.0);
        // The sum at most eta: one window of updates after the first.
        assert_eq!(theorem1_bound(3, 2.0, 0.5, 1.0, &[1.2]), 6.0);
    }

    #[test]
    fn sweep_finds_the_closest_pair_and_every_close_one() {
        let mut rng = crate::rng::Stream::derive(1, "t", 0);
        for m in 1..=3 {
            let n = 60;
            let x: Vec<f64> = (0..n * m).map(|_| rng.range(0.0, 10.0)).collect();
            let mut brute = f64::INFINITY;
            let mut close = BTreeSet::new();
            for a in 0..n {
                for b in a + 1..n {
                    let s = dist(&x[a * m..(a + 1) * m], &x[b * m..(b + 1) * m]);
                    brute = brute.min(s);
                    if s < 0.8 {
                        close.insert((a, b));
                    }
                }
            }
            let mut found = BTreeSet::new();
            let best = sweep_pairs(&x, n, m, 0.8, &mut Vec::new(), |a, b| {
                found.insert((a, b));
            });
            assert_eq!(best, brute);
            assert_eq!(found, close);
        }
    }

    #[test]
    fn convergence_is_from_the_last_excursion_and_collisions_count_onsets() {
        let topo = Topology::new(TopologyShape::Line, 2, None).unwrap();
        let mut tr = Tracker::new(1, 1.0, 0.2, 1e-6, false);
        let frames: [[f64; 2]; 6] = [
            [0.0, 3.0],
            [0.0, 1.0],
            [0.0, 0.3],
            [0.0, 1.0],
            [0.0, 0.2],
            [0.0, 1.0],
        ];
        for (t, f) in frames.iter().enumerate() {
            tr.observe(t as u64, f, 1, &topo, None);
        }
        assert_eq!(tr.convergence_step(), Some(5));
        assert_eq!(tr.collisions, 2);
        assert!((tr.min_pair - 0.2).abs() < 1e-12);
        assert_eq!(tr.v_rises, 2);
        tr.observe(6, &[0.0, 2.0], 1, &topo, None);
        assert_eq!(tr.convergence_step(), None);
    }
}
