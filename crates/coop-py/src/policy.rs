//! Driving search variants from Python: `coop.Observation` (what the
//! deciding vehicles see, as read-only numpy arrays), the conversion of a
//! Python answer (a list or integer array of candidate indices) into the
//! core's actions, and [`PyPolicy`], a Python object with
//! `decide(observation)` as the core's [`Decider`].

use std::sync::Mutex;

use coop_core::search::{ActionError, Decider, Observation};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::PyArrayDescrMethods;
use numpy::{IntoPyArray, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyString};

use crate::errors::run_failure;
use crate::interrupt::Running;

/// What the vehicles deciding at one step see (see `Simulation.observe`).
///
/// Every array is read-only; rows follow `vehicles`. k vehicles, m
/// candidates each (in turn order: 0 the hardest right turn, m - 1 the
/// hardest left), T terms of the variant's J.
#[pyclass(name = "Observation", module = "coop", frozen)]
pub struct PyObservation {
    /// The step k being decided.
    #[pyo3(get)]
    step: u64,
    /// (k,) int64: the deciding vehicles' ids.
    #[pyo3(get)]
    vehicles: Py<PyAny>,
    /// (k, 3): x, y, heading (radians) of the pose each vehicle chooses
    /// from: p(k), or p(k+q) when the variant plans q steps ahead.
    #[pyo3(get)]
    pose: Py<PyAny>,
    /// (k, m, 3): each candidate's pose.
    #[pyo3(get)]
    candidates: Py<PyAny>,
    /// (k, m): each candidate's turn angle, radians.
    #[pyo3(get)]
    turn: Py<PyAny>,
    /// (k, m) bool: whether the boundary rule allows the candidate.
    #[pyo3(get)]
    feasible: Py<PyAny>,
    /// (k, m, T): raw term values (NaN for infeasible candidates).
    #[pyo3(get)]
    raw_terms: Py<PyAny>,
    /// (k, m, T): the terms normalised over the feasible candidates as the
    /// planner normalises them (NaN for infeasible candidates).
    #[pyo3(get)]
    terms: Py<PyAny>,
    /// (k, T): the variant's weights.
    #[pyo3(get)]
    weights: Py<PyAny>,
    /// (k, 2): the rivaling force F_i at the pose each chooses from.
    #[pyo3(get)]
    force: Py<PyAny>,
    names: Vec<String>,
    k: usize,
    m: usize,
}

/// A read-only numpy array of `shape` over `data`.
fn frozen_array<'py, T: numpy::Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> PyResult<Py<PyAny>> {
    let arr = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("array of shape {shape:?}: {e}")))?
        .into_pyarray(py);
    let kw = PyDict::new(py);
    kw.set_item("write", false)?;
    arr.as_any().call_method("setflags", (), Some(&kw))?;
    Ok(arr.into_any().unbind())
}

impl PyObservation {
    /// The core's observation as numpy arrays.
    pub fn from_core(py: Python<'_>, o: &Observation) -> PyResult<Self> {
        let (k, m, t) = (o.vehicles.len(), o.m, o.term_count());
        let flat3 = |v: &[[f64; 3]]| v.iter().flatten().copied().collect::<Vec<f64>>();
        Ok(Self {
            step: o.step,
            vehicles: frozen_array(py, o.vehicles.iter().map(|&v| v as i64).collect(), &[k])?,
            pose: frozen_array(py, flat3(&o.pose), &[k, 3])?,
            candidates: frozen_array(py, flat3(&o.candidates), &[k, m, 3])?,
            turn: frozen_array(py, o.turn.clone(), &[k, m])?,
            feasible: frozen_array(py, o.feasible.clone(), &[k, m])?,
            raw_terms: frozen_array(py, o.raw_terms.clone(), &[k, m, t])?,
            terms: frozen_array(py, o.terms.clone(), &[k, m, t])?,
            weights: frozen_array(py, o.weights.clone(), &[k, t])?,
            force: frozen_array(py, o.force.iter().flatten().copied().collect(), &[k, 2])?,
            names: o.term_names.iter().map(|s| (*s).to_owned()).collect(),
            k,
            m,
        })
    }
}

#[pymethods]
impl PyObservation {
    /// The T term names of the variant's J, in the order it sums them
    /// (the last axis of `terms`, `raw_terms` and `weights`).
    #[getter]
    fn term_names(&self) -> Vec<String> {
        self.names.clone()
    }

    fn __repr__(&self) -> String {
        let names: Vec<String> = self.names.iter().map(|n| format!("'{n}'")).collect();
        format!(
            "Observation(step={}, vehicles={}, candidates={}, term_names=[{}])",
            self.step,
            self.k,
            self.m,
            names.join(", ")
        )
    }
}

/// Actions that are not candidate indices: which vehicle (by its row), and
/// what is wrong. The step is added where it is known.
pub struct BadActions {
    vehicle: Option<usize>,
    message: String,
}

impl BadActions {
    /// As the core words an [`ActionError`]: `step K, vehicle V: ...`.
    pub fn at_step(self, step: u64) -> ActionError {
        ActionError {
            step,
            vehicle: self.vehicle,
            message: self.message,
        }
    }

    /// Without the step (the core adds it): `vehicle V: ...`.
    fn without_step(self) -> String {
        match self.vehicle {
            Some(v) => format!("vehicle {v}: {}", self.message),
            None => self.message,
        }
    }
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

const WANTED: &str = "one candidate index (an integer in 0..m, or -1) per vehicle";

/// One action: a Python or numpy integer (not a bool or float).
fn one_action(item: &Bound<'_, PyAny>) -> Result<i64, String> {
    let not_int = || {
        format!(
            "action {} ({}) is not an integer candidate index (or -1)",
            item.repr().map(|r| r.to_string()).unwrap_or_default(),
            type_name(item)
        )
    };
    if item.is_instance_of::<PyBool>() || item.is_instance_of::<PyFloat>() {
        return Err(not_int());
    }
    let int = if item.is_instance_of::<PyInt>() {
        item.clone()
    } else if item.get_type().hasattr("__index__").unwrap_or(false) {
        // numpy integer scalars; a numpy bool's __index__ refuses.
        item.call_method0("__index__").map_err(|_| not_int())?
    } else {
        return Err(not_int());
    };
    int.extract::<i64>()
        .map_err(|_| format!("action {int} is out of range (a candidate index in 0..m, or -1)"))
}

/// `actions` (a sequence of integers, or a 1-D integer numpy array), one
/// per entry of `vehicles`; the core checks the count and the range.
pub fn actions_from_py(
    actions: &Bound<'_, PyAny>,
    vehicles: &[usize],
) -> Result<Vec<i64>, BadActions> {
    let whole = |message: String| BadActions {
        vehicle: None,
        message,
    };
    let items: Bound<'_, PyAny> = if let Ok(arr) = actions.cast::<PyUntypedArray>() {
        if arr.ndim() != 1 {
            return Err(whole(format!(
                "actions must be a 1-D array, {WANTED}; got an array of shape ({})",
                arr.shape()
                    .iter()
                    .map(|d| format!("{d},"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )));
        }
        let dtype = arr.dtype();
        match dtype.kind() {
            b'i' | b'u' => {
                let list = arr
                    .call_method0("tolist")
                    .map_err(|e| whole(format!("actions: {e}")))?;
                return list.extract::<Vec<i64>>().map_err(|_| {
                    whole(format!(
                        "actions hold a value out of range ({WANTED}): {list}"
                    ))
                });
            }
            b'O' => arr.clone().into_any(),
            _ => {
                return Err(whole(format!(
                    "actions must be integers, {WANTED}; got an array of dtype {}",
                    dtype.str().map(|s| s.to_string()).unwrap_or_default()
                )))
            }
        }
    } else if actions.is_instance_of::<PyString>() || actions.is_instance_of::<PyBytes>() {
        return Err(whole(format!(
            "actions must be a sequence of integers, {WANTED}; got a {}",
            type_name(actions)
        )));
    } else {
        actions.clone()
    };
    let iter = items.try_iter().map_err(|_| {
        whole(format!(
            "actions must be a sequence of integers or an integer numpy array, {WANTED}; got a {}",
            type_name(actions)
        ))
    })?;
    let mut out = Vec::with_capacity(vehicles.len());
    for (i, item) in iter.enumerate() {
        let at = |message: String| match vehicles.get(i) {
            Some(&v) => BadActions {
                vehicle: Some(v),
                message,
            },
            None => BadActions {
                vehicle: None,
                message: format!(
                    "entry {i} (there are {} deciding vehicles): {message}",
                    vehicles.len()
                ),
            },
        };
        let item = item.map_err(|e| whole(format!("actions: {e}")))?;
        out.push(one_action(&item).map_err(at)?);
    }
    Ok(out)
}

/// A Python object's `decide(observation) -> actions`, as the core's
/// [`Decider`]; the first exception it raises is kept for the caller to
/// chain (`raise coop.RunError(...) from exc`).
pub struct PyPolicy {
    /// The variant it drives.
    pub variant: String,
    obj: Py<PyAny>,
    raised: Mutex<Option<PyErr>>,
    /// The engine's threads inside `decide`, for Ctrl-C to interrupt.
    pub running: Running,
}

/// Checks that `obj` has a callable `decide`.
pub fn check_policy(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    match obj.getattr("decide") {
        Ok(d) if d.is_callable() => Ok(()),
        _ => Err(PyTypeError::new_err(format!(
            "{what} must be an object with a method decide(observation) -> actions (got a {})",
            type_name(obj)
        ))),
    }
}

/// Calls `policy.decide(obs)` and converts the answer. `Err(Some(e))` when
/// decide raised `e`; `Err(None)` with the message for unusable actions.
pub fn call_decide(
    py: Python<'_>,
    policy: &Bound<'_, PyAny>,
    obs: &Observation,
) -> Result<Vec<i64>, (Option<PyErr>, String)> {
    let raised = |e: PyErr| {
        let msg = format!(
            "{}.decide raised {}",
            type_name(policy),
            e.value(py)
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| e.to_string())
        );
        (Some(e), msg)
    };
    let o = PyObservation::from_core(py, obs).map_err(raised)?;
    let answer = policy.call_method1("decide", (o,)).map_err(raised)?;
    actions_from_py(&answer, &obs.vehicles).map_err(|b| (None, b.without_step()))
}

impl PyPolicy {
    pub fn new(variant: String, obj: Py<PyAny>) -> Self {
        Self {
            variant,
            obj,
            raised: Mutex::new(None),
            running: Running::default(),
        }
    }

    /// The exception decide raised, if it did.
    pub fn take_raised(&self) -> Option<PyErr> {
        self.raised.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

impl Decider for PyPolicy {
    fn decide(&self, obs: &Observation) -> Result<Vec<i64>, String> {
        Python::attach(|py| {
            let answer = self
                .running
                .run(py, || call_decide(py, self.obj.bind(py), obs));
            answer.map_err(|(err, msg)| {
                if let Some(e) = err {
                    let mut slot = self.raised.lock().unwrap_or_else(|p| p.into_inner());
                    slot.get_or_insert(e);
                }
                msg
            })
        })
    }
}

/// `coop.RunError(message)` raised from `cause` (what decide raised).
pub fn policy_raised(py: Python<'_>, message: String, cause: PyErr) -> PyErr {
    let err = run_failure(py, message);
    err.set_cause(py, Some(cause));
    err
}
