//! Every integration test of the workspace, in one test binary (one link
//! instead of nine): the CLI end to end, logs, determinism and the
//! chapter's checks on the engine. `cargo test --test integration cli::`
//! runs one module.

mod common;

mod bad_scenarios;
mod bound;
mod chapter;
mod cli;
mod coverage;
mod determinism;
mod env;
mod foxglove_logs;
mod geo;
mod knowledge;
mod layers;
mod layouts;
mod losses;
mod maps;
mod policies;
mod rasters;
mod regions;
mod rollout;
mod schema;
mod specialised;
mod swarm;
mod targets;
