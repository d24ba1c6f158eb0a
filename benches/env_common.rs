//! What the `env` bench and the `env_rate` example share: a batch of a
//! search scenario's `cooperative` copies, and the random feasible actions
//! they are stepped with.

use coop_core::run::env::{Batch, Buffers, EnvConfig, EnvError, Observe, VecEnv};
use coop_core::Scenario;

/// The lean observation the throughput target is set for: the map patch,
/// the pose and the known others (and the mask, to pick actions by).
pub const LEAN: &[&str] = &["map", "pose", "others", "action_mask"];

/// A reset batch of `envs` copies of `sc` (a search scenario) with
/// `patch`-cell patches on `threads` threads, observing `observe`, and its
/// buffers.
pub fn batch(
    sc: &Scenario,
    envs: usize,
    patch: usize,
    threads: usize,
    observe: Observe,
) -> Result<(VecEnv, Buffers), EnvError> {
    let Scenario::Search(o) = sc else {
        return Err(EnvError::Setup("not a search scenario".into()));
    };
    let mut config = EnvConfig::new(o);
    config.patch = patch;
    config.observe = observe;
    let b = Batch {
        num_envs: envs,
        seed: 0,
        autoreset: true,
        threads,
        max_memory: None,
    };
    let mut v = VecEnv::new(sc, "cooperative", config, &b)?;
    let mut buf = Buffers::new(v.layout(), envs);
    v.reset(None, buf.out())?;
    Ok((v, buf))
}

/// One feasible candidate per vehicle of every copy into `out`, drawn by a
/// fixed-seed LCG (`state`) so that every run samples the same moves; 0
/// where none is feasible.
pub fn random_actions(buf: &Buffers, m: usize, state: &mut u64, out: &mut Vec<i64>) {
    out.clear();
    for row in buf.action_mask.chunks(m) {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let feasible = row.iter().filter(|&&f| f == 1).count().max(1);
        let pick = ((*state >> 33) as usize) % feasible;
        let j = row
            .iter()
            .enumerate()
            .filter(|(_, &f)| f == 1)
            .nth(pick)
            .map_or(0, |(j, _)| j);
        out.push(j as i64);
    }
}
