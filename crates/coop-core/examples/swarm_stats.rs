//! Convergence statistics of a swarm scenario over many seeds, set against
//! Theorem 1's bound (the "Fig. 1.13" table of docs/swarm.md).
//!
//! `cargo run --release -p coop-core --example swarm_stats -- [SCENARIO] [SEEDS] [KEY=VALUE ...]`
//! (defaults: scenarios/swarm_async.toml, 100 seeds 0..SEEDS, no overrides);
//! `... --example swarm_stats -- --scan [CASES]` runs the random scan below.
//!
//! It runs every variant of the scenario with the seeded walk, then again
//! from positions drawn uniformly in a square with only the rule that every
//! pair starts more than d apart (rejection sampling, side 2 d sqrt(N)), to
//! show why the walk is "appropriate for the topology" and the uniform draw
//! is not.

use coop_core::rng::Stream;
use coop_core::{sweep, Scenario, SweepOptions, SweepRow};

fn stats(v: &mut [f64]) -> (f64, f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    (mean, median, v[0], v[n - 1])
}

fn num(r: &SweepRow, k: &str) -> Option<f64> {
    // null (no convergence, no bound) reads as None
    r.metrics.get(k).and_then(|v| v.as_f64())
}

fn report(title: &str, rows: &[SweepRow]) {
    println!("\n### {title}\n");
    let mut names: Vec<&str> = rows.iter().map(|r| r.variant.as_str()).collect();
    names.dedup();
    names.sort();
    names.dedup();
    for name in names {
        let rows: Vec<&SweepRow> = rows.iter().filter(|r| r.variant == name).collect();
        let n = rows.len();
        let conv: Vec<f64> = rows
            .iter()
            .filter_map(|r| num(r, "convergence_step"))
            .collect();
        let bounds: Vec<f64> = rows
            .iter()
            .filter_map(|r| num(r, "theorem1_bound"))
            .collect();
        let ratios: Vec<f64> = rows
            .iter()
            .filter_map(|r| Some(num(r, "convergence_step")? / num(r, "theorem1_bound")?))
            .collect();
        let within = rows
            .iter()
            .filter(|r| r.metrics.get("within_bound").and_then(|v| v.as_bool()) == Some(true))
            .count();
        let bounded = rows
            .iter()
            .filter(|r| num(r, "theorem1_bound").is_some())
            .count();
        let collisions: f64 = rows.iter().filter_map(|r| num(r, "collisions")).sum();
        let with_collisions = rows
            .iter()
            .filter(|r| num(r, "collisions").unwrap_or(0.0) > 0.0)
            .count();
        let mut min_d: Vec<f64> = rows
            .iter()
            .filter_map(|r| num(r, "min_pair_distance"))
            .collect();
        let rises = rows
            .iter()
            .filter(|r| num(r, "V_rises").unwrap_or(0.0) > 0.0)
            .count();
        let max_delay = rows
            .iter()
            .filter_map(|r| num(r, "max_delay"))
            .fold(0.0, f64::max);
        println!("variant `{name}`, {n} seeds:\n");
        println!("| quantity | mean | median | min | max |");
        println!("|---|---|---|---|---|");
        let line = |label: &str, mut v: Vec<f64>| {
            if v.is_empty() {
                println!("| {label} | - | - | - | - |");
            } else {
                let (a, b, c, d) = stats(&mut v);
                println!("| {label} | {a:.2} | {b:.2} | {c:.2} | {d:.2} |");
            }
        };
        line("convergence step", conv.clone());
        line("Theorem 1 bound", bounds);
        line("convergence step / bound", ratios);
        line("min pair distance", min_d.clone());
        println!();
        min_d.sort_by(f64::total_cmp);
        println!(
            "converged: {} of {n}; within the bound: {within} of the {bounded} it applies to; collisions: {collisions} \
             (in {with_collisions} seeds); smallest distance over all seeds: {:.4}; \
             V(t) rose at some step in {rises} of {n}; largest delay t - tau: {max_delay}",
            conv.len(),
            min_d.first().copied().unwrap_or(f64::NAN),
        );
    }
}

/// N positions in M dimensions, uniform in [0, side]^M, every pair more than
/// `d` apart (the first draw that fits, per member).
fn uniform(seed: u64, n: usize, m: usize, d: f64, side: f64) -> Vec<Vec<f64>> {
    let mut rng = Stream::derive(seed, "uniform", 0);
    let mut out: Vec<Vec<f64>> = Vec::new();
    while out.len() < n {
        let p: Vec<f64> = (0..m).map(|_| rng.range(0.0, side)).collect();
        let far = out.iter().all(|q| {
            q.iter()
                .zip(&p)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
                > d
        });
        if far {
            out.push(p);
        }
    }
    out
}

/// Random swarms like tests/swarm.rs draws (line topology, N 2-9, M 1-4,
/// B 1-6, beta 1.1-4, eta 0.2-1, any gain in (1/beta, 1)), each run past its
/// bound: how often Theorem 1's printed bound, and the bound plus one window
/// of B steps per link beyond the first, are exceeded.
fn scan(cases: u64) {
    let mut rng = Stream::derive(5, "scan", 0);
    let (mut over, mut over_allowance, mut worst) = (0u64, 0u64, 0.0f64);
    let (mut beta_max, mut eta_min) = (f64::NAN, f64::NAN);
    let mut examples = Vec::new();
    for case in 0..cases {
        let n = 2 + rng.below(8);
        let m = 1 + rng.below(4);
        let b = 1 + rng.below(6);
        let beta = rng.range(1.1, 4.0);
        let eta = rng.range(0.2, 1.0);
        let gain = 1.0 / beta + rng.range(0.01, 0.99) * (1.0 - 1.0 / beta);
        let spread = rng.range(0.0, 30.0);
        let text = format!(
            "kind = \"swarm\"\nsteps = 1\n[swarm]\nradius = 0.15\nsensor_range = 0.5\n\
             members = {n}\ndimensions = {m}\n[initial]\nspread_deg = {spread}\n\
             [variants.a]\nbeta = {beta}\neta = {eta}\ngain = {gain}\nbound = {b}\n"
        );
        let sc = Scenario::load(&text, &[]).expect("scan scenarios are valid");
        let first = sweep(
            &sc,
            &[case],
            &SweepOptions {
                steps: Some(1),
                threads: 1,
                ..Default::default()
            },
        )
        .expect("runs");
        let bound = num(&first[0], "theorem1_bound").expect("g_f, partial, stationary");
        let allowance = bound + (b * (n - 2)) as f64;
        let steps = allowance.ceil() as u64 + 2 * b + 2;
        let r = &sweep(
            &sc,
            &[case],
            &SweepOptions {
                steps: Some(steps),
                threads: 1,
                ..Default::default()
            },
        )
        .expect("runs")[0];
        let conv = num(r, "convergence_step").unwrap_or(f64::INFINITY);
        if conv > bound {
            over += 1;
            worst = worst.max(conv / bound);
            beta_max = beta_max.max(beta);
            eta_min = eta_min.min(eta);
            if examples.len() < 5 {
                examples.push(format!(
                    "N = {n}, M = {m}, B = {b}, beta = {beta:.3}, eta = {eta:.3}, \
                     gain = {gain:.3}: converged at {conv}, bound {bound:.2}"
                ));
            }
        }
        if conv > allowance {
            over_allowance += 1;
        }
    }
    println!("{cases} random swarms (g_f, partial asynchronism, line topology):");
    println!("- converged later than Theorem 1's printed bound: {over} (worst ratio {worst:.3})");
    println!("  (those had beta <= {beta_max:.3} and eta >= {eta_min:.3})");
    println!("- later than the bound plus (N - 2) B: {over_allowance}");
    for e in examples {
        println!("  - {e}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--scan") {
        let cases = args
            .get(1)
            .map_or(20_000, |s| s.parse().expect("CASES is a number"));
        scan(cases);
        return;
    }
    let path = args
        .first()
        .cloned()
        .unwrap_or_else(|| "scenarios/swarm_async.toml".into());
    let seeds: u64 = args
        .get(1)
        .map_or(100, |s| s.parse().expect("SEEDS is a number"));
    let overrides: Vec<(String, String)> = args
        .iter()
        .skip(2)
        .map(|a| coop_core::scenario::parse_override(a).expect("KEY=VALUE"))
        .collect();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let sc = Scenario::load(&text, &overrides).unwrap_or_else(|e| panic!("{path}: {e}"));
    let Scenario::Swarm(o) = &sc else {
        panic!("{path} is not a swarm scenario")
    };
    let seed_list: Vec<u64> = (0..seeds).collect();
    let mut title = path.clone();
    for a in args.iter().skip(2) {
        title = format!("{title} {a}");
    }
    println!("{title}, seeds 0..{seeds}, {} steps", sc.steps());
    let rows = sweep(&sc, &seed_list, &SweepOptions::default()).expect("sweep");
    report("seeded walk (initial.generator = \"walk\")", &rows);

    if o.initial.origin.is_some() || o.formation.is_some() {
        return; // the uniform comparison is for the stationary Fig. 1.13 case
    }
    let (n, m) = (o.swarm.members as usize, o.swarm.dimensions as usize);
    let d = o.swarm.comfortable_distance;
    let side = 2.0 * d * (n as f64).sqrt();
    let mut uniform_rows = Vec::new();
    for &seed in &seed_list {
        let pos = uniform(seed, n, m, d, side);
        let pos = serde_json::to_string(&pos).expect("numbers serialise");
        let mut over = overrides.clone();
        over.push(("initial.generator".to_owned(), "\"given\"".to_owned()));
        over.push(("initial.positions".to_owned(), pos));
        let sc = Scenario::load(&text, &over).expect("uniform positions load");
        uniform_rows.extend(sweep(&sc, &[seed], &SweepOptions::default()).expect("sweep"));
    }
    report(
        &format!("uniform in a square of side {side:.2}, pairs > d only"),
        &uniform_rows,
    );
}
