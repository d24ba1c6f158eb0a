//! The strategy registry: the one place a variant's `strategy` becomes a
//! vehicle's [`Policy`]. A new strategy is its own file (a `Policy`) and
//! one entry in the `strategies!` list here, which declares its
//! [`Strategy`] variant, its name, whether it reads its map and whether it
//! runs alone, and what builds it.

use super::baseline::RandomSearch;
use super::coverage::{Coverage, LaneOrder};
use super::greedy::Greedy;
use super::map_coverage::MapCoverage;
use super::options::{CoverageOptions, SearchOptions};
use super::planner::Planner;
use super::policy::{Context, Move, Policy};
use super::terms::Objective;
use super::vehicle::{choose, Kinematics};

/// What a strategy's policy is built from: the scenario, the variant's
/// weighted terms, and vehicle `i`'s kinematics.
pub struct Build<'a> {
    /// The scenario's options.
    pub o: &'a SearchOptions,
    /// The variant's weighted terms.
    pub objective: &'a Objective,
    /// The vehicle's kinematics.
    pub kin: &'a Kinematics,
    /// The vehicle's id.
    pub i: usize,
    /// Map-aware coverage's parameters (the variant's, or the defaults).
    pub coverage: &'a CoverageOptions,
}

impl Build<'_> {
    /// The coverage pattern in `order` over the vehicle's sector (the
    /// region cut into equal vertical strips, one per vehicle).
    fn coverage(&self, order: LaneOrder) -> Box<dyn Policy> {
        let (o, i) = (self.o, self.i);
        let area = self.kin.area().cloned();
        let (x0, x1) = super::coverage::sector_bounds(
            area.as_deref(),
            o.region.width,
            i,
            o.vehicles.count as usize,
        );
        Box::new(
            Coverage::new(
                order,
                x0,
                x1,
                o.region.height,
                o.vehicles.swath,
                self.kin.turn_radius,
                self.kin.step,
            )
            .in_region(o.region.width)
            .in_area(area),
        )
    }
}

/// Declares [`Strategy`] (its variants, names, `ALL`, `reads_map`,
/// `built_in`) and [`build`] from one list: a strategy is its file and one
/// line here.
macro_rules! strategies {
    ($( $(#[$doc:meta])* $variant:ident: $name:literal, reads_map: $reads:literal,
        built_in: $built_in:literal => $make:expr; )*) => {
        /// How a variant's vehicles choose their moves.
        #[derive(
            Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize,
            schemars::JsonSchema,
        )]
        #[serde(rename_all = "lowercase")]
        pub enum Strategy {
            $( $(#[$doc])* $variant, )*
        }

        impl Strategy {
            /// Every strategy, in the order the docs list them.
            pub const ALL: &'static [Strategy] = &[ $( Strategy::$variant, )* ];

            /// Its name in a scenario (`strategy = "zamboni"`), as serde
            /// spells it.
            pub fn name(self) -> &'static str {
                match self { $( Strategy::$variant => $name, )* }
            }

            /// Whether its vehicles read region sums of their maps (so
            /// their maps keep prefix sums).
            pub fn reads_map(self) -> bool {
                match self { $( Strategy::$variant => $reads, )* }
            }

            /// Whether one vehicle can be left to it alone (every strategy
            /// but `external`, which needs a policy supplied at run time,
            /// and `rollout`, a decision of the whole team): what a
            /// learning environment's vehicles can be left to.
            pub fn built_in(self) -> bool {
                match self { $( Strategy::$variant => $built_in, )* }
            }
        }

        /// Builds vehicle `i`'s policy for `strategy` in `o`, with
        /// `objective` the variant's weighted terms.
        pub fn build(
            strategy: Strategy,
            o: &SearchOptions,
            objective: &Objective,
            kin: &Kinematics,
            i: usize,
            coverage: &CoverageOptions,
        ) -> Box<dyn Policy> {
            let b = Build { o, objective, kin, i, coverage };
            match strategy { $( Strategy::$variant => ($make)(&b), )* }
        }
    };
}

strategies! {
    /// The recursive q-step look-ahead planner with cost J.
    Planner: "planner", reads_map: true, built_in: true => |b: &Build| -> Box<dyn Policy> {
        Box::new(Planner::new(b.objective.clone(), b.o.planner.lookahead as usize))
    };
    /// Random search within the turn limit and the boundary.
    Random: "random", reads_map: false, built_in: true =>
        |_: &Build| -> Box<dyn Policy> { Box::new(RandomSearch) };
    /// The standard zamboni coverage pattern, one sector per vehicle.
    Zamboni: "zamboni", reads_map: false, built_in: true =>
        |b: &Build| b.coverage(LaneOrder::Zamboni);
    /// The lawnmower (boustrophedon): adjacent lanes in order, one sector
    /// per vehicle.
    Lawnmower: "lawnmower", reads_map: false, built_in: true =>
        |b: &Build| b.coverage(LaneOrder::Lawnmower);
    /// Map-aware coverage: the patterns' lanes, flown where the vehicle's
    /// own map says there is work, in sectors of equal work that the
    /// survivors lay again when a loss becomes known (search::map_coverage).
    Coverage: "coverage", reads_map: true, built_in: true => |b: &Build| -> Box<dyn Policy> {
        let v = &b.o.vehicles;
        Box::new(MapCoverage::new(
            b.o.region.width,
            b.o.region.height,
            v.swath,
            b.kin.turn_radius,
            b.kin.step,
            b.coverage.skip_known,
            b.coverage.stretch,
            b.i,
            v.count as usize,
        ).in_area(b.kin.area().cloned()))
    };
    /// The one-step S1 maximiser: the feasible move that senses the most
    /// uncertainty now (a lower bound on planning).
    Greedy: "greedy", reads_map: true, built_in: true =>
        |b: &Build| -> Box<dyn Policy> { Box::new(Greedy::new(b.o)) };
    /// A policy supplied at run time (from Python); the CLI cannot run it.
    External: "external", reads_map: true, built_in: false =>
        |_: &Build| -> Box<dyn Policy> { Box::new(ExternalOnly) };
    /// Multiagent rollout over a base strategy (`rollout = { base, ...
    /// }`): a team's decision, made by the step (search::sim::rollout);
    /// each vehicle's own policy is its base's, and a vehicle alone
    /// (`build` of `rollout`) flies the default base, the zamboni.
    Rollout: "rollout", reads_map: true, built_in: false =>
        |b: &Build| b.coverage(LaneOrder::Zamboni);
}

impl Strategy {
    /// The strategy named `name`.
    pub fn from_name(name: &str) -> Option<Strategy> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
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
