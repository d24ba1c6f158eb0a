//! Running scenarios: all variants side by side, and sweeps over seeds, on a
//! thread pool of a given size, with results in a fixed order.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use indexmap::IndexMap;
use rayon::prelude::*;
use serde_json::Value;

use crate::record::{RunResult, VariantResult};
use crate::scenario::Scenario;

pub mod env;
pub mod layout;
mod memory;
pub mod search;
mod search_frames;
pub mod swarm;
mod swarm_frames;

pub(crate) use memory::check_env_memory;
use memory::check_memory;
pub use memory::{check_run_memory, memory_estimate, memory_parts};

/// Progress callback: (steps done, steps in total), over all variants.
pub type ProgressFn<'a> = dyn Fn(u64, u64) + Sync + 'a;

/// How to run a scenario.
#[derive(Clone, Copy, Default)]
pub struct RunOptions<'a> {
    /// Master seed (default: the scenario's).
    pub seed: Option<u64>,
    /// Step count (default: the scenario's).
    pub steps: Option<u64>,
    /// Worker threads (0: one per core). Results do not depend on it.
    pub threads: usize,
    /// Whether to build log messages.
    pub log: bool,
    /// Set to stop the run early with [`RunError::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Called as steps complete.
    pub progress: Option<&'a ProgressFn<'a>>,
    /// Policies that drive search variants, by variant name: each replaces
    /// that variant's own strategy for the run.
    pub policies: &'a [(&'a str, &'a dyn crate::search::Decider)],
    /// Refuse, before anything runs, a run whose [`memory_estimate`] is
    /// above this many bytes (none: no limit). The CLI and the Python
    /// module set it to the memory the machine has available.
    pub max_memory: Option<u64>,
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RunError {
    /// The cancel flag was set.
    #[error("the run was interrupted")]
    Cancelled,
    /// The thread pool could not be built.
    #[error("cannot start {threads} worker threads: {message}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The reason.
        message: String,
    },
    /// The master seed is above [`MAX_SEED`].
    #[error("seed must be in 0..={max} (got {0}): a scenario stores its seed as a TOML integer", max = MAX_SEED)]
    Seed(u64),
    /// The step count is zero or above the limit.
    #[error("steps must be in 1..={max} (got {0})", max = crate::limits::MAX_STEPS)]
    Steps(u64),
    /// The run would need more memory than allowed.
    #[error(
        "this would hold about {} in memory at once, most of it for {driver}; more than the {} allowed \
         (the memory available; --max-memory / max_memory= sets the limit): {advice}",
        human_bytes(*estimate), human_bytes(*limit)
    )]
    Memory {
        /// Estimated bytes.
        estimate: u64,
        /// The limit, bytes.
        limit: u64,
        /// Steps asked for.
        steps: u64,
        /// Variants run.
        variants: usize,
        /// Whether log messages were asked for.
        log: bool,
        /// The largest part of the estimate, with the keys that drive it.
        driver: String,
        /// What to change.
        advice: String,
    },
    /// A policy failed or gave actions that cannot be flown.
    #[error("variant `{variant}`: {message}")]
    Policy {
        /// The variant it drove.
        variant: String,
        /// What went wrong, naming the step (and vehicle).
        message: String,
    },
    /// A variant whose strategy is `external` was run with no policy.
    #[error("variant `{0}` has strategy = \"external\": it runs only with a policy supplied at run time (from Python: coop.run(scenario, policies={{\"{0}\": obj}}))")]
    External(String),
}

/// What a variant runner sees of the run: logging, cancellation, progress.
pub struct Control<'a> {
    /// Whether to build log messages.
    pub log: bool,
    cancel: Option<&'a AtomicBool>,
    progress: Option<&'a ProgressFn<'a>>,
    done: AtomicU64,
    total: u64,
}

impl<'a> Control<'a> {
    /// A control with nothing attached.
    pub fn quiet(log: bool) -> Self {
        Self {
            log,
            cancel: None,
            progress: None,
            done: AtomicU64::new(0),
            total: 0,
        }
    }

    /// The flag that cancels the run, for work between ticks (set-up).
    pub fn cancel_flag(&self) -> Option<&'a AtomicBool> {
        self.cancel
    }

    /// Called once per step: reports progress, fails if cancelled.
    pub fn tick(&self) -> Result<(), RunError> {
        if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(RunError::Cancelled);
        }
        if let Some(p) = self.progress {
            let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            p(done, self.total);
        }
        Ok(())
    }
}

pub use crate::limits::{human_bytes, MAX_SEED, MAX_THREADS};

/// `seed` if it is a valid master seed.
pub fn check_seed(seed: u64) -> Result<u64, RunError> {
    if seed > MAX_SEED {
        return Err(RunError::Seed(seed));
    }
    Ok(seed)
}

/// The worker threads a pool of `threads` has (0: one per core).
pub(super) fn workers(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool, RunError> {
    if threads > MAX_THREADS {
        return Err(RunError::Threads {
            threads,
            message: format!("at most {MAX_THREADS} are supported"),
        });
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Threads {
            threads,
            message: e.to_string(),
        })
}

fn run_one(
    scenario: &Scenario,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
    policies: &[(&str, &dyn crate::search::Decider)],
) -> Result<VariantResult, RunError> {
    match scenario {
        Scenario::Search(o) => {
            let policy = policies.iter().find(|p| p.0 == variant).map(|p| p.1);
            search::run_variant_with(o, variant, seed, steps, ctl, policy)
        }
        Scenario::Swarm(o) => swarm::run_variant(o, variant, seed, steps, ctl),
    }
}

/// Runs every variant of `scenario`.
pub fn run(scenario: &Scenario, opts: &RunOptions<'_>) -> Result<RunResult, RunError> {
    let seed = check_seed(opts.seed.unwrap_or_else(|| scenario.seed()))?;
    let steps = opts.steps.unwrap_or_else(|| scenario.steps());
    if steps == 0 || steps > crate::scenario::search::MAX_STEPS {
        return Err(RunError::Steps(steps));
    }
    let names = scenario.variant_names();
    if let Some(limit) = opts.max_memory {
        check_run_memory(scenario, steps, opts.log, opts.threads, limit)?;
    }
    let ctl = Control {
        log: opts.log,
        cancel: opts.cancel,
        progress: opts.progress,
        done: AtomicU64::new(0),
        total: steps * names.len() as u64,
    };
    let variants = pool(opts.threads)?.install(|| {
        names
            .par_iter()
            .map(|name| run_one(scenario, name, seed, steps, &ctl, opts.policies))
            .collect::<Result<Vec<_>, _>>()
    })?;
    Ok(RunResult {
        scenario: scenario.name().to_owned(),
        kind: scenario.kind().to_owned(),
        seed,
        steps,
        resolved_toml: scenario.resolved_toml_for(seed, steps),
        variants,
    })
}

/// One row of a sweep: a seed, a variant and its final metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// Master seed.
    pub seed: u64,
    /// Variant name.
    pub variant: String,
    /// Final metrics.
    pub metrics: IndexMap<String, Value>,
}

/// How to run a sweep.
#[derive(Clone, Copy, Default)]
pub struct SweepOptions<'a> {
    /// Step count (default: the scenario's).
    pub steps: Option<u64>,
    /// Worker threads (0: one per core). Rows do not depend on it.
    pub threads: usize,
    /// Set to stop the sweep early with [`RunError::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Called as steps complete: (steps done, steps in total) over every
    /// seed and variant.
    pub progress: Option<&'a ProgressFn<'a>>,
    /// Refuse, before anything runs, a sweep whose runs in flight at once
    /// (a block of seeds per thread, see [`memory_parts`]) are estimated to
    /// need more than this many bytes.
    pub max_memory: Option<u64>,
}

/// Runs every variant of `scenario` for each seed and collects the rows,
/// in (seed order, variant order) whatever the thread count.
pub fn sweep(
    scenario: &Scenario,
    seeds: &[u64],
    opts: &SweepOptions<'_>,
) -> Result<Vec<SweepRow>, RunError> {
    let mut rows = Vec::new();
    sweep_each(scenario, seeds, opts, |r| {
        rows.push(r);
        true
    })?;
    Ok(rows)
}

/// Seeds run at once per worker thread: rows are handed over block by
/// block, so a sweep of millions of seeds holds a few blocks of rows, and
/// a block's slowest run idles the other threads only briefly.
const SEEDS_PER_THREAD: usize = 4;

/// Runs every variant of `scenario` for each seed, handing each row to
/// `on_row` in (seed order, variant order) whatever the thread count, as
/// blocks of runs finish; only a block of rows is held at a time. `on_row`
/// returns false to stop the sweep (which then returns `Ok`).
pub fn sweep_each(
    scenario: &Scenario,
    seeds: &[u64],
    opts: &SweepOptions<'_>,
    mut on_row: impl FnMut(SweepRow) -> bool,
) -> Result<(), RunError> {
    let steps = opts.steps.unwrap_or_else(|| scenario.steps());
    if steps == 0 || steps > crate::scenario::search::MAX_STEPS {
        return Err(RunError::Steps(steps));
    }
    if let Some(&s) = seeds.iter().find(|&&s| s > MAX_SEED) {
        return Err(RunError::Seed(s));
    }
    let names = scenario.variant_names();
    let pool = pool(opts.threads)?;
    let ctl = Control {
        log: false,
        cancel: opts.cancel,
        progress: opts.progress,
        done: AtomicU64::new(0),
        total: steps
            .saturating_mul(names.len() as u64)
            .saturating_mul(seeds.len() as u64),
    };
    let block = pool.current_num_threads().max(1) * SEEDS_PER_THREAD;
    if let Some(limit) = opts.max_memory {
        // A block's runs hold their series until the block ends; each
        // thread sets up one variant at a time.
        let jobs = seeds.len().saturating_mul(names.len());
        let mut parts = memory_parts(scenario, steps, false, jobs.min(pool.current_num_threads()));
        parts[0].1 *= seeds.len().min(block) as f64;
        check_memory(&parts, limit, steps, names.len(), false)?;
    }
    for chunk in seeds.chunks(block) {
        let jobs: Vec<(u64, &String)> = chunk
            .iter()
            .flat_map(|&s| names.iter().map(move |n| (s, n)))
            .collect();
        let rows = pool.install(|| {
            jobs.par_iter()
                .map(|&(seed, name)| {
                    let r = run_one(scenario, name, seed, steps, &ctl, &[])?;
                    Ok(SweepRow {
                        seed,
                        variant: name.clone(),
                        metrics: r.final_metrics,
                    })
                })
                .collect::<Result<Vec<_>, RunError>>()
        })?;
        for r in rows {
            if !on_row(r) {
                return Ok(());
            }
        }
    }
    Ok(())
}
