//! Every conversion between Rust and Python values, in one place: JSON
//! values (summaries, metrics) to Python objects, Python override values to
//! TOML text for the core, TOML values to Python, and result arrays and
//! metric series to numpy arrays.

use coop_core::record::{Array, Column};
use numpy::ndarray::{Array1, Array2, ArrayD, IxDyn};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;
use serde_json::Value;

/// A JSON value as the Python object `json.loads` would give.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)?
            } else if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?
            }
        }
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Metrics (an ordered name -> JSON map) as a Python dict, in order.
pub fn metrics_to_py<'py, 'a>(
    py: Python<'py>,
    m: impl IntoIterator<Item = (&'a String, &'a Value)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in m {
        d.set_item(k, json_to_py(py, v)?)?;
    }
    Ok(d)
}

/// A count, index or seed argument: a Python or numpy integer (not a
/// bool) in `0..=max`. A negative or too large one is a `ValueError` naming
/// the argument (not pyo3's nameless `OverflowError`), anything else a
/// `TypeError` naming it.
pub fn unsigned(v: &Bound<'_, PyAny>, name: &str, max: u64) -> PyResult<u64> {
    let shown = || {
        v.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into())
    };
    let not_int = || {
        let ty = v
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        PyTypeError::new_err(format!(
            "{name} must be an integer (got {} of type {ty})",
            shown()
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Err(not_int());
    }
    let int = if v.is_instance_of::<PyInt>() {
        v.clone()
    } else if v.get_type().hasattr("__index__").unwrap_or(false) {
        // numpy integers; a numpy bool's __index__ refuses.
        v.call_method0("__index__").map_err(|_| not_int())?
    } else {
        return Err(not_int());
    };
    if int.lt(0)? {
        return Err(PyValueError::new_err(format!(
            "{name} must be a non-negative integer (got {})",
            shown()
        )));
    }
    match int.extract::<u64>() {
        Ok(x) if x <= max => Ok(x),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be at most {max} (got {})",
            shown()
        ))),
    }
}

/// [`unsigned`] for an optional argument (None stays None).
pub fn opt_unsigned(v: Option<&Bound<'_, PyAny>>, name: &str, max: u64) -> PyResult<Option<u64>> {
    v.filter(|x| !x.is_none())
        .map(|x| unsigned(x, name, max))
        .transpose()
}

/// [`opt_unsigned`] up to `usize::MAX`, as a `usize`.
pub fn opt_usize(v: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<usize>> {
    Ok(opt_unsigned(v, name, usize::MAX as u64)?.map(|x| x as usize))
}

/// The deepest an override value may nest (lists and dicts in lists and
/// dicts). The same bound as the deepest key path an override may name
/// (coop-core's `MAX_KEY_DEPTH`): the deepest values of the format
/// (`vehicles.priors`, tables of polygons of vertices) nest six deep.
/// It keeps a self-referential or pathologically deep list from
/// overflowing the stack.
pub const MAX_VALUE_DEPTH: usize = coop_core::scenario::MAX_KEY_DEPTH;

fn toml_value(v: &Bound<'_, PyAny>, depth: usize) -> Result<toml_edit::Value, String> {
    let nested = |x: &Bound<'_, PyAny>| {
        if depth >= MAX_VALUE_DEPTH {
            return Err(format!(
                "the value nests lists or dicts more than {MAX_VALUE_DEPTH} deep \
                 (or contains itself)"
            ));
        }
        toml_value(x, depth + 1)
    };
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(b.is_true().into());
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(Into::into)
            .map_err(|_| format!("{v} is out of TOML's integer range"));
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(f.value().into());
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_cow().map_err(|e| e.to_string())?.into_owned().into());
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml_edit::InlineTable::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| format!("table keys must be strings (got {k})"))?;
            t.insert(&k, nested(&x)?);
        }
        return Ok(toml_edit::Value::InlineTable(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = toml_edit::Array::new();
        for x in v.try_iter().map_err(|e| e.to_string())? {
            a.push(nested(&x.map_err(|e| e.to_string())?)?);
        }
        return Ok(toml_edit::Value::Array(a));
    }
    if v.is_none() {
        return Err("None has no TOML value".into());
    }
    // numpy scalars and arrays, and anything else that says what it is.
    if let Ok(list) = v.call_method0("tolist") {
        if !list.is(v) {
            return nested(&list);
        }
    }
    if let Ok(b) = v.extract::<bool>() {
        return Ok(b.into());
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.into());
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(f.into());
    }
    let ty = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    Err(format!("a {ty} value has no TOML form"))
}

/// A Python override value as the TOML text `--set KEY=VALUE` would take:
/// `3`, `true`, `2.5`, `"random"`, `[0.2, 0.3, 0.5]`, `{ x = 1 }`.
pub fn py_to_toml(v: &Bound<'_, PyAny>) -> Result<String, String> {
    let mut value = toml_value(v, 0)?;
    value.decor_mut().clear();
    Ok(value.to_string())
}

/// A TOML value (from a scenario's resolved text) as a Python object.
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_bound_py_any(py)?,
        toml::Value::Integer(i) => i.into_bound_py_any(py)?,
        toml::Value::Float(f) => f.into_bound_py_any(py)?,
        toml::Value::Boolean(b) => b.into_bound_py_any(py)?,
        toml::Value::Datetime(d) => d.to_string().into_bound_py_any(py)?,
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A core array as a numpy float64 array of its shape.
pub fn array_to_py<'py>(py: Python<'py>, a: &Array) -> PyResult<Bound<'py, PyAny>> {
    let arr = ArrayD::from_shape_vec(IxDyn(&a.shape), a.data.clone())
        .map_err(|e| PyValueError::new_err(format!("array of shape {:?}: {e}", a.shape)))?;
    Ok(arr.into_pyarray(py).into_any())
}

/// A flat row-major buffer as a numpy float64 array of `shape`.
pub fn buffer_to_py<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let arr = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("array of shape {shape:?}: {e}")))?;
    Ok(arr.into_pyarray(py).into_any())
}

/// A metric series as numpy: integers as int64, numbers as float64 with NaN
/// where the value does not apply (JSON null), rows as a 2-D float64 array
/// (steps x row length, NaN-padded should rows differ in length).
pub fn column_to_py<'py>(py: Python<'py>, c: &Column) -> PyResult<Bound<'py, PyAny>> {
    Ok(match c {
        Column::Int(v) => {
            let data: Vec<i64> = v.iter().map(|&x| x as i64).collect();
            Array1::from_vec(data).into_pyarray(py).into_any()
        }
        Column::Float(v) => {
            let data: Vec<f64> = v.iter().map(|x| x.unwrap_or(f64::NAN)).collect();
            Array1::from_vec(data).into_pyarray(py).into_any()
        }
        Column::Rows(rows) => {
            let width = rows.iter().map(Vec::len).max().unwrap_or(0);
            let mut out = Array2::from_elem((rows.len(), width), f64::NAN);
            for (i, r) in rows.iter().enumerate() {
                for (j, x) in r.iter().enumerate() {
                    out[[i, j]] = *x;
                }
            }
            out.into_pyarray(py).into_any()
        }
    })
}

/// A series column rebuilt from its summary JSON: `step`-like integer
/// arrays, numbers with nulls, or rows of numbers.
pub fn column_from_json(v: &Value) -> Option<Column> {
    let a = v.as_array()?;
    if !a.is_empty() && a.iter().all(Value::is_array) {
        let rows = a
            .iter()
            .map(|r| {
                r.as_array()
                    .map(|r| r.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
            })
            .collect::<Option<Vec<Vec<f64>>>>()?;
        return Some(Column::Rows(rows));
    }
    if !a.is_empty() && a.iter().all(Value::is_u64) {
        return Some(Column::Int(a.iter().filter_map(Value::as_u64).collect()));
    }
    a.iter()
        .map(|x| match x {
            Value::Null => Some(None),
            other => other.as_f64().map(Some),
        })
        .collect::<Option<Vec<_>>>()
        .map(Column::Float)
}

/// A list of Python floats as a 1-D numpy array (for small per-step values).
pub fn vec_to_py<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyAny> {
    Array1::from_vec(v).into_pyarray(py).into_any()
}
