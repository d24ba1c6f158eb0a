//! How a vehicle chooses its moves: the [`Policy`] trait, and the one place
//! a variant's `strategy` becomes a policy ([`build`]).
//!
//! Each step every vehicle decides from its own state only. The simulation
//! gives its policy a [`Context`]: the pose it chooses from, the m
//! candidates around it and which of them the boundary rule allows, its own
//! knowledge of the search map, the plan points it knows of the others and
//! the rivaling force they exert, the step index and the vehicle's own
//! seeded stream. The policy answers with a [`Move`].
//!
//! A policy that plans ahead ([`Policy::lookahead`] = q > 0) chooses
//! p(k+q+1) from p(k+q) while the vehicle flies p(k) -> p(k+1): the
//! simulation keeps the q planned poses (the first q a priori, straight
//! ahead where the boundary allows) and tells the others the last of them.
//!
//! Adding a strategy: one file with a type implementing [`Policy`], a
//! variant of [`Strategy`] and one arm in [`build`] (docs/extending.md).

use std::fmt;

use crate::geom::Vec2;
use crate::map::{SearchMap, Spans};
use crate::rng::Stream;

use super::rivaling::KnownPath;
use super::vehicle::{Candidate, Kinematics, Pose};

/// What one vehicle's policy sees when it decides.
pub struct Context<'a> {
    /// The vehicles' kinematics and the boundary rule.
    pub kin: &'a Kinematics,
    /// The deciding vehicle's id.
    pub vehicle: usize,
    /// The step k being decided.
    pub step: u64,
    /// The pose it chooses from: p(k), or p(k+q) for a look-ahead policy.
    pub pose: Pose,
    /// The m candidates around `pose`, in turn order (`feasible` set where
    /// the boundary rule allows them).
    pub candidates: &'a [Candidate],
    /// The vehicle's own knowledge of the search map.
    pub map: &'a dyn SearchMap,
    /// The last plan points it knows of the others (near ones only, where
    /// an index picks them; empty unless the policy
    /// [`needs_force`](Policy::needs_force) or
    /// [`reads_others`](Policy::reads_others)).
    pub others: &'a [KnownPath],
    /// The rivaling force F_i at `pose` (zero unless the policy
    /// [`needs_force`](Policy::needs_force)).
    pub force: Vec2,
    /// The vehicle's own seeded stream.
    pub rng: &'a mut Stream,
    /// What the vehicle knows of the targets (its target map, reports,
    /// fuel and mode), where the scenario has them.
    pub targets: Option<&'a crate::search::targets::VehicleTargets>,
}

/// A policy's answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Move {
    /// Candidate `i` of [`Context::candidates`] (by its index).
    Candidate(usize),
    /// Any pose one step from [`Context::pose`] within the turn limit (a
    /// coverage pattern steering continuously, or a fallback).
    Pose(Pose),
}

/// A strategy, as one vehicle runs it (it owns the vehicle's strategy state).
///
/// A policy is `Clone` (through [`PolicyClone`], implemented for every
/// `Clone` policy): `strategy = "rollout"` simulates the team forward on a
/// copy of the whole variant, its policies included.
pub trait Policy: PolicyClone + Send + fmt::Debug {
    /// Steps q it plans ahead (0: it chooses the move flown now).
    fn lookahead(&self) -> usize {
        0
    }

    /// Whether it reads [`Context::force`] (computing it costs a look at
    /// the others' paths).
    fn needs_force(&self) -> bool {
        false
    }

    /// Whether it reads [`Context::others`] without the force (map-aware
    /// coverage leaves the lanes teammates fly).
    fn reads_others(&self) -> bool {
        false
    }

    /// Chooses the move from `ctx.pose`.
    fn decide(&mut self, ctx: &mut Context<'_>) -> Move;

    /// Whether its moves are (nearly always) one of the candidates: a
    /// rollout over it then finds its move first, one step on a copy, and
    /// does not predict that candidate a second time (default: false, for
    /// a policy that steers continuously).
    fn picks_candidates(&self) -> bool {
        false
    }

    /// The vehicles still flying changed (a loss became known): this one is
    /// `rank` of `of`, by id. Only the patterns act on it, and only where
    /// the variant asks them to (`redivide`).
    fn regroup(&mut self, rank: usize, of: usize) {
        let _ = (rank, of);
    }

    /// Moves the sweep rectangle of the last chosen move into `out`, if the
    /// decision computed it (it is the footprint the sensor will sense).
    fn take_sweep(&mut self, out: &mut Spans) -> bool {
        let _ = out;
        false
    }
}

/// A boxed copy of a policy: implemented for every `Clone` policy, so a
/// policy only derives `Clone`.
pub trait PolicyClone {
    /// A copy of this policy, with its state.
    fn clone_box(&self) -> Box<dyn Policy>;
}

impl<P: Policy + Clone + 'static> PolicyClone for P {
    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Policy> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The feasible candidates of `cands`, into `out`.
pub(crate) fn feasible_into(cands: &[Candidate], out: &mut Vec<Candidate>) {
    out.clear();
    out.extend(cands.iter().filter(|c| c.feasible).copied());
}
