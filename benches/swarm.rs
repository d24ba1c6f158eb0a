//! Criterion benchmarks of the swarm engine: one time index of eq. 15 for
//! N = 10 and N = 1000 members (partial asynchrony, g_f, M = 2).
//! Run: `cargo bench -p coop-benches --bench swarm`.

use coop_core::swarm::SwarmSim;
use coop_core::Scenario;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

fn scenario(members: usize) -> Scenario {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/swarm_async.toml");
    let text = std::fs::read_to_string(path).expect("scenario file");
    let o = vec![("swarm.members".to_owned(), members.to_string())];
    Scenario::load(&text, &o).expect("valid scenario")
}

fn swarm_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("swarm_step");
    for n in [10usize, 1000] {
        let s = scenario(n);
        let Scenario::Swarm(o) = &s else {
            panic!("a swarm scenario")
        };
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(format!("partial_gf_{n}_members"), |b| {
            b.iter_batched_ref(
                || {
                    let mut sim = SwarmSim::new(o, "partial_gf", 1);
                    for _ in 0..5 {
                        sim.step();
                    }
                    sim
                },
                |sim| sim.step(),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, swarm_step);
criterion_main!(benches);
