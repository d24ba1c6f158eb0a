//! The environment's output record: its sizes (`Layout`), the views a step
//! writes into (`Out`) and owned buffers of them (`Buffers`).

use super::config::Observe;

/// The sizes of one environment's observation, and the names along its axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Vehicles (N).
    pub n: usize,
    /// Candidates per vehicle (m).
    pub m: usize,
    /// Cost terms per candidate (T), named by `term_names`.
    pub t: usize,
    /// Patch side (P).
    pub patch: usize,
    /// Rows of `others` (K).
    pub k: usize,
    /// The terms' names, in the planner's order.
    pub term_names: Vec<&'static str>,
    /// The metrics `coop run` reports, in its order (`metrics`' columns).
    pub metric_names: Vec<String>,
    /// The parts observed: a part not observed has no rows.
    pub observe: Observe,
}

impl Layout {
    /// Rows of a part observed when `on` (N), or none.
    pub fn rows(&self, on: bool) -> usize {
        if on {
            self.n
        } else {
            0
        }
    }
}

/// Features per row of `others`.
pub const OTHER_FEATURES: usize = 4;

/// The environment's output record, declared once: calls `$m!` with every
/// output as `name: element type, |layout| shape per environment, group
/// "Python key", "doc"`, in the order the Python dicts hold them (group
/// `obs`: the observation; `rest`: the step's results). The Rust views
/// ([`Out`]), the owned buffers ([`Buffers`]) and coop-py's numpy arrays
/// are all generated from it, so an output is added in this one table.
#[macro_export]
macro_rules! env_outputs {
    ($m:ident) => {
        $m! {
            patch: f32, |l: &$crate::run::env::Layout| [l.rows(l.observe.map), l.patch, l.patch],
                obs "map", "(N, P, P) certainty patches.";
            pose: f32, |l: &$crate::run::env::Layout| [l.rows(l.observe.pose), 3],
                obs "pose", "(N, 3) poses.";
            others: f32,
                |l: &$crate::run::env::Layout| {
                    [l.rows(l.observe.others), l.k, $crate::run::env::OTHER_FEATURES]
                },
                obs "others", "(N, K, 4) known others.";
            others_mask: i8, |l: &$crate::run::env::Layout| [l.rows(l.observe.others), l.k],
                obs "others_mask", "(N, K) which rows of `others` are filled.";
            raw_terms: f32, |l: &$crate::run::env::Layout| [l.rows(l.observe.terms), l.m, l.t],
                obs "raw_terms", "(N, m, T) raw terms.";
            terms: f32, |l: &$crate::run::env::Layout| [l.rows(l.observe.terms), l.m, l.t],
                obs "terms", "(N, m, T) normalised terms.";
            action_mask: i8, |l: &$crate::run::env::Layout| [l.rows(l.observe.action_mask), l.m],
                obs "action_mask", "(N, m) feasible candidates.";
            reward: f64, |l: &$crate::run::env::Layout| [l.n],
                rest "reward", "(N,) the reward of the last step (the team's, on every row).";
            terminated: bool, |l: &$crate::run::env::Layout| [l.n],
                rest "terminated", "(N,) vehicles stopped for good.";
            truncated: bool, |_l: &$crate::run::env::Layout| [],
                rest "truncated", "(1,) the episode reached its steps.";
            metrics: f64, |l: &$crate::run::env::Layout| [l.metric_names.len()],
                rest "metrics", "(metrics,) the metrics `coop run` reports (NaN where null).";
            step: u64, |_l: &$crate::run::env::Layout| [],
                rest "step", "(1,) the step reached.";
            seed: u64, |_l: &$crate::run::env::Layout| [],
                rest "seed", "(1,) the episode's seed.";
            planner_action: i64, |l: &$crate::run::env::Layout| [l.rows(l.observe.planner_action)],
                rest "planner_action", "(N,) the planner's choices.";
        }
    };
}

/// Elements of one environment's output of shape `shape`.
pub fn elements(shape: &[usize]) -> usize {
    shape.iter().product()
}

macro_rules! declare_out {
    ($( $name:ident: $ty:ty, $shape:expr, $group:ident $key:literal, $doc:literal; )*) => {
        /// One environment's (or a batch's, stacked) outputs, flat
        /// row-major ([`env_outputs!`](crate::env_outputs)).
        #[derive(Debug)]
        pub struct Out<'a> {
            $( #[doc = $doc] pub $name: &'a mut [$ty], )*
        }

        impl<'a> Out<'a> {
            /// Splits a batch's outputs into one per environment.
            pub(super) fn split(self, l: &Layout, envs: usize) -> Vec<Out<'a>> {
                $( let mut $name = self.$name.chunks_mut(elements(&($shape)(l)).max(1)); )*
                (0..envs)
                    .map(|_| Out {
                        $( $name: $name.next().unwrap_or_default(), )*
                    })
                    .collect()
            }
        }

        /// Buffers for a batch's outputs, owned (for Rust callers and tests).
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Buffers {
            $( #[doc = $doc] pub $name: Vec<$ty>, )*
        }

        impl Buffers {
            /// Buffers for `envs` environments of layout `l`.
            pub fn new(l: &Layout, envs: usize) -> Self {
                Self {
                    $( $name: vec![<$ty>::default(); envs * elements(&($shape)(l))], )*
                }
            }

            /// Views of all of them.
            pub fn out(&mut self) -> Out<'_> {
                Out {
                    $( $name: &mut self.$name, )*
                }
            }
        }
    };
}

crate::env_outputs!(declare_out);
