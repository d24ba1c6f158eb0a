//! `VecEnv`: many copies of one environment stepped at once on a thread
//! pool, with next-step autoreset.

use super::*;

/// `num_envs` copies of one environment, stepped at once on a thread pool.
///
/// Copy i's first episode has master seed `seed + i`, its j-th (from 0)
/// `seed + i + j * num_envs`, so every episode of a batch has its own seed.
/// With `autoreset`, a copy whose episode ended is reset at the next
/// [`VecEnv::step`], which ignores its actions then and reports reward 0
/// (Gymnasium's next-step autoreset). Results do not depend on the pool's
/// threads: each copy steps alone, from its own seed.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<SearchEnv>,
    needs_reset: Vec<bool>,
    episodes: Vec<u64>,
    /// Copy i's episode j has seed `bases[i] + j * num_envs`.
    bases: Vec<u64>,
    /// Neither reset nor stepped yet: a reset without a seed starts the
    /// first episodes, not the second.
    fresh: bool,
    autoreset: bool,
    /// None for one thread.
    pool: Option<rayon::ThreadPool>,
}

/// `f` over `items` in order, on `pool` when there is one.
fn map_on<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: Vec<T>,
    f: impl Fn(T) -> R + Sync + Send,
) -> Vec<R> {
    match pool {
        Some(p) => p.install(|| items.into_par_iter().map(f).collect()),
        None => items.into_iter().map(f).collect(),
    }
}

/// `f` over `items` in order, on `pool` when there is one, in runs of
/// neighbouring items (four per thread); `f` gets the next item of its run
/// too (to prefetch its memory).
fn map_ahead<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: Vec<T>,
    f: impl Fn(T, Option<&T>) -> R + Sync + Send,
) -> Vec<R> {
    let run = |items: Vec<T>| {
        let mut out = Vec::with_capacity(items.len());
        let mut items = items.into_iter().peekable();
        while let Some(x) = items.next() {
            out.push(f(x, items.peek()));
        }
        out
    };
    let Some(p) = pool else {
        return run(items);
    };
    // A few runs per thread, so that a thread slowed down can hand some to
    // the other (rayon steals whole runs; their order is kept).
    let per = items
        .len()
        .div_ceil(4 * p.current_num_threads().max(1))
        .max(1);
    let mut runs = Vec::new();
    let mut items = items.into_iter().peekable();
    while items.peek().is_some() {
        runs.push(items.by_ref().take(per).collect::<Vec<T>>());
    }
    p.install(|| runs.into_par_iter().map(run).collect::<Vec<Vec<R>>>())
        .into_iter()
        .flatten()
        .collect()
}

/// How many copies a [`VecEnv`] holds and how it steps them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Batch {
    /// Copies.
    pub num_envs: usize,
    /// Copy i's first episode's master seed is `seed + i`.
    pub seed: u64,
    /// Reset a copy whose episode ended at the next step.
    pub autoreset: bool,
    /// The pool's threads (0: one per core); a batch of fewer than
    /// [`POOL_FROM`] copies of a small team steps on the calling thread.
    pub threads: usize,
    /// Refuse the batch when the estimate of its memory is above this
    /// (bytes).
    pub max_memory: Option<u64>,
}

/// Copies from which a batch of a small team steps on a pool of threads
/// (fewer step on the calling thread: measured in docs/performance.md,
/// waking the pool cost more than it saved).
pub const POOL_FROM: usize = 16;

/// The most copies a batch may hold.
pub const MAX_ENVS: usize = 1 << 16;

impl VecEnv {
    /// The copies `batch` asks for of variant `variant` of `scenario`.
    pub fn new(
        scenario: &Scenario,
        variant: &str,
        config: EnvConfig,
        batch: &Batch,
    ) -> Result<Self, EnvError> {
        let Batch {
            num_envs,
            seed,
            autoreset,
            threads,
            max_memory,
        } = *batch;
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(EnvError::Setup(format!(
                "`num_envs` must be in 1..={MAX_ENVS} (got {num_envs})"
            )));
        }
        let last = seed.saturating_add(num_envs as u64 - 1);
        check_seed(last).map_err(|_| {
            EnvError::Setup(format!(
                "`seed` + `num_envs` - 1 must be at most {} (got {seed} + {num_envs} - 1)",
                crate::limits::MAX_SEED
            ))
        })?;
        if threads > crate::run::MAX_THREADS {
            return Err(EnvError::Setup(format!(
                "`threads` must be at most {} (got {threads})",
                crate::run::MAX_THREADS
            )));
        }
        let o = search_options(scenario)?;
        check_setup(o, variant, &config)?;
        // What a copy holds depends on how its map is held, known once the
        // map is set up: a batch too large even with maps held as states
        // is refused before that (on a large map it takes seconds).
        let check = |compact: bool| match max_memory {
            Some(limit) => crate::run::check_env_memory(
                scenario,
                config.steps,
                config.log_dir.is_some(),
                num_envs,
                limit,
                compact,
            ),
            None => Ok(()),
        };
        check(true)?;
        let prior = prior_of(o);
        if !prior.is_compact() {
            check(false)?;
        }
        // One thread, or fewer than POOL_FROM copies: no pool, every copy
        // steps on the calling thread (waking a pool's threads costs more
        // than a few copies' steps), unless the team is large enough to
        // decide in parallel (it would then use rayon's global pool).
        let large = o.vehicles.count as usize >= crate::search::sim::PARALLEL_FROM;
        let pool = if large || (num_envs >= POOL_FROM && threads != 1) {
            let p = crate::run::pool(threads)?;
            (large || p.current_num_threads() > 1).then_some(p)
        } else {
            None
        };
        let envs = map_on(pool.as_ref(), (0..num_envs).collect(), |i| {
            SearchEnv::build(
                scenario,
                variant,
                config.clone(),
                seed + i as u64,
                i,
                prior.clone(),
            )
        })
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            needs_reset: vec![false; num_envs],
            episodes: vec![0; num_envs],
            envs,
            bases: (0..num_envs as u64).map(|i| seed + i).collect(),
            fresh: true,
            autoreset,
            pool,
        })
    }

    /// The copies.
    pub fn envs(&self) -> &[SearchEnv] {
        &self.envs
    }

    /// Copy `i`.
    pub fn env(&self, i: usize) -> &SearchEnv {
        &self.envs[i]
    }

    /// The copies' observation layout.
    pub fn layout(&self) -> &Layout {
        self.envs[0].layout()
    }

    /// The threads its copies step on (1: the calling thread).
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Copies.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether it holds no copies (never: at least one is required).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    fn episode_seed(&self, i: usize, episode: u64) -> Result<u64, EnvError> {
        let n = self.envs.len() as u64;
        episode
            .checked_mul(n)
            .and_then(|x| x.checked_add(self.bases[i]))
            .filter(|&s| s <= crate::limits::MAX_SEED)
            .ok_or_else(|| {
                EnvError::Setup(format!(
                    "env {i}: episode {episode}'s seed would pass {}",
                    crate::limits::MAX_SEED
                ))
            })
    }

    /// Resets every copy: copy i to seed `seed + i` when `seed` is given
    /// (the batch's episodes then count from there), else to its next
    /// episode's seed (its first, on a batch never reset nor stepped).
    /// Writes the observations into `out`.
    pub fn reset(&mut self, seed: Option<u64>, out: Out<'_>) -> Result<(), EnvError> {
        if let Some(s) = seed {
            let n = self.envs.len() as u64;
            check_seed(s.saturating_add(n - 1))?;
            self.bases = (0..n).map(|i| s + i).collect();
            self.episodes.fill(0);
        } else if !self.fresh {
            for e in &mut self.episodes {
                *e += 1;
            }
        }
        self.fresh = false;
        let seeds = (0..self.envs.len())
            .map(|i| self.episode_seed(i, self.episodes[i]))
            .collect::<Result<Vec<_>, _>>()?;
        let layout = self.layout().clone();
        let outs = out.split(&layout, self.envs.len());
        self.needs_reset.fill(false);
        let work: Vec<_> = self.envs.iter_mut().zip(outs).zip(seeds).collect();
        map_on(self.pool.as_ref(), work, |((env, mut out), seed)| {
            env.reset(seed)?;
            env.write(0.0, &mut out);
            Ok(())
        })
        .into_iter()
        .collect()
    }

    /// Resets copy i to seed `seeds[i]` (one seed per copy; its later
    /// episodes have seeds `seeds[i] + j * num_envs`) and writes the
    /// observations into `out`.
    pub fn reset_each(&mut self, seeds: &[u64], out: Out<'_>) -> Result<(), EnvError> {
        let e = self.envs.len();
        if seeds.len() != e {
            return Err(EnvError::Setup(format!(
                "`seed`: {} seeds for {e} environments (give one per environment, or one int)",
                seeds.len()
            )));
        }
        for (i, &s) in seeds.iter().enumerate() {
            check_seed(s).map_err(|_| {
                EnvError::Setup(format!(
                    "`seed`: env {i}'s seed {s} is above {}",
                    crate::limits::MAX_SEED
                ))
            })?;
        }
        let old = std::mem::replace(&mut self.bases, seeds.to_vec());
        let episodes = std::mem::replace(&mut self.episodes, vec![0; e]);
        let fresh = std::mem::replace(&mut self.fresh, true);
        // As `reset` from the first episode: `fresh` keeps it from counting one.
        let r = self.reset(None, out);
        if r.is_err() {
            self.bases = old;
            self.episodes = episodes;
            self.fresh = fresh;
        }
        r
    }

    /// Same-step autoreset: resets every copy whose episode ended (at the
    /// step just taken) to its next episode and writes those copies'
    /// first observations into their rows of `out` (the other rows are
    /// left as they are). Returns which copies it reset.
    pub fn reset_done(&mut self, out: Out<'_>) -> Result<Vec<bool>, EnvError> {
        let done: Vec<bool> = self.envs.iter().map(SearchEnv::done).collect();
        let mut seeds = vec![None; self.envs.len()];
        for (i, s) in seeds.iter_mut().enumerate() {
            if done[i] {
                *s = Some(self.episode_seed(i, self.episodes[i] + 1)?);
            }
        }
        for (i, d) in done.iter().enumerate() {
            if *d {
                self.episodes[i] += 1;
                self.needs_reset[i] = false;
            }
        }
        let layout = self.layout().clone();
        let outs = out.split(&layout, self.envs.len());
        let work: Vec<_> = self
            .envs
            .iter_mut()
            .zip(outs)
            .zip(seeds)
            .filter(|(_, s)| s.is_some())
            .collect();
        map_on(self.pool.as_ref(), work, |((env, mut out), seed)| {
            env.reset(seed.expect("filtered"))?;
            env.write(0.0, &mut out);
            Ok(())
        })
        .into_iter()
        .collect::<Result<Vec<()>, EnvError>>()?;
        Ok(done)
    }

    /// Writes every copy's current observation into `out` (no step).
    pub fn observe(&mut self, out: Out<'_>) {
        let layout = self.layout().clone();
        let outs = out.split(&layout, self.envs.len());
        let work: Vec<_> = self.envs.iter_mut().zip(outs).collect();
        map_on(self.pool.as_ref(), work, |(env, mut out)| {
            env.write(0.0, &mut out)
        });
    }

    /// Steps every copy with its row of `actions` ((num_envs, N), flat) and
    /// writes the results into `out`. Nothing steps when any row is bad.
    pub fn step(&mut self, actions: &[i64], out: Out<'_>) -> Result<(), EnvError> {
        let n = self.layout().n;
        let e = self.envs.len();
        if actions.len() != e * n {
            return Err(EnvError::Action {
                env: None,
                step: self.envs[0].step_index(),
                agent: None,
                message: format!(
                    "{} actions for {e} environments of {n} vehicles: give an array of shape ({e}, {n})",
                    actions.len()
                ),
            });
        }
        let autoreset = self.autoreset;
        self.fresh = false;
        // Check every copy first, so a bad row steps none.
        let needs = &self.needs_reset;
        let work: Vec<_> = self
            .envs
            .iter_mut()
            .enumerate()
            .zip(actions.chunks(n))
            .filter(|((i, _), _)| !needs[*i])
            .collect();
        map_on(self.pool.as_ref(), work, |((i, env), a)| {
            env.check(a).map_err(|err| match err {
                EnvError::Action {
                    step,
                    agent,
                    message,
                    ..
                } => EnvError::Action {
                    env: Some(i),
                    step,
                    agent,
                    message,
                },
                other => other,
            })
        })
        .into_iter()
        .collect::<Result<Vec<()>, _>>()?;
        let mut seeds = vec![None; e];
        for (i, s) in seeds.iter_mut().enumerate() {
            if self.needs_reset[i] {
                self.episodes[i] += 1;
                *s = Some(self.episode_seed(i, self.episodes[i])?);
            }
        }
        let layout = self.layout().clone();
        let outs = out.split(&layout, e);
        let work: Vec<_> = self.envs.iter_mut().zip(outs).zip(seeds).collect();
        let done = map_ahead(self.pool.as_ref(), work, |((env, mut out), seed), next| {
            let reward = match seed {
                Some(s) => {
                    env.reset(s)?;
                    0.0
                }
                // Checked above.
                None => env.apply()?,
            };
            // The next copy's memory is asked for a vehicle at a time,
            // while this one's observation is written.
            let next = next.map(|((e, _), _)| &**e);
            env.write_ahead(reward, &mut out, next);
            Ok(autoreset && env.done())
        })
        .into_iter()
        .collect::<Result<Vec<bool>, EnvError>>()?;
        self.needs_reset = done;
        Ok(())
    }

    /// Writes the logs of the episodes in progress (see [`SearchEnv::flush`]).
    pub fn flush(&mut self) -> Result<(), EnvError> {
        self.envs.iter_mut().try_for_each(SearchEnv::flush)
    }
}
