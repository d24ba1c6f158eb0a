//! `strategy = "rollout"`: multiagent rollout (after Bertsekas,
//! "Multiagent rollout algorithms and reinforcement learning", 2019) over a
//! base strategy.
//!
//! At each decision step the vehicles decide one at a time, in id order.
//! Vehicle i scores each of its options (its base's own move, then each
//! feasible candidate) by simulating the team forward: the vehicles before
//! it take the moves they chose this step, it takes the option, the
//! vehicles after it their base's move, and from the next step on every
//! vehicle flies the base. The simulation is this engine's own step, run on
//! a copy of the variant ([`SearchSim`] is `Clone`, its policies with it);
//! the terminal cost is the study's metric at the horizon's last step: the
//! team map's uncertainty, or the target gain where the map has a target
//! prior. The option with the lowest cost wins (the base's move on ties).
//!
//! With `knowledge = "team"` the copy is the engine's whole state, so the
//! prediction is exact: with `horizon = "end"` the base's continuation of
//! the last step's choice is one of every step's options, and the run's
//! final metric is no worse than the base's (the cost-improvement
//! property). `fortified = true` keeps the best trajectory found so far and
//! follows it (every vehicle on its base) whenever a new choice predicts
//! worse; with exact predictions and the horizon at the end it never has
//! to, but with a shorter horizon, or a policy driven from outside, it can.
//!
//! With `knowledge = "own"` each vehicle simulates from what it knows: the
//! copy's maps, every vehicle's and the team's, are replaced by the
//! deciding vehicle's own map, the others fly from the last plan point it
//! heard from each (where it heard one), and the messages still in flight
//! are dropped (it cannot know what they carry). Each vehicle chooses
//! without knowing the others' choices this step (their base's move is
//! what it assumes). That is the chapter's decentralised setting; its
//! predictions are not exact, so nothing bounds it by its base.

use rayon::prelude::*;
use serde::{de, Deserialize, Deserializer, Serialize, Serializer};

use crate::map::LearningMap;

use super::super::options::Strategy;
use super::SearchSim;

/// How far ahead a rollout simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizon {
    /// This many steps (at least 1), or to the run's last step if sooner.
    Steps(u64),
    /// To the run's last step.
    End,
}

impl Serialize for Horizon {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Horizon::Steps(n) => s.serialize_u64(*n),
            Horizon::End => s.serialize_str("end"),
        }
    }
}

impl<'de> Deserialize<'de> for Horizon {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl de::Visitor<'_> for V {
            type Value = Horizon;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(r#"a number of steps (at least 1) or "end""#)
            }
            fn visit_i64<E: de::Error>(self, n: i64) -> Result<Horizon, E> {
                if n < 1 {
                    return Err(E::custom(format!(
                        r#"a horizon is at least 1 step (got {n}), or "end""#
                    )));
                }
                Ok(Horizon::Steps(n as u64))
            }
            fn visit_u64<E: de::Error>(self, n: u64) -> Result<Horizon, E> {
                self.visit_i64(i64::try_from(n).unwrap_or(i64::MAX))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Horizon, E> {
                if s == "end" {
                    Ok(Horizon::End)
                } else {
                    Err(E::custom(format!(
                        r#"unknown horizon "{s}": a number of steps or "end""#
                    )))
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl schemars::JsonSchema for Horizon {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Horizon".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "Steps simulated ahead: a number of steps, or \"end\" (the run's last step)",
            "oneOf": [
                {"type": "integer", "minimum": 1},
                {"type": "string", "enum": ["end"]}
            ]
        })
    }
}

/// What a vehicle's forward simulation starts from.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum RolloutKnowledge {
    /// The engine's own state, exactly: a centralised planner, the upper
    /// bound on what cooperation can buy.
    #[default]
    Team,
    /// The deciding vehicle's own map and what it heard of the others'
    /// plans: decentralised, with no guarantee on imperfect channels.
    Own,
}

/// `rollout = { base, horizon, knowledge, fortified }` under a variant
/// whose strategy is `rollout`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RolloutOptions {
    /// The strategy every vehicle flies in the simulation, and whose move is
    /// each vehicle's first option: any built-in strategy but `rollout`
    /// and `external` (default: `zamboni`, the base that meets the cost
    /// aim; `planner` wins more at 3.5 times the cost: docs/benchmark.md).
    #[serde(default = "d_base")]
    pub base: Strategy,
    /// Steps simulated ahead, or `"end"` (default: `"end"`; see
    /// docs/benchmark.md for what shorter horizons lose).
    #[serde(default = "d_horizon")]
    pub horizon: Horizon,
    /// `"team"` (the engine's state, exact) or `"own"` (each vehicle's own
    /// map and the plan points it heard) (default: `"team"`).
    #[serde(default)]
    pub knowledge: RolloutKnowledge,
    /// Keep the best trajectory found so far and follow it when a new
    /// choice predicts worse (default: true).
    #[serde(default = "d_fortified")]
    pub fortified: bool,
}

fn d_base() -> Strategy {
    Strategy::Zamboni
}

fn d_horizon() -> Horizon {
    Horizon::End
}

fn d_fortified() -> bool {
    true
}

impl Default for RolloutOptions {
    fn default() -> Self {
        Self {
            base: d_base(),
            horizon: d_horizon(),
            knowledge: RolloutKnowledge::default(),
            fortified: d_fortified(),
        }
    }
}

/// A rollout variant's settings, as the step uses them.
#[derive(Clone, Debug)]
pub(crate) struct Rollout {
    pub options: RolloutOptions,
    /// The run's last step (`steps`): where `horizon = "end"` stops.
    pub end: u64,
    /// Per vehicle, the best trajectory it found so far: its terminal step
    /// and predicted cost (following it means every vehicle on its base
    /// from here).
    pub best: Vec<Option<(u64, f64)>>,
    /// The team's predicted cost of the last step's choice, and its end.
    pub last: Option<(u64, f64)>,
}

impl<M: LearningMap> SearchSim<M> {
    /// The cost a rollout minimises: the team map's uncertainty, or minus
    /// the target gain where the map has a target prior.
    fn rollout_cost(&self) -> f64 {
        if self.has_targets {
            -self.gain
        } else {
            self.uncertainty_sum
        }
    }

    /// Steps this copy on its base from its current state to `end`.
    fn fly_base_to(&mut self, end: u64) {
        while self.step < end {
            self.advance(None);
        }
    }

    /// A copy to predict on: the engine's own state (team knowledge), or
    /// vehicle `own`'s view of it.
    fn copy_for(&self, own: Option<usize>) -> Self {
        let mut copy = self.clone();
        copy.rollout = None;
        if let Some(i) = own {
            copy.assume_view_of(i);
        }
        copy
    }

    /// The cost of `actions` this step, then the base to `end`, on this copy.
    fn predict(mut self, actions: &[i64], end: u64) -> f64 {
        self.advance(Some(actions));
        self.fly_base_to(end);
        self.rollout_cost()
    }

    /// Replaces what this copy knows by vehicle `i`'s view: every map is
    /// its map, the others fly from the plan points it heard, and nothing
    /// is in flight.
    fn assume_view_of(&mut self, i: usize) {
        let known = self.knowledge.known_slice(i).to_vec();
        let map = self.knowledge.map_of(i).cloned();
        if let Some(map) = map {
            self.uncertainty_sum = map.uncertainty_total();
            self.team = map.clone();
            self.knowledge.assume_everywhere(&map);
        }
        for (j, p) in known.iter().enumerate() {
            if j == i {
                continue;
            }
            if let Some(p) = p {
                let kin = &self.params.spec(j).kin;
                self.vehicles[j].place(kin, p.point, p.heading);
            }
        }
    }

    /// The actions of a rollout step: `given` (one per vehicle, -1 where
    /// the step decides) with every vehicle left to it decided by rollout.
    pub(super) fn rollout_actions(&mut self, given: Option<&[i64]>) -> Vec<i64> {
        let n = self.vehicles.len();
        let mut actions: Vec<i64> = given.map_or_else(|| vec![-1; n], <[i64]>::to_vec);
        let Some(r) = self.rollout.clone() else {
            return actions;
        };
        if self.step % self.params.decision_period != 0 {
            return actions;
        }
        self.begin();
        let o = &r.options;
        let end = match o.horizon {
            Horizon::End => r.end,
            Horizon::Steps(h) => self.step.saturating_add(h).min(r.end),
        }
        .max(self.step + 1);
        let own = o.knowledge == RolloutKnowledge::Own;
        // The base's continuation of the trajectory chosen last step is
        // this step's all-base option: with exact predictions to the same
        // end, its cost is the one predicted then.
        let mut inherited = match r.last {
            Some((e, cost)) if !own && given.is_none() && e == end => Some(cost),
            _ => None,
        };
        let mut best = r.best;
        let mut cands = Vec::new();
        for i in 0..n {
            if actions[i] >= 0 || !self.moves(i) {
                continue;
            }
            let v = &self.vehicles[i];
            self.params.spec(i).kin.candidates(v.origin(), &mut cands);
            // Decentralised, vehicle i knows nothing of the others' choices
            // this step; centralised, it knows those before it.
            let trial = if own {
                given.map_or_else(|| vec![-1; n], <[i64]>::to_vec)
            } else {
                actions.clone()
            };
            // The base's own move (one step on a copy), where it picks
            // candidates: that candidate is the first option already, and
            // is not predicted twice.
            let base_move = v.policy.picks_candidates().then(|| {
                let mut probe = self.copy_for(own.then_some(i));
                probe.advance(Some(&trial));
                probe.vehicles[i].origin()
            });
            let options: Vec<i64> = std::iter::once(-1)
                .chain(
                    cands
                        .iter()
                        .filter(|c| c.feasible && Some(c.pose) != base_move)
                        .map(|c| c.index as i64),
                )
                .collect();
            // The copies are made here, one per option still to predict,
            // and predicted in parallel (policies need not be `Sync`).
            let jobs: Vec<(usize, Vec<i64>, Self)> = options
                .iter()
                .enumerate()
                .filter(|&(_, &a)| !(a == -1 && inherited.is_some()))
                .map(|(j, &a)| {
                    let mut t = trial.clone();
                    t[i] = a;
                    (j, t, self.copy_for(own.then_some(i)))
                })
                .collect();
            let mut costs = vec![inherited.unwrap_or(f64::NAN); options.len()];
            let predicted: Vec<(usize, f64)> = jobs
                .into_par_iter()
                .map(|(j, t, copy)| (j, copy.predict(&t, end)))
                .collect();
            for (j, c) in predicted {
                costs[j] = c;
            }
            let (mut choice, mut cost) = (-1, costs[0]);
            for (&a, &c) in options.iter().zip(&costs) {
                if c < cost {
                    (choice, cost) = (a, c);
                }
            }
            // Fortified: a choice that predicts worse than the best
            // trajectory this vehicle found (to the same end) gives way to
            // that trajectory, whose next move is the base's.
            match best[i] {
                Some((e, b)) if o.fortified && e == end && cost > b => {
                    (choice, cost) = (-1, costs[0]);
                }
                _ => best[i] = Some((end, cost)),
            }
            actions[i] = choice;
            inherited = (!own).then_some(cost);
        }
        if let Some(rollout) = &mut self.rollout {
            rollout.best = best;
            rollout.last = inherited.map(|c| (end, c));
        }
        actions
    }
}
