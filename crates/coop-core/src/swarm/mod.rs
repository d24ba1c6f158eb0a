//! Asynchronous M-dimensional swarms (section 5).

use crate::record::VariantResult;
use crate::scenario::swarm::SwarmOptions;
use crate::{Control, RunError};

/// Runs variant `variant` of `o`.
pub fn run_variant(
    _o: &SwarmOptions,
    _variant: &str,
    _seed: u64,
    _steps: u64,
    _ctl: &Control<'_>,
) -> Result<VariantResult, RunError> {
    unimplemented!("the swarm engine lands with its own issue")
}
