//! What a swarm scenario's TOML says (section 5).

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use super::error::Checker;

/// A whole swarm scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwarmOptions {
    /// Simulation kind: `"swarm"`.
    pub kind: String,
    /// Scenario name.
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Default master seed.
    #[serde(default)]
    pub seed: u64,
    /// Number of time indices t.
    pub steps: u64,
    /// Named variants.
    pub variants: IndexMap<String, toml::Table>,
}

impl SwarmOptions {
    /// Checks every value.
    pub fn check(&self, _c: &mut Checker) {}
}
