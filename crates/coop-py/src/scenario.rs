//! `coop.Scenario`: a validated scenario, with the text and overrides it was
//! loaded from so that further overrides report lines of the user's file.

use std::path::PathBuf;

use coop_core::Scenario;
use pyo3::exceptions::{PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use crate::conv;
use crate::errors::{scenario_error, scenario_problem};

/// A validated scenario (search or swarm).
#[pyclass(name = "Scenario", module = "coop", frozen)]
pub struct PyScenario {
    pub inner: Scenario,
    text: String,
    overrides: Vec<(String, String)>,
    origin: Option<String>,
    default_name: Option<String>,
}

impl PyScenario {
    /// Loads `text` with `overrides`; `origin` names the file in messages and
    /// `default_name` is the name a scenario without one takes.
    pub fn from_parts(
        py: Python<'_>,
        text: String,
        overrides: Vec<(String, String)>,
        origin: Option<String>,
        default_name: Option<String>,
    ) -> PyResult<Self> {
        Self::load_parts(py, text, overrides, origin, default_name, Vec::new())
    }

    /// [`PyScenario::from_parts`], serving the rasters in `known` as they
    /// are (read, parsed and held once for every variant of a scenario).
    fn load_parts(
        py: Python<'_>,
        text: String,
        overrides: Vec<(String, String)>,
        origin: Option<String>,
        default_name: Option<String>,
        known: coop_cli::input::Known,
    ) -> PyResult<Self> {
        // Data files relative to the scenario file's folder (the working
        // directory for a scenario given as text).
        let base = origin
            .as_deref()
            .map_or(std::path::PathBuf::from("."), |o| {
                coop_cli::input::folder_of(std::path::Path::new(o)).to_path_buf()
            });
        let read = coop_cli::input::file_reader(&base, known);
        let mut inner = Scenario::load_from(&text, &overrides, &read)
            .map_err(|e| scenario_error(py, &e, origin.as_deref()))?;
        drop(read);
        if let Some(n) = &default_name {
            inner.set_default_name(n);
        }
        Ok(Self {
            inner,
            text,
            overrides,
            origin,
            default_name,
        })
    }

    /// This scenario with `extra` overrides applied after its own.
    pub fn with_raw_overrides(
        &self,
        py: Python<'_>,
        extra: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let mut all = self.overrides.clone();
        all.extend(extra);
        Self::load_parts(
            py,
            self.text.clone(),
            all,
            self.origin.clone(),
            self.default_name.clone(),
            self.inner.rasters(),
        )
    }

    /// The file it was read from, as given.
    pub fn origin(&self) -> Option<&str> {
        self.origin.as_deref()
    }
}

/// `overrides=` (a dict of `--set` key paths to values) as `(path, TOML)`
/// pairs; a value with no TOML form is a `ScenarioError` naming its key.
pub fn overrides_from_py(
    py: Python<'_>,
    overrides: Option<&Bound<'_, PyAny>>,
    origin: Option<&str>,
) -> PyResult<Vec<(String, String)>> {
    let Some(o) = overrides.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    let d = o.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "overrides must be a dict of key paths to values (got {})",
            type_name(o)
        ))
    })?;
    let mut out = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("override keys must be strings (got {k:?})"))
        })?;
        let key = key.trim().to_owned();
        if key.is_empty() {
            return Err(scenario_problem(
                py,
                "",
                "an override needs a key path such as vehicles.speed",
                true,
                origin,
            ));
        }
        let raw = conv::py_to_toml(&v).map_err(|m| scenario_problem(py, &key, m, true, origin))?;
        out.push((key, raw));
    }
    Ok(out)
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// What `coop.load` was given: a path, or TOML text.
enum Source {
    Text(String),
    Path(PathBuf),
}

fn source_of(src: &Bound<'_, PyAny>) -> PyResult<Source> {
    if let Ok(s) = src.cast::<PyString>() {
        let s = s.to_cow()?.into_owned();
        let is_file = !s.contains('\n') && std::path::Path::new(&s).is_file();
        if !is_file && (s.contains('\n') || s.contains('=')) {
            return Ok(Source::Text(s));
        }
        return Ok(Source::Path(PathBuf::from(s)));
    }
    if let Ok(p) = src.extract::<PathBuf>() {
        return Ok(Source::Path(p));
    }
    Err(PyTypeError::new_err(format!(
        "load() takes a path or TOML text (got {})",
        type_name(src)
    )))
}

/// `coop.load(path_or_toml_text, overrides=None)`.
pub fn load(
    py: Python<'_>,
    src: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyScenario> {
    match source_of(src)? {
        Source::Text(text) => {
            let o = overrides_from_py(py, overrides, None)?;
            PyScenario::from_parts(py, text, o, None, None)
        }
        Source::Path(path) => {
            let shown = path.display().to_string();
            let text = coop_cli::input::read_scenario(&path)
                .map_err(|m| scenario_problem(py, "", m, false, None))?;
            let o = overrides_from_py(py, overrides, Some(&shown))?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            PyScenario::from_parts(py, text, o, Some(shown), Some(stem))
        }
    }
}

impl PyScenario {
    /// `variant` if the scenario has it (else a `ScenarioError` naming
    /// `variants.<name>`), or its first variant.
    pub fn variant_or_first(&self, py: Python<'_>, variant: Option<String>) -> PyResult<String> {
        let names = self.inner.variant_names();
        match variant {
            Some(v) if names.contains(&v) => Ok(v),
            Some(v) => Err(crate::errors::scenario_problem(
                py,
                &format!("variants.{v}"),
                format!(
                    "unknown variant `{v}`, expected one of {}",
                    names.join(", ")
                ),
                false,
                self.origin(),
            )),
            None => names
                .first()
                .cloned()
                .ok_or_else(|| crate::errors::coop_error(py, "the scenario has no variants")),
        }
    }
}

/// A scenario argument: a `Scenario`, or anything `coop.load` takes.
pub fn as_scenario<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyScenario>> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.clone());
    }
    Bound::new(py, load(py, obj, None)?)
}

fn lookup<'a>(root: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    let mut cur = root;
    for seg in key.split('.') {
        cur = match cur {
            toml::Value::Table(t) => t.get(seg)?,
            toml::Value::Array(a) => a.get(seg.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

#[pymethods]
impl PyScenario {
    /// The scenario's name (the file stem when the file gives none).
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// `"search"` or `"swarm"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }

    /// The default master seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// The default step count.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    /// The variant names, in file order.
    #[getter]
    fn variants(&self) -> Vec<String> {
        self.inner.variant_names()
    }

    /// The file it was read from (None for TOML text).
    #[getter]
    fn path(&self) -> Option<&str> {
        self.origin.as_deref()
    }

    /// The overrides applied, as key path -> TOML text.
    #[getter]
    fn overrides<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.overrides {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The scenario with every default filled in, as TOML that loads back
    /// to the same scenario (what Dask tasks and logs carry).
    #[getter]
    fn resolved_toml(&self) -> String {
        self.inner.resolved_toml()
    }

    /// The resolved value at a dotted key path, e.g. `"vehicles.count"` or
    /// `"vehicles.start.0"`.
    #[pyo3(signature = (key, default=None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let root: toml::Value = toml::from_str(&self.inner.resolved_toml())
            .map_err(|e| crate::errors::coop_error(py, format!("resolved TOML: {e}")))?;
        match (lookup(&root, key), default) {
            (Some(v), _) => conv::toml_to_py(py, v),
            (None, Some(d)) => Ok(d),
            (None, None) => Err(PyKeyError::new_err(key.to_owned())),
        }
    }

    /// A new scenario with these overrides applied on top of this one's.
    fn with_overrides(
        &self,
        py: Python<'_>,
        overrides: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let extra = overrides_from_py(py, overrides, self.origin.as_deref())?;
        self.with_raw_overrides(py, extra)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, kind={:?}, variants={:?}, steps={}, seed={})",
            self.inner.name(),
            self.inner.kind(),
            self.inner.variant_names(),
            self.inner.steps(),
            self.inner.seed()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.import("coop._coop")?.getattr("_scenario_from_parts")?;
        let args = (
            self.text.clone(),
            self.overrides.clone(),
            self.origin.clone(),
            self.default_name.clone(),
        );
        (f, args).into_pyobject(py)
    }
}

/// Rebuilds a pickled `Scenario`.
#[pyfunction]
pub fn _scenario_from_parts(
    py: Python<'_>,
    text: String,
    overrides: Vec<(String, String)>,
    origin: Option<String>,
    default_name: Option<String>,
) -> PyResult<PyScenario> {
    PyScenario::from_parts(py, text, overrides, origin, default_name)
}
