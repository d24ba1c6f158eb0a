//! What a variant reports: the per-step metrics and the channel's counts,
//! from one table ([`SearchSim::metric_list`]).

use super::*;

/// How many metrics [`SearchSim::metrics`] reports.
const METRICS: usize = 10;

/// One metric's value, typed as `coop run --json` writes it.
#[derive(Clone, Copy, Debug)]
enum Metric {
    /// A number.
    Value(f64),
    /// A number, or null where it does not apply.
    Maybe(Option<f64>),
    /// A count.
    Count(u64),
    /// A count (a step), or null.
    MaybeCount(Option<u64>),
}

impl Metric {
    fn json(self) -> Value {
        match self {
            Metric::Value(x) => json!(x),
            Metric::Maybe(x) => json!(x),
            Metric::Count(x) => json!(x),
            Metric::MaybeCount(x) => json!(x),
        }
    }

    /// As a float: NaN for null.
    fn value(self) -> f64 {
        match self {
            Metric::Value(x) => x,
            Metric::Maybe(x) => x.unwrap_or(f64::NAN),
            Metric::Count(x) => x as f64,
            Metric::MaybeCount(x) => x.map_or(f64::NAN, |x| x as f64),
        }
    }
}

impl<M: LearningMap> SearchSim<M> {
    /// The metrics at the current step.
    pub fn metrics(&self) -> IndexMap<String, Value> {
        let all = self.metric_list();
        all[..METRICS]
            .iter()
            .map(|(k, v)| ((*k).to_owned(), v.json()))
            .collect()
    }

    /// Every metric of [`SearchSim::final_metrics`], in its order: those of
    /// [`SearchSim::metrics`] (the first [`METRICS`]), then the channel's.
    fn metric_list(&self) -> [(&'static str, Metric); METRICS + 4] {
        let (sent, dropped) = self.message_counts();
        let vehicle_steps = (self.vehicles.len() as f64 * self.step as f64).max(1.0);
        [
            ("uncertainty_pct", Metric::Value(self.uncertainty_pct())),
            ("target_gain_pct", Metric::Maybe(self.target_gain_pct())),
            ("overlap_pct", Metric::Value(self.overlap_pct())),
            ("targets_detected", Metric::Count(self.targets_detected())),
            ("false_alarms", Metric::Count(self.false_alarms())),
            (
                "first_detection_step",
                Metric::MaybeCount(self.objects.as_ref().and_then(|t| t.first_detection_step())),
            ),
            ("targets_engaged", Metric::Count(self.targets_engaged())),
            (
                "duplicate_engagements",
                Metric::Count(self.duplicate_engagements()),
            ),
            ("fuel_left_min", Metric::Maybe(self.fuel_left_min())),
            ("vehicles_lost", Metric::Count(self.vehicles_lost())),
            ("messages_sent", Metric::Count(sent)),
            ("messages_dropped", Metric::Count(dropped)),
            ("bytes_sent", Metric::Count(self.bytes_sent())),
            (
                "bytes_per_vehicle_step",
                Metric::Value(self.bytes_sent() as f64 / vehicle_steps),
            ),
        ]
    }

    /// Real targets engaged at least once (0 without targets).
    pub fn targets_engaged(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.engaged())
    }

    /// Engagements of a target already engaged (0 without targets).
    pub fn duplicate_engagements(&self) -> u64 {
        self.objects
            .as_ref()
            .map_or(0, |t| t.duplicate_engagements())
    }

    /// The least fuel a vehicle has left (`None` without `[engage]`).
    pub fn fuel_left_min(&self) -> Option<f64> {
        self.objects.as_ref().and_then(|t| t.fuel_left_min())
    }

    /// Vehicles lost: at a `losses.at` step, to `losses.hazard`, or out of
    /// fuel (`[engage]`).
    pub fn vehicles_lost(&self) -> u64 {
        self.flying.iter().filter(|f| !**f).count() as u64
    }

    /// How many real targets some vehicle has reported (0 without targets).
    pub fn targets_detected(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.detected())
    }

    /// Reports from cells without a target so far (0 without targets).
    pub fn false_alarms(&self) -> u64 {
        self.objects.as_ref().map_or(0, |t| t.false_alarms())
    }

    /// Messages sent and dropped so far.
    pub fn message_counts(&self) -> (u64, u64) {
        self.knowledge.message_counts()
    }

    /// The metrics `coop run` reports at the end: [`SearchSim::metrics`]
    /// and the channel's `messages_sent`, `messages_dropped`, `bytes_sent`
    /// (in all, like the message counts) and `bytes_per_vehicle_step`.
    pub fn final_metrics(&self) -> IndexMap<String, Value> {
        self.metric_list()
            .iter()
            .map(|(k, v)| ((*k).to_owned(), v.json()))
            .collect()
    }

    /// [`SearchSim::final_metrics`]' values in its order, into `out` (NaN
    /// where it has null), without building the map: the learning
    /// environment writes them every step.
    pub fn final_metric_values(&self, out: &mut [f64]) {
        for (dst, (_, v)) in out.iter_mut().zip(self.metric_list()) {
            *dst = v.value();
        }
    }

    /// Cell visits sensed so far, by every vehicle.
    pub fn visits(&self) -> u64 {
        self.visits
    }

    /// Bytes the vehicles have transmitted so far (`bytes_sent`;
    /// `bytes_per_vehicle_step` is this per vehicle-step).
    pub fn bytes_sent(&self) -> u64 {
        self.knowledge.bytes_sent()
    }

    /// Percentage of uncertainty over the region, on the team's combined map (section 4.2).
    pub fn uncertainty_pct(&self) -> f64 {
        100.0 * self.uncertainty_sum / self.geometry.len() as f64
    }

    /// Percentage of target search gain collected (section 4.3); `None` without targets.
    pub fn target_gain_pct(&self) -> Option<f64> {
        (self.has_targets && self.target_total > 0.0).then(|| 100.0 * self.gain / self.target_total)
    }

    /// Percentage of cell visits on cells another vehicle had sensed first.
    pub fn overlap_pct(&self) -> f64 {
        if self.visits == 0 {
            0.0
        } else {
            100.0 * self.overlap_visits as f64 / self.visits as f64
        }
    }
}
