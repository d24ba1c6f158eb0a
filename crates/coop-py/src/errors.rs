//! The exception tree, and each core error mapped to its own class:
//!
//! ```text
//! coop.CoopError(Exception)
//! ├── coop.ScenarioError(CoopError, ValueError)   scenario::ScenarioError: .problems
//! ├── coop.LogError(CoopError, OSError)           record::mcap::LogError, log file I/O
//! └── coop.RunError(CoopError)                    RunError::Threads, RunError::Steps,
//!     │                                           RunError::External, a policy that raised
//!     └── coop.Interrupted(RunError, KeyboardInterrupt)   RunError::Cancelled (Ctrl-C)
//! ```
//!
//! Actions that cannot be flown (RunError::Policy, a policy's bad answer, or
//! bad `Simulation.step(actions)`) are a `ValueError` naming the step and
//! vehicle.
//!
//! Messages are the CLI's: a scenario loaded from a file names the file in
//! every line (`path: line 4: vehicles.speeed: unknown field ...`).

use coop_core::scenario::Problem as CoreProblem;
use coop_core::{RunError, ScenarioError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The exception classes, made once per interpreter.
struct Classes {
    coop: Py<PyType>,
    scenario: Py<PyType>,
    log: Py<PyType>,
    run: Py<PyType>,
    interrupted: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn make_class(
    py: Python<'_>,
    name: &str,
    bases: Vec<Bound<'_, PyAny>>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", "coop")?;
    ns.set_item("__doc__", doc)?;
    let t = py
        .import("builtins")?
        .getattr("type")?
        .call1((name, PyTuple::new(py, bases)?, ns))?;
    Ok(t.cast_into::<PyType>()?.unbind())
}

fn build(py: Python<'_>) -> PyResult<Classes> {
    let builtins = py.import("builtins")?;
    let b = |n: &str| builtins.getattr(n);
    let coop = make_class(
        py,
        "CoopError",
        vec![b("Exception")?],
        "Base class of every error coop raises.",
    )?;
    let scenario = make_class(
        py,
        "ScenarioError",
        vec![coop.bind(py).clone().into_any(), b("ValueError")?],
        "A scenario that cannot run. `problems` lists each problem with its key \
         path, line and message; str() gives the same lines as the coop CLI.",
    )?;
    let log = make_class(
        py,
        "LogError",
        vec![coop.bind(py).clone().into_any(), b("OSError")?],
        "An MCAP log that cannot be written or read, or a file that is not a coop log.",
    )?;
    let run = make_class(
        py,
        "RunError",
        vec![coop.bind(py).clone().into_any()],
        "A run that could not start or finish.",
    )?;
    let interrupted = make_class(
        py,
        "Interrupted",
        vec![run.bind(py).clone().into_any(), b("KeyboardInterrupt")?],
        "A run stopped by Ctrl-C (SIGINT); nothing was written.",
    )?;
    Ok(Classes {
        coop,
        scenario,
        log,
        run,
        interrupted,
    })
}

fn classes(py: Python<'_>) -> &Classes {
    CLASSES
        .get_or_try_init(py, || build(py))
        .expect("builtins.type makes exception classes")
}

/// Adds the exception classes and `Problem` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = CLASSES.get_or_try_init(py, || build(py))?;
    m.add("CoopError", c.coop.bind(py))?;
    m.add("ScenarioError", c.scenario.bind(py))?;
    m.add("LogError", c.log.bind(py))?;
    m.add("RunError", c.run.bind(py))?;
    m.add("Interrupted", c.interrupted.bind(py))?;
    m.add_class::<Problem>()?;
    Ok(())
}

/// One problem of a scenario: the key path, its line, and what is wrong.
#[pyclass(module = "coop", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Problem {
    /// Dotted TOML key path, e.g. `vehicles.speed` (empty for a syntax error).
    #[pyo3(get)]
    pub path: String,
    /// 1-based line in the scenario text, where the key stands there.
    #[pyo3(get)]
    pub line: Option<usize>,
    /// Whether the value came from `overrides=`.
    #[pyo3(get)]
    pub from_override: bool,
    /// What is wrong, naming the value.
    #[pyo3(get)]
    pub message: String,
}

impl Problem {
    fn core(&self) -> CoreProblem {
        CoreProblem {
            path: self.path.clone(),
            line: self.line,
            from_override: self.from_override,
            message: self.message.clone(),
        }
    }
}

#[pymethods]
impl Problem {
    #[new]
    #[pyo3(signature = (path, line, from_override, message))]
    fn new(path: String, line: Option<usize>, from_override: bool, message: String) -> Self {
        Self {
            path,
            line,
            from_override,
            message,
        }
    }

    fn __str__(&self) -> String {
        self.core().to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "Problem(path={:?}, line={}, from_override={}, message={:?})",
            self.path,
            self.line.map_or("None".to_owned(), |l| l.to_string()),
            if self.from_override { "True" } else { "False" },
            self.message
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let p = slf.get();
        let args = (p.path.clone(), p.line, p.from_override, p.message.clone());
        (slf.get_type(), args).into_pyobject(slf.py())
    }
}

/// `coop.CoopError(message)`.
pub fn coop_error(py: Python<'_>, message: impl Into<String>) -> PyErr {
    PyErr::from_type(classes(py).coop.bind(py).clone(), message.into())
}

/// `coop.LogError(message)`.
pub fn log_error(py: Python<'_>, message: impl Into<String>) -> PyErr {
    PyErr::from_type(classes(py).log.bind(py).clone(), message.into())
}

/// `coop.ScenarioError` for `e`; `origin` (the file) prefixes every line as
/// the CLI does.
pub fn scenario_error(py: Python<'_>, e: &ScenarioError, origin: Option<&str>) -> PyErr {
    let lines: Vec<String> = e
        .problems
        .iter()
        .map(|p| match origin {
            Some(o) => format!("{o}: {p}"),
            None => p.to_string(),
        })
        .collect();
    let err = PyErr::from_type(classes(py).scenario.bind(py).clone(), lines.join("\n"));
    let problems: Vec<Problem> = e
        .problems
        .iter()
        .map(|p| Problem {
            path: p.path.clone(),
            line: p.line,
            from_override: p.from_override,
            message: p.message.clone(),
        })
        .collect();
    if let Err(set) = err.value(py).setattr("problems", problems) {
        return set;
    }
    err
}

/// `coop.ScenarioError` with one problem at `path`.
pub fn scenario_problem(
    py: Python<'_>,
    path: &str,
    message: impl Into<String>,
    from_override: bool,
    origin: Option<&str>,
) -> PyErr {
    let e = ScenarioError {
        problems: vec![CoreProblem {
            path: path.to_owned(),
            line: None,
            from_override,
            message: message.into(),
        }],
    };
    scenario_error(py, &e, origin)
}

/// `coop.RunError(message)`.
pub fn run_failure(py: Python<'_>, message: impl Into<String>) -> PyErr {
    PyErr::from_type(classes(py).run.bind(py).clone(), message.into())
}

/// `coop.RunError` or `coop.Interrupted` for `e`; a `ValueError` for a seed
/// out of range and for actions that cannot be flown ([`RunError::Policy`]:
/// where the policy raised instead, the caller chains that exception to a
/// `coop.RunError`).
pub fn run_error(py: Python<'_>, e: &RunError) -> PyErr {
    let c = classes(py);
    let ty = match e {
        RunError::Cancelled => &c.interrupted,
        RunError::Policy { .. } | RunError::Seed(_) => return PyValueError::new_err(e.to_string()),
        RunError::Threads { .. }
        | RunError::Steps(_)
        | RunError::External(_)
        | RunError::Memory { .. } => &c.run,
    };
    PyErr::from_type(ty.bind(py).clone(), e.to_string())
}
