//! Scaling of the search engine with team size and map size: one full step
//! (decide, sense, merge, exchange) of N cooperative vehicles on maps of
//! 200^2, 1000^2 and 4000^2 cells, for the combinations whose per-vehicle
//! maps fit in memory (each vehicle keeps its own map; see
//! docs/performance.md). Throughput is in vehicle-steps.
//! The `large_team` group steps `scenarios/large_team.toml` (500 vehicles,
//! 4000^2, a lossy, delayed, ranged, relaying channel: the ledger) and 100
//! vehicles on 1000^2 with and without loss 0.2.
//! Run: `cargo bench -p coop-benches --bench scaling`
//! (`-- large_team` for that group alone).

use coop_core::search::SearchSim;
use coop_core::Scenario;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn scenario(n: usize, side: usize) -> Option<Scenario> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/high_uncertainty_5.toml");
    let text = std::fs::read_to_string(path).expect("scenario file");
    let starts: Vec<String> = (0..n)
        .map(|i| {
            let cols = (n as f64).sqrt().ceil() as usize;
            let gap = side as f64 / (cols as f64 + 1.0);
            format!(
                "[{}, {}, {}]",
                gap * (1 + i % cols) as f64,
                gap * (1 + i / cols) as f64,
                (i * 37) % 360
            )
        })
        .collect();
    let o = vec![
        ("vehicles.count".to_owned(), n.to_string()),
        (
            "vehicles.start".to_owned(),
            format!("[{}]", starts.join(", ")),
        ),
        ("region.width".to_owned(), side.to_string()),
        ("region.height".to_owned(), side.to_string()),
        ("map.polygons".to_owned(), "[]".to_owned()),
    ];
    Scenario::load(&text, &o).ok()
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling_step");
    group.sample_size(10);
    for side in [200usize, 1000, 4000] {
        for n in [5usize, 50, 500] {
            let Some(s) = scenario(n, side) else {
                eprintln!(
                    "skipping {n} vehicles on {side}^2: per-vehicle maps exceed the memory limit"
                );
                continue;
            };
            let Scenario::Search(o) = &s else {
                unreachable!()
            };
            group.throughput(Throughput::Elements(n as u64));
            // One simulation, stepped on: building a 4000^2 world per sample
            // would dwarf the step being measured.
            let mut sim = SearchSim::new(o, "cooperative", 0);
            group.bench_function(format!("{n}_vehicles_{side}x{side}"), |b| {
                b.iter(|| sim.step())
            });
        }
    }
    group.finish();
}

fn large_team(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("scenarios/large_team.toml")).expect("scenario");
    let mut group = c.benchmark_group("large_team");
    group.sample_size(10);
    let Scenario::Search(o) = Scenario::load(&text, &[]).expect("large_team.toml loads") else {
        unreachable!()
    };
    group.throughput(Throughput::Elements(500));
    let mut sim = SearchSim::new(&o, "cooperative", 0);
    group.bench_function("step_500_vehicles_4000x4000_lossy", |b| {
        b.iter(|| sim.step())
    });
    // 100 vehicles on 1000^2: the ideal channel against loss 0.2.
    let text = std::fs::read_to_string(root.join("scenarios/high_uncertainty_5.toml")).unwrap();
    for loss in ["0.0", "0.2"] {
        let set = [
            ("vehicles.count", "100"),
            ("vehicles.start", "[]"),
            (
                "vehicles.layout",
                "{ kind = \"grid\", region = [0, 0, 1000, 1000], heading_deg = 90 }",
            ),
            ("region.width", "1000"),
            ("region.height", "1000"),
            ("map.polygons", "[]"),
            ("comms.loss", loss),
        ]
        .map(|(k, v)| (k.to_owned(), v.to_owned()));
        let Scenario::Search(o) = Scenario::load(&text, &set).expect("loads") else {
            unreachable!()
        };
        group.throughput(Throughput::Elements(100));
        let mut sim = SearchSim::new(&o, "cooperative", 0);
        group.bench_function(format!("step_100_vehicles_1000x1000_loss_{loss}"), |b| {
            b.iter(|| sim.step())
        });
    }
    group.finish();
}

criterion_group!(benches, scaling, large_team);
criterion_main!(benches);
