//! Cooperative search (sections 2-4): vehicles that learn a search map,
//! plan a recursive q-step path with the multi-objective cost J, cooperate
//! through the rivaling force of each other's paths and talk every T_c steps;
//! and the random, zamboni, lawnmower, map-aware coverage and greedy
//! strategies they are compared against, each a [`Policy`].

pub mod baseline;
pub mod bound;
pub mod comms;
pub mod cost;
pub mod coverage;
pub mod gossip;
pub mod greedy;
pub mod knowledge;
pub mod map_coverage;
pub mod observe;
pub mod options;
pub mod path_index;
pub mod planner;
pub mod policy;
pub mod rivaling;
pub mod sensor;
pub mod sim;
pub mod strategies;
pub mod targets;
pub mod terms;
pub mod vehicle;
pub(crate) mod visitors;
pub mod weights;
pub mod window;

pub use observe::{ActionError, Decider, Observation};
pub use options::SearchOptions;
pub use policy::{Context, Move, Policy};
pub use sim::{Knowledge, SearchSim, Setup};
