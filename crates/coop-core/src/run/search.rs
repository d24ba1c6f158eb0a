//! Driving a search variant through a run: [`run_variant`] steps it
//! (with its own strategy, or a run-time [`Decider`]) and the
//! [`Recorder`] keeps what comes out of it step by step, the series, the
//! arrays and the log messages (`run_search_frames`), for `coop run` and the
//! learning environment's episode logs.

use indexmap::IndexMap;

use crate::map::{Grid, GridGeometry, LearningMap, MapKind, RbfMap};
use crate::record::foxglove::LOG_START_NS;
use crate::record::{Array, Column, VariantResult};
use crate::search::observe::Decider;
use crate::search::options::{SearchOptions, Strategy};
use crate::search::sim::{Metric, MetricDef, MetricKind, Scope, SearchSim, Setup, METRICS};
use crate::search::targets::TargetWorld;

use super::search_frames as frames;
use super::{Control, RunError};

/// Runs variant `variant` of `o` for `steps` steps.
pub fn run_variant(
    o: &SearchOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
) -> Result<VariantResult, RunError> {
    run_variant_with(o, variant, seed, steps, ctl, None)
}

/// As [`run_variant`], driven by `policy` when given (it replaces the
/// variant's own strategy; an `external` variant needs one).
pub fn run_variant_with(
    o: &SearchOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
    policy: Option<&dyn Decider>,
) -> Result<VariantResult, RunError> {
    if policy.is_none() && o.variants[variant].strategy == Strategy::External {
        return Err(RunError::External(variant.to_owned()));
    }
    match o.map.kind {
        MapKind::Grid => run_on::<Grid>(o, variant, seed, steps, ctl, policy),
        MapKind::Rbf => run_on::<RbfMap>(o, variant, seed, steps, ctl, policy),
    }
}

/// [`run_variant_with`] on maps of kind `M`.
fn run_on<M: LearningMap>(
    o: &SearchOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
    policy: Option<&dyn Decider>,
) -> Result<VariantResult, RunError> {
    let mut sim: SearchSim<M> = Setup::new(o, variant, seed)
        .steps(steps)
        .driven(policy.is_some())
        .cancel(ctl.cancel_flag())
        .try_build()
        .map_err(|_| RunError::Cancelled)?;
    let failed = |message: String| RunError::Policy {
        variant: variant.to_owned(),
        message,
    };
    let mut recorder = Recorder::new(
        &sim,
        variant,
        ctl.log,
        o.record.map_every,
        steps,
        o.vehicles.dt,
    )
    .on_earth(o.region.origin);
    recorder.record(&sim);
    for _ in 0..steps {
        ctl.tick()?;
        match policy {
            None => sim.step(),
            Some(p) => {
                let obs = sim.observe();
                let actions = p
                    .decide(&obs)
                    .map_err(|m| failed(format!("step {}: {m}", obs.step)))?;
                sim.step_with(&actions).map_err(|e| failed(e.to_string()))?;
            }
        }
        recorder.record(&sim);
    }
    Ok(recorder.finish(&sim))
}

/// What a run records of a search variant, step by step: the metric series,
/// the poses (and target positions) for the result's arrays and, when
/// logging, the Foxglove messages. [`Recorder::finish`] turns it into the
/// variant's [`VariantResult`] (`coop run` and the learning environment's
/// episode logs both use it).
#[derive(Debug)]
pub struct Recorder {
    variant: String,
    n: usize,
    log_on: bool,
    map_every: u64,
    steps: u64,
    dt_ns: u64,
    step_col: Vec<u64>,
    /// One column per series metric ([`crate::search::sim::Scope::Series`]),
    /// in the table's order.
    series: Vec<(&'static str, Column)>,
    /// Scratch for a step's series values.
    now: Vec<(&'static MetricDef, Metric)>,
    /// Real target positions, step-major.
    target_pos: Vec<[f64; 2]>,
    /// Step-major while running; transposed to vehicle-major at the end.
    poses: Vec<[f64; 3]>,
    log: Vec<crate::record::LogMessage>,
    trails: frames::Trails,
    /// What the last `/targets` scene showed: each target's report step,
    /// and how many engagements; `None` before the first.
    logged_targets: Option<(Vec<Option<u64>>, usize)>,
    /// The region's place on the Earth (`region.origin`).
    geo: Option<crate::geo::EnuFrame>,
}

impl Recorder {
    /// A recorder for `sim` (variant `variant`), logging when `log` (the
    /// map every `map_every` steps and at step `steps`, the last), with
    /// steps of `dt` seconds.
    pub fn new<M: LearningMap>(
        sim: &SearchSim<M>,
        variant: &str,
        log: bool,
        map_every: u64,
        steps: u64,
        dt: f64,
    ) -> Self {
        let n = sim.vehicles.len();
        // Buffers grow with the steps actually run (no up-front allocation for
        // the full step count: an interrupted long run holds only what it did).
        Self {
            variant: variant.to_owned(),
            n,
            log_on: log,
            map_every,
            steps,
            dt_ns: (dt * 1e9).round() as u64,
            step_col: Vec::new(),
            series: METRICS
                .iter()
                .filter(|d| d.scope == Scope::Series)
                .map(|d| {
                    let column = match d.kind {
                        MetricKind::Count | MetricKind::MaybeCount => Column::Int(Vec::new()),
                        MetricKind::Value | MetricKind::Maybe => Column::Float(Vec::new()),
                    };
                    (d.name, column)
                })
                .collect(),
            now: Vec::new(),
            target_pos: Vec::new(),
            poses: Vec::new(),
            log: Vec::new(),
            trails: frames::Trails::new(n, variant),
            logged_targets: None,
            geo: None,
        }
    }

    /// With the region placed on the Earth by `origin`: the log carries
    /// each vehicle's fix and the region's corners, and the result the
    /// trajectories in latitude and longitude.
    pub fn on_earth(mut self, origin: Option<crate::search::options::GeoOrigin>) -> Self {
        self.geo = origin.map(|g| g.frame());
        self
    }

    /// Records `sim` at its current step.
    pub fn record<M: LearningMap>(&mut self, sim: &SearchSim<M>) {
        let k = sim.step_index();
        self.step_col.push(k);
        sim.series_metrics(&mut self.now);
        for ((_, column), (_, v)) in self.series.iter_mut().zip(&self.now) {
            match (column, *v) {
                (Column::Int(c), Metric::Count(x)) => c.push(x),
                (Column::Float(c), Metric::Value(x)) => c.push(Some(x)),
                (Column::Float(c), Metric::Maybe(x)) => c.push(x),
                _ => unreachable!("a series column has its metric's kind"),
            }
        }
        if let Some(t) = sim.targets() {
            self.target_pos
                .extend(t.truth().targets.iter().map(|x| [x.pos.x, x.pos.y]));
        }
        self.poses.extend(
            sim.vehicles
                .iter()
                .map(|v| [v.pose.pos.x, v.pose.pos.y, v.pose.heading]),
        );
        if self.log_on {
            let (log, trails) = (&mut self.log, &mut self.trails);
            let t = LOG_START_NS + k * self.dt_ns;
            frames::agents(sim, t, trails, log);
            if let Some(geo) = &self.geo {
                frames::fixes(sim, geo, t, trails, log);
            }
            frames::metrics(sim, t, &self.now, log);
            if k % self.map_every == 0 || k == self.steps {
                frames::search_map(sim, t, trails, log);
                frames::target_map(sim, t, trails, log);
            }
            // The targets: all of them first and whenever they move; else
            // only those whose report or engagements changed, and the new
            // engagements (entities stay in the scene until replaced), so
            // that a log of many static targets costs what changes.
            if let Some(w) = sim.targets() {
                let (reported_now, engaged_now) = (w.detected_at(), w.engagements().len());
                let only = match &self.logged_targets {
                    Some((reported, from)) if !w.truth().moves() => {
                        let mut js: Vec<usize> = (0..reported_now.len())
                            .filter(|&j| reported_now[j] != reported[j])
                            .collect();
                        js.extend(w.engagements()[*from..].iter().filter_map(|e| e.target));
                        js.sort_unstable();
                        js.dedup();
                        Some((js, *from))
                    }
                    _ => None,
                };
                let quiet = only
                    .as_ref()
                    .is_some_and(|(js, from)| js.is_empty() && *from == engaged_now);
                if !quiet {
                    let only = only.as_ref().map(|(js, from)| (&js[..], *from));
                    frames::targets(sim, t, trails, only, log);
                }
                match &mut self.logged_targets {
                    Some((reported, from)) => {
                        reported.copy_from_slice(reported_now);
                        *from = engaged_now;
                    }
                    None => self.logged_targets = Some((reported_now.to_vec(), engaged_now)),
                }
            }
        }
    }

    /// The variant's result, `sim` being at its last recorded step.
    pub fn finish<M: LearningMap>(self, sim: &SearchSim<M>) -> VariantResult {
        let n = self.n;
        let len = self.step_col.len();
        let mut series = IndexMap::new();
        series.insert("step".into(), Column::Int(self.step_col));
        for (name, column) in self.series {
            series.insert(name.into(), column);
        }
        let final_metrics = sim.final_metrics();
        let mut traj = vec![0.0; n * len * 2];
        let mut headings = vec![0.0; n * len];
        for (at, p) in self.poses.iter().enumerate() {
            let (k, i) = (at / n, at % n);
            let dst = i * len + k;
            traj[2 * dst] = p[0];
            traj[2 * dst + 1] = p[1];
            headings[dst] = p[2];
        }
        let latlon = self.geo.as_ref().map(|geo| geo.latlon(&traj));
        let g = sim.geometry().clone();
        let mut arrays = IndexMap::new();
        arrays.insert(
            "trajectories".into(),
            Array {
                shape: vec![n, len, 2],
                data: traj,
            },
        );
        if let Some(latlon) = latlon {
            arrays.insert(
                "trajectories_latlon".into(),
                Array {
                    shape: vec![n, len, 2],
                    data: latlon,
                },
            );
        }
        arrays.insert(
            "headings".into(),
            Array {
                shape: vec![n, len],
                data: headings,
            },
        );
        arrays.insert(
            "final_map".into(),
            Array {
                shape: vec![g.rows, g.cols],
                data: sim.team_map().values().to_vec(),
            },
        );
        if let Some(t) = sim.targets() {
            target_arrays(t, &g, n, len, &self.target_pos, &mut arrays);
        }
        let (width, height) = (g.cols as f64 * g.cell, g.rows as f64 * g.cell);
        VariantResult {
            name: self.variant,
            final_metrics,
            series,
            arrays,
            log: self.log,
            bounds: Some([0.0, 0.0, width, height]),
        }
    }
}

/// The target arrays of a run: `target_tracks` (targets x (steps + 1) x 2,
/// the real positions), `target_priority`, `target_detected_step` (the step
/// each was first reported, -1 for never), `engagements` (one row per
/// engagement: step, vehicle, committed cell, real target or -1),
/// `recharges` with `engage.bases` (one row per landing: step, vehicle,
/// base, the step it resumed or -1) and `target_map` (each vehicle's final
/// target map, vehicles x rows x cols).
fn target_arrays(
    t: &TargetWorld,
    g: &GridGeometry,
    n: usize,
    len: usize,
    step_major: &[[f64; 2]],
    arrays: &mut IndexMap<String, Array>,
) {
    let count = t.truth().targets.len();
    let mut tracks = vec![0.0; count * len * 2];
    for (at, p) in step_major.iter().enumerate() {
        let (k, j) = (at / count, at % count);
        let dst = j * len + k;
        tracks[2 * dst] = p[0];
        tracks[2 * dst + 1] = p[1];
    }
    arrays.insert(
        "target_tracks".into(),
        Array {
            shape: vec![count, len, 2],
            data: tracks,
        },
    );
    arrays.insert(
        "target_priority".into(),
        Array {
            shape: vec![count],
            data: t.truth().targets.iter().map(|x| x.priority).collect(),
        },
    );
    arrays.insert(
        "target_detected_step".into(),
        Array {
            shape: vec![count],
            data: t
                .detected_at()
                .iter()
                .map(|d| d.map_or(-1.0, |k| k as f64))
                .collect(),
        },
    );
    if t.has_bases() {
        let r = t.recharges();
        arrays.insert(
            "recharges".into(),
            Array {
                shape: vec![r.len(), 4],
                data: r
                    .iter()
                    .flat_map(|x| {
                        [
                            x.landed as f64,
                            x.vehicle as f64,
                            x.base as f64,
                            x.resumed.map_or(-1.0, |k| k as f64),
                        ]
                    })
                    .collect(),
            },
        );
    }
    let e = t.engagements();
    arrays.insert(
        "engagements".into(),
        Array {
            shape: vec![e.len(), 4],
            data: e
                .iter()
                .flat_map(|x| {
                    [
                        x.step as f64,
                        x.vehicle as f64,
                        f64::from(x.cell),
                        x.target.map_or(-1.0, |t| t as f64),
                    ]
                })
                .collect(),
        },
    );
    let mut maps = Vec::with_capacity(n * g.len());
    for i in 0..n {
        maps.extend_from_slice(t.map(i).values());
    }
    arrays.insert(
        "target_map".into(),
        Array {
            shape: vec![n, g.rows, g.cols],
            data: maps,
        },
    );
}

#[cfg(test)]
mod tests {
    use crate::record::foxglove::metrics_schema;
    use crate::record::Topic;
    use crate::run::{run, RunOptions};
    use crate::search::sim::{Scope, METRICS};
    use crate::Scenario;

    /// The metric table is the one list: the final metrics, the series, the
    /// log's metrics messages (with and without targets) and their schema
    /// all name its metrics, in its order.
    #[test]
    fn every_metric_list_comes_from_the_table_in_its_order() {
        let all: Vec<&str> = METRICS.iter().map(|d| d.name).collect();
        let series: Vec<&str> = METRICS
            .iter()
            .filter(|d| d.scope == Scope::Series)
            .map(|d| d.name)
            .collect();
        let with_step = |names: &[&'static str]| {
            let mut v = vec!["step"];
            v.extend_from_slice(names);
            v
        };
        let props = |recharges: bool| -> Vec<String> {
            let schema: serde_json::Value =
                serde_json::from_str(&metrics_schema("search", recharges)).unwrap();
            schema["properties"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect()
        };
        assert_eq!(props(false), with_step(&series));
        // A log with bases declares their count too, last.
        let mut with_bases = with_step(&series);
        with_bases.push("recharges");
        assert_eq!(props(true), with_bases);
        for (text, targets) in [
            (
                include_str!("../../../../scenarios/search_engage.toml"),
                true,
            ),
            (
                include_str!("../../../../scenarios/high_uncertainty_2.toml"),
                false,
            ),
        ] {
            let scenario = Scenario::load(text, &[]).unwrap();
            let opts = RunOptions {
                steps: Some(3),
                threads: 1,
                log: true,
                ..RunOptions::default()
            };
            let r = run(&scenario, &opts).unwrap();
            let v = &r.variants[0];
            assert_eq!(v.final_metrics.keys().collect::<Vec<_>>(), all);
            assert_eq!(v.series.keys().collect::<Vec<_>>(), with_step(&series));
            let logged: Vec<&str> = METRICS
                .iter()
                .filter(|d| d.scope == Scope::Series && (d.logged_always || targets))
                .map(|d| d.name)
                .collect();
            let mut messages = 0;
            for m in v.log.iter().filter(|m| m.topic == Topic::Metrics) {
                let j: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                let keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
                assert_eq!(keys, with_step(&logged));
                messages += 1;
            }
            assert_eq!(messages, 4, "a message a step, step 0 included");
        }
    }
}
