//! `coop._coop`: the Python extension behind the `coop` package, a thin layer
//! over coop-core. Types are newtypes over core types (`scenario`, `result`,
//! `simulation`), conversions live in `conv`, the exception tree in
//! `errors`; long calls run off the GIL (`interrupt`).

mod conv;
mod env;
mod errors;
mod interrupt;
mod log;
mod policy;
mod result;
mod scenario;
mod simulation;
mod sweep;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use coop_core::record::file::{self, AtomicFile, WriteError};
use coop_core::record::RunResult;
use coop_core::search::Decider;
use coop_core::{RunError, RunOptions, Scenario};
use pyo3::exceptions::{PyKeyboardInterrupt, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{log_error, run_error};
use crate::interrupt::{cancellable, cancellable_with, Running};
use crate::policy::{check_policy, policy_raised, PyObservation, PyPolicy};
use crate::result::{PyRunResult, PyVariant, RunData};
use crate::scenario::{as_scenario, PyScenario};
use crate::simulation::PySimulation;

/// Loads and validates a scenario from a file path or TOML text, with
/// `overrides` (a dict of `--set` key paths to values) applied.
#[pyfunction]
#[pyo3(signature = (source, overrides=None))]
fn load(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyScenario> {
    scenario::load(py, source, overrides)
}

/// Why `run` failed.
enum Failure {
    Run(RunError),
    Log(String),
}

/// Checks that `out` can take a log, before the run (see [`AtomicFile`]).
fn check_output(out: &Path) -> Result<(), String> {
    AtomicFile::create(out).map(drop)
}

/// Writes the log all or nothing, as `coop run -o` does.
fn write_atomically(out: &Path, r: &RunResult, cancel: &AtomicBool) -> Result<(), Failure> {
    file::write_log_file(out, r, Some(cancel))
        .map(drop)
        .map_err(|e| match e {
            WriteError::Cancelled => Failure::Run(RunError::Cancelled),
            WriteError::Failed(m) => Failure::Log(m),
        })
}

/// `policies=`: a dict of variant names to objects with `decide`, each
/// checked against the scenario.
fn policies_from_py(
    sc: &PyScenario,
    policies: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<PyPolicy>> {
    let Some(p) = policies.filter(|p| !p.is_none()) else {
        return Ok(Vec::new());
    };
    let d = p.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(
            "policies must be a dict of variant names to objects with decide(observation)",
        )
    })?;
    if d.is_empty() {
        return Ok(Vec::new());
    }
    if let Scenario::Swarm(_) = sc.inner {
        return Err(PyValueError::new_err(
            "policies drive search variants; this scenario is a swarm",
        ));
    }
    let names = sc.inner.variant_names();
    let mut out = Vec::with_capacity(d.len());
    for (k, obj) in d.iter() {
        let name: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("policies keys must be variant names (got {k})"))
        })?;
        if !names.contains(&name) {
            return Err(PyValueError::new_err(format!(
                "policies: unknown variant `{name}`; the variants are {}",
                names.join(", ")
            )));
        }
        check_policy(&obj, &format!("policies[{name:?}]"))?;
        out.push(PyPolicy::new(name, obj.unbind()));
    }
    Ok(out)
}

/// Runs every variant of `scenario` (a `Scenario`, a path or TOML text).
/// `seed` and `steps` default to the scenario's; `log` writes an MCAP log
/// there; `threads` (default: one per core) never changes the results.
/// `policies` maps variant names to objects with `decide(observation) ->
/// actions`, each driving its variant in place of its own strategy. A run
/// estimated to need more than `max_memory` bytes (default: the memory
/// available) raises `coop.RunError` before it starts.
#[pyfunction]
#[pyo3(signature = (scenario, seed=None, steps=None, log=None, threads=None, policies=None, max_memory=None))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of coop.run
fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    seed: Option<&Bound<'_, PyAny>>,
    steps: Option<&Bound<'_, PyAny>>,
    log: Option<PathBuf>,
    threads: Option<&Bound<'_, PyAny>>,
    policies: Option<&Bound<'_, PyAny>>,
    max_memory: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRunResult> {
    let seed = conv::opt_unsigned(seed, "seed", u64::MAX)?;
    let steps = conv::opt_unsigned(steps, "steps", u64::MAX)?;
    let threads = conv::opt_usize(threads, "threads")?;
    let max_memory = conv::opt_unsigned(max_memory, "max_memory", u64::MAX)?;
    let sc = as_scenario(py, scenario)?;
    let inner = &sc.get().inner;
    let deciders = policies_from_py(sc.get(), policies)?;
    let table: Vec<(&str, &dyn Decider)> = deciders
        .iter()
        .map(|p| (p.variant.as_str(), p as &dyn Decider))
        .collect();
    let table = table.as_slice();
    if let Some(out) = &log {
        check_output(out).map_err(|m| log_error(py, m))?;
    }
    let out = log.as_deref();
    let running: Vec<&Running> = deciders.iter().map(|p| &p.running).collect();
    let done = cancellable_with(
        py,
        |cancel| {
            let opts = RunOptions {
                seed,
                steps,
                threads: threads.unwrap_or(0),
                log: out.is_some(),
                cancel: Some(cancel),
                progress: None,
                policies: table,
                max_memory: max_memory.or_else(coop_cli::available_memory),
            };
            let r = coop_core::run(inner, &opts).map_err(Failure::Run)?;
            if let Some(out) = out {
                write_atomically(out, &r, cancel)?;
            }
            Ok(r)
        },
        &running,
    )?;
    match done {
        Ok(r) => Ok(PyRunResult::new(RunData::from_run(
            r,
            log.map(|p| p.display().to_string()),
        ))),
        Err(Failure::Run(e)) => {
            // A policy that raised: coop.RunError from its exception.
            if let RunError::Policy { variant, .. } = &e {
                let raised = deciders
                    .iter()
                    .find(|p| &p.variant == variant)
                    .and_then(PyPolicy::take_raised);
                if let Some(cause) = raised {
                    // Ctrl-C inside decide, as anywhere else in a run.
                    if cause.is_instance_of::<PyKeyboardInterrupt>(py) {
                        let stop = run_error(py, &RunError::Cancelled);
                        stop.set_cause(py, Some(cause));
                        return Err(stop);
                    }
                    return Err(policy_raised(py, e.to_string(), cause));
                }
            }
            Err(run_error(py, &e))
        }
        Err(Failure::Log(m)) => Err(log_error(py, m)),
    }
}

/// Rebuilds a result from an MCAP log written by coop.
#[pyfunction]
fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<PyRunResult> {
    let shown = path.display().to_string();
    // Off the GIL and interruptible: Ctrl-C stops the read within a record.
    let data = cancellable(py, |cancel| {
        let bytes = coop_cli::input::read_log_file(&path)?;
        let (c, decoded) = coop_core::record::decode::read_arrays(&bytes, Some(cancel))
            .map_err(|e| format!("{shown}: {e}"))?;
        log::result_from_log(c, decoded, shown.clone()).map_err(|e| format!("{shown}: {e}"))
    })?
    .map_err(|m| log_error(py, m))?;
    Ok(PyRunResult::new(data))
}

/// `coop._coop.cli(argv)`: the coop command line, the same clap CLI as
/// the `coop` binary, on `argv` (program name first), with the GIL
/// released; returns the exit code.
#[pyfunction]
fn cli(py: Python<'_>, argv: Vec<std::ffi::OsString>) -> u8 {
    py.detach(|| coop_cli::main(argv))
}

#[pymodule]
fn _coop(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The core's own list: coop.env re-exports it as BUILTIN_STRATEGIES.
    m.add(
        "BUILTIN_STRATEGIES",
        pyo3::types::PyTuple::new(m.py(), env::builtin_strategies())?,
    )?;
    // The observation's parts, as `observe=` names them.
    m.add(
        "OBSERVE_PARTS",
        pyo3::types::PyTuple::new(m.py(), coop_core::run::env::Observe::NAMES)?,
    )?;
    errors::register(m)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyRunResult>()?;
    m.add_class::<PyVariant>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyObservation>()?;
    m.add_class::<env::PyVecEnv>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_rows, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::_scenario_from_parts, m)?)?;
    Ok(())
}
