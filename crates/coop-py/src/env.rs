//! `coop._coop._VectorEnv`: the core's batch of learning environments
//! (`coop_core::run::env::VecEnv`), stepped with the GIL released and
//! written straight into fresh numpy arrays. `coop.env` (Python) builds the
//! PettingZoo and Gymnasium interfaces on it.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use coop_core::record::file::AtomicFile;
use coop_core::run::env::{
    Batch, EnvConfig, EnvError, Infeasible, Layout, Observe, Out, Reward, VecEnv,
};
use coop_core::search::options::{SearchOptions, Strategy};
use coop_core::Scenario;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::conv;
use crate::errors::{coop_error, log_error};
use crate::scenario::{as_scenario, PyScenario};

/// Fresh numpy arrays for one batch's outputs: one per output of the
/// core's record (`coop_core::env_outputs!`), shaped `(envs, *shape)`.
macro_rules! declare_arrays {
    ($( $name:ident: $ty:ty, $shape:expr, $group:ident $key:literal, $doc:literal; )*) => {
        struct Arrays<'py> {
            $( $name: Bound<'py, PyArrayDyn<$ty>>, )*
        }

        impl<'py> Arrays<'py> {
            fn new(py: Python<'py>, e: usize, l: &Layout) -> Self {
                // Zeroed rather than uninitialised: every element is
                // written, but zeroing costs little next to a step and
                // rules out stale memory.
                Self {
                    $( $name: {
                        let mut shape = vec![e];
                        shape.extend_from_slice(&($shape)(l));
                        PyArrayDyn::zeros(py, shape, false)
                    }, )*
                }
            }

            /// Runs `f` on the batch and views of the arrays with the GIL
            /// released (see [`PyVecEnv::with_env`] for the lock).
            fn fill<R: Send>(
                &self,
                py: Python<'_>,
                env: &Mutex<VecEnv>,
                f: impl for<'a> FnOnce(&mut VecEnv, Out<'a>) -> R + Send,
            ) -> R {
                // SAFETY: the arrays were just created here, are contiguous
                // and are not yet visible to any Python code, so nothing
                // else reads or writes them while `f` runs.
                unsafe {
                    let out = Out {
                        $( $name: self.$name.as_slice_mut().expect("contiguous"), )*
                    };
                    py.detach(move || f(&mut env.lock().unwrap_or_else(PoisonError::into_inner), out))
                }
            }

            /// `(observations, results)`: the arrays of group `obs` and of
            /// group `rest`, by their keys, in the record's order.
            fn into_dicts(
                self,
                py: Python<'py>,
            ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
                let obs = PyDict::new(py);
                let rest = PyDict::new(py);
                $(
                    let group = if stringify!($group) == "obs" { &obs } else { &rest };
                    group.set_item($key, self.$name)?;
                )*
                Ok((obs, rest))
            }
        }
    };
}

coop_core::env_outputs!(declare_arrays);

/// `_VectorEnv`'s batch, as a dict of `coop.env.VectorEnv`'s arguments of
/// the same names: how many copies, their seeds and threads.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct BatchArgs<'py> {
    num_envs: Bound<'py, PyAny>,
    seed: Option<Bound<'py, PyAny>>,
    autoreset: bool,
    threads: Bound<'py, PyAny>,
    max_memory: Option<Bound<'py, PyAny>>,
}

/// `_VectorEnv`'s configuration, as a dict of `coop.env.VectorEnv`'s
/// options of the same names: what each copy observes, is rewarded by and
/// leaves to built-in strategies.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct ConfigArgs<'py> {
    patch: Bound<'py, PyAny>,
    patch_cell: Option<f64>,
    max_others: Option<Bound<'py, PyAny>>,
    others_range: Option<f64>,
    reward: String,
    builtin: Vec<(usize, String)>,
    steps: Option<Bound<'py, PyAny>>,
    log_dir: Option<PathBuf>,
    infeasible: String,
    observe: Option<Vec<String>>,
}

impl ConfigArgs<'_> {
    /// The engine's configuration for scenario `o`, the defaults of
    /// [`EnvConfig::new`] where an option is `None` (or `"auto"`).
    fn config(&self, o: &SearchOptions) -> PyResult<EnvConfig> {
        let patch = usize_arg(&self.patch, "patch")?;
        let max_others = conv::opt_usize(self.max_others.as_ref(), "max_others")?;
        let steps = conv::opt_unsigned(self.steps.as_ref(), "steps", u64::MAX)?;
        let mut config = EnvConfig::new(o);
        config.patch = patch;
        if let Some(c) = self.patch_cell {
            config.patch_cell = c;
        }
        if let Some(k) = max_others {
            config.max_others = k;
        }
        if let Some(r) = self.others_range {
            config.others_range = r;
        }
        config.reward = match self.reward.as_str() {
            "auto" => config.reward,
            "uncertainty" => Reward::Uncertainty,
            "target_gain" => Reward::TargetGain,
            other => {
                return Err(PyValueError::new_err(format!(
                    "reward must be \"auto\", \"uncertainty\" or \"target_gain\" (got {other:?})"
                )))
            }
        };
        let n = config.strategies.len();
        for (i, s) in &self.builtin {
            let agent = format!("vehicle_{i}");
            if *i >= n {
                return Err(PyValueError::new_err(format!(
                    "builtin: there is no {agent} (the scenario has vehicle_0 to vehicle_{})",
                    n.saturating_sub(1)
                )));
            }
            config.strategies[*i] = Some(strategy(s, &agent)?);
        }
        if let Some(s) = steps {
            config.steps = s;
        }
        config.log_dir = self.log_dir.clone();
        config.infeasible = match self.infeasible.as_str() {
            "nearest" => Infeasible::Nearest,
            "error" => Infeasible::Error,
            other => {
                return Err(PyValueError::new_err(format!(
                    "infeasible must be \"nearest\" or \"error\" (got {other:?})"
                )))
            }
        };
        if let Some(parts) = &self.observe {
            config.observe = Observe::from_names(parts.iter().map(String::as_str))
                .map_err(PyValueError::new_err)?;
        }
        Ok(config)
    }
}

/// A count or index argument as a `usize` (see [`conv::unsigned`]).
fn usize_arg(v: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    Ok(conv::unsigned(v, name, usize::MAX as u64)? as usize)
}

/// The Python exception for an environment's refusal.
fn env_error(py: Python<'_>, e: EnvError) -> PyErr {
    match e {
        EnvError::Action { .. } | EnvError::Setup(_) => PyValueError::new_err(e.to_string()),
        EnvError::Log { .. } => coop_error(py, e.to_string()),
    }
}

fn strategy(name: &str, agent: &str) -> PyResult<Strategy> {
    match Strategy::from_name(name).filter(|s| s.built_in()) {
        Some(s) => Ok(s),
        None => Err(PyValueError::new_err(format!(
            "builtin: {agent} cannot be left to `{name}`: expected one of {}",
            builtin_strategies().join(", ")
        ))),
    }
}

/// The strategies a vehicle can be left to, by name (`coop.env.BUILTIN_STRATEGIES`).
pub fn builtin_strategies() -> Vec<&'static str> {
    Strategy::ALL
        .iter()
        .filter(|s| s.built_in())
        .map(|s| s.name())
        .collect()
}

/// Checks that episode logs can be written in `dir`, creating it as the
/// first log would: a `log_dir` that cannot take them is refused when the
/// batch is built, not when the first episode ends (and is lost).
fn check_log_dir(dir: &Path) -> Result<(), String> {
    let shown = dir.display();
    if std::fs::metadata(dir).is_ok_and(|m| !m.is_dir()) {
        return Err(format!(
            "log_dir {shown} is not a directory: give the directory to write episode logs in"
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("log_dir {shown}: cannot create the directory: {e}"))?;
    // A temporary file that is never put in place: it leaves nothing.
    AtomicFile::create(&dir.join(".coop-log-dir-check.mcap"))
        .map(drop)
        .map_err(|e| format!("log_dir {shown} cannot take episode logs: {e}"))
}

/// A batch of learning environments over one search variant (see
/// `coop.env.VectorEnv`, which wraps it).
#[pyclass(name = "_VectorEnv", module = "coop._coop")]
pub struct PyVecEnv {
    /// Locked only with the GIL released (see [`PyVecEnv::with_env`]).
    inner: Mutex<VecEnv>,
    /// The batch's fixed shapes and names, read without the lock.
    layout: Layout,
    /// (width, height, cell size) of the region.
    region: (f64, f64, f64),
    #[pyo3(get)]
    variant: String,
    #[pyo3(get)]
    num_envs: usize,
    #[pyo3(get)]
    steps: u64,
    #[pyo3(get)]
    reward_kind: &'static str,
    #[pyo3(get)]
    learners: Vec<usize>,
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (scenario, variant, batch, config))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        variant: Option<String>,
        batch: BatchArgs<'_>,
        config: ConfigArgs<'_>,
    ) -> PyResult<Self> {
        // Counts as the engine takes them; it checks their ranges.
        let num_envs = usize_arg(&batch.num_envs, "num_envs")?;
        let seed = conv::opt_unsigned(batch.seed.as_ref(), "seed", u64::MAX)?;
        let threads = usize_arg(&batch.threads, "threads")?;
        let max_memory = conv::opt_unsigned(batch.max_memory.as_ref(), "max_memory", u64::MAX)?;
        let bound = as_scenario(py, scenario)?;
        let sc: &PyScenario = bound.get();
        let Scenario::Search(o) = &sc.inner else {
            return Err(PyValueError::new_err(
                "the learning environment runs search scenarios; this one is a swarm",
            ));
        };
        let variant = sc.variant_or_first(py, variant)?;
        let config = config.config(o)?;
        let n = config.strategies.len();
        let learners = (0..n).filter(|&i| config.strategies[i].is_none()).collect();
        let seed = seed.unwrap_or_else(|| sc.inner.seed());
        let steps = config.steps;
        let reward_kind = config.reward.name();
        let scenario = sc.inner.clone();
        let inner = py
            .detach(|| {
                let batch = Batch {
                    num_envs,
                    seed,
                    autoreset: batch.autoreset,
                    threads,
                    max_memory: max_memory.or_else(coop_cli::available_memory),
                };
                VecEnv::new(&scenario, &variant, config, &batch)
            })
            .map_err(|e| env_error(py, e))?;
        // Once the rest is known good, so that a refused batch leaves no
        // directory behind.
        if let Some(dir) = &inner.env(0).config().log_dir {
            check_log_dir(dir).map_err(|m| log_error(py, m))?;
        }
        let layout = inner.layout().clone();
        let g = inner.env(0).sim().geometry();
        let region = (g.width(), g.height(), g.cell);
        Ok(Self {
            inner: Mutex::new(inner),
            layout,
            region,
            variant,
            num_envs,
            steps,
            reward_kind,
            learners,
        })
    }

    /// (N, m, T, P, K): vehicles, candidates, terms, patch side, others.
    #[getter]
    fn dims(&self) -> (usize, usize, usize, usize, usize) {
        let l = &self.layout;
        (l.n, l.m, l.t, l.patch, l.k)
    }

    /// The terms' names (the last axis of `terms`).
    #[getter]
    fn term_names(&self) -> Vec<String> {
        self.layout
            .term_names
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    }

    /// The metrics' names (the columns of `metrics`).
    #[getter]
    fn metric_names(&self) -> Vec<String> {
        self.layout.metric_names.clone()
    }

    /// (width, height, cell size) of the region.
    #[getter]
    fn region(&self) -> (f64, f64, f64) {
        self.region
    }

    /// Resets every copy (copy i to `seed + i` when given); returns
    /// `(observations, results)` dicts of stacked arrays.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let seed = conv::opt_unsigned(seed, "seed", u64::MAX)?;
        let arrays = Arrays::new(py, self.num_envs, &self.layout);
        arrays
            .fill(py, &self.inner, |env, out| env.reset(seed, out))
            .map_err(|e| env_error(py, e))?;
        arrays.into_dicts(py)
    }

    /// Resets copy i to `seeds[i]` (one per copy); returns `(observations,
    /// results)` as `reset` does.
    fn reset_each<'py>(
        &self,
        py: Python<'py>,
        seeds: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let seeds = seeds
            .iter()
            .map(|s| conv::opt_unsigned(Some(s), "seed", u64::MAX).map(|s| s.unwrap_or(0)))
            .collect::<PyResult<Vec<u64>>>()?;
        let arrays = Arrays::new(py, self.num_envs, &self.layout);
        arrays
            .fill(py, &self.inner, |env, out| env.reset_each(&seeds, out))
            .map_err(|e| env_error(py, e))?;
        arrays.into_dicts(py)
    }

    /// Same-step autoreset: resets the copies whose episode just ended;
    /// returns `(observations, results, reset)`, the first two with those
    /// copies' new first rows (the other rows zero), `reset` which copies.
    fn reset_done<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Vec<bool>)> {
        let arrays = Arrays::new(py, self.num_envs, &self.layout);
        let done = arrays
            .fill(py, &self.inner, |env, out| env.reset_done(out))
            .map_err(|e| env_error(py, e))?;
        let (obs, rest) = arrays.into_dicts(py)?;
        Ok((obs, rest, done))
    }

    /// Steps every copy with `actions`, an (num_envs, N) int64 array.
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let actions: PyReadonlyArray2<'py, i64> = actions.extract().map_err(|_| {
            PyTypeError::new_err("actions must be a 2-D int64 numpy array (num_envs, N)")
        })?;
        let a = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("actions must be a contiguous array"))?
            .to_vec();
        let arrays = Arrays::new(py, self.num_envs, &self.layout);
        arrays
            .fill(py, &self.inner, |env, out| env.step(&a, out))
            .map_err(|e| env_error(py, e))?;
        arrays.into_dicts(py)
    }

    /// Copy `i`'s team map (rows, cols): the certainty the metrics read.
    fn team_map<'py>(&self, py: Python<'py>, i: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let i = self.check_copy(i)?;
        let (values, rows, cols) = self.with_env(py, |v| {
            let sim = v.env(i).sim();
            let g = sim.geometry();
            let values = coop_core::map::SearchMap::values(sim.team_map()).to_vec();
            (values, g.rows, g.cols)
        });
        Ok(PyArray1::from_vec(py, values)
            .reshape([rows, cols])?
            .into_any())
    }

    /// Copy `i`'s vehicles' poses p(k) (N, 3): x, y, heading (radians).
    fn poses<'py>(&self, py: Python<'py>, i: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let i = self.check_copy(i)?;
        let (data, n) = self.with_env(py, |v| {
            let sim = v.env(i).sim();
            let data: Vec<f64> = sim
                .vehicles
                .iter()
                .flat_map(|v| [v.pose.pos.x, v.pose.pos.y, v.pose.heading])
                .collect();
            (data, sim.vehicles.len())
        });
        Ok(PyArray1::from_vec(py, data).reshape([n, 3])?.into_any())
    }

    /// Writes the logs of the episodes in progress (when logging).
    fn flush(&self, py: Python<'_>) -> PyResult<()> {
        self.with_env(py, VecEnv::flush)
            .map_err(|e| env_error(py, e))
    }
}

impl PyVecEnv {
    /// Runs `f` on the batch with the GIL released. The lock is taken only
    /// off the GIL, and the GIL is never taken while it is held, so a
    /// second thread (a monitor reading `team_map` while a trainer steps)
    /// waits for the first instead of holding the GIL the first needs back.
    fn with_env<R: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut VecEnv) -> R + Send) -> R {
        let inner = &self.inner;
        py.detach(move || f(&mut inner.lock().unwrap_or_else(PoisonError::into_inner)))
    }

    /// Copy `i`'s index, or a `ValueError` naming it.
    fn check_copy(&self, i: &Bound<'_, PyAny>) -> PyResult<usize> {
        let i = usize_arg(i, "i (the copy)")?;
        if i >= self.num_envs {
            return Err(PyValueError::new_err(format!(
                "env {i}: there are {} copies (0 to {})",
                self.num_envs,
                self.num_envs - 1
            )));
        }
        Ok(i)
    }
}
