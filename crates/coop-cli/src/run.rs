//! `coop run` and `coop validate`.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::Args;
use coop_core::record::file::{self, AtomicFile, WriteError};
use coop_core::{RunError, RunOptions, Scenario};

use crate::output;
use crate::progress::Bar;
use crate::Failure;

/// Arguments shared by the commands that load a scenario.
#[derive(Args, Clone)]
pub struct ScenarioArgs {
    /// The scenario TOML file.
    pub scenario: PathBuf,
    /// Override a scenario value by key path, e.g. --set vehicles.speed=3 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `coop run`.
#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write an MCAP log (Foxglove-ready) to this path.
    #[arg(short, long, value_name = "LOG.mcap")]
    pub output: Option<PathBuf>,
    /// Master seed, 0 to 2^63-1 (default: the scenario's `seed`).
    #[arg(long, value_parser = parse_seed)]
    pub seed: Option<u64>,
    /// Number of steps (default: the scenario's `steps`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Worker threads; 0, the default, is one per core. Results do not depend on it.
    #[arg(long, default_value_t = 0, hide_default_value = true)]
    pub threads: usize,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Refuse a run estimated to need more memory than this (e.g. 8G, or
    /// `none`); the default is the memory the machine has available.
    #[arg(long, value_name = "SIZE", value_parser = crate::parse_memory)]
    pub max_memory: Option<u64>,
}

/// `coop validate`.
#[derive(Args)]
pub struct ValidateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Refuse a scenario whose run is estimated to need more memory than
    /// this (e.g. 8G, or `none`); the default is the memory the machine has
    /// available, as for `coop run`.
    #[arg(long, value_name = "SIZE", value_parser = crate::parse_memory)]
    pub max_memory: Option<u64>,
}

/// `coop layout`.
#[derive(Args)]
pub struct LayoutArgs {
    /// The scenario TOML file, or a log written by `coop run -o`.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// Reads and validates a scenario, naming the file in every problem.
pub fn load(args: &ScenarioArgs) -> Result<Scenario, Failure> {
    load_with(args, &[], true, Vec::new())
}

/// Says on stderr which variants the overrides added to the file's `text`,
/// with the nearest existing name: `--set variants.cooprative.strategy=...`
/// is more likely a typo than a fourth variant.
fn warn_new_variants(args: &ScenarioArgs, text: &str, loaded: &Scenario) {
    // The file's own variants, in its order: their names only (loading
    // the file again would read its data files again).
    let Ok(table) = text.parse::<toml::Table>() else {
        return;
    };
    let shipped: Vec<String> = table
        .get("variants")
        .and_then(toml::Value::as_table)
        .map(|v| v.keys().cloned().collect())
        .unwrap_or_default();
    let mut err = std::io::stderr().lock();
    for name in loaded.variant_names() {
        if shipped.contains(&name) {
            continue;
        }
        let hint = coop_core::scenario::error::closest(&name, shipped.iter().map(String::as_str))
            .map(|c| format!("; did you mean `{c}`?"))
            .unwrap_or_default();
        let _ = writeln!(
            err,
            "warning: `{name}` is a new variant, added by an override to {}'s {}{hint}",
            args.scenario.display(),
            shipped.join(", ")
        );
    }
}

/// [`load`], or, when the file is a coop log, the scenario stored in it
/// (`coop layout run.mcap`).
pub fn load_scenario_or_log(args: &ScenarioArgs) -> Result<Scenario, Failure> {
    let path = &args.scenario;
    if !crate::input::is_mcap(path) {
        return load(args);
    }
    let bytes = crate::input::read_log_file(path).map_err(Failure::input)?;
    let log = coop_core::record::mcap::read_log(&bytes, false)
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    let Some(text) = log.coop("scenario_toml") else {
        return Err(Failure::input(format!(
            "{}: the log holds no scenario",
            path.display()
        )));
    };
    // The stored scenario names its data files by absolute path.
    let read = crate::input::file_reader(crate::input::folder_of(path), Vec::new());
    Scenario::load_from(text, &set_overrides(args)?, &read)
        .map_err(|e| Failure::input(format!("{} (its stored scenario): {e}", path.display())))
}

/// The `--set KEY=VALUE` overrides, as (key, TOML value).
fn set_overrides(args: &ScenarioArgs) -> Result<Vec<(String, String)>, Failure> {
    args.set
        .iter()
        .map(|s| {
            coop_core::scenario::parse_override(s)
                .map_err(|e| Failure::input(format!("--set {s}: {}", e.problems[0].message)))
        })
        .collect()
}

/// [`load`] with `extra` overrides applied after `--set`'s (a sweep's
/// `--grid` point); `warn`: say which variants the overrides added.
pub fn load_with(
    args: &ScenarioArgs,
    extra: &[(String, String)],
    warn: bool,
    known: crate::input::Known,
) -> Result<Scenario, Failure> {
    let path = &args.scenario;
    let text = crate::input::read_scenario(path).map_err(Failure::input)?;
    let mut overrides = set_overrides(args)?;
    overrides.extend_from_slice(extra);
    // A problem with a sweep's grid point names the --grid it came from.
    let grid_point = |p: &coop_core::scenario::Problem| {
        let related = |k: &str| {
            p.path == k
                || p.path.starts_with(&format!("{k}."))
                || k.starts_with(&format!("{}.", p.path))
        };
        let from_set = args
            .set
            .iter()
            .any(|s| coop_core::scenario::parse_override(s).is_ok_and(|(k, _)| related(&k)));
        extra
            .iter()
            .find(|(k, _)| p.from_override && !from_set && related(k))
    };
    let read = crate::input::file_reader(crate::input::folder_of(path), known);
    let mut scenario = Scenario::load_from(&text, &overrides, &read).map_err(|e| {
        let lines: Vec<String> = e
            .problems
            .iter()
            .map(|p| match grid_point(p) {
                Some((k, v)) => format!("{}: --grid {k}={v}: {}", path.display(), p.message),
                None => format!("{}: {p}", path.display()),
            })
            .collect();
        Failure::input(lines.join("\n"))
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    scenario.set_default_name(&stem);
    if warn && !overrides.is_empty() {
        warn_new_variants(args, &text, &scenario);
    }
    Ok(scenario)
}

/// Sets `flag` on Ctrl-C (once per process).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = Arc::clone(&flag);
    // A second handler cannot be installed; without one Ctrl-C simply kills
    // the process, which still leaves no file at the output path.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
    flag
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let scenario = load(&args.scenario)?;
    if args.steps == Some(0) {
        return Err(Failure::input("--steps must be >= 1 (got 0)"));
    }
    if let Some(out) = &args.output {
        if same_file(out, &args.scenario.scenario) {
            return Err(Failure::input(format!(
                "-o {} is the scenario file itself: the log would replace it; choose another output path",
                out.display()
            )));
        }
        // Refuse a path the log cannot go to before the run, not after.
        drop(AtomicFile::create(out).map_err(Failure::input)?);
    }
    let cancel = interrupt_flag();
    let steps = args.steps.unwrap_or_else(|| scenario.steps());
    let total = steps * scenario.variant_names().len() as u64;
    let bar = Bar::new(total, "steps");
    let bar_ref = bar.as_ref();
    let progress = move |done: u64, _total: u64| {
        if let Some(b) = bar_ref {
            b.set(done);
        }
    };
    let opts = RunOptions {
        seed: args.seed,
        steps: args.steps,
        threads: args.threads,
        log: args.output.is_some(),
        cancel: Some(&cancel),
        progress: Some(&progress),
        policies: &[],
        max_memory: crate::memory_limit(args.max_memory),
    };
    let result = coop_core::run(&scenario, &opts);
    if let Some(b) = &bar {
        b.finish();
    }
    let result = match result {
        Ok(r) => r,
        Err(e) => return Err(run_failure(e)),
    };
    if let Some(out) = &args.output {
        let messages = file::write_log_file(out, &result, Some(&cancel)).map_err(|e| match e {
            WriteError::Cancelled => Failure::interrupted(),
            WriteError::Failed(m) => Failure::runtime(m),
        })?;
        let size = std::fs::metadata(out).map_or(0, |m| m.len());
        let _ = writeln!(
            std::io::stderr().lock(),
            "wrote {} ({}, {messages} messages)",
            out.display(),
            coop_core::human_bytes(size)
        );
    }
    let text = if args.json {
        format!("{}\n", result.summary())
    } else {
        let idle = match &scenario {
            Scenario::Search(o) => coop_core::search::sim::idle_metrics(o),
            Scenario::Swarm(_) => Vec::new(),
        };
        output::table(&result, &idle)
    };
    output::emit(&text)
}

pub fn validate(args: ValidateArgs) -> Result<(), Failure> {
    let s = load(&args.scenario)?;
    // A run of it, as `coop run` would start it without flags, must fit.
    if let Some(limit) = crate::memory_limit(args.max_memory) {
        coop_core::check_run_memory(&s, s.steps(), false, 0, limit).map_err(run_failure)?;
    }
    output::emit(&format!(
        "{}: ok ({} scenario `{}`, {} variants: {}, {} steps)\n",
        args.scenario.scenario.display(),
        s.kind(),
        s.name(),
        s.variant_names().len(),
        s.variant_names().join(", "),
        s.steps()
    ))
}

/// `coop bound`.
#[derive(Args)]
pub struct BoundArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of steps (default: the scenario's `steps`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Print JSON: `{"uncertainty_pct": ...}`, with `target_gain_pct`
    /// where the scenario has a target prior, and the visits and steps.
    #[arg(long)]
    pub json: bool,
}

/// `coop bound`: the coverage bound of a search scenario
/// (`coop_core::search::bound`).
pub fn bound(args: BoundArgs) -> Result<(), Failure> {
    let s = load(&args.scenario)?;
    let Scenario::Search(o) = &s else {
        return Err(Failure::input(format!(
            "{}: `coop bound` takes a search scenario (this one is a swarm)",
            args.scenario.scenario.display()
        )));
    };
    let steps = args.steps.unwrap_or(o.steps);
    if steps == 0 || steps > coop_core::limits::MAX_STEPS {
        return Err(Failure::input(format!(
            "--steps must be in 1..={} (got {steps})",
            coop_core::limits::MAX_STEPS
        )));
    }
    let cancel = interrupt_flag();
    let b = coop_core::search::bound::coverage_bound(o, steps, Some(&cancel))
        .map_err(|_| Failure::interrupted())?;
    if args.json {
        let mut j = serde_json::Map::new();
        j.insert("scenario".into(), s.name().into());
        j.insert("steps".into(), steps.into());
        j.insert("visits".into(), b.visits.into());
        j.insert("uncertainty_pct".into(), b.uncertainty_pct.into());
        if let Some(g) = b.target_gain_pct {
            j.insert("target_gain_pct".into(), g.into());
        }
        return output::emit(&format!("{}\n", serde_json::Value::Object(j)));
    }
    let mut text = format!(
        "{} (search), {steps} steps: the coverage bound, {} cell visits allocated perfectly \
         (no kinematics, no overlap)\nuncertainty_pct  >= {:.3}\n",
        s.name(),
        b.visits,
        b.uncertainty_pct
    );
    if let Some(g) = b.target_gain_pct {
        text.push_str(&format!("target_gain_pct  <= {g:.3}\n"));
    }
    output::emit(&text)
}

/// Whether `a` and `b` name the same existing file (through links or
/// different spellings of the path).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// `--seed`: an integer in 0..=MAX_SEED, the range a scenario can store.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    let v: u64 = s.trim().parse().map_err(|_| {
        format!(
            "`{s}` is not a seed: seeds are integers in 0..={}",
            coop_core::MAX_SEED
        )
    })?;
    coop_core::check_seed(v).map_err(|e| e.to_string())
}

/// What a failed core run means for the command line: Ctrl-C is exit 130,
/// everything else is input the CLI cannot run (exit 2).
pub fn run_failure(e: RunError) -> Failure {
    match e {
        RunError::Cancelled => Failure::interrupted(),
        RunError::External(v) => Failure::input(format!(
            "variants.{v}.strategy: \"external\" needs a policy supplied at run time, \
             which the coop CLI cannot do; run it from Python: \
             coop.run(scenario, policies={{\"{v}\": policy}})"
        )),
        e @ (RunError::Steps(_)
        | RunError::Seed(_)
        | RunError::Memory { .. }
        | RunError::Threads { .. }
        | RunError::Policy { .. }) => Failure::input(e.to_string()),
    }
}
