//! The run summary: the JSON object `coop run --json` prints and
//! `Result.summary()` returns.

use serde_json::{json, Value};

use super::{variants_json, VariantResult};

/// `{"scenario", "seed", "steps", "variants": {NAME: {"final", "series"}}}`.
pub fn summary_from_parts(
    scenario: &str,
    seed: u64,
    steps: u64,
    variants: &[VariantResult],
) -> Value {
    json!({
        "scenario": scenario,
        "seed": seed,
        "steps": steps,
        "variants": variants_json(variants),
    })
}
