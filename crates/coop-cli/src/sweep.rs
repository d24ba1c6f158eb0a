//! `coop sweep`: every variant over many seeds, summarised.

use clap::Args;
use serde_json::{json, Value};
use stats::Stats;

use crate::output::{self, align, cell};
use crate::run::{interrupt_flag, load, run_failure, ScenarioArgs};
use crate::Failure;

/// `coop sweep`.
#[derive(Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seeds: a range `A..B` (B excluded) or a list `1,5,9`.
    #[arg(long, default_value = "0..20")]
    pub seeds: String,
    /// Number of steps (default: the scenario's `steps`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Worker threads; 0, the default, is one per core. Results do not depend on it.
    #[arg(long, default_value_t = 0, hide_default_value = true)]
    pub threads: usize,
    /// Print every row as CSV instead of the summary.
    #[arg(long, conflicts_with = "json")]
    pub csv: bool,
    /// Print rows and summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Parses `A..B` or `a,b,c`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("--seeds must be A..B or a,b,c (got `{s}`)");
    let max = coop_core::MAX_SEED;
    let range = |x: u64| {
        if x > max {
            Err(format!("--seeds: seeds must be in 0..={max} (got {x}): a scenario stores its seed as a TOML integer"))
        } else {
            Ok(x)
        }
    };
    if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let b: u64 = b.trim().parse().map_err(|_| bad())?;
        if b <= a {
            return Err(format!("--seeds range {a}..{b} is empty"));
        }
        range(a)?;
        range(b - 1)?;
        if b - a > 10_000_000 {
            return Err(format!("--seeds range {a}..{b} is too large"));
        }
        return Ok((a..b).collect());
    }
    s.split(',')
        .map(|x| x.trim().parse().map_err(|_| bad()).and_then(range))
        .collect()
}

mod stats {
    /// Mean, sample standard deviation, min and max.
    #[derive(Default)]
    pub struct Stats {
        pub values: Vec<f64>,
    }

    impl Stats {
        pub fn mean(&self) -> f64 {
            self.values.iter().sum::<f64>() / self.values.len() as f64
        }
        pub fn sd(&self) -> f64 {
            let n = self.values.len();
            if n < 2 {
                return 0.0;
            }
            let m = self.mean();
            (self.values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        }
        pub fn min(&self) -> f64 {
            self.values.iter().copied().fold(f64::INFINITY, f64::min)
        }
        pub fn max(&self) -> f64 {
            self.values
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
        }
    }
}

pub fn sweep(args: SweepArgs) -> Result<(), Failure> {
    let scenario = load(&args.scenario)?;
    let seeds = parse_seeds(&args.seeds).map_err(Failure::input)?;
    if args.steps == Some(0) {
        return Err(Failure::input("--steps must be >= 1 (got 0)"));
    }
    let cancel = interrupt_flag();
    let rows = match coop_core::sweep(&scenario, &seeds, args.steps, args.threads, Some(&cancel)) {
        Ok(r) => r,
        Err(e) => return Err(run_failure(e)),
    };
    let mut keys: Vec<String> = Vec::new();
    for r in &rows {
        for k in r.metrics.keys() {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let variants = scenario.variant_names();
    let mut stats: Vec<Vec<Stats>> = variants
        .iter()
        .map(|_| keys.iter().map(|_| Stats::default()).collect())
        .collect();
    for r in &rows {
        let vi = variants
            .iter()
            .position(|v| *v == r.variant)
            .expect("row of a known variant");
        for (ki, k) in keys.iter().enumerate() {
            if let Some(x) = r.metrics.get(k).and_then(Value::as_f64) {
                stats[vi][ki].values.push(x);
            }
        }
    }
    let mut out = String::new();
    if args.csv {
        let header: Vec<String> = keys.iter().map(|k| output::csv_field(k)).collect();
        out.push_str(&format!("seed,variant,{}\n", header.join(",")));
        for r in &rows {
            let vals: Vec<String> = keys
                .iter()
                .map(|k| r.metrics.get(k).map(|v| v.to_string()).unwrap_or_default())
                .collect();
            out.push_str(&format!(
                "{},{},{}\n",
                r.seed,
                output::csv_field(&r.variant),
                vals.join(",")
            ));
        }
    } else if args.json {
        let rows_json: Vec<Value> = rows
            .iter()
            .map(|r| {
                let mut o = serde_json::Map::new();
                o.insert("seed".into(), json!(r.seed));
                o.insert("variant".into(), json!(r.variant));
                for (k, v) in &r.metrics {
                    o.insert(k.clone(), v.clone());
                }
                Value::Object(o)
            })
            .collect();
        out = format!(
            "{}\n",
            json!({"scenario": scenario.name(), "seeds": seeds, "rows": rows_json})
        );
    } else {
        out.push_str(&format!(
            "{} ({}), {} seeds ({}), mean ± sd [min, max]\n",
            scenario.name(),
            scenario.kind(),
            seeds.len(),
            args.seeds
        ));
        let mut table = vec![std::iter::once("variant".to_owned())
            .chain(keys.iter().cloned())
            .collect::<Vec<_>>()];
        for (vi, v) in variants.iter().enumerate() {
            let mut row = vec![v.clone()];
            for s in &stats[vi] {
                row.push(if s.values.is_empty() {
                    "-".into()
                } else {
                    format!(
                        "{:.2} ± {:.2} [{}, {}]",
                        s.mean(),
                        s.sd(),
                        cell(&json!(s.min())),
                        cell(&json!(s.max()))
                    )
                });
            }
            table.push(row);
        }
        out.push_str(&align(&table));
    }
    crate::output::emit(&out)
}
