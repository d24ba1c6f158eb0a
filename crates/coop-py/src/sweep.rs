//! Sweeps: every variant over many seeds, for one override set or a grid of
//! them, run by `coop_core::sweep` on a rayon pool with the GIL released.
//! Rows come in (override set, seed, variant) order whatever the thread
//! count.

use coop_core::{RunError, SweepRow};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::conv;
use crate::errors::{run_error, run_failure};
use crate::interrupt::cancellable;
use crate::scenario::{as_scenario, overrides_from_py, PyScenario};

/// About what one row costs as a Python dict of a dozen entries.
const ROW_BYTES: u64 = 1500;

/// `overrides=`: None, one dict, or a list of dicts.
fn override_sets<'py>(
    overrides: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<Option<Bound<'py, PyDict>>>> {
    let Some(o) = overrides.filter(|o| !o.is_none()) else {
        return Ok(vec![None]);
    };
    if let Ok(d) = o.cast::<PyDict>() {
        return Ok(vec![Some(d.clone())]);
    }
    let bad = || {
        PyTypeError::new_err(
            "overrides must be a dict, or a list of dicts (a grid of override sets)",
        )
    };
    let items = o.try_iter().map_err(|_| bad())?;
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        out.push(Some(item.cast_into::<PyDict>().map_err(|_| bad())?));
    }
    Ok(out)
}

/// One row as a plain dict: `seed`, `variant`, each override, the final metrics.
fn row_dict<'py>(
    py: Python<'py>,
    row: &SweepRow,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("seed", row.seed)?;
    d.set_item("variant", &row.variant)?;
    if let Some(set) = set {
        for (k, v) in set.iter() {
            d.set_item(k, v)?;
        }
    }
    for (k, v) in &row.metrics {
        d.set_item(k, conv::json_to_py(py, v)?)?;
    }
    // An override of `seed` does not change the sweep's seeds: keep the row's.
    d.set_item("seed", row.seed)?;
    d.set_item("variant", &row.variant)?;
    Ok(d)
}

/// `coop._coop.sweep_rows`: the rows of a sweep as a list of dicts.
#[pyfunction]
#[pyo3(signature = (scenario, seeds, overrides=None, threads=None, steps=None))]
pub fn sweep_rows<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    seeds: Vec<u64>,
    overrides: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    steps: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let threads = conv::opt_usize(threads, "threads")?;
    let steps = conv::opt_unsigned(steps, "steps", u64::MAX)?;
    let base = as_scenario(py, scenario)?;
    let base: &PyScenario = base.get();
    let sets = override_sets(overrides)?;
    // Every override set must load before anything runs.
    let mut scenarios = Vec::with_capacity(sets.len());
    for set in &sets {
        let raw = overrides_from_py(py, set.as_ref().map(|d| d.as_any()), base.origin())?;
        scenarios.push(base.with_raw_overrides(py, raw)?.inner);
    }
    // The rows come back as dicts, all at once: refuse a sweep whose rows
    // cannot fit before any of it runs.
    let rows = (seeds.len() as u64)
        .saturating_mul(scenarios.len() as u64)
        .saturating_mul(base.inner.variant_names().len() as u64);
    let need = rows.saturating_mul(ROW_BYTES);
    if let Some(have) = coop_cli::available_memory().filter(|&have| need > have) {
        return Err(run_failure(
            py,
            format!(
                "a sweep of {rows} rows would hold about {} as Python dicts, more than the {} \
                 available: sweep fewer seeds at a time, or use coop.distributed.sweep",
                coop_core::human_bytes(need),
                coop_core::human_bytes(have)
            ),
        ));
    }
    let threads = threads.unwrap_or(0);
    let results = cancellable(py, |cancel| {
        scenarios
            .iter()
            .map(|s| {
                let opts = coop_core::SweepOptions {
                    steps,
                    threads,
                    cancel: Some(cancel),
                    progress: None,
                    max_memory: coop_cli::available_memory(),
                };
                coop_core::sweep(s, &seeds, &opts)
            })
            .collect::<Result<Vec<_>, RunError>>()
    })?
    .map_err(|e| run_error(py, &e))?;
    let out = PyList::empty(py);
    for (rows, set) in results.iter().zip(&sets) {
        for r in rows {
            out.append(row_dict(py, r, set.as_ref())?)?;
        }
    }
    Ok(out)
}
