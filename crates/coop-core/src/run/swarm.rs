//! One swarm variant from x(0) to its final metrics, series, arrays and log.

use indexmap::IndexMap;
use serde_json::{json, Value};

use super::swarm_frames as frames;
use super::{Control, RunError};
use crate::record::foxglove::LOG_START_NS;
use crate::record::{Array, Column, VariantResult};
use crate::swarm::metrics::{theorem1_bound, Tracker};
use crate::swarm::options::SwarmOptions;
use crate::swarm::sim::SwarmSim;
use crate::swarm::stepfn::StepKind;

/// Runs variant `variant` of the checked scenario `o` for `steps` time
/// indices under master seed `seed`.
///
/// `final` holds `convergence_step` (null if the errors are not all within
/// the tolerance from some step to the end), `theorem1_bound` and
/// `lemma2_bound` (null where their assumptions do not hold: g_a, total
/// asynchronism, a moving leader, a formation, an initial distance not above
/// d, or for Lemma 2 N != 2), `within_bound`, `min_pair_distance`,
/// `collisions`, `max_error` (final max_i ||e^i| - d|) and more; `series`
/// holds `step`, `distances` (one row of N - 1 per step), `V` and
/// `max_error`; `arrays` holds `positions` [N, steps+1, M] and `distances`
/// [N-1, steps+1].
pub fn run_variant(
    o: &SwarmOptions,
    variant: &str,
    seed: u64,
    steps: u64,
    ctl: &Control<'_>,
) -> Result<VariantResult, RunError> {
    let s = &o.swarm;
    let mut sim = SwarmSim::new(o, variant, seed);
    let n = sim.members();
    let mut tr = Tracker::for_sim(&sim, s.radius, s.tolerance);
    let len = steps as usize + 1;
    let mut step_col = Vec::with_capacity(len);
    let mut dist_rows = Vec::with_capacity(len);
    let mut v_col = Vec::with_capacity(len);
    let mut err_col = Vec::with_capacity(len);
    let mut form_col = Vec::with_capacity(len);
    let dt_ns = (s.dt * 1e9).round() as u64;
    let every = o.record.every.max(1);
    let mut log = Vec::new();
    for k in 0..=steps {
        if k > 0 {
            ctl.tick()?;
            sim.step();
        }
        tr.observe_sim(&sim);
        step_col.push(k);
        dist_rows.push(tr.distances.clone());
        v_col.push(Some(tr.v));
        err_col.push(Some(tr.max_error));
        form_col.push(tr.formation_error);
        if ctl.log && (k % every == 0 || k == steps) {
            let t = LOG_START_NS.saturating_add(k.saturating_mul(dt_ns));
            frames::scene(&sim, s.radius, t, variant, &mut log);
            frames::metrics(k, &tr, t, &mut log);
        }
    }
    let mut distances = vec![0.0; (n - 1) * len];
    for (k, row) in dist_rows.iter().enumerate() {
        for (i, e) in row.iter().enumerate() {
            distances[i * len + k] = *e;
        }
    }
    let mut series = IndexMap::new();
    series.insert("step".into(), Column::Int(step_col));
    series.insert("distances".into(), Column::Rows(dist_rows));
    series.insert("V".into(), Column::Float(v_col));
    series.insert("max_error".into(), Column::Float(err_col));
    if sim.formation().is_some() {
        series.insert("formation_error".into(), Column::Float(form_col));
    }
    let mut arrays = IndexMap::new();
    arrays.insert(
        "positions".into(),
        Array {
            shape: vec![n, len, sim.dimensions()],
            data: sim.trajectories(),
        },
    );
    arrays.insert(
        "distances".into(),
        Array {
            shape: vec![n - 1, len],
            data: distances,
        },
    );
    let bounds = ctl
        .log
        .then(|| drawn_bounds(&arrays["positions"], s.radius));
    Ok(VariantResult {
        name: variant.to_owned(),
        final_metrics: final_metrics(&sim, &tr),
        series,
        arrays,
        log,
        bounds,
    })
}

/// The x-y box the members' spheres (radius `radius`) cover over the run,
/// from `positions` (n, K, M); the scene shows the first coordinate on x
/// and the second (0 for M = 1) on y.
fn drawn_bounds(positions: &Array, radius: f64) -> [f64; 4] {
    let m = positions.shape[2];
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in positions.data.chunks_exact(m) {
        let (x, y) = (p[0], if m > 1 { p[1] } else { 0.0 });
        if x.is_finite() && y.is_finite() {
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
    }
    if b[0] > b[2] {
        return [0.0; 4];
    }
    [b[0] - radius, b[1] - radius, b[2] + radius, b[3] + radius]
}

/// The final metrics of a variant (`"final"` in `coop run --json`) from its
/// simulation and the tracker that has observed every step of it.
pub fn final_metrics(sim: &SwarmSim, tr: &Tracker) -> IndexMap<String, Value> {
    let g = sim.step_function();
    let d = tr.comfortable_distance();
    let e0 = tr.initial_distances();
    let applies = g.kind() == StepKind::Gf
        && !sim.leader().is_mobile()
        && sim.formation().is_none()
        && e0.iter().all(|&e| e > d);
    let bound = sim
        .timing()
        .partial_bound()
        .filter(|_| applies)
        .map(|b| theorem1_bound(b, g.beta(), g.eta(), d, e0));
    let conv = tr.convergence_step();
    let mut f: IndexMap<String, Value> = IndexMap::new();
    f.insert("convergence_step".into(), json!(conv));
    f.insert("theorem1_bound".into(), json!(bound));
    f.insert(
        "lemma2_bound".into(),
        json!(bound.filter(|_| sim.members() == 2)),
    );
    f.insert(
        "within_bound".into(),
        json!(bound.map(|b| conv.is_some_and(|c| c as f64 <= b))),
    );
    f.insert("min_pair_distance".into(), json!(tr.min_pair));
    f.insert("collisions".into(), json!(tr.collisions));
    f.insert("max_error".into(), json!(tr.max_error));
    f.insert("formation_error".into(), json!(tr.formation_error));
    f.insert("V".into(), json!(tr.v));
    f.insert("V_rises".into(), json!(tr.v_rises));
    f.insert(
        "initial_excess".into(),
        json!(e0.iter().map(|e| e - d).sum::<f64>()),
    );
    f.insert("updates".into(), json!(sim.updates()));
    f.insert("proximity_updates".into(), json!(sim.proximity_updates()));
    f.insert("max_delay".into(), json!(sim.max_delay()));
    f
}
