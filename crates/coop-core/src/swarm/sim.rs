//! One swarm variant, time index by time index (eq. 15 in M dimensions).
//!
//! At each t, from the positions x(t) and their history:
//! 1. member 1 moves along its path (stationary by default);
//! 2. each follower j reads its proximity sensor: if its parent p is within
//!    epsilon, it now knows x^p(t) (real time);
//! 3. if t is in T^j, j reads its neighbour-position sensor, x^p(tau(t)),
//!    and keeps whichever of that and its last proximity reading is newer,
//!    then moves by g(|x^p_known - x^j(t)| - d) along the unit vector towards
//!    x^p_known (in formation: by g(|z|) along z = x^p_known - r^j - x^j(t));
//! 4. every move is applied at once, giving x(t+1).
//!
//! Decisions read only x(t) and older positions, so the member order in which
//! they are computed cannot change the result.

use super::formation::{Formation, FormationShape};
use super::initial::{self, Generator, Walk};
use super::leader::LeaderPath;
use super::options::SwarmOptions;
use super::schedule::{Asynchrony, Schedule};
use super::space::{at, dist};
use super::stepfn::StepFunction;
use super::topology::Topology;

/// What a follower last learnt of its parent's position.
#[derive(Clone, Debug)]
struct Known {
    time: Option<u64>,
    pos: Vec<f64>,
    by_proximity: bool,
}

/// A swarm variant in progress.
#[derive(Clone, Debug)]
pub struct SwarmSim {
    m: usize,
    d: f64,
    eps: f64,
    topo: Topology,
    g: StepFunction,
    timing: Asynchrony,
    formation: Option<Formation>,
    leader: LeaderPath,
    schedules: Vec<Schedule>,
    known: Vec<Known>,
    /// x(0), x(1), ..., x(t), each N x M.
    history: Vec<f64>,
    t: u64,
    updates: u64,
    proximity_updates: u64,
    max_delay: u64,
}

impl SwarmSim {
    /// Variant `variant` of the checked scenario `o` under master seed `seed`.
    pub fn new(o: &SwarmOptions, variant: &str, seed: u64) -> Self {
        let s = &o.swarm;
        let (n, m) = (s.members as usize, s.dimensions as usize);
        let d = s.comfortable_distance;
        let v = &o.variants[variant];
        let topo = o
            .build_topology()
            .expect("the topology was checked at load");
        let formation = o
            .build_formation(&topo)
            .map(|f| f.expect("the formation was checked at load"));
        let leader = LeaderPath::new(&o.leader);
        let g = StepFunction::new(v.step, v.beta, v.eta, v.gain)
            .expect("the step function was checked at load");
        let timing = Asynchrony::from_mode(v.asynchrony, v.bound, v.delay_scale);
        let start = o.leader_start();
        let x0 = match (&o.initial.generator, &o.initial.positions) {
            (Generator::Given, Some(p)) => p.concat(),
            _ => {
                let mut spread = o.initial.spread_deg.to_radians();
                if let Some(f) = o
                    .formation
                    .as_ref()
                    .filter(|f| f.shape == FormationShape::V)
                {
                    // Keep each arm's members on their own side of the V.
                    spread = spread.min(f.half_angle_deg.to_radians() / 2.0);
                }
                let walk = Walk {
                    spacing: o.initial.spacing,
                    spread,
                };
                let behind: Option<Vec<f64>> = leader
                    .first_direction(&start)
                    .map(|u| u.iter().map(|x| -x).collect());
                initial::walk(
                    &walk,
                    &topo,
                    m,
                    d,
                    &start,
                    behind.as_deref(),
                    formation.as_ref(),
                    seed,
                )
            }
        };
        let schedules = (0..n).map(|i| Schedule::new(timing, seed, i)).collect();
        let known = vec![
            Known {
                time: None,
                pos: vec![0.0; m],
                by_proximity: false,
            };
            n
        ];
        Self {
            m,
            d,
            eps: s.sensor_range,
            topo,
            g,
            timing,
            formation,
            leader,
            schedules,
            known,
            history: x0,
            t: 0,
            updates: 0,
            proximity_updates: 0,
            max_delay: 0,
        }
    }

    /// t: steps completed so far.
    pub fn step_index(&self) -> u64 {
        self.t
    }

    /// d.
    pub fn comfortable_distance(&self) -> f64 {
        self.d
    }

    /// M.
    pub fn dimensions(&self) -> usize {
        self.m
    }

    /// N.
    pub fn members(&self) -> usize {
        self.topo.len()
    }

    /// The topology.
    pub fn topology(&self) -> &Topology {
        &self.topo
    }

    /// The formation, if any.
    pub fn formation(&self) -> Option<&Formation> {
        self.formation.as_ref()
    }

    /// The step function.
    pub fn step_function(&self) -> &StepFunction {
        &self.g
    }

    /// The timing model.
    pub fn timing(&self) -> Asynchrony {
        self.timing
    }

    /// Member 1's motion.
    pub fn leader(&self) -> &LeaderPath {
        &self.leader
    }

    /// x(t), N x M.
    pub fn positions(&self) -> &[f64] {
        self.positions_at(self.t)
    }

    /// x(k) for k <= t, N x M.
    pub fn positions_at(&self, k: u64) -> &[f64] {
        let nm = self.topo.len() * self.m;
        let b = k as usize * nm;
        &self.history[b..b + nm]
    }

    /// Position updates made so far (moves at t in T^j).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Updates that used a proximity reading rather than the delayed one.
    pub fn proximity_updates(&self) -> u64 {
        self.proximity_updates
    }

    /// The largest t - tau drawn so far.
    pub fn max_delay(&self) -> u64 {
        self.max_delay
    }

    /// Advances one time index.
    pub fn step(&mut self) {
        let (n, m, t) = (self.topo.len(), self.m, self.t);
        let nm = n * m;
        let base = t as usize * nm;
        let mut next = self.history[base..base + nm].to_vec();
        self.leader.advance(&mut next[..m]);
        let cur = &self.history[base..base + nm];
        let mut z = vec![0.0; m];
        for j in 1..n {
            let p = self.topo.parent(j).expect("followers have a parent");
            let (xp, xj) = (at(cur, m, p), at(cur, m, j));
            let known = &mut self.known[j];
            if dist(xp, xj) <= self.eps {
                known.time = Some(t);
                known.pos.copy_from_slice(xp);
                known.by_proximity = true;
            }
            let sched = &mut self.schedules[j];
            if !sched.updates_at(t) {
                continue;
            }
            let tau = sched.update(t);
            self.max_delay = self.max_delay.max(t - tau);
            if !matches!(known.time, Some(k) if k >= tau) {
                let b = tau as usize * nm + p * m;
                known.time = Some(tau);
                known.pos.copy_from_slice(&self.history[b..b + m]);
                known.by_proximity = false;
            }
            self.updates += 1;
            self.proximity_updates += u64::from(known.by_proximity);
            for k in 0..m {
                z[k] = known.pos[k] - xj[k];
            }
            if let Some(f) = &self.formation {
                z.iter_mut().zip(f.link(j)).for_each(|(z, r)| *z -= r);
            }
            let len = z.iter().map(|v| v * v).sum::<f64>().sqrt();
            let err = if self.formation.is_some() {
                len
            } else {
                len - self.d
            };
            let step = self.g.apply(err);
            if len > 0.0 {
                for k in 0..m {
                    next[j * m + k] = xj[k] + step * z[k] / len;
                }
            } else if self.formation.is_none() {
                // On top of the known position, with no direction to back off
                // along: back off along the first axis.
                next[j * m] = xj[0] + step;
            }
        }
        self.history.extend_from_slice(&next);
        self.t += 1;
    }

    /// Every position so far, as [N, t+1, M] row-major.
    pub fn trajectories(&self) -> Vec<f64> {
        let (n, m) = (self.topo.len(), self.m);
        let len = self.t as usize + 1;
        let mut out = vec![0.0; n * len * m];
        for k in 0..len {
            for i in 0..n {
                let src = (k * n + i) * m;
                let dst = (i * len + k) * m;
                out[dst..dst + m].copy_from_slice(&self.history[src..src + m]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    fn load(extra: &str) -> SwarmOptions {
        let text = format!(
            "kind = \"swarm\"\nsteps = 10\n{extra}\n[variants.a]\nasynchrony = \"synchronous\"\n"
        );
        match Scenario::load(&text, &[]).unwrap() {
            Scenario::Swarm(o) => o,
            _ => unreachable!(),
        }
    }

    #[test]
    fn two_members_follow_eq_15_exactly() {
        // g_f with beta 2 (gain 0.75), eta 0.5: from 3 away, steps of
        // 0.75 (3 - 1) = 1.5 to 1.5 away, then exactly d.
        let o = load(
            "[swarm]\nmembers = 2\ndimensions = 2\n[initial]\ngenerator = \"given\"\n\
             positions = [[0.0, 0.0], [3.0, 0.0]]",
        );
        let mut s = SwarmSim::new(&o, "a", 0);
        s.step();
        assert_eq!(s.positions(), [0.0, 0.0, 1.5, 0.0]);
        s.step();
        assert_eq!(s.positions(), [0.0, 0.0, 1.0, 0.0]);
        s.step();
        assert_eq!(s.positions(), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(s.updates(), 3);
    }

    #[test]
    fn a_chain_settles_at_d_link_by_link() {
        // Member 2 sits still 1 from member 1 while member 3 chases it; with
        // B = 1 nothing is delayed, so member 3 lands on d exactly.
        let o = load(
            "[swarm]\nmembers = 3\ndimensions = 1\nsensor_range = 0.9\n[initial]\n\
             generator = \"given\"\npositions = [[0.0], [1.01], [4.0]]",
        );
        let mut s = SwarmSim::new(&o, "a", 0);
        for _ in 0..20 {
            s.step();
        }
        let x = s.positions();
        assert!(
            (x[1] - 1.0).abs() < 1e-12 && (x[2] - 2.0).abs() < 1e-12,
            "{x:?}"
        );
        assert_eq!(s.proximity_updates(), 0);
    }

    #[test]
    fn inside_epsilon_the_real_time_reading_replaces_the_delayed_one() {
        // Member 1 closes in on member 2 at 0.1 per step; member 2's
        // neighbour readings are up to 5 steps old, but whenever member 1 is
        // within epsilon it steps to exactly d from where member 1 is now
        // (a stale reading would leave it closer).
        let o = load(
            "[swarm]\nmembers = 2\ndimensions = 1\nsensor_range = 0.9\n[initial]\n\
             generator = \"given\"\npositions = [[0.0], [1.2]]\n[leader]\n\
             motion = \"velocity\"\nvelocity = [0.1]\n[variants.b]\nbound = 6\neta = 1.0",
        );
        let mut s = SwarmSim::new(&o, "b", 5);
        for _ in 0..200 {
            s.step();
        }
        assert!(s.proximity_updates() > 10, "{}", s.proximity_updates());
        let mut checked = 0;
        for t in 0..200 {
            let (x, next) = (s.positions_at(t), s.positions_at(t + 1));
            if x[1] - x[0] <= 0.9 && next[1] != x[1] {
                assert!(
                    (next[1] - (x[0] + 1.0)).abs() < 1e-12,
                    "t = {t}: {x:?} -> {next:?}"
                );
                checked += 1;
            }
        }
        assert!(checked > 10);
    }

    #[test]
    fn same_seed_same_run() {
        let text = "kind = \"swarm\"\nsteps = 50\n[variants.p]\nbound = 4\n";
        let Scenario::Swarm(o) = Scenario::load(text, &[]).unwrap() else {
            unreachable!()
        };
        let run = |seed| {
            let mut s = SwarmSim::new(&o, "p", seed);
            for _ in 0..50 {
                s.step();
            }
            s.trajectories()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
