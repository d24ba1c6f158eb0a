//! `coop.Result` and `coop.Variant`: what a run (or a log) holds, as the
//! `--json` summary, numpy arrays and pandas DataFrames.

use std::sync::Arc;

use coop_core::map::SearchMap;
use coop_core::record::decode::Grids;
use coop_core::record::mcap::ChannelInfo;
use coop_core::record::{Column, RunResult, VariantResult};
use coop_core::search::SearchSim;
use coop_core::Scenario;
use pyo3::exceptions::{PyImportError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

use crate::conv;
use crate::errors::coop_error;
use crate::scenario::PyScenario;

/// The parts of a run that Python reads (log messages already written).
pub struct RunData {
    /// The run itself, without its log messages.
    pub run: RunResult,
    /// The summary stored in a log, returned as it is.
    pub stored_summary: Option<Value>,
    /// A log's map grids by variant, as bytes until `maps` is asked for
    /// (empty for a run).
    pub maps: Vec<Option<Grids>>,
    /// A log's channels (empty for a run).
    pub channels: Vec<ChannelInfo>,
    /// The log it was read from or written to.
    pub log_path: Option<String>,
}

impl RunData {
    /// A run's result; its log messages are dropped (they were written, or
    /// never asked for).
    pub fn from_run(mut run: RunResult, log_path: Option<String>) -> Self {
        for v in &mut run.variants {
            v.log = Vec::new();
        }
        Self {
            run,
            stored_summary: None,
            maps: Vec::new(),
            channels: Vec::new(),
            log_path,
        }
    }

    fn summary(&self) -> Value {
        match &self.stored_summary {
            Some(s) => s.clone(),
            None => self.run.summary(),
        }
    }
}

/// What a run produced: every variant's final metrics, series and arrays.
#[pyclass(name = "Result", module = "coop", frozen)]
pub struct PyRunResult {
    data: Arc<RunData>,
}

impl PyRunResult {
    pub fn new(data: RunData) -> Self {
        Self {
            data: Arc::new(data),
        }
    }

    fn index_of(&self, name: &str) -> PyResult<usize> {
        self.data
            .run
            .variants
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "no variant `{name}`; the variants are {}",
                    self.names().join(", ")
                ))
            })
    }

    fn names(&self) -> Vec<String> {
        self.data
            .run
            .variants
            .iter()
            .map(|v| v.name.clone())
            .collect()
    }
}

/// What to install for `to_pandas()` (`coop-sim` is not on the package
/// index: the extra installs from the checkout); the same as the Python
/// layer's `coop._PANDAS_HINT`.
const PANDAS_HINT: &str = "to_pandas() needs pandas: pip install pandas (or, from the repository root, pip install './crates/coop-py[pandas]')";

fn pandas(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("pandas")
        .map_err(|_| PyImportError::new_err(PANDAS_HINT))
}

/// One variant's series as DataFrame columns: scalar series as they are,
/// rows of numbers (the swarm's distances) as `NAME_1`, `NAME_2`, ...
fn series_columns<'py>(
    py: Python<'py>,
    v: &VariantResult,
    cols: &Bound<'py, PyDict>,
) -> PyResult<()> {
    for (k, c) in &v.series {
        match c {
            Column::Rows(rows) => {
                let width = rows.iter().map(Vec::len).max().unwrap_or(0);
                for j in 0..width {
                    let col: Vec<f64> = rows
                        .iter()
                        .map(|r| r.get(j).copied().unwrap_or(f64::NAN))
                        .collect();
                    cols.set_item(format!("{k}_{}", j + 1), conv::vec_to_py(py, col))?;
                }
            }
            other => cols.set_item(k, conv::column_to_py(py, other)?)?,
        }
    }
    Ok(())
}

fn series_len(v: &VariantResult) -> usize {
    v.series.values().map(Column::len).max().unwrap_or(0)
}

#[pymethods]
impl PyRunResult {
    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.data.run.scenario
    }

    /// `"search"` or `"swarm"`.
    #[getter]
    fn kind(&self) -> &str {
        &self.data.run.kind
    }

    /// The master seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.data.run.seed
    }

    /// Steps simulated.
    #[getter]
    fn steps(&self) -> u64 {
        self.data.run.steps
    }

    /// The scenario with every default filled in, as TOML.
    #[getter]
    fn resolved_toml(&self) -> &str {
        &self.data.run.resolved_toml
    }

    /// The variant names, in scenario order.
    #[getter]
    fn variants(&self) -> Vec<String> {
        self.names()
    }

    /// The MCAP log this result was written to or read from.
    #[getter]
    fn log_path(&self) -> Option<&str> {
        self.data.log_path.as_deref()
    }

    /// A log's channels: topic, schema, encodings and message count (empty
    /// for a run).
    #[getter]
    fn channels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for c in &self.data.channels {
            let d = PyDict::new(py);
            d.set_item("topic", &c.topic)?;
            d.set_item("schema", &c.schema)?;
            d.set_item("schema_encoding", &c.schema_encoding)?;
            d.set_item("message_encoding", &c.message_encoding)?;
            d.set_item("count", c.count)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The object `coop run --json` prints for the same scenario and seed.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        conv::json_to_py(py, &self.data.summary())
    }

    /// The variant `name`.
    fn variant(&self, name: &str) -> PyResult<PyVariant> {
        Ok(PyVariant {
            data: Arc::clone(&self.data),
            index: self.index_of(name)?,
        })
    }

    fn __getitem__(&self, name: &str) -> PyResult<PyVariant> {
        self.variant(name)
    }

    fn __contains__(&self, name: &str) -> bool {
        self.data.run.variants.iter().any(|v| v.name == name)
    }

    fn __len__(&self) -> usize {
        self.data.run.variants.len()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let items: Vec<PyVariant> = (0..self.data.run.variants.len())
            .map(|index| PyVariant {
                data: Arc::clone(&self.data),
                index,
            })
            .collect();
        PyList::new(py, items)?.try_iter().map(Bound::into_any)
    }

    /// Every variant's final metrics, as `{variant: {metric: value}}`.
    fn finals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for v in &self.data.run.variants {
            d.set_item(&v.name, conv::metrics_to_py(py, &v.final_metrics)?)?;
        }
        Ok(d)
    }

    /// Every variant's series in one long DataFrame: a `variant` column,
    /// then one column per series.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = pandas(py)?;
        let frames = PyList::empty(py);
        for v in &self.data.run.variants {
            let cols = PyDict::new(py);
            let names = vec![v.name.as_str(); series_len(v)];
            cols.set_item("variant", names)?;
            series_columns(py, v, &cols)?;
            frames.append(pd.getattr("DataFrame")?.call1((cols,))?)?;
        }
        let kw = PyDict::new(py);
        kw.set_item("ignore_index", true)?;
        pd.getattr("concat")?.call((frames,), Some(&kw))
    }

    /// The final metrics as a DataFrame, one row per variant.
    fn final_to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = pandas(py)?;
        let rows = PyList::empty(py);
        for v in &self.data.run.variants {
            let d = PyDict::new(py);
            d.set_item("variant", &v.name)?;
            for (k, x) in &v.final_metrics {
                d.set_item(k, conv::json_to_py(py, x)?)?;
            }
            rows.append(d)?;
        }
        pd.getattr("DataFrame")?.call1((rows,))
    }

    /// The a priori search map S(x, y; theta(0)) (rows x cols, row 0 at
    /// y = 0): the polygons and target prior the vehicles start from.
    fn a_priori_map<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        // The resolved scenario names its data files by absolute path.
        let read = coop_cli::input::file_reader(std::path::Path::new("."), Vec::new());
        let s = Scenario::load_from(&self.data.run.resolved_toml, &[], &read)
            .map_err(|e| coop_error(py, format!("the result's scenario does not load: {e}")))?;
        let Scenario::Search(o) = &s else {
            return Err(coop_error(py, "a_priori_map() is for search results"));
        };
        let first = s.variant_names().into_iter().next().unwrap_or_default();
        let sim = SearchSim::new(o, &first, self.data.run.seed);
        let g = sim.geometry();
        conv::buffer_to_py(py, sim.team_map().values().to_vec(), &[g.rows, g.cols])
    }

    /// The scenario this result was run from (its resolved TOML).
    fn load_scenario(&self, py: Python<'_>) -> PyResult<PyScenario> {
        PyScenario::from_parts(
            py,
            self.data.run.resolved_toml.clone(),
            Vec::new(),
            None,
            None,
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Result(scenario={:?}, kind={:?}, seed={}, steps={}, variants={:?})",
            self.data.run.scenario,
            self.data.run.kind,
            self.data.run.seed,
            self.data.run.steps,
            self.names()
        )
    }
}

/// One variant of a result.
#[pyclass(name = "Variant", module = "coop", frozen)]
pub struct PyVariant {
    data: Arc<RunData>,
    index: usize,
}

impl PyVariant {
    fn v(&self) -> &VariantResult {
        &self.data.run.variants[self.index]
    }

    /// A log's map grids, if it has them.
    fn grids(&self) -> Option<&Grids> {
        self.data.maps.get(self.index)?.as_ref()
    }

    fn array<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        if let (Some(g), "maps") = (self.grids(), key) {
            return conv::array_to_py(py, &g.to_array()).map(Some);
        }
        self.v()
            .arrays
            .get(key)
            .map(|a| conv::array_to_py(py, a))
            .transpose()
    }

    /// The names of the arrays, in order (a log's `maps` after `final_map`).
    fn array_names(&self) -> Vec<&str> {
        let mut names = Vec::new();
        for k in self.v().arrays.keys() {
            if k == "map_steps" && self.grids().is_some() {
                names.push("maps");
            }
            names.push(k.as_str());
        }
        names
    }
}

#[pymethods]
impl PyVariant {
    /// The variant's name.
    #[getter]
    fn name(&self) -> &str {
        &self.v().name
    }

    /// Final metrics (None where a metric does not apply).
    #[getter]
    fn r#final<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        conv::metrics_to_py(py, &self.v().final_metrics)
    }

    /// Metric series, one entry per recorded step, as numpy arrays.
    #[getter]
    fn series<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, c) in &self.v().series {
            d.set_item(k, conv::column_to_py(py, c)?)?;
        }
        Ok(d)
    }

    /// Every array of the variant (trajectories, maps, positions...).
    #[getter]
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for k in self.array_names() {
            d.set_item(k, self.array(py, k)?)?;
        }
        Ok(d)
    }

    /// One metric series by name.
    fn metric<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.v().series.get(name) {
            Some(c) => conv::column_to_py(py, c),
            None => Err(PyKeyError::new_err(format!(
                "no series `{name}`; the series are {}",
                self.v()
                    .series
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// Search: vehicle positions, vehicles x (steps + 1) x 2.
    #[getter]
    fn trajectories<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "trajectories")
    }

    /// Search, with a `region.origin`: vehicle positions in latitude and
    /// longitude (degrees, WGS 84), vehicles x (steps + 1) x 2; `None`
    /// for a region off the map.
    #[getter]
    fn trajectories_latlon<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "trajectories_latlon")
    }

    /// Search: vehicle headings in radians, vehicles x (steps + 1).
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "headings")
    }

    /// Search: the team's combined certainty map at the end, rows x cols
    /// (row 0 at y = 0).
    #[getter]
    fn final_map<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "final_map")
    }

    /// Search with `[targets]`: each vehicle's final target map (the
    /// probability of a target per cell), vehicles x rows x cols; None
    /// without targets.
    #[getter]
    fn target_map<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "target_map")
    }

    /// Search with `[targets]`: the real targets' positions, targets x
    /// (steps + 1) x 2; None without targets.
    #[getter]
    fn target_tracks<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "target_tracks")
    }

    /// Search with `[targets]`: one row per engagement, in order: step,
    /// vehicle, committed cell, engaged real target (-1 for none); None
    /// without targets.
    #[getter]
    fn engagements<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "engagements")
    }

    /// Search with `engage.bases`: one row per landing on a base, in
    /// order: step landed, vehicle, base (its index), step it resumed (-1
    /// while recharging); None without bases.
    #[getter]
    fn recharges<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "recharges")
    }

    /// Swarm: member positions, members x (steps + 1) x M.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "positions")
    }

    /// Swarm: inter-neighbour distances |e^i(t)|, (members - 1) x (steps + 1).
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.array(py, "distances")
    }

    /// The series as a DataFrame, one row per step.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = pandas(py)?;
        let cols = PyDict::new(py);
        series_columns(py, self.v(), &cols)?;
        pd.getattr("DataFrame")?.call1((cols,))
    }

    fn __repr__(&self) -> String {
        let v = self.v();
        format!(
            "Variant(name={:?}, series={:?}, arrays={:?})",
            v.name,
            v.series.keys().collect::<Vec<_>>(),
            self.array_names()
        )
    }
}
