//! coop-core: the engine behind `coop`.
//!
//! It models the book chapter "Cooperative control design for uninhabited
//! air vehicles" (Polycarpou, Passino, Yang, Liu): cooperative search by
//! vehicles that learn a search map and plan with a multi-objective cost and a
//! rivaling force (sections 2-4, [`search`]), and M-dimensional asynchronous
//! swarms with sensing delays (section 5, [`swarm`]).
//!
//! Determinism: a run is a pure function of its scenario, master seed and
//! step count. Every random stream is derived from the master seed by name
//! ([`rng::Stream`]); nothing reads a clock or a thread-local generator; and
//! parallel work (variants, vehicles, sweep runs) only ever reads shared state
//! and writes its own, with results combined in a fixed order. The same
//! scenario and seed therefore give the same bytes on 1 or N threads.
//!
//! The engine is pure: no printing, no clocks, no global state, and no file
//! access outside [`record::file`] (the all-or-nothing output file that the
//! CLI and the Python module share). Seed, thread count, cancellation and
//! progress come in through [`RunOptions`].

pub(crate) mod fixed;
pub mod geo;
pub mod geom;
pub mod limits;
pub mod map;
mod prefetch;
pub mod record;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod search;
pub mod swarm;

pub use run::{
    check_run_memory, check_seed, human_bytes, memory_estimate, run, sweep, sweep_each, Control,
    ProgressFn, RunError, RunOptions, SweepOptions, SweepRow, MAX_SEED,
};
pub use scenario::{Scenario, ScenarioError};
