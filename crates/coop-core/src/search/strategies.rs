//! The strategy registry: the one place a variant's `strategy` becomes a
//! vehicle's [`Policy`]. A new strategy is its own file (a `Policy`), a
//! [`Strategy`] variant with its name, and one arm here.

use super::baseline::RandomSearch;
use super::coverage::{Coverage, LaneOrder};
use super::greedy::Greedy;
use super::options::{SearchOptions, Strategy};
use super::planner::Planner;
use super::policy::{Context, Move, Policy};
use super::terms::Objective;
use super::vehicle::{choose, Kinematics};

/// Builds vehicle `i`'s policy for `strategy` in `o`, with `objective` the
/// variant's weighted terms.
pub fn build(
    strategy: Strategy,
    o: &SearchOptions,
    objective: &Objective,
    kin: &Kinematics,
    i: usize,
) -> Box<dyn Policy> {
    let coverage = |order| {
        let n = o.vehicles.count as f64;
        let sector = o.region.width / n;
        Box::new(Coverage::new(
            order,
            sector * i as f64,
            sector * (i + 1) as f64,
            o.region.height,
            o.vehicles.swath,
            kin.turn_radius,
            kin.step,
        ))
    };
    match strategy {
        Strategy::Planner => Box::new(Planner::new(
            objective.clone(),
            o.planner.lookahead as usize,
        )),
        Strategy::Random => Box::new(RandomSearch),
        Strategy::Zamboni => coverage(LaneOrder::Zamboni),
        Strategy::Lawnmower => coverage(LaneOrder::Lawnmower),
        Strategy::Greedy => Box::new(Greedy::new(o)),
        Strategy::External => Box::new(ExternalOnly),
    }
}

/// The own strategy of an `external` variant, which only runs with a
/// policy supplied at run time: where that policy leaves the choice
/// (no candidate is feasible), the feasible candidate with the smallest
/// turn, else the fallback toward the centre.
#[derive(Clone, Copy, Debug)]
pub struct ExternalOnly;

impl Policy for ExternalOnly {
    fn decide(&mut self, ctx: &mut Context<'_>) -> Move {
        Move::Pose(choose(ctx.kin, ctx.pose, ctx.candidates, |c| -c.turn.abs()).pose)
    }
}
