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
//! bit-for-bit those of per-vehicle maps (tests/knowledge.rs).
//!
//! Any other channel, or a decaying map, keeps one dense map per vehicle.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::map::{Grid, GridGeometry, LearningMap, SearchMap};

/// A fast hasher for cell indices (multiplicative, not DoS-resistant:
/// the keys are our own).
#[derive(Default, Clone, Copy)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.0 = u64::from(i).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// Cell index -> number of visits.
pub type CellCounts = HashMap<u32, u16, BuildHasherDefault<CellHasher>>;

/// A vehicle's own knowledge.
#[derive(Clone, Debug)]
pub enum OwnMap {
    /// A dense map of everything the vehicle knows.
    Dense(Grid),
    /// The vehicle's visits not yet delivered to the others.
    Pending(CellCounts),
}

/// The shared part of the team's knowledge, in shared mode.
#[derive(Clone, Debug)]
pub struct SharedMap {
    /// Every delivered visit applied.
    pub base: Grid,
    /// Per cell: how many vehicles hold pending visits of it.
    pub holders: Vec<u16>,
}

impl SharedMap {
    /// Records one visit of `cell` by the vehicle holding `pending`.
    pub fn sense(&mut self, pending: &mut CellCounts, cell: u32) {
        let n = pending.entry(cell).or_insert(0);
        if *n == 0 {
            self.holders[cell as usize] += 1;
        }
        *n = n.saturating_add(1);
    }

    /// Applies a delivered message of `cells` from the vehicle holding `pending`.
    pub fn deliver(&mut self, pending: &mut CellCounts, cells: &[u32]) {
        for &c in cells {
            self.base.visit(c as usize);
            if let Some(n) = pending.get_mut(&c) {
                *n -= 1;
                if *n == 0 {
                    pending.remove(&c);
                    self.holders[c as usize] -= 1;
                }
            }
        }
    }
}

/// A vehicle's map as the planner reads it.
#[derive(Clone, Copy)]
pub enum KnownMap<'a> {
    /// Its own dense map.
    Dense(&'a Grid),
    /// The shared map with its pending visits on top.
    Shared {
        /// The shared part.
        shared: &'a SharedMap,
        /// The vehicle's pending visits.
        pending: &'a CellCounts,
    },
}

impl<'a> KnownMap<'a> {
    /// The view of `own` (with `shared` in shared mode).
    pub fn of(own: &'a OwnMap, shared: Option<&'a SharedMap>) -> Self {
        match (own, shared) {
            (OwnMap::Dense(g), _) => KnownMap::Dense(g),
            (OwnMap::Pending(p), Some(shared)) => KnownMap::Shared { shared, pending: p },
            (OwnMap::Pending(_), None) => unreachable!("pending visits need the shared map"),
        }
    }

    /// The whole map, row-major.
    pub fn to_vec(&self) -> Vec<f64> {
        (0..self.geometry().len())
            .map(|c| self.certainty(c))
            .collect()
    }
}

impl SearchMap for KnownMap<'_> {
    fn geometry(&self) -> &GridGeometry {
        match self {
            KnownMap::Dense(g) => g.geometry(),
            KnownMap::Shared { shared, .. } => shared.base.geometry(),
        }
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.certainty(cell),
            KnownMap::Shared { shared, pending } => {
                let mut t = shared.base.certainty(cell);
                if shared.holders[cell] > 0 {
                    if let Some(&k) = pending.get(&(cell as u32)) {
                        for _ in 0..k {
                            t = shared.base.learned(t);
                        }
                    }
                }
                t
            }
        }
    }

    #[inline]
    fn visit_gain(&self, cell: usize) -> f64 {
        match self {
            KnownMap::Dense(g) => g.visit_gain(cell),
            KnownMap::Shared { shared, .. } => shared.base.gain_at(self.certainty(cell)),
        }
    }
}
