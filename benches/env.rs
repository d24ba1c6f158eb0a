//! The learning environment (`coop_core::run::env`): one step of a
//! `VecEnv` batch of `high_uncertainty_5` copies with random feasible
//! actions, observations (11 x 11 patches unless said) included, on one and
//! on two threads; and the patch size's cost. Throughput is in
//! vehicle-steps (5 per copy). The copies auto-reset, so the steps sampled
//! run through whole episodes of the scenario's 2000 steps.
//! Run: `cargo bench -p coop-benches --bench env`

use coop_core::run::env::{Buffers, Observe, VecEnv};
use coop_core::Scenario;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

mod env_common;
use env_common::random_actions;

fn scenario() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/high_uncertainty_5.toml");
    Scenario::load(&std::fs::read_to_string(path).expect("scenario"), &[]).expect("loads")
}

/// A batch of `envs` copies with `patch`-cell patches on `threads` threads,
/// and its buffers.
fn batch(envs: usize, patch: usize, threads: usize) -> (VecEnv, Buffers) {
    env_common::batch(&scenario(), envs, patch, threads, Observe::ALL).expect("a batch")
}

/// The batch's step over `sizes` (copies, threads), observing `observe`,
/// as criterion group `name`.
fn bench_steps(c: &mut Criterion, name: &str, sizes: &[(usize, usize)], observe: Observe) {
    let mut group = c.benchmark_group(name);
    group.sample_size(20);
    for &(envs, threads) in sizes {
        let (mut v, mut buf) =
            env_common::batch(&scenario(), envs, 11, threads, observe).expect("a batch");
        let m = v.layout().m;
        group.throughput(Throughput::Elements((envs * v.layout().n) as u64));
        let (mut state, mut actions) = (1u64, Vec::new());
        group.bench_function(
            BenchmarkId::new(format!("{threads}_threads"), format!("{envs}_envs")),
            |b| {
                b.iter(|| {
                    random_actions(&buf, m, &mut state, &mut actions);
                    v.step(&actions, buf.out()).expect("a step");
                })
            },
        );
    }
    group.finish();
}

fn bench_batch(c: &mut Criterion) {
    let sizes = [(1usize, 1usize), (16, 1), (256, 1), (256, 2)];
    bench_steps(c, "env_step", &sizes, Observe::ALL);
    // The lean observation (map, pose, others): no cost terms, no planner.
    let lean = Observe::from_names(env_common::LEAN.iter().copied()).expect("parts");
    bench_steps(c, "env_step_lean", &[(256, 1), (256, 2)], lean);
    let mut group = c.benchmark_group("env_patch");
    group.sample_size(20);
    for patch in [1usize, 11, 31, 63] {
        let (mut v, mut buf) = batch(64, patch, 2);
        let m = v.layout().m;
        group.throughput(Throughput::Elements((64 * v.layout().n) as u64));
        let (mut state, mut actions) = (1u64, Vec::new());
        group.bench_function(BenchmarkId::new("64_envs_2_threads", patch), |b| {
            b.iter(|| {
                random_actions(&buf, m, &mut state, &mut actions);
                v.step(&actions, buf.out()).expect("a step");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_batch);
criterion_main!(benches);
