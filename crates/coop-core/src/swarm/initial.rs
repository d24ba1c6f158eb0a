//! Initial positions "appropriate for the topology" (section 5): a seeded
//! random walk out along the communication tree.
//!
//! Every follower is placed from its parent by one step of length
//! U(spacing_min, spacing_max) d in a direction that deviates at most
//! `spread` from its branch's direction:
//!
//! - The branch directions are a radial tree layout in a random plane of
//!   R^M (for M = 1, the line): the members that follow one member split its
//!   wedge of directions in proportion to their subtrees' leaf counts, and
//!   each step deviates at most a quarter of its wedge, so siblings leave
//!   their parent at least a quarter of their two wedges apart. Member 1's
//!   wedge is the whole circle, or the half behind it when it moves, so a
//!   mobile swarm trails its leader. A line gets one random direction, and
//!   its walk is monotone along it: non-neighbours are at least
//!   2 spacing_min d cos(spread) apart, not just d.
//! - In a formation, the branch direction of each member is the direction of
//!   its place in the formation.
//!
//! Last, if any pair (neighbours or not) is closer than spacing_min d, the
//! whole layout is scaled about member 1 until none is, so every initial
//! distance exceeds d (section 5's assumption) and non-neighbours start at
//! least as far apart as neighbours. Followers then move towards their
//! parents from the outside in, along their own branch, and do not cross.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use super::formation::Formation;
use super::space::{dist, random_unit};
use super::topology::Topology;
use crate::rng::Stream;

/// How initial positions are made.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Generator {
    /// The seeded random walk along the topology (see `swarm::initial`).
    #[default]
    Walk,
    /// `positions`, as given.
    Given,
}

/// The walk's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walk {
    /// Step lengths, multiples of d: [min, max], 1 < min <= max.
    pub spacing: [f64; 2],
    /// Largest deviation of a step from its branch direction, radians.
    pub spread: f64,
}

/// Why the walk cannot lay out a topology.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// In 1-D a member has more followers than there are free directions.
    #[error("in 1 dimension member {member} can lead at most {max} follower(s), but leads {got}")]
    OneDimension {
        /// The member, 1-based.
        member: usize,
        /// Followers allowed.
        max: usize,
        /// Followers it has.
        got: usize,
    },
    /// Two followers of one member would leave it too close together.
    #[error(
        "members {a} and {b} both follow member {parent} and would leave it only {sep_deg:.2} \
         degrees apart, {dist:.4} apart at the comfortable distance d, within 2w = {two_w}: \
         use a less bushy tree or a larger d / w"
    )]
    Siblings {
        /// The parent, 1-based.
        parent: usize,
        /// One follower, 1-based.
        a: usize,
        /// The other, 1-based.
        b: usize,
        /// Their smallest angular separation, degrees.
        sep_deg: f64,
        /// Their distance at d from the parent.
        dist: f64,
        /// 2w.
        two_w: f64,
    },
}

/// (centre angle, width) of each member's wedge of directions, radians.
fn wedges(topo: &Topology, mobile: bool) -> Vec<(f64, f64)> {
    let n = topo.len();
    let mut leaves = vec![1usize; n];
    for &i in topo.order().iter().rev() {
        if !topo.children(i).is_empty() {
            leaves[i] = topo.children(i).iter().map(|&c| leaves[c]).sum();
        }
    }
    let mut w = vec![(0.0, if mobile { PI } else { TAU }); n];
    for &i in topo.order() {
        let (c, width) = w[i];
        let total = leaves[i] as f64;
        let mut lo = c - width / 2.0;
        for &ch in topo.children(i) {
            let cw = width * leaves[ch] as f64 / total;
            w[ch] = (lo + cw / 2.0, cw);
            lo += cw;
        }
    }
    w
}

/// The largest deviation of a step in a wedge of `width`.
fn jitter(spread: f64, width: f64) -> f64 {
    spread.min(width / 4.0)
}

/// Checks that the walk can lay out `topo` in M = `m` dimensions with no two
/// followers of one member closer than 2`w` at the comfortable distance `d`.
/// (Formations place followers themselves; see [`Formation::new`].)
pub fn check(
    topo: &Topology,
    m: usize,
    d: f64,
    w: f64,
    spread: f64,
    mobile: bool,
) -> Result<(), LayoutError> {
    if m == 1 {
        for i in 0..topo.len() {
            let max = match (i, mobile) {
                (0, false) => 2,
                _ => 1,
            };
            let got = topo.children(i).len();
            if got > max {
                return Err(LayoutError::OneDimension {
                    member: i + 1,
                    max,
                    got,
                });
            }
        }
        return Ok(());
    }
    let wd = wedges(topo, mobile);
    for i in 0..topo.len() {
        let ch = topo.children(i);
        if ch.len() < 2 {
            continue;
        }
        let full_circle = i == 0 && !mobile;
        let pairs = ch.len() - usize::from(!full_circle || ch.len() == 2);
        for k in 0..pairs {
            let (a, b) = (ch[k], ch[(k + 1) % ch.len()]);
            let (wa, wb) = (wd[a].1, wd[b].1);
            let sep = ((wa + wb) / 2.0 - jitter(spread, wa) - jitter(spread, wb)).min(PI);
            let at_d = 2.0 * d * (sep / 2.0).sin();
            if at_d <= 2.0 * w {
                return Err(LayoutError::Siblings {
                    parent: i + 1,
                    a: a + 1,
                    b: b + 1,
                    sep_deg: sep.to_degrees(),
                    dist: at_d,
                    two_w: 2.0 * w,
                });
            }
        }
    }
    Ok(())
}

/// Where the walk puts everyone: flat N x M positions with member 1 at
/// `origin`. `behind` is the unit direction the swarm should trail in (the
/// reverse of a mobile leader's first move), `formation` the formation, if
/// any. The draws come from the stream `("swarm/initial", 0)` of `seed` only.
#[allow(clippy::too_many_arguments)] // each argument is a separate, checked scenario value
pub fn walk(
    walk: &Walk,
    topo: &Topology,
    m: usize,
    d: f64,
    origin: &[f64],
    behind: Option<&[f64]>,
    formation: Option<&Formation>,
    seed: u64,
) -> Vec<f64> {
    let n = topo.len();
    let mut rng = Stream::derive(seed, "swarm/initial", 0);
    let a1 = match behind {
        Some(b) => b.to_vec(),
        None => random_unit(&mut rng, m, &[]),
    };
    let a2 = (m >= 2).then(|| random_unit(&mut rng, m, &[&a1]));
    let wd = wedges(topo, behind.is_some());
    let mut x = vec![0.0; n * m];
    x[..m].copy_from_slice(origin);
    for &j in &topo.order()[1..] {
        let p = topo.parent(j).expect("followers have a parent");
        let (centre, max_dev): (Vec<f64>, f64) = match (formation, &a2) {
            (Some(f), _) => (f.dir(j).to_vec(), walk.spread),
            (None, None) => {
                let sign = if topo.arm(j) == 0 { 1.0 } else { -1.0 };
                (a1.iter().map(|v| sign * v).collect(), 0.0)
            }
            (None, Some(a2)) => {
                let (phi, width) = wd[j];
                let c = (0..m)
                    .map(|k| phi.cos() * a1[k] + phi.sin() * a2[k])
                    .collect();
                (c, jitter(walk.spread, width))
            }
        };
        let dev = if m >= 2 { max_dev * rng.uniform() } else { 0.0 };
        let side = if m >= 2 {
            random_unit(&mut rng, m, &[&centre])
        } else {
            vec![0.0]
        };
        let len = d * rng.range(walk.spacing[0], walk.spacing[1]);
        for k in 0..m {
            let u = dev.cos() * centre[k] + dev.sin() * side[k];
            x[j * m + k] = x[p * m + k] + len * u;
        }
    }
    let want = walk.spacing[0] * d;
    let closest = min_pair(&x, n, m);
    if closest > 0.0 && closest < want {
        let k = want / closest * (1.0 + 1e-9);
        for j in 1..n {
            for c in 0..m {
                x[j * m + c] = origin[c] + k * (x[j * m + c] - origin[c]);
            }
        }
    }
    x
}

/// The smallest distance between any two of the `n` points (infinite for n < 2).
pub fn min_pair(x: &[f64], n: usize, m: usize) -> f64 {
    let mut best = f64::INFINITY;
    for a in 0..n {
        for b in a + 1..n {
            best = best.min(dist(&x[a * m..(a + 1) * m], &x[b * m..(b + 1) * m]));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::topology::TopologyShape;

    const WALK: Walk = Walk {
        spacing: [1.5, 3.0],
        spread: 0.5,
    };

    #[test]
    fn lines_are_monotone_and_spaced() {
        for m in 1..=4 {
            for seed in 0..50 {
                let topo = Topology::new(TopologyShape::Line, 8, None).unwrap();
                let x = walk(&WALK, &topo, m, 1.0, &vec![0.0; m], None, None, seed);
                let b: Vec<f64> = (0..m).map(|k| x[m + k]).collect();
                for j in 1..8 {
                    let s = dist(&x[(j - 1) * m..j * m], &x[j * m..(j + 1) * m]);
                    assert!((1.5..=3.0 + 1e-9).contains(&s), "link {j}: {s}");
                    let proj: f64 = (0..m)
                        .map(|k| (x[j * m + k] - x[(j - 1) * m + k]) * b[k])
                        .sum();
                    assert!(proj > 0.0);
                }
                assert!(min_pair(&x, 8, m) >= 1.5 - 1e-9);
            }
        }
    }

    #[test]
    fn same_seed_same_layout() {
        let topo = Topology::new(TopologyShape::V, 7, None).unwrap();
        let a = walk(&WALK, &topo, 3, 2.0, &[1.0, 2.0, 3.0], None, None, 4);
        let b = walk(&WALK, &topo, 3, 2.0, &[1.0, 2.0, 3.0], None, None, 4);
        let c = walk(&WALK, &topo, 3, 2.0, &[1.0, 2.0, 3.0], None, None, 5);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(&a[..3], [1.0, 2.0, 3.0]);
    }

    #[test]
    fn bushy_trees_are_spread_until_every_pair_is_far_enough() {
        let parents: Vec<u64> = (2..=13).map(|j| if j <= 7 { 1 } else { j - 6 }).collect();
        let topo = Topology::new(TopologyShape::Tree, 13, Some(&parents)).unwrap();
        check(&topo, 2, 1.0, 0.1, 0.5, false).unwrap();
        for seed in 0..20 {
            let x = walk(&WALK, &topo, 2, 1.0, &[0.0, 0.0], None, None, seed);
            assert!(min_pair(&x, 13, 2) >= 1.5 - 1e-9);
        }
    }

    #[test]
    fn a_mobile_leader_is_trailed() {
        let topo = Topology::new(TopologyShape::Tree, 6, Some(&[1, 1, 1, 2, 3])).unwrap();
        let behind = [-1.0, 0.0];
        for seed in 0..20 {
            let x = walk(&WALK, &topo, 2, 1.0, &[0.0, 0.0], Some(&behind), None, seed);
            assert!((1..6).all(|j| x[2 * j] < 0.0), "{x:?}");
        }
    }

    #[test]
    fn impossible_layouts_are_refused() {
        let star = Topology::new(TopologyShape::Tree, 4, Some(&[1, 1, 1])).unwrap();
        assert!(matches!(
            check(&star, 1, 1.0, 0.1, 0.5, false),
            Err(LayoutError::OneDimension {
                member: 1,
                max: 2,
                got: 3
            })
        ));
        let v = Topology::new(TopologyShape::V, 5, None).unwrap();
        check(&v, 1, 1.0, 0.1, 0.5, false).unwrap();
        assert!(check(&v, 1, 1.0, 0.1, 0.5, true).is_err());
        let parents: Vec<u64> = vec![1; 80];
        let big = Topology::new(TopologyShape::Tree, 81, Some(&parents)).unwrap();
        let e = check(&big, 2, 1.0, 0.1, 0.5, false).unwrap_err();
        assert!(matches!(e, LayoutError::Siblings { parent: 1, .. }), "{e}");
        check(&big, 2, 1.0, 0.01, 0.5, false).unwrap();
    }
}
