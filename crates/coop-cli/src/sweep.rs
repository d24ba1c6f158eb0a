//! `coop sweep`: every variant over many seeds, and over a grid of
//! parameter values, summarised. Rows stream out as blocks of runs finish
//! (`--csv`, `--json`), and the summary keeps running sums, so memory does
//! not grow with the number of seeds.

use std::io::{BufWriter, ErrorKind, Write};

use clap::Args;
use coop_core::{Scenario, SweepOptions, SweepRow};
use serde_json::{json, Value};

use crate::output::{self, align, cell};
use crate::progress::Bar;
use crate::run::{interrupt_flag, load_with, run_failure, ScenarioArgs};
use crate::Failure;

/// `coop sweep`.
#[derive(Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seeds: a range `A..B` (B excluded) or a list `1,5,9`.
    #[arg(long, default_value = "0..20")]
    pub seeds: String,
    /// Sweep a key over values, e.g. --grid planner.ahead_length=10,20,30
    /// (repeatable: every combination runs, with every seed).
    #[arg(long = "grid", value_name = "KEY=V1,V2,...")]
    pub grid: Vec<String>,
    /// Number of steps (default: the scenario's `steps`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Worker threads; 0, the default, is one per core. Results do not depend on it.
    #[arg(long, default_value_t = 0, hide_default_value = true)]
    pub threads: usize,
    /// Print every row as CSV instead of the summary.
    #[arg(long, conflicts_with = "json")]
    pub csv: bool,
    /// Print every row as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Refuse a sweep whose runs in flight at once are estimated to need
    /// more memory than this (e.g. 8G, or `none`); the default is the
    /// memory the machine has available.
    #[arg(long, value_name = "SIZE", value_parser = crate::parse_memory)]
    pub max_memory: Option<u64>,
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

/// The most grid points a sweep may have.
const MAX_GRID_POINTS: usize = 100_000;

/// Splits `v1,v2,...` at the commas outside brackets, braces and quotes,
/// so that `[1, 2],[3, 4]` is two TOML arrays; in a `"..."` string a
/// backslash escapes the next character (`"a\",b"` is one value).
fn split_values(s: &str) -> Vec<&str> {
    let (mut depth, mut quote, mut start) = (0i32, None, 0);
    let mut escaped = false;
    let mut out = Vec::new();
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (Some('"'), _) if escaped => escaped = false,
            (Some('"'), '\\') => escaped = true,
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(s[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(s[start..].trim());
    out
}

/// The `--grid` axes: key and values, in the order given.
fn parse_grid(args: &[String]) -> Result<Vec<(String, Vec<String>)>, Failure> {
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    let mut points = 1usize;
    for a in args {
        let (key, values) = coop_core::scenario::parse_override(a)
            .map_err(|_| Failure::input(format!("--grid {a}: must look like KEY=V1,V2,...")))?;
        if axes.iter().any(|(k, _)| *k == key) {
            return Err(Failure::input(format!("--grid {key}: given twice")));
        }
        let values: Vec<String> = split_values(&values)
            .into_iter()
            .map(str::to_owned)
            .collect();
        if values.iter().any(String::is_empty) {
            return Err(Failure::input(format!("--grid {a}: a value is empty")));
        }
        points = points.saturating_mul(values.len());
        if points > MAX_GRID_POINTS {
            return Err(Failure::input(format!(
                "--grid: more than {MAX_GRID_POINTS} combinations; sweep fewer values"
            )));
        }
        axes.push((key, values));
    }
    Ok(axes)
}

/// A `--grid` value as JSON: its TOML value (`10` is a number), or the
/// bare word as a string, as `--set` reads it.
fn value_json(raw: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|t| t.get("v").cloned())
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or_else(|| json!(raw))
}

/// Every combination of the axes' values, the last axis fastest.
fn grid_points(axes: &[(String, Vec<String>)]) -> Vec<Vec<(String, String)>> {
    let mut points = vec![Vec::new()];
    for (key, values) in axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q: Vec<(String, String)> = p.clone();
                    q.push((key.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    points
}

/// Running mean, sample standard deviation, min and max of one column.
#[derive(Clone, Default)]
struct Stats {
    n: u64,
    sum: f64,
    /// Welford's running mean and sum of squared deviations, for the sd.
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
    integers: bool,
}

impl Stats {
    fn push(&mut self, x: f64, integer: bool) {
        if self.n == 0 {
            (self.min, self.max, self.integers) = (x, x, true);
        }
        self.n += 1;
        self.sum += x;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.integers &= integer;
    }

    fn cell(&self) -> String {
        if self.n == 0 {
            return "-".into();
        }
        if self.min == self.max {
            // A constant column (a count, a fixed setting) is its value.
            return if self.integers {
                format!("{}", self.min)
            } else {
                cell(&json!(self.min))
            };
        }
        let sd = if self.n < 2 {
            0.0
        } else {
            (self.m2 / (self.n - 1) as f64).sqrt()
        };
        format!(
            "{:.2} ± {:.2} [{}, {}]",
            self.sum / self.n as f64,
            sd,
            cell(&json!(self.min)),
            cell(&json!(self.max))
        )
    }
}

/// Where rows go as they come.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sink {
    Csv,
    Json,
    Table,
}

/// Standard output, buffered; a reader that went away ends the output
/// quietly (as in `emit`), any other error is a failure.
struct Out<W: Write> {
    w: W,
    gone: bool,
    error: Option<std::io::Error>,
    /// Bytes and rows handed to `w` so far.
    bytes: u64,
    rows: u64,
}

impl<W: Write> Out<W> {
    fn put(&mut self, text: &str) -> bool {
        if self.gone || self.error.is_some() {
            return false;
        }
        match self.w.write_all(text.as_bytes()) {
            Ok(()) => {
                self.bytes += text.len() as u64;
                true
            }
            Err(e) if e.kind() == ErrorKind::BrokenPipe => {
                self.gone = true;
                false
            }
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }

    fn finish(mut self) -> Result<(), Failure> {
        if !self.gone && self.error.is_none() {
            if let Err(e) = self.w.flush() {
                if e.kind() != ErrorKind::BrokenPipe {
                    self.error = Some(e);
                }
            }
        }
        match self.error {
            Some(e) => Err(Failure::runtime(format!("cannot write to stdout: {e}"))),
            None => Ok(()),
        }
    }
}

pub fn sweep(args: SweepArgs) -> Result<(), Failure> {
    let axes = parse_grid(&args.grid)?;
    let points = grid_points(&axes);
    // The first point reads the data files; the others share its rasters.
    let first = load_with(&args.scenario, &points[0], true, Vec::new())?;
    let known = first.rasters();
    let mut scenarios = vec![first];
    for p in &points[1..] {
        scenarios.push(load_with(&args.scenario, p, false, known.clone())?);
    }
    let scenario = &scenarios[0];
    let seeds = parse_seeds(&args.seeds).map_err(Failure::input)?;
    if args.steps == Some(0) {
        return Err(Failure::input("--steps must be >= 1 (got 0)"));
    }
    let cancel = interrupt_flag();
    let variants = scenario.variant_names();
    let steps_each: Vec<u64> = scenarios
        .iter()
        .map(|s| args.steps.unwrap_or_else(|| s.steps()))
        .collect();
    let per_seed: u64 = steps_each.iter().sum::<u64>() * variants.len() as u64;
    let bar = Bar::new(per_seed.saturating_mul(seeds.len() as u64), "steps");
    let grid_keys: Vec<&str> = axes.iter().map(|(k, _)| k.as_str()).collect();
    let mut out = Out {
        w: BufWriter::new(std::io::stdout().lock()),
        gone: false,
        error: None,
        bytes: 0,
        rows: 0,
    };
    let sink = if args.csv {
        Sink::Csv
    } else if args.json {
        Sink::Json
    } else {
        Sink::Table
    };
    if sink == Sink::Json {
        out.put(&json_head(scenario, &seeds, &axes));
    }
    // Metric columns: those of the first seed's rows (they do not depend
    // on the seed), in order of first appearance; the CSV header waits
    // for them.
    let mut keys: Option<Vec<String>> = None;
    let mut waiting: Vec<SweepRow> = Vec::new();
    let mut stats: Vec<Vec<Vec<Stats>>> = vec![vec![Vec::new(); variants.len()]; points.len()];
    let bar_ref = bar.as_ref();
    let mut done_before = 0u64;
    for (pi, (point, sc)) in points.iter().zip(&scenarios).enumerate() {
        let base = done_before;
        let progress = move |done: u64, _total: u64| {
            if let Some(b) = bar_ref {
                b.set(base + done);
            }
        };
        let opts = SweepOptions {
            steps: args.steps,
            threads: args.threads,
            cancel: Some(&cancel),
            progress: Some(&progress),
            max_memory: crate::memory_limit(args.max_memory),
        };
        let stats = &mut stats[pi];
        let mut emit = |r: &SweepRow, keys: &[String], out: &mut Out<_>| {
            write_row(sink, r, keys, point, &variants, stats, out)
        };
        let result = coop_core::sweep_each(sc, &seeds, &opts, |r| {
            if let Some(k) = &keys {
                return emit(&r, k, &mut out);
            }
            waiting.push(r);
            if waiting.len() < variants.len() {
                return true;
            }
            let mut k: Vec<String> = Vec::new();
            for row in &waiting {
                for name in row.metrics.keys() {
                    if !k.contains(name) {
                        k.push(name.clone());
                    }
                }
            }
            if sink == Sink::Csv {
                out.put(&csv_header(&grid_keys, &k));
            }
            let go = waiting.iter().all(|row| emit(row, &k, &mut out));
            keys = Some(k);
            go
        });
        if let Err(e) = result {
            if let Some(b) = &bar {
                b.finish();
            }
            return Err(stopped(e, sink, &mut out));
        }
        done_before += steps_each[pi] * variants.len() as u64 * seeds.len() as u64;
        if out.gone || out.error.is_some() {
            break;
        }
    }
    let keys = keys.unwrap_or_default();
    if let Some(b) = &bar {
        b.finish();
    }
    match sink {
        Sink::Json => {
            out.put("]}\n");
        }
        Sink::Csv => {}
        Sink::Table => {
            let table = Summary {
                scenarios: &scenarios,
                seeds: (seeds.len(), &args.seeds),
                points: &points,
                grid_keys: &grid_keys,
                variants: &variants,
                keys: &keys,
                stats: &stats,
            };
            out.put(&table.text());
        }
    }
    out.finish()
}

/// The JSON output's opening: the scenario, the seeds, the grid and the
/// opening of `rows`.
fn json_head(scenario: &Scenario, seeds: &[u64], axes: &[(String, Vec<String>)]) -> String {
    let mut head = format!(
        "{{\"scenario\":{},\"seeds\":{}",
        json!(scenario.name()),
        json!(seeds)
    );
    if !axes.is_empty() {
        let grid: serde_json::Map<String, Value> = axes
            .iter()
            .map(|(k, vs)| (k.clone(), vs.iter().map(|v| value_json(v)).collect()))
            .collect();
        head.push_str(&format!(",\"grid\":{}", Value::Object(grid)));
    }
    head.push_str(",\"rows\":[");
    head
}

/// The CSV header: seed, variant, the grid's keys, the metric columns.
fn csv_header(grid_keys: &[&str], keys: &[String]) -> String {
    let mut header = String::from("seed,variant");
    for name in grid_keys
        .iter()
        .copied()
        .chain(keys.iter().map(String::as_str))
    {
        header.push(',');
        header.push_str(&output::csv_field(name));
    }
    header.push('\n');
    header
}

/// Adds row `r` (of grid point `point`) to its variant's `stats` and
/// writes it to `out` in `sink`'s format, its metrics in the columns
/// `keys`; false once stdout is gone.
fn write_row<W: Write>(
    sink: Sink,
    r: &SweepRow,
    keys: &[String],
    point: &[(String, String)],
    variants: &[String],
    stats: &mut [Vec<Stats>],
    out: &mut Out<W>,
) -> bool {
    let vi = variants.iter().position(|v| *v == r.variant).unwrap_or(0);
    let st = &mut stats[vi];
    st.resize(keys.len(), Stats::default());
    for (ki, k) in keys.iter().enumerate() {
        if let Some(x) = r.metrics.get(k).and_then(|v| v.as_f64().map(|x| (x, v))) {
            st[ki].push(x.0, x.1.is_u64() || x.1.is_i64());
        }
    }
    match sink {
        Sink::Table => true,
        Sink::Csv => {
            let mut line = format!("{},{}", r.seed, output::csv_field(&r.variant));
            for (_, v) in point {
                line.push(',');
                line.push_str(&output::csv_field(v));
            }
            for k in keys {
                line.push(',');
                if let Some(v) = r.metrics.get(k) {
                    line.push_str(&v.to_string());
                }
            }
            line.push('\n');
            out.rows += 1;
            out.put(&line)
        }
        Sink::Json => {
            let mut o = serde_json::Map::new();
            o.insert("seed".into(), json!(r.seed));
            o.insert("variant".into(), json!(r.variant));
            for (k, v) in point {
                o.insert(k.clone(), value_json(v));
            }
            for (k, v) in &r.metrics {
                o.insert(k.clone(), v.clone());
            }
            let sep = if out.rows == 0 { "" } else { "," };
            out.rows += 1;
            out.put(&format!("{sep}{}", Value::Object(o)))
        }
    }
}

/// The failure of a sweep stopped by `e`: once rows went out, an
/// interrupted sweep says how much, and that it is incomplete (JSON
/// without its closing brackets): what went out stays out.
fn stopped<W: Write>(e: coop_core::RunError, sink: Sink, out: &mut Out<W>) -> Failure {
    let cancelled = matches!(e, coop_core::RunError::Cancelled);
    let mut f = run_failure(e);
    if cancelled && out.bytes > 0 {
        let _ = out.w.flush();
        f.message = format!(
            "interrupted after {} rows ({} bytes) were written to stdout; \
             the sweep's output is incomplete{}",
            out.rows,
            out.bytes,
            if sink == Sink::Json {
                " (not closed JSON)"
            } else {
                ""
            }
        );
    }
    f
}

/// The summary table of a sweep: per grid point and variant, each metric's
/// mean ± sd [min, max] over the seeds.
struct Summary<'a> {
    scenarios: &'a [Scenario],
    /// How many seeds, and as given.
    seeds: (usize, &'a str),
    points: &'a [Vec<(String, String)>],
    grid_keys: &'a [&'a str],
    variants: &'a [String],
    keys: &'a [String],
    stats: &'a [Vec<Vec<Stats>>],
}

impl Summary<'_> {
    fn text(&self) -> String {
        let scenario = &self.scenarios[0];
        let mut text = format!(
            "{} ({}), {} seeds ({}), mean ± sd [min, max]\n",
            scenario.name(),
            scenario.kind(),
            self.seeds.0,
            self.seeds.1
        );
        // As in `coop run`'s table, metrics that cannot apply to the
        // scenario (targets, engagement, fuel without them) are left out,
        // unless some grid point makes them apply.
        let idle = |k: &str| {
            self.scenarios.iter().all(|s| match s {
                Scenario::Search(o) => coop_core::search::sim::idle_metrics(o).contains(&k),
                Scenario::Swarm(_) => false,
            })
        };
        let keys = self.keys;
        let shown: Vec<usize> = (0..keys.len()).filter(|&ki| !idle(&keys[ki])).collect();
        let mut table = vec![std::iter::once("variant".to_owned())
            .chain(self.grid_keys.iter().map(|k| (*k).to_owned()))
            .chain(shown.iter().map(|&ki| keys[ki].clone()))
            .collect::<Vec<_>>()];
        for (pi, point) in self.points.iter().enumerate() {
            for (vi, v) in self.variants.iter().enumerate() {
                let mut row = vec![v.clone()];
                row.extend(point.iter().map(|(_, value)| value.clone()));
                let st = &self.stats[pi][vi];
                for &ki in &shown {
                    row.push(st.get(ki).map_or_else(|| "-".into(), Stats::cell));
                }
                table.push(row);
            }
        }
        text.push_str(&align(&table));
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_values_split_outside_brackets_and_quotes() {
        assert_eq!(split_values("10, 20,30"), ["10", "20", "30"]);
        assert_eq!(split_values("[1, 2],[3, 4]"), ["[1, 2]", "[3, 4]"]);
        assert_eq!(split_values("\"a,b\",c"), ["\"a,b\"", "c"]);
        // An escaped quote does not end the string; a literal string has no
        // escapes.
        assert_eq!(split_values(r#""a\",b",c"#), [r#""a\",b""#, "c"]);
        assert_eq!(split_values(r#""a\\",b"#), [r#""a\\""#, "b"]);
        assert_eq!(split_values(r#"'a\',b"#), [r#"'a\'"#, "b"]);
    }

    #[test]
    fn grid_points_run_the_last_axis_fastest() {
        let axes = vec![
            ("a".to_owned(), vec!["1".to_owned(), "2".to_owned()]),
            ("b".to_owned(), vec!["x".to_owned(), "y".to_owned()]),
        ];
        let p = grid_points(&axes);
        let flat: Vec<String> = p
            .iter()
            .map(|q| {
                q.iter()
                    .map(|(_, v)| v.as_str())
                    .collect::<Vec<_>>()
                    .join("")
            })
            .collect();
        assert_eq!(flat, ["1x", "1y", "2x", "2y"]);
        assert_eq!(grid_points(&[]), vec![Vec::<(String, String)>::new()]);
    }

    #[test]
    fn constant_columns_print_their_value() {
        let mut s = Stats::default();
        for _ in 0..3 {
            s.push(8000.0, true);
        }
        assert_eq!(s.cell(), "8000");
        let mut s = Stats::default();
        for x in [1.0, 2.0, 3.0, 4.0] {
            s.push(x, false);
        }
        assert_eq!(s.cell(), "2.50 ± 1.29 [1.000, 4.000]");
    }
}
