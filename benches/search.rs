//! Criterion benchmarks of the search engine: one map visit, one vehicle's
//! candidate evaluation, one step of N vehicles, the whole
//! high_uncertainty_5 cooperative variant, sweep throughput, and a whole
//! high_uncertainty_5 run with and without its MCAP log.
//! Run: `cargo bench -p coop-benches --bench search`.

use std::hint::black_box;
use std::path::Path;

use coop_core::geom::Vec2;
use coop_core::map::{Grid, GridGeometry, LearningMap, SearchMap, Spans};
use coop_core::search::planner::Planner;
use coop_core::search::rivaling::{KnownPath, RivalingForce};
use coop_core::search::sensor::{sweep_spans, triangle_spans};
use coop_core::search::terms::Objective;
use coop_core::search::vehicle::{Kinematics, Pose};
use coop_core::search::SearchSim;
use coop_core::search::{Context, Policy};
use coop_core::{Control, RunOptions, Scenario};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

fn scenario(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    let text = std::fs::read_to_string(path).expect("scenario file");
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scenario::load(&text, &o).expect("valid scenario")
}

fn search_options(s: &Scenario) -> &coop_core::scenario::SearchOptions {
    match s {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => panic!("a search scenario"),
    }
}

fn map_visit(c: &mut Criterion) {
    let g = GridGeometry::new(200.0, 200.0, 1.0);
    let mut m = Grid::new(g, vec![0.0; 40_000], 0.5, 0.0);
    let mut cell = 0usize;
    c.bench_function("map/visit", |b| {
        b.iter(|| {
            cell = (cell + 7919) % 40_000;
            m.visit(black_box(cell));
        })
    });
}

fn candidates(c: &mut Criterion) {
    let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
    let g = GridGeometry::new(200.0, 200.0, 1.0);
    let theta: Vec<f64> = (0..g.len())
        .map(|i| ((i * 37) % 100) as f64 / 100.0)
        .collect();
    // With prefix sums, as the simulation's planning maps keep them.
    let map = Grid::new(g, theta, 0.5, 0.0).with_prefix();
    let sc = scenario("high_uncertainty_5.toml", &[]);
    let o = search_options(&sc);
    let mut planner = Planner::new(Objective::new(o, &o.planner.weights), 3);
    let rivaling = RivalingForce::from_options(&Default::default());
    let others = [
        KnownPath {
            point: Vec2::new(110.0, 102.0),
            heading: 0.1,
        },
        KnownPath {
            point: Vec2::new(90.0, 120.0),
            heading: 2.0,
        },
    ];
    let origin = Pose {
        pos: Vec2::new(100.0, 100.0),
        heading: 0.3,
    };
    let mut cands = Vec::new();
    let mut rng = coop_core::rng::Stream::derive(0, "bench", 0);
    c.bench_function("planner/decide_m3_S1_S2_C1", |b| {
        b.iter(|| {
            let origin = black_box(origin);
            kin.candidates(origin, &mut cands);
            let force = rivaling.total(origin.pos, origin.heading, &others);
            let mut ctx = Context {
                targets: None,
                kin: &kin,
                vehicle: 0,
                step: 0,
                pose: origin,
                candidates: &cands,
                map: &map,
                others: &others,
                force,
                rng: &mut rng,
            };
            planner.decide(&mut ctx)
        })
    });
}

fn region_sums(c: &mut Criterion) {
    let g = GridGeometry::new(200.0, 200.0, 1.0);
    let theta: Vec<f64> = (0..g.len())
        .map(|i| ((i * 37) % 100) as f64 / 100.0)
        .collect();
    let map = Grid::new(g.clone(), theta, 0.5, 0.0).with_prefix();
    let mut r = Spans::default();
    let mut h = 0.0f64;
    let mut group = c.benchmark_group("regions");
    // The S2 triangle of high_uncertainty_5: length 20, half-angle 30 deg.
    group.bench_function("s2_triangle_spans_and_sum", |b| {
        b.iter(|| {
            h += 0.1;
            triangle_spans(
                &g,
                Vec2::new(100.0, 100.0),
                h,
                20.0,
                30f64.to_radians(),
                &mut r,
            );
            map.uncertainty_sum(&r)
        })
    });
    // The S1 sweep of one move: 2 units long, swath 8.
    group.bench_function("s1_sweep_spans_and_sum", |b| {
        b.iter(|| {
            h += 0.1;
            let p0 = Vec2::new(100.0, 100.0);
            sweep_spans(&g, p0, p0 + coop_core::geom::unit(h) * 2.0, 8.0, &mut r);
            map.gain_sum(&r)
        })
    });
    group.finish();
}

fn full_step(c: &mut Criterion) {
    let s = scenario("high_uncertainty_5.toml", &[]);
    let o = search_options(&s);
    let mut group = c.benchmark_group("step");
    group.throughput(Throughput::Elements(5));
    group.bench_function("hu5_cooperative_5_vehicles", |b| {
        b.iter_batched(
            || {
                let mut sim = SearchSim::new(o, "cooperative", 0);
                for _ in 0..100 {
                    sim.step();
                }
                sim
            },
            |mut sim| sim.step(),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn whole_variant(c: &mut Criterion) {
    let s = scenario(
        "high_uncertainty_5.toml",
        &[("variants.coverage", "{ strategy = \"coverage\" }")],
    );
    let o = search_options(&s);
    let mut group = c.benchmark_group("variant");
    group.sample_size(20);
    group.throughput(Throughput::Elements(5 * 2000));
    // The planner, and map-aware coverage (its passes' tours included).
    for (name, variant) in [
        ("hu5_cooperative_2000_steps_no_log", "cooperative"),
        ("hu5_coverage_2000_steps_no_log", "coverage"),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                coop_core::run::search::run_variant(o, variant, 0, 2000, &Control::quiet(false))
                    .unwrap()
            })
        });
    }
    group.finish();
}

/// One step of `strategy = "rollout"` over the zamboni (team knowledge,
/// horizon to the end) on high_uncertainty_5 in a run of 200 steps, from
/// its first step: each vehicle's options predicted over 200 steps
/// (docs/benchmark.md, "Multiagent rollout", gives whole runs).
fn rollout_step(c: &mut Criterion) {
    let s = scenario(
        "high_uncertainty_5.toml",
        &[(
            "variants.r",
            "{ strategy = \"rollout\", rollout = { base = \"zamboni\" } }",
        )],
    );
    let o = search_options(&s);
    let sim = SearchSim::setup(o, "r", 0).steps(200).build();
    let mut group = c.benchmark_group("rollout");
    group.sample_size(10);
    group.throughput(Throughput::Elements(5));
    group.bench_function("hu5_zamboni_team_end_200_step_0", |b| {
        b.iter_batched(|| sim.clone(), |mut s| s.step(), BatchSize::LargeInput)
    });
    group.finish();
}

fn sweep_throughput(c: &mut Criterion) {
    let s = scenario("low_uncertainty.toml", &[]);
    let seeds: Vec<u64> = (0..8).collect();
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    // 8 seeds x 3 variants = 24 runs per iteration.
    group.throughput(Throughput::Elements(24));
    for threads in [1usize, 2] {
        group.bench_function(format!("low_uncertainty_24_runs_{threads}_threads"), |b| {
            b.iter(|| {
                coop_core::sweep(
                    &s,
                    &seeds,
                    &coop_core::SweepOptions {
                        threads,
                        ..Default::default()
                    },
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

fn logged_run(c: &mut Criterion) {
    let s = scenario("high_uncertainty_5.toml", &[]);
    let mut group = c.benchmark_group("log");
    group.sample_size(10);
    // All three variants on one thread; the logged run also encodes the MCAP
    // log (into memory), as `coop run -o` does after the variants finish.
    for log in [false, true] {
        let name = if log {
            "hu5_run_logged"
        } else {
            "hu5_run_unlogged"
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                let opts = RunOptions {
                    threads: 1,
                    log,
                    ..RunOptions::default()
                };
                let r = coop_core::run(&s, &opts).unwrap();
                if log {
                    let mut out = std::io::Cursor::new(Vec::new());
                    coop_core::record::mcap::write_log(&mut out, &r).unwrap();
                    black_box(out.into_inner().len());
                }
                r
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    map_visit,
    candidates,
    region_sums,
    full_step,
    whole_variant,
    rollout_step,
    sweep_throughput,
    logged_run
);
criterion_main!(benches);
