//! `coop`: run, validate, sweep and inspect coop scenarios.
//!
//! The command line as a library: the `coop` binary (`main.rs`) and the
//! Python wheel's `coop` command (`python -m coop`) both call [`main`], so
//! there is one CLI.
//!
//! Exit codes: 0 success; 2 bad input (a scenario that does not load, a
//! missing file, bad arguments); 1 a failure while running or writing;
//! 130 interrupted (Ctrl-C). A failed or interrupted run never leaves a
//! partial file at the output path: logs are written to a temporary file
//! beside it and renamed into place only when complete.

pub mod input;
mod inspect;
mod output;
mod progress;
mod run;
mod sweep;

use std::ffi::OsString;
use std::io::Write;

use clap::{CommandFactory, Parser, Subcommand};

/// Cooperative search and asynchronous swarm simulation.
#[derive(Parser)]
#[command(name = "coop", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every variant of a scenario and print a comparison table.
    Run(run::RunArgs),
    /// Check a scenario without running it.
    Validate(run::ValidateArgs),
    /// Run every variant over many seeds and summarise the final metrics.
    Sweep(sweep::SweepArgs),
    /// Tell what a coop MCAP log holds.
    Inspect(inspect::InspectArgs),
    /// Print the coverage bound of a search scenario: the least uncertainty
    /// (and the most target gain) any strategy could reach in its steps.
    Bound(run::BoundArgs),
    /// Print a Foxglove layout for a scenario's logs, given the scenario or
    /// one of its logs (import it with Layouts > Import from file): its
    /// variants side by side, their maps and their metric plots.
    Layout(run::LayoutArgs),
    /// Print the scenario format's JSON Schema (for editors: put
    /// `#:schema PATH` on a scenario's first line) or, with --markdown,
    /// its reference (docs/scenarios.md).
    Schema {
        /// Print the reference as Markdown instead.
        #[arg(long)]
        markdown: bool,
    },
    /// Print a shell completion script for bash, zsh, fish, elvish or powershell.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff: `coop man > coop.1 && man ./coop.1`),
    /// or a subcommand's with its options (`coop man run > coop-run.1`).
    Man {
        /// The subcommand whose page to print (run, validate, sweep, ...).
        command: Option<String>,
    },
}

/// The memory this process may still use, in bytes: the lowest of the
/// kernel's `MemAvailable`, the cgroup's limit less its usage (a
/// container), and what an address-space limit leaves ([`address_space`]).
/// `None` where none can be read (not Linux).
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo.as_deref().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    let read = |p: &str| std::fs::read_to_string(p).ok()?.trim().parse::<u64>().ok();
    let cgroup = match (
        read("/sys/fs/cgroup/memory.max"),
        read("/sys/fs/cgroup/memory.current"),
    ) {
        (Some(max), Some(cur)) => Some(max.saturating_sub(cur)),
        _ => None,
    };
    [available, cgroup, address_space()]
        .into_iter()
        .flatten()
        .min()
}

/// What an address-space limit (`ulimit -v`, RLIMIT_AS) leaves for a run's
/// estimate: the limit less what the process has mapped already, over
/// [`ADDRESS_SPACE_PER_BYTE`]. `None` without such a limit.
fn address_space() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let soft = limits
        .lines()
        .find_map(|l| l.strip_prefix("Max address space"))?
        .split_whitespace()
        .next()?
        .parse::<u64>()
        .ok()?;
    let mapped = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmSize:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024);
    Some(soft.saturating_sub(mapped) / ADDRESS_SPACE_PER_BYTE)
}

/// Address space a run maps for each byte of its memory estimate, at most:
/// allocations reserved but not yet touched, thread stacks and allocator
/// arenas count against `ulimit -v` but not against resident memory. The
/// peak mapped size measured against the estimate ran from 0.9 (large_team)
/// to 3.6 (large_team with `planner.ahead_length = 200`, whose ledger
/// windows are mapped whole and touched in part): docs/performance.md.
const ADDRESS_SPACE_PER_BYTE: u64 = 4;

/// Parses a memory size: `8G`, `512M`, `1.5GB`, `300000000`; `none` (no
/// limit) is `u64::MAX`.
pub fn parse_memory(s: &str) -> Result<u64, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("none") {
        return Ok(u64::MAX);
    }
    let upper = t.to_ascii_uppercase();
    let body = upper.trim_end_matches('B').trim_end_matches('I');
    let (num, scale) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 1e3),
        Some('M') => (&body[..body.len() - 1], 1e6),
        Some('G') => (&body[..body.len() - 1], 1e9),
        Some('T') => (&body[..body.len() - 1], 1e12),
        _ => (body, 1.0),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok((v * scale) as u64),
        _ => Err(format!(
            "`{s}` is not a memory size: give bytes or a size such as 512M or 8G, or `none`"
        )),
    }
}

/// The memory limit for `--max-memory`: the value given, none for `none`,
/// and by default the memory available.
pub fn memory_limit(arg: Option<u64>) -> Option<u64> {
    match arg {
        Some(u64::MAX) => None,
        Some(limit) => Some(limit),
        None => available_memory(),
    }
}

/// An error with its exit code.
pub struct Failure {
    /// Process exit code.
    pub code: u8,
    /// One or more lines to print after `error: `.
    pub message: String,
}

impl Failure {
    /// Bad input: exit code 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }

    /// A failure while running: exit code 1.
    pub fn runtime(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }

    /// Interrupted: exit code 130.
    pub fn interrupted() -> Self {
        Self {
            code: 130,
            message: "interrupted; no output was written".into(),
        }
    }
}

/// Runs the CLI on `args` (the first is the program name) and returns the
/// exit code: 0 success, 1 a failure while running or writing, 2 bad input
/// or arguments, 130 interrupted.
pub fn main<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    main_with(args, false)
}

/// [`main`], told whether standard output was closed when the process
/// started (which only the binary can know: see its `closed_stdout`). A
/// closed stdout fails the command, since nothing it prints could be read.
pub fn main_with<I, T>(args: I, stdout_closed: bool) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print on stdout and succeed; the rest is
            // bad arguments, exit code 2.
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(2);
        }
    };
    let result = if stdout_closed {
        Err(Failure::runtime(
            "standard output is closed; nothing could be printed",
        ))
    } else {
        dispatch(cli)
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            // An unwritable stderr (`2>/dev/full`) cannot be told; the exit
            // code still says what happened.
            let mut err = std::io::stderr().lock();
            for line in f.message.lines() {
                let _ = writeln!(err, "error: {line}");
            }
            f.code
        }
    }
}

fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Validate(a) => run::validate(a),
        Command::Bound(a) => run::bound(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Inspect(a) => inspect::inspect(a),
        Command::Layout(a) => {
            let s = run::load_scenario_or_log(&a.scenario)?;
            let layout = coop_core::run::layout::foxglove_layout(&s);
            let text = serde_json::to_string_pretty(&layout).expect("JSON values serialise");
            output::emit(&format!("{text}\n"))
        }
        Command::Schema { markdown } => {
            let text = if markdown {
                coop_core::scenario::schema::reference_markdown()
            } else {
                let schema = coop_core::scenario::schema::json_schema();
                let mut t = serde_json::to_string_pretty(&schema).expect("JSON values serialise");
                t.push('\n');
                t
            };
            output::emit(&text)
        }
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "coop", &mut out);
            output::emit(&String::from_utf8_lossy(&out))
        }
        Command::Man { command } => {
            let mut cli = Cli::command();
            cli.build();
            let page = match command {
                None => cli,
                Some(name) => {
                    let names: Vec<String> = cli
                        .get_subcommands()
                        .map(|c| c.get_name().to_owned())
                        .filter(|n| n != "help")
                        .collect();
                    let Some(sub) = cli.find_subcommand(&name) else {
                        return Err(Failure::input(format!(
                            "coop man {name}: no such subcommand; one of {}",
                            names.join(", ")
                        )));
                    };
                    // Named as the top page refers to it: coop-run(1). clap
                    // takes a command's name as a `&'static str` (without its
                    // `string` feature); this runs once, before exiting.
                    let page_name: &'static str =
                        Box::leak(format!("coop-{}", sub.get_name()).into_boxed_str());
                    sub.clone()
                        .name(page_name)
                        .version(env!("CARGO_PKG_VERSION"))
                }
            };
            let mut out = Vec::new();
            clap_mangen::Man::new(page)
                .render(&mut out)
                .map_err(|e| Failure::runtime(format!("cannot render the manual: {e}")))?;
            output::emit(&String::from_utf8_lossy(&out))
        }
    }
}
