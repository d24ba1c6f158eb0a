//! `coop.Simulation`: one variant driven step by step from Python, over the
//! core's own `SearchSim` or `SwarmSim` (and, for swarms, the core's
//! `Tracker` measuring each step as `coop run` does).

use std::sync::atomic::{AtomicBool, Ordering};

use coop_core::scenario::swarm::SwarmOptions;
use coop_core::search::SearchSim;
use coop_core::swarm::metrics::Tracker;
use coop_core::swarm::SwarmSim;
use coop_core::{RunError, Scenario};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;

use crate::conv;
use crate::errors::{coop_error, run_error, scenario_problem};
use crate::interrupt::cancellable;
use crate::scenario::{as_scenario, PyScenario};

/// A swarm variant and the core's tracker, observing every step as
/// `coop run` does.
struct SwarmRun {
    sim: SwarmSim,
    tracker: Tracker,
}

impl SwarmRun {
    fn new(o: &SwarmOptions, variant: &str, seed: u64) -> Self {
        let sim = SwarmSim::new(o, variant, seed);
        let mut tracker = Tracker::for_sim(&sim, o.swarm.radius, o.swarm.tolerance);
        tracker.observe_sim(&sim);
        Self { sim, tracker }
    }

    fn step(&mut self) {
        self.sim.step();
        self.tracker.observe_sim(&self.sim);
    }
}

enum Sim {
    Search(Box<SearchSim>),
    Swarm(Box<SwarmRun>),
}

impl Sim {
    fn step(&mut self) {
        match self {
            Sim::Search(s) => s.step(),
            Sim::Swarm(s) => s.step(),
        }
    }
}

/// One variant of a scenario, advanced step by step.
#[pyclass(name = "Simulation", module = "coop")]
pub struct PySimulation {
    sim: Sim,
    kind: &'static str,
    variant: String,
    seed: u64,
}

impl PySimulation {
    fn search(&self, py: Python<'_>, what: &str) -> PyResult<&SearchSim> {
        match &self.sim {
            Sim::Search(s) => Ok(s),
            Sim::Swarm(_) => Err(coop_error(
                py,
                format!("{what} is for search simulations; this one is a swarm"),
            )),
        }
    }

    fn swarm(&self, py: Python<'_>, what: &str) -> PyResult<&SwarmRun> {
        match &self.sim {
            Sim::Swarm(s) => Ok(s),
            Sim::Search(_) => Err(coop_error(
                py,
                format!("{what} is for swarm simulations; this one is a search"),
            )),
        }
    }
}

#[pymethods]
impl PySimulation {
    /// Variant `variant` (default: the first) of `scenario` under master
    /// seed `seed` (default: the scenario's), at step 0.
    #[new]
    #[pyo3(signature = (scenario, variant=None, seed=None))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        variant: Option<String>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let sc = as_scenario(py, scenario)?;
        let sc: &PyScenario = sc.get();
        let names = sc.inner.variant_names();
        let variant = match variant {
            Some(v) if names.contains(&v) => v,
            Some(v) => {
                return Err(scenario_problem(
                    py,
                    &format!("variants.{v}"),
                    format!(
                        "unknown variant `{v}`, expected one of {}",
                        names.join(", ")
                    ),
                    false,
                    sc.origin(),
                ))
            }
            None => names
                .first()
                .cloned()
                .ok_or_else(|| coop_error(py, "the scenario has no variants"))?,
        };
        let seed = seed.unwrap_or_else(|| sc.inner.seed());
        let sim = match &sc.inner {
            Scenario::Search(o) => Sim::Search(Box::new(SearchSim::new(o, &variant, seed))),
            Scenario::Swarm(o) => Sim::Swarm(Box::new(SwarmRun::new(o, &variant, seed))),
        };
        Ok(Self {
            sim,
            kind: sc.inner.kind(),
            variant,
            seed,
        })
    }

    /// `"search"` or `"swarm"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }

    /// The variant simulated.
    #[getter]
    fn variant(&self) -> &str {
        &self.variant
    }

    /// The master seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps completed so far (k for search, t for swarms).
    #[getter]
    fn step_index(&self) -> u64 {
        match &self.sim {
            Sim::Search(s) => s.step_index(),
            Sim::Swarm(s) => s.sim.step_index(),
        }
    }

    /// Advances `n` steps with the GIL released (Ctrl-C stops at a step
    /// boundary and raises `coop.Interrupted`).
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let sim = &mut self.sim;
        let done = cancellable(py, move |cancel: &AtomicBool| {
            for _ in 0..n {
                if cancel.load(Ordering::Relaxed) {
                    return Err(RunError::Cancelled);
                }
                sim.step();
            }
            Ok(())
        })?;
        done.map_err(|e| run_error(py, &e))
    }

    /// The metrics at the current step, as `coop run` reports them.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.sim {
            Sim::Search(s) => {
                let mut m = s.metrics();
                let (sent, dropped) = s.message_counts();
                m.insert("messages_sent".into(), json!(sent));
                m.insert("messages_dropped".into(), json!(dropped));
                conv::metrics_to_py(py, &m)
            }
            Sim::Swarm(s) => {
                conv::metrics_to_py(py, &coop_core::swarm::final_metrics(&s.sim, &s.tracker))
            }
        }
    }

    /// Current positions: vehicles x 2 (search) or members x M (swarm).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.sim {
            Sim::Search(s) => {
                let data: Vec<f64> = s
                    .vehicles
                    .iter()
                    .flat_map(|v| [v.pose.pos.x, v.pose.pos.y])
                    .collect();
                conv::buffer_to_py(py, data, &[s.vehicles.len(), 2])
            }
            Sim::Swarm(s) => conv::buffer_to_py(
                py,
                s.sim.positions().to_vec(),
                &[s.sim.members(), s.sim.dimensions()],
            ),
        }
    }

    /// Search: each vehicle's pose p(k), h(k) as x, y, heading (radians),
    /// vehicles x 3.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "poses")?;
        let data: Vec<f64> = s
            .vehicles
            .iter()
            .flat_map(|v| [v.pose.pos.x, v.pose.pos.y, v.pose.heading])
            .collect();
        conv::buffer_to_py(py, data, &[s.vehicles.len(), 3])
    }

    /// Search: each vehicle's planned poses p(k+1) ... p(k+q) as x, y,
    /// heading, vehicles x q x 3 (q = 0 for the random and zamboni baselines).
    #[getter]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "plans")?;
        let q = s.vehicles.iter().map(|v| v.plan.len()).max().unwrap_or(0);
        let mut data = vec![f64::NAN; s.vehicles.len() * q * 3];
        for (i, v) in s.vehicles.iter().enumerate() {
            for (j, p) in v.plan.iter().enumerate() {
                let at = (i * q + j) * 3;
                data[at..at + 3].copy_from_slice(&[p.pos.x, p.pos.y, p.heading]);
            }
        }
        conv::buffer_to_py(py, data, &[s.vehicles.len(), q, 3])
    }

    /// Search: each vehicle's rivaling force F_i at its last decision,
    /// vehicles x 2.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "forces")?;
        let data: Vec<f64> = s
            .vehicles
            .iter()
            .flat_map(|v| [v.force.x, v.force.y])
            .collect();
        conv::buffer_to_py(py, data, &[s.vehicles.len(), 2])
    }

    /// Search: the team's combined certainty map, rows x cols (row 0 at y = 0).
    #[getter]
    fn team_map<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "team_map")?;
        let g = s.geometry();
        conv::buffer_to_py(py, s.team_map().values().to_vec(), &[g.rows, g.cols])
    }

    /// Search: vehicle `i`'s own search map (what it sensed and was told),
    /// rows x cols.
    fn vehicle_map<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "vehicle_map")?;
        if i >= s.vehicles.len() {
            return Err(PyIndexError::new_err(format!(
                "vehicle {i} does not exist; there are {}",
                s.vehicles.len()
            )));
        }
        let g = s.geometry();
        conv::buffer_to_py(py, s.known_map(i).to_vec(), &[g.rows, g.cols])
    }

    /// Search: every vehicle's own map, vehicles x rows x cols.
    #[getter]
    fn vehicle_maps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.search(py, "vehicle_maps")?;
        let g = s.geometry();
        let mut data = Vec::with_capacity(s.vehicles.len() * g.len());
        for i in 0..s.vehicles.len() {
            data.extend(s.known_map(i).to_vec());
        }
        conv::buffer_to_py(py, data, &[s.vehicles.len(), g.rows, g.cols])
    }

    /// Search: the map layout: rows, cols and cell size.
    #[getter]
    fn map_shape(&self, py: Python<'_>) -> PyResult<(usize, usize, f64)> {
        let s = self.search(py, "map_shape")?;
        let g = s.geometry();
        Ok((g.rows, g.cols, g.cell))
    }

    /// Swarm: every position so far, members x (t + 1) x M.
    #[getter]
    fn trajectories<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.swarm(py, "trajectories")?;
        let (n, m) = (s.sim.members(), s.sim.dimensions());
        let len = s.sim.step_index() as usize + 1;
        conv::buffer_to_py(py, s.sim.trajectories(), &[n, len, m])
    }

    /// Swarm: the inter-neighbour distances |e^i(t)| now, one per link
    /// (link i joins member i + 1 to the member it follows).
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.swarm(py, "distances")?;
        Ok(conv::vec_to_py(py, s.tracker.distances.clone()))
    }

    /// Swarm: the member each member follows (0-based; None for member 0).
    #[getter]
    fn parents(&self, py: Python<'_>) -> PyResult<Vec<Option<usize>>> {
        let s = self.swarm(py, "parents")?;
        let topo = s.sim.topology();
        Ok((0..topo.len()).map(|i| topo.parent(i)).collect())
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(kind={:?}, variant={:?}, seed={}, step_index={})",
            self.kind,
            self.variant,
            self.seed,
            self.step_index()
        )
    }
}
