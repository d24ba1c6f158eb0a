//! `coop.Simulation`: one variant driven step by step from Python, over the
//! core's own `SearchSim` or `SwarmSim` (and, for swarms, the core's
//! `Tracker` measuring each step as `coop run` does).

use std::ops::Deref;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::ThreadId;

use coop_core::map::SearchMap;
use coop_core::scenario::swarm::SwarmOptions;
use coop_core::search::options::Strategy;
use coop_core::search::SearchSim;
use coop_core::swarm::metrics::Tracker;
use coop_core::swarm::SwarmSim;
use coop_core::{RunError, Scenario};
use numpy::PyUntypedArray;
use pyo3::exceptions::{
    PyIndexError, PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError,
};
use pyo3::gc::PyVisit;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use pyo3::PyTraverseError;

use crate::conv;
use crate::errors::{coop_error, run_error, run_failure};
use crate::interrupt::cancellable;
use crate::policy::{actions_from_py, call_decide, check_policy, policy_raised, PyObservation};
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

/// Builds variant `variant` of `sc` at step 0. Search variants are driven
/// (they plan `planner.lookahead` ahead whatever their strategy) when a
/// policy drives them or their strategy is `external`; otherwise they are
/// built as `coop run` builds them.
fn build_sim(sc: &Scenario, variant: &str, seed: u64, with_policy: bool) -> Sim {
    match sc {
        Scenario::Search(o) => {
            let external = o.variants[variant].strategy == Strategy::External;
            Sim::Search(Box::new(if with_policy || external {
                SearchSim::setup(o, variant, seed).driven(true).build()
            } else {
                SearchSim::new(o, variant, seed)
            }))
        }
        Scenario::Swarm(o) => Sim::Swarm(Box::new(SwarmRun::new(o, variant, seed))),
    }
}

/// Whether `x`, given as step's first argument, is actions rather than a
/// step count.
fn looks_like_actions(x: &Bound<'_, PyAny>) -> bool {
    x.is_instance_of::<PyList>()
        || x.is_instance_of::<PyTuple>()
        || x.cast::<PyUntypedArray>().is_ok()
}

/// `coop.Interrupted` from a KeyboardInterrupt, anything else as it is.
fn interrupted(py: Python<'_>, e: PyErr) -> PyErr {
    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
        let stop = run_error(py, &RunError::Cancelled);
        stop.set_cause(py, Some(e));
        return stop;
    }
    e
}

/// Which thread is inside the policy's `decide`, if one is: the
/// simulation must not move until it answers.
#[derive(Default)]
struct DecidingState {
    thread: Option<ThreadId>,
    /// `decide` called `step` or `reset` and was refused: the refusal is
    /// the error to raise, not wrapped in a `coop.RunError`.
    reentered: bool,
}

/// Shared so that the step that set it can clear it without borrowing the
/// simulation (which another thread may hold by then).
#[derive(Clone, Default)]
struct Deciding(Arc<Mutex<DecidingState>>);

impl Deciding {
    fn state(&self) -> MutexGuard<'_, DecidingState> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// `Err` while a policy decides: re-entry from its own thread, or
    /// another thread's call.
    fn check(&self, what: &str) -> PyResult<()> {
        let mut s = self.state();
        match s.thread {
            None => Ok(()),
            Some(t) if t == std::thread::current().id() => {
                s.reentered = true;
                Err(PyRuntimeError::new_err(format!(
                    "Simulation.{what} was called from inside its policy's decide(): decide \
                     only answers the observation (return the actions; the simulation \
                     steps them)"
                )))
            }
            Some(_) => Err(busy()),
        }
    }

    /// `Err` while a policy decides on another thread.
    fn check_other_thread(&self) -> PyResult<()> {
        match self.state().thread {
            Some(t) if t != std::thread::current().id() => Err(busy()),
            _ => Ok(()),
        }
    }

    fn start(&self) {
        *self.state() = DecidingState {
            thread: Some(std::thread::current().id()),
            reentered: false,
        };
    }

    /// Ends a decision; whether `decide` tried to move the simulation.
    fn finish(&self) -> bool {
        std::mem::take(&mut *self.state()).reentered
    }
}

/// A second caller while one steps: the GIL is released during a step, so
/// another thread may call in; it is refused, not made to wait.
fn busy() -> PyErr {
    PyRuntimeError::new_err(
        "this Simulation is busy: another thread is stepping or observing it (a Simulation \
         takes one call at a time; give each thread its own)",
    )
}

/// The simulation for reading, or [`busy`].
fn borrow<'py>(slf: &Bound<'py, PySimulation>) -> PyResult<PyRef<'py, PySimulation>> {
    slf.try_borrow().map_err(|_| busy())
}

/// The simulation for stepping, or [`busy`].
fn borrow_mut<'py>(slf: &Bound<'py, PySimulation>) -> PyResult<PyRefMut<'py, PySimulation>> {
    slf.try_borrow_mut().map_err(|_| busy())
}

/// A search simulation, locked for reading.
struct SearchRef<'a>(MutexGuard<'a, Sim>);

impl Deref for SearchRef<'_> {
    type Target = SearchSim;
    fn deref(&self) -> &SearchSim {
        match &*self.0 {
            Sim::Search(s) => s,
            Sim::Swarm(_) => unreachable!("checked to be a search"),
        }
    }
}

/// A swarm simulation, locked for reading.
struct SwarmRef<'a>(MutexGuard<'a, Sim>);

impl Deref for SwarmRef<'_> {
    type Target = SwarmRun;
    fn deref(&self) -> &SwarmRun {
        match &*self.0 {
            Sim::Swarm(s) => s,
            Sim::Search(_) => unreachable!("checked to be a swarm"),
        }
    }
}

/// One variant of a scenario, advanced step by step.
///
/// `Simulation(scenario, variant=None, seed=None, policy=None)`: variant
/// `variant` (default: the first) under master seed `seed` (default: the
/// scenario's), at step 0.
///
/// Without a policy, a search variant of any strategy steps exactly as
/// `coop run` does. With `policy` (an object with `decide(observation) ->
/// actions`, asked on every `step()` without actions), or for a variant
/// whose strategy is `external`, it is driven: its vehicles plan
/// `planner.lookahead` steps ahead whatever the strategy (for the planner
/// that changes nothing; a policy of all -1 reproduces it bit for bit).
///
/// `observe()` and `step(actions)` work on every search variant. A
/// simulation ends at the scenario's `steps` (`done`); `reset()` starts
/// again.
#[pyclass(name = "Simulation", module = "coop")]
pub struct PySimulation {
    /// Behind a lock only because a variant's strategies are `Send` but not
    /// `Sync`; stepping takes `&mut self` and never locks.
    sim: Mutex<Sim>,
    /// What `reset` rebuilds from.
    scenario: Py<PyScenario>,
    kind: &'static str,
    variant: String,
    seed: u64,
    /// The scenario's step count: `done` once reached.
    steps: u64,
    /// `decide(observation) -> actions`, called on every step without actions.
    policy: Option<Py<PyAny>>,
    /// Set while the policy decides, to refuse a `step` or `reset` from
    /// inside `decide` (which would recurse) or from another thread.
    deciding: Deciding,
}

impl PySimulation {
    /// The simulation, for reading.
    fn lock(&self) -> MutexGuard<'_, Sim> {
        self.sim.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The simulation, for stepping.
    fn sim_mut(&mut self) -> &mut Sim {
        self.sim.get_mut().unwrap_or_else(PoisonError::into_inner)
    }

    fn search(&self, py: Python<'_>, what: &str) -> PyResult<SearchRef<'_>> {
        let g = self.lock();
        match &*g {
            Sim::Search(_) => Ok(SearchRef(g)),
            Sim::Swarm(_) => Err(coop_error(
                py,
                format!("{what} is for search simulations; this one is a swarm"),
            )),
        }
    }

    fn search_mut(&mut self, py: Python<'_>, what: &str) -> PyResult<&mut SearchSim> {
        match self.sim_mut() {
            Sim::Search(s) => Ok(s),
            Sim::Swarm(_) => Err(coop_error(
                py,
                format!("{what} is for search simulations; this one is a swarm"),
            )),
        }
    }

    fn swarm(&self, py: Python<'_>, what: &str) -> PyResult<SwarmRef<'_>> {
        let g = self.lock();
        match &*g {
            Sim::Swarm(_) => Ok(SwarmRef(g)),
            Sim::Search(_) => Err(coop_error(
                py,
                format!("{what} is for swarm simulations; this one is a search"),
            )),
        }
    }

    fn index(&self) -> u64 {
        match &*self.lock() {
            Sim::Search(s) => s.step_index(),
            Sim::Swarm(s) => s.sim.step_index(),
        }
    }

    /// `coop.CoopError` unless `n` more steps fit in the scenario's.
    fn check_remaining(&self, py: Python<'_>, n: u64) -> PyResult<()> {
        let k = self.index();
        if k >= self.steps {
            return Err(coop_error(
                py,
                format!(
                    "the scenario's {} steps are done; reset() to start again",
                    self.steps
                ),
            ));
        }
        if n > self.steps - k {
            return Err(coop_error(
                py,
                format!(
                    "step({n}): only {} of the scenario's {} steps remain (step_index {k}); \
                     nothing was stepped",
                    self.steps - k,
                    self.steps
                ),
            ));
        }
        Ok(())
    }

    /// The deciding vehicles (every vehicle, in id order).
    fn deciding(&self, py: Python<'_>, what: &str) -> PyResult<(u64, Vec<usize>)> {
        let s = self.search(py, what)?;
        Ok((s.step_index(), (0..s.vehicles.len()).collect()))
    }

    /// One step with `actions` (already converted) through the core's checks.
    fn fly(&mut self, py: Python<'_>, actions: &[i64], prefix: &str) -> PyResult<()> {
        // Converting the actions ran Python code: a policy may have started
        // deciding on another thread since the caller checked.
        self.deciding.check_other_thread()?;
        let s = self.search_mut(py, "step(actions)")?;
        py.detach(|| s.step_with(actions))
            .map_err(|e| PyValueError::new_err(format!("{prefix}{e}")))
    }

    /// One step with explicit actions.
    fn step_actions(slf: &Bound<'_, Self>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let py = slf.py();
        let (step, vehicles) = {
            let me = borrow(slf)?;
            me.check_remaining(py, 1)?;
            me.deciding(py, "step(actions)")?
        };
        let actions = actions_from_py(actions, &vehicles)
            .map_err(|b| PyValueError::new_err(b.at_step(step).to_string()))?;
        borrow_mut(slf)?.fly(py, &actions, "")
    }

    /// One step decided by `policy`.
    fn step_policy(slf: &Bound<'_, Self>, policy: &Bound<'_, PyAny>) -> PyResult<()> {
        let py = slf.py();
        py.check_signals().map_err(|e| interrupted(py, e))?;
        let (obs, variant, deciding) = {
            let mut me = borrow_mut(slf)?;
            // Between two of step(n)'s steps another thread may have started.
            me.deciding.check_other_thread()?;
            me.check_remaining(py, 1)?;
            let variant = me.variant.clone();
            let deciding = me.deciding.clone();
            let s = me.search_mut(py, "a policy")?;
            (py.detach(|| s.observe()), variant, deciding)
        };
        let prefix = format!("variant `{variant}`: ");
        deciding.start();
        let answer = call_decide(py, policy, &obs);
        let reentered = deciding.finish();
        let actions = answer.map_err(|(err, msg)| {
            let msg = format!("{prefix}step {}: {msg}", obs.step);
            match err {
                Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => interrupted(py, e),
                // decide let the refusal of its step() through: that is the
                // error, said once (not each level's repr of the one below).
                Some(e) if reentered && e.is_instance_of::<PyRuntimeError>(py) => e,
                Some(e) => policy_raised(py, msg, e),
                None => PyValueError::new_err(msg),
            }
        })?;
        borrow_mut(slf)?.fly(py, &actions, &prefix)
    }
}

#[pymethods]
impl PySimulation {
    /// Variant `variant` (default: the first) of `scenario` under master
    /// seed `seed` (default: the scenario's), at step 0. With `policy` (an
    /// object with `decide(observation) -> actions`), every `step()`
    /// without actions asks it for the moves.
    #[new]
    #[pyo3(signature = (scenario, variant=None, seed=None, policy=None))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        variant: Option<String>,
        seed: Option<&Bound<'_, PyAny>>,
        policy: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let seed = conv::opt_unsigned(seed, "seed", u64::MAX)?;
        let bound = as_scenario(py, scenario)?;
        let sc: &PyScenario = bound.get();
        let variant = sc.variant_or_first(py, variant)?;
        let policy = policy.filter(|p| !p.is_none());
        if let Some(p) = &policy {
            if let Scenario::Swarm(_) = sc.inner {
                return Err(PyValueError::new_err(
                    "policies drive search variants; this scenario is a swarm",
                ));
            }
            check_policy(p, "policy")?;
        }
        let seed = coop_core::check_seed(seed.unwrap_or_else(|| sc.inner.seed()))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let sim = build_sim(&sc.inner, &variant, seed, policy.is_some());
        Ok(Self {
            sim: Mutex::new(sim),
            kind: sc.inner.kind(),
            variant,
            seed,
            steps: sc.inner.steps(),
            policy: policy.map(Bound::unbind),
            scenario: bound.unbind(),
            deciding: Deciding::default(),
        })
    }

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        visit.call(&self.policy)?;
        visit.call(&self.scenario)?;
        Ok(())
    }

    fn __clear__(&mut self) {
        self.policy = None;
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

    /// The policy given (None without one).
    #[getter]
    fn policy(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.policy.as_ref().map(|p| p.clone_ref(py))
    }

    /// Steps completed so far (k for search, t for swarms).
    #[getter]
    fn step_index(&self) -> u64 {
        self.index()
    }

    /// Whether the scenario's steps are all done (`step` then raises;
    /// `reset()` starts again).
    #[getter]
    fn done(&self) -> bool {
        self.index() >= self.steps
    }

    /// Advances the simulation.
    ///
    /// `step(n=1)` advances `n` steps, each vehicle moving by the variant's
    /// own strategy (or, for a Simulation built with `policy=`, as
    /// `policy.decide(self.observe())` says). Without a policy the steps run
    /// with the GIL released; Ctrl-C stops at a step boundary and raises
    /// `coop.Interrupted`.
    ///
    /// `step(actions)` (or `step(actions=...)`) advances one step with one
    /// candidate index per entry of `observe().vehicles`, in that order; -1
    /// leaves that vehicle to the variant's own strategy. Bad actions raise
    /// `ValueError` naming the step and vehicle, and nothing changes.
    ///
    /// Stepping past the scenario's steps raises `coop.CoopError`.
    #[pyo3(signature = (n=None, actions=None))]
    fn step(
        slf: &Bound<'_, Self>,
        n: Option<&Bound<'_, PyAny>>,
        actions: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let py = slf.py();
        let n = n.filter(|x| !x.is_none());
        let mut actions = actions.filter(|x| !x.is_none());
        let mut count = None;
        if let Some(x) = n {
            if looks_like_actions(x) {
                if actions.is_some() {
                    return Err(PyTypeError::new_err(
                        "step() got actions twice: as its first argument and as actions=",
                    ));
                }
                actions = Some(x);
            } else {
                count = Some(conv::unsigned(x, "n", u64::MAX)?);
            }
        }
        borrow(slf)?.deciding.check("step()")?;
        if let Some(a) = actions {
            if let Some(c) = count.filter(|&c| c != 1) {
                return Err(PyValueError::new_err(format!(
                    "step(): actions are for one step; give actions or n, not both (got n={c})"
                )));
            }
            return Self::step_actions(slf, a);
        }
        let n = count.unwrap_or(1);
        if n == 0 {
            return Ok(());
        }
        let policy = {
            let me = borrow(slf)?;
            me.check_remaining(py, n)?;
            me.policy.as_ref().map(|p| p.clone_ref(py))
        };
        if let Some(p) = policy {
            for _ in 0..n {
                Self::step_policy(slf, p.bind(py))?;
            }
            return Ok(());
        }
        let mut me = borrow_mut(slf)?;
        if let Sim::Search(s) = me.sim_mut() {
            if s.is_external() {
                return Err(run_failure(
                    py,
                    format!(
                        "variant `{}` has strategy = \"external\": step it with actions \
                         (sim.step(actions)) or build the Simulation with policy=obj",
                        me.variant
                    ),
                ));
            }
        }
        let sim = me.sim_mut();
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

    /// Search: what the vehicles deciding at this step see, as a
    /// `coop.Observation` (their poses, candidates, feasibility, the
    /// variant's terms and weights, the rivaling force).
    fn observe(slf: &Bound<'_, Self>) -> PyResult<PyObservation> {
        let py = slf.py();
        let mut me = borrow_mut(slf)?;
        // Its own policy may observe; another thread may not while it decides.
        me.deciding.check_other_thread()?;
        let s = me.search_mut(py, "observe")?;
        let o = py.detach(|| s.observe());
        PyObservation::from_core(py, &o)
    }

    /// Starts again from step 0 under master seed `seed` (default: the
    /// current `seed`), with the same variant and policy.
    #[pyo3(signature = (seed=None))]
    fn reset(slf: &Bound<'_, Self>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = conv::opt_unsigned(seed, "seed", u64::MAX)?;
        let mut me = borrow_mut(slf)?;
        me.deciding.check("reset()")?;
        let seed = coop_core::check_seed(seed.unwrap_or(me.seed))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let sc: &PyScenario = me.scenario.get();
        let sim = build_sim(&sc.inner, &me.variant, seed, me.policy.is_some());
        *me.sim_mut() = sim;
        me.seed = seed;
        Ok(())
    }

    /// The metrics at the current step, as `coop run` reports them.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &*self.lock() {
            Sim::Search(s) => conv::metrics_to_py(py, &s.final_metrics()),
            Sim::Swarm(s) => conv::metrics_to_py(
                py,
                &coop_core::run::swarm::final_metrics(&s.sim, &s.tracker),
            ),
        }
    }

    /// Current positions: vehicles x 2 (search) or members x M (swarm).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &*self.lock() {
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
    fn vehicle_map<'py>(
        &self,
        py: Python<'py>,
        i: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let i = conv::unsigned(i, "i (the vehicle)", usize::MAX as u64)? as usize;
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
            "Simulation(kind={:?}, variant={:?}, seed={}, step_index={}, steps={}{})",
            self.kind,
            self.variant,
            self.seed,
            self.index(),
            self.steps,
            if self.policy.is_some() {
                ", policy=..."
            } else {
                ""
            }
        )
    }
}
