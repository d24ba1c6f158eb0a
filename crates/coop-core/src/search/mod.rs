//! Cooperative search (sections 2-4): vehicles that learn a search map,
//! plan a recursive q-step path with the multi-objective cost J, cooperate
//! through the rivaling force of each other's paths and talk every T_c steps;
//! and the random and zamboni baselines they are compared against.

pub mod baseline;
pub mod comms;
pub mod cost;
pub mod coverage;
mod frames;
pub mod knowledge;
pub mod path_index;
pub mod planner;
pub mod rivaling;
pub mod sensor;
pub mod sim;
pub mod vehicle;

pub use sim::{run_variant, Knowledge, SearchSim};
