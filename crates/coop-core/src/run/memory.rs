//! The memory a run will hold, estimated before it starts from the
//! scenario's sizes (measured costs: docs/performance.md, "Memory"), and
//! the refusal of a run that would not fit.

use super::{workers, RunError};
use crate::scenario::Scenario;
use crate::search::options::SearchOptions;
use crate::search::sim::Representation;

/// Refuses a run whose estimate, the sum of `parts`, is above `limit`,
/// naming the largest part.
pub(super) fn check_memory(
    parts: &[(String, f64)],
    limit: u64,
    steps: u64,
    variants: usize,
    log: bool,
) -> Result<(), RunError> {
    let total: f64 = parts.iter().map(|p| p.1).sum();
    let estimate = total.min(u64::MAX as f64) as u64;
    if estimate <= limit {
        return Ok(());
    }
    let (driver, _) = parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .cloned()
        .unwrap_or_default();
    let advice = if driver.starts_with("`steps`") {
        "lower `steps`, run fewer variants, or split the run"
    } else if driver.starts_with("`map.rbf.spacing`") {
        "raise `map.rbf.spacing` (fewer weights), or run fewer variants at once (--threads)"
    } else {
        "lower the key named, or run fewer variants at once (--threads)"
    };
    Err(RunError::Memory {
        estimate,
        limit,
        steps,
        variants,
        log,
        driver,
        advice: advice.to_owned(),
    })
}

/// Roughly the memory a run of `steps` steps holds at its end, in bytes,
/// with `workers` variants set up at once; see [`memory_parts`].
pub fn memory_estimate(scenario: &Scenario, steps: u64, log: bool, workers: usize) -> u64 {
    let at_once = scenario.variant_names().len().min(workers);
    let total: f64 = memory_parts(scenario, steps, log, at_once)
        .iter()
        .map(|p| p.1)
        .sum();
    total.min(u64::MAX as f64) as u64
}

/// The parts of [`memory_estimate`], each with the scenario keys that
/// drive it: what grows with the step count (each variant's metric series
/// and positions, and with `log` its log messages, held until the log is
/// written) for every variant, and what a variant holds however long it
/// runs (its maps, its vehicles and what each knows of its neighbours) for
/// `at_once` variants set up at the same time (one per worker thread). The costs are measured
/// on this project's scenarios (docs/performance.md, "Memory"): a guide
/// for refusing runs that cannot fit, not an account; it may be off by a
/// factor of two either way.
pub fn memory_parts(
    scenario: &Scenario,
    steps: u64,
    log: bool,
    at_once: usize,
) -> Vec<(String, f64)> {
    parts_of(scenario, steps, log, at_once, false)
}

/// What `at_once` search variants set up at the same time hold however long
/// they run (the ledger's batches for `steps` steps + 1), as named parts: the map, each representation's knowledge, RBF
/// networks, targets and what each vehicle knows of its neighbours.
fn search_held(
    o: &SearchOptions,
    steps: f64,
    at_once: f64,
    compact: bool,
    parts: &mut Vec<(String, f64)>,
) {
    let first = parts.len();
    let n = f64::from(o.vehicles.count);
    let r = &o.region;
    let (cols, rows) = (
        (r.width / r.cell_size).round(),
        (r.height / r.cell_size).round(),
    );
    let cells = cols * rows;
    let targets = o.map.targets.is_some();
    // Besides the first visitors (a byte a cell up to 254 vehicles,
    // two up to 65534, else four): as grids, 32 B a cell; as states,
    // a byte a cell for the team's map and for the shared one; eight
    // more for a target field (measured: 160 kB a copy of
    // high_uncertainty_5 as states, against 1.5 MB as grids).
    let visitors =
        crate::search::visitors::FirstVisitors::bytes_per_cell(o.vehicles.count as usize) as f64;
    let (per_cell, held) = match (compact, targets) {
        (false, false) => (32.0 + visitors, ""),
        (false, true) => (40.0 + visitors, ""),
        (true, false) => (2.0 + visitors, ", held as a byte a cell"),
        (true, true) => (10.0 + visitors, ", held as a byte a cell"),
    };
    parts.push((
        format!("`region` of {cols} x {rows} cells: the team's map, its prior and sums{held}"),
        per_cell * cells * at_once,
    ));
    if r.boundary.is_some() || !r.holes.is_empty() {
        // The cells in the area, a byte a cell, with each variant's prior;
        // and while targets are drawn over them, a weight a cell.
        let draw = if o.targets.is_some() && !targets {
            8.0
        } else {
            0.0
        };
        parts.push((
            "`region.boundary` / `region.holes`: which cells lie in the area".to_string(),
            (1.0 + draw) * cells * at_once,
        ));
    }
    let rbf = o.map.kind == crate::map::MapKind::Rbf;
    let representation = Representation::of(o);
    let held = representation.bytes(o, steps) * at_once;
    match representation {
        Representation::Dense => parts.push((
            format!(
                "`vehicles.count` = {n} maps of {cells} cells: each vehicle's own \
                 (a decaying `map`, an RBF map or `vehicles.priors`, on a channel \
                 that is not ideal)"
            ),
            held,
        )),
        Representation::Ledger => {
            let period = o.comms.period.max(1) as f64;
            parts.push((
                format!(
                    "`vehicles.count` = {n} and `steps`: the ledger of {:.0} sensed \
                     batches and who heard each, and each vehicle's map around it",
                    n * steps / period
                ),
                held,
            ));
        }
        Representation::Shared => {}
    }
    if rbf {
        // Every vehicle's network and the team's: 8 B a weight.
        let rb = o.map.rbf();
        let (px, py) = (
            rb.points_along(r.width, r.cell_size) as f64,
            rb.points_along(r.height, r.cell_size) as f64,
        );
        parts.push((
            format!(
                "`map.rbf.spacing`: {n} + 1 RBF networks of {px} x {py} weights \
                 (one per vehicle and the team's)"
            ),
            8.0 * px * py * (n + 1.0) * at_once,
        ));
    }
    if let Some(t) = &o.targets {
        let count = t.list.len() as f64 + t.draw.as_ref().map_or(0.0, |d| f64::from(d.count));
        parts.push((
            format!(
                "`targets`: {n} target maps of {cells} cells (one per vehicle) \
                 and {count} targets"
            ),
            (8.0 * cells * n + 8.0 * cells + 64.0 * count) * at_once,
        ));
    }
    // What each vehicle holds of the others within the rivaling
    // force's reach, and its own state.
    let reach = std::f64::consts::PI * o.rivaling.max_distance.powi(2);
    let near = ((n - 1.0).max(0.0) * reach / (r.width * r.height)).min((n - 1.0).max(0.0));
    parts.push((
        format!(
            "`vehicles.count` = {n}: each vehicle's state and what it knows of \
             its ~{near:.0} neighbours within `rivaling.max_distance`"
        ),
        (8192.0 + 85.0 * near) * n * at_once,
    ));
    // A rollout predicts each vehicle's options on copies of its variant,
    // all made before they are flown: its base's move and every candidate.
    let rollout = o
        .variants
        .values()
        .any(|v| v.strategy == crate::search::options::Strategy::Rollout);
    if rollout {
        let copies = f64::from(o.vehicles.headings) + 1.0;
        let variant: f64 = parts[first..].iter().map(|p| p.1).sum();
        parts.push((
            format!(
                "`strategy = \"rollout\"`: {copies} copies of the variant at once \
                 (its base's move and each of `vehicles.headings` candidates)"
            ),
            variant * copies,
        ));
    }
    // The rasters read (held once, shared by every variant and every
    // rollout copy, so counted after them), and the resampled field each
    // prior is made from.
    let field = o.targets.as_ref().and_then(|t| match &t.motion {
        crate::search::targets::MotionOptions::Drift { field: Some(f), .. } => Some(f),
        _ => None,
    });
    let rasters = [
        o.map.prior.as_ref().and_then(|r| r.data.as_ref()),
        o.map.targets.as_ref().and_then(|t| t.data.as_ref()),
        field.and_then(|f| f.east.data.as_ref()),
        field.and_then(|f| f.north.data.as_ref()),
    ];
    let keys = [
        "map.prior.file",
        "map.targets.file",
        "targets.motion.field.east.file",
        "targets.motion.field.north.file",
    ];
    for (key, r) in keys.iter().zip(rasters) {
        if let Some(r) = r {
            // The raster, and the field resampled from it (a current
            // field's cells are two numbers, held by the truth and by
            // the prediction: counted as two fields per part).
            let fields = if key.starts_with("targets.") {
                2.0
            } else {
                1.0
            };
            parts.push((
                format!("`{key}`: a raster of {} x {} values", r.rows, r.cols),
                8.0 * (r.rows * r.cols) as f64 + fields * 8.0 * cells,
            ));
        }
    }
}

/// A search variant's bytes per step, and what its result holds to the end
/// whatever the step count.
fn search_per_step(o: &SearchOptions, log: bool) -> (f64, f64) {
    let n = f64::from(o.vehicles.count);
    let r = &o.region;
    let cells = (r.width / r.cell_size).round() * (r.height / r.cell_size).round();
    let mut end_of_variant;
    // Per step: the metric series, poses and summary (measured 1.7
    // kB a step for 5 vehicles, with the growth slack of their
    // buffers), each target's position twice (as run, and in the
    // `target_tracks` array); with the log its messages (3.6 kB a
    // vehicle-step of scenes, 1.4 B a cell a map, 850 B a target
    // each step it is drawn: every step if they move, else once),
    // and 15 % for the slack of the log's buffers.
    let count = o.targets.as_ref().map_or(0.0, |t| {
        t.list.len() as f64 + t.draw.as_ref().map_or(0.0, |d| f64::from(d.count))
    });
    let moving = o
        .targets
        .as_ref()
        .is_some_and(|t| t.motion != Default::default());
    let maps = if o.targets.is_some() { 2.0 } else { 1.0 };
    let mut b = 200.0 + 300.0 * n + 32.0 * count;
    // On the Earth (`region.origin`): the trajectories in latitude and
    // longitude, and with the log a LocationFix a vehicle-step (about 400
    // bytes of JSON).
    let on_earth = o.region.origin.is_some();
    if on_earth {
        b += 16.0 * n;
    }
    // Held by every variant's result to the end: its final map (and
    // with targets each vehicle's target map), and with the log the
    // first scene of every target.
    end_of_variant = 8.0 * cells * if o.targets.is_some() { n + 1.0 } else { 1.0 };
    if log {
        let scenes = 300.0
            + 3600.0 * n
            + maps * 1.4 * cells / o.record.map_every.max(1) as f64
            + if moving { 850.0 * count } else { 0.0 }
            + if on_earth { 400.0 * n } else { 0.0 };
        b += 1.15 * scenes;
        end_of_variant += 1.15 * 850.0 * count;
    }
    (b, end_of_variant)
}

/// [`memory_parts`], with `compact` for maps held as states
/// (`Prior::for_batch`, the learning environment's copies).
fn parts_of(
    scenario: &Scenario,
    steps: u64,
    log: bool,
    at_once: usize,
    compact: bool,
) -> Vec<(String, f64)> {
    let variants = scenario.variant_names().len() as f64;
    let at_once = at_once.max(1) as f64;
    let steps = steps as f64 + 1.0;
    // The per-step part comes first (a sweep scales it by its block of
    // seeds), then what each variant set up at once holds.
    let mut parts = vec![(String::new(), 0.0)];
    let mut end_of_variant = 0.0;
    let per_variant_step = match scenario {
        Scenario::Search(o) => {
            search_held(o, steps, at_once, compact, &mut parts);
            let (b, end) = search_per_step(o, log);
            end_of_variant = end;
            b
        }
        Scenario::Swarm(o) => {
            let n = f64::from(o.swarm.members);
            let m = f64::from(o.swarm.dimensions);
            let mut b = 100.0 + (16.0 + 110.0 * m) * n;
            if log {
                b += 300.0 + 1500.0 * n;
            }
            b
        }
    };
    parts[0] = (
        format!(
            "`steps` = {} x {variants} variants: the per-step series and positions{}",
            steps - 1.0,
            if log { " and the log's messages" } else { "" }
        ),
        per_variant_step * steps * variants,
    );
    if end_of_variant > 0.0 {
        let Scenario::Search(o) = scenario else {
            unreachable!("only search variants hold maps to the end")
        };
        let r = &o.region;
        parts.insert(
            1,
            (
                format!(
                    "`region` of {} x {} cells: each of the {variants} variants' final maps, \
                 held to the end{}",
                    (r.width / r.cell_size).round(),
                    (r.height / r.cell_size).round(),
                    if log {
                        ", and its log's first scene of the targets"
                    } else {
                        ""
                    }
                ),
                end_of_variant * variants,
            ),
        );
    }
    parts
}

/// Refuses `copies` copies of one variant of `scenario` (a learning
/// environment's batch), each holding `steps` steps (and their log when
/// `log`), when the estimate is above `limit`; `compact`: their maps are
/// held as states.
pub(crate) fn check_env_memory(
    scenario: &Scenario,
    steps: u64,
    log: bool,
    copies: usize,
    limit: u64,
    compact: bool,
) -> Result<(), RunError> {
    let variants = scenario.variant_names().len().max(1) as f64;
    let mut parts = parts_of(scenario, steps, log, 1, compact);
    // The per-step part counts every variant; a copy runs one.
    parts[0].1 /= variants;
    parts[0].0 = format!("`steps` = {steps}: each copy's per-step series");
    for p in &mut parts {
        p.1 *= copies as f64;
        p.0 = format!("{} (x {copies} copies: `num_envs`)", p.0);
    }
    check_memory(&parts, limit, steps, copies, log)
}

/// Refuses, as [`run`] would before it starts, a run of `steps` steps on
/// `threads` threads (0: one per core) whose [`memory_estimate`] is above
/// `limit` (what `coop validate` checks).
pub fn check_run_memory(
    scenario: &Scenario,
    steps: u64,
    log: bool,
    threads: usize,
    limit: u64,
) -> Result<(), RunError> {
    let variants = scenario.variant_names().len();
    let at_once = variants.min(workers(threads));
    let parts = memory_parts(scenario, steps, log, at_once);
    check_memory(&parts, limit, steps, variants, log)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{run, RunOptions};

    const SWARM: &str =
        "kind = \"swarm\"\nsteps = 10\n[swarm]\nmembers = 4\n[variants.a]\n[variants.b]\n";

    #[test]
    fn the_memory_estimate_grows_with_steps_variants_and_the_log() {
        let s = Scenario::load(SWARM, &[]).unwrap();
        let a = memory_estimate(&s, 1_000, false, 1);
        let b = memory_estimate(&s, 2_001, false, 1);
        assert_eq!(b, 2 * a, "linear in steps + 1");
        assert!(memory_estimate(&s, 1_000, true, 1) > a);
        let one = Scenario::load(&SWARM.replace("[variants.b]\n", ""), &[]).unwrap();
        assert_eq!(memory_estimate(&one, 1_000, false, 1) * 2, a);
    }

    fn search(vehicles: usize, side: f64, extra: &str) -> Scenario {
        let starts = vec!["[1.0, 1.0, 0.0]"; vehicles].join(", ");
        Scenario::load(
            &format!(
                "kind = \"search\"\nsteps = 10\n[region]\nwidth = {side}\nheight = {side}\n\
                 [vehicles]\ncount = {vehicles}\nstart = [{starts}]\n{extra}\n\
                 [variants.a]\nstrategy = \"planner\"\n[variants.b]\nstrategy = \"random\"\n\
                 [variants.c]\nstrategy = \"random\"\n"
            ),
            &[],
        )
        .unwrap()
    }

    #[test]
    fn what_a_variant_holds_however_long_it_runs_is_estimated_and_named() {
        // The map: per cell, for as many variants as run at once.
        let small = memory_estimate(&search(2, 100.0, ""), 10, false, 1);
        let big = search(2, 8000.0, "");
        let one = memory_estimate(&big, 10, false, 1);
        assert!(one > 2_000_000_000 && one > 1000 * small, "{one}");
        // A second variant set up at once adds its maps (33 B a cell); the
        // three final maps (8 B a cell each) are held either way.
        let cells = 8000.0 * 8000.0;
        let two = memory_estimate(&big, 10, false, 2);
        assert!((two - one) as f64 > 32.0 * cells, "{one} {two}");
        assert!((one as f64) > (33.0 + 24.0) * cells, "{one}");
        assert_eq!(
            memory_estimate(&big, 10, false, 8),
            memory_estimate(&big, 10, false, 3)
        );
        // A lossy channel keeps the ledger: a copy of the prior and what
        // each vehicle heard, not a map per vehicle; with a decaying map
        // each vehicle has its own.
        let shared = memory_estimate(&search(2, 4000.0, ""), 10, false, 1);
        let lossy = memory_estimate(&search(2, 4000.0, "[comms]\nloss = 0.1"), 10, false, 1);
        assert!(
            lossy > shared && lossy < shared * 3 / 2,
            "{lossy} vs {shared}"
        );
        let decaying = search(2, 4000.0, "[comms]\nloss = 0.1\n[map]\ndecay = 0.01");
        assert!(memory_estimate(&decaying, 10, false, 1) > shared * 3 / 2);
        // Crowds: each vehicle holds what it knows of its neighbours.
        let crowd = search(20_000, 1000.0, "");
        let parts = memory_parts(&crowd, 10, false, 1);
        let three = memory_parts(&crowd, 10, false, 3);
        assert_eq!(three.last().unwrap().1, 3.0 * parts.last().unwrap().1);
        let (driver, bytes) = parts.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        assert!(driver.contains("`vehicles.count` = 20000"), "{driver}");
        assert!(*bytes > 300e6, "{bytes}");
        match run(
            &crowd,
            &RunOptions {
                max_memory: Some(100_000_000),
                threads: 1,
                ..Default::default()
            },
        ) {
            Err(e @ RunError::Memory { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("`vehicles.count` = 20000"), "{msg}");
                assert!(msg.contains("neighbours"), "{msg}");
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn a_run_that_cannot_fit_is_refused_before_it_starts() {
        let s = Scenario::load(SWARM, &[]).unwrap();
        let opts = RunOptions {
            steps: Some(crate::scenario::search::MAX_STEPS),
            max_memory: Some(1 << 30),
            ..Default::default()
        };
        match run(&s, &opts) {
            Err(RunError::Memory {
                estimate,
                limit,
                steps,
                variants,
                log,
                ..
            }) => {
                assert_eq!(
                    (limit, steps, variants, log),
                    (1 << 30, opts.steps.unwrap(), 2, false)
                );
                assert_eq!(estimate, memory_estimate(&s, steps, false, workers(0)));
                let msg = run(&s, &opts).unwrap_err().to_string();
                assert!(msg.contains("lower `steps`"), "{msg}");
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
        // Within the limit it runs.
        let small = RunOptions {
            max_memory: Some(1 << 30),
            ..Default::default()
        };
        assert!(run(&s, &small).is_ok());
    }
}
