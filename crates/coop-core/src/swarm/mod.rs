//! Asynchronous M-dimensional swarms (section 5): N members of radius w with
//! a proximity sensor (range epsilon, real time) and a neighbour-position
//! sensor (delayed), each following one member of a fixed tree rooted at
//! member 1, and stepping by g_a or g_f of its distance error (eq. 15) at the
//! times T^i of a synchronous, partially or totally asynchronous schedule.
//! Beyond the stationary case, member 1 may move and the followers may keep a
//! formation.
//!
//! Data flow: [`topology`], [`formation`], [`leader`] and [`initial`] set the
//! swarm up from the checked scenario; [`sim`] steps eq. 15 with
//! [`stepfn`] and [`schedule`]; [`metrics`] measures each step against
//! Lemma 2 and Theorem 1; [`run_variant`] collects series, arrays and log.

pub mod formation;
pub mod initial;
pub mod leader;
pub mod metrics;
pub mod options;
pub mod schedule;
pub mod sim;
pub mod space;
pub mod stepfn;
pub mod topology;

pub use sim::SwarmSim;
