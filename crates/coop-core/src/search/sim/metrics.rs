//! What a variant reports: the metric table, declared once
//! ([`METRICS`]), from which the per-step and final metrics, the recorded
//! series, the `/VARIANT/metrics` log messages and their schema, the idle
//! metrics of the `coop run` table and the learning environment's
//! `metrics` columns all come.

use super::*;

/// How a metric's value is typed, as `coop run --json` writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetricKind {
    /// A number.
    Value,
    /// A number, or null where it does not apply.
    Maybe,
    /// A count.
    Count,
    /// A count (a step), or null.
    MaybeCount,
}

/// When a metric is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Every step ([`SearchSim::metrics`]), recorded as a series column and
    /// written to the log's metrics messages.
    Series,
    /// Every step ([`SearchSim::metrics`]), but neither recorded as a
    /// series nor logged (it is known from the series).
    Step,
    /// At the end only ([`SearchSim::final_metrics`]): the channel's counts.
    Final,
}

/// The runs in which a metric cannot change (the `coop run` table leaves
/// it out there; `--json` reports it, 0 or null).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Idle {
    /// None: it can always change.
    Never,
    /// Runs without `[targets]`.
    NoTargets,
    /// Runs without `[engage]` or without `[targets]`.
    NoEngagement,
    /// Runs without `[engage]` where nothing can be lost (`losses`).
    NoLosses,
}

/// One metric of [`METRICS`].
#[derive(Clone, Copy, Debug)]
pub struct MetricDef {
    /// Its key (JSON, series, log field, Python).
    pub name: &'static str,
    /// Its type.
    pub kind: MetricKind,
    /// When it is reported.
    pub scope: Scope,
    /// Whether its log field is written without `[targets]` too (else
    /// only with targets); for [`Scope::Series`] metrics.
    pub logged_always: bool,
    /// Where it cannot change.
    pub idle: Idle,
    /// What it measures (the log schema's description).
    pub doc: &'static str,
}

/// Declares [`METRICS`] and [`SearchSim::metric_list`] from one table:
/// each metric is a method of [`SearchSim`] of the same name.
macro_rules! metric_table {
    ($( $name:ident: $kind:ident, $scope:ident, $logged:literal, $idle:ident, $doc:literal; )*) => {
        /// Every metric a search variant reports, in the order of
        /// [`SearchSim::final_metrics`] (and of every list taken from it).
        pub const METRICS: &[MetricDef] = &[
            $( MetricDef {
                name: stringify!($name),
                kind: MetricKind::$kind,
                scope: Scope::$scope,
                logged_always: $logged,
                idle: Idle::$idle,
                doc: $doc,
            }, )*
        ];

        const COUNT: usize = [$(stringify!($name)),*].len();

        impl<M: LearningMap> SearchSim<M> {
            /// Every metric's value at the current step, in [`METRICS`]' order.
            fn metric_list(&self) -> [Metric; COUNT] {
                [ $( Metric::$kind(self.$name()) ),* ]
            }
        }
    };
}

metric_table! {
    uncertainty_pct: Value, Series, true, Never,
        "the team's uncertainty, % of the region";
    target_gain_pct: Maybe, Series, true, Never,
        "target-prior mass swept, % (null without a prior)";
    overlap_pct: Value, Series, true, Never,
        "visits on ground another vehicle sensed first, %";
    targets_detected: Count, Series, false, NoTargets,
        "real targets reported (with targets)";
    false_alarms: Count, Series, false, NoTargets,
        "reports with no target (with targets)";
    first_detection_step: MaybeCount, Step, false, NoTargets,
        "the step of the first real report (null before it)";
    targets_engaged: Count, Series, false, NoEngagement,
        "targets engaged at least once (with targets)";
    duplicate_engagements: Count, Series, false, NoEngagement,
        "engagements of a target already engaged (with targets)";
    fuel_left_min: Maybe, Series, false, NoEngagement,
        "the least fuel left (null without [engage])";
    vehicles_lost: Count, Series, false, NoLosses,
        "vehicles lost so far (with targets)";
    messages_sent: Count, Final, false, Never,
        "messages sent in all";
    messages_dropped: Count, Final, false, Never,
        "messages the channel dropped in all";
    bytes_sent: Count, Final, false, Never,
        "bytes transmitted in all (a broadcast counted once)";
    bytes_per_vehicle_step: Value, Final, false, Never,
        "bytes_sent per vehicle-step";
}

/// One metric's value.
#[derive(Clone, Copy, Debug)]
pub enum Metric {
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
    /// As `coop run --json` writes it.
    pub fn json(self) -> Value {
        match self {
            Metric::Value(x) => json!(x),
            Metric::Maybe(x) => json!(x),
            Metric::Count(x) => json!(x),
            Metric::MaybeCount(x) => json!(x),
        }
    }

    /// As a float: NaN for null.
    pub fn value(self) -> f64 {
        match self {
            Metric::Value(x) => x,
            Metric::Maybe(x) => x.unwrap_or(f64::NAN),
            Metric::Count(x) => x as f64,
            Metric::MaybeCount(x) => x.map_or(f64::NAN, |x| x as f64),
        }
    }
}

/// The metrics that cannot change in a run of `o` ([`Idle`]), by name.
pub fn idle_metrics(o: &SearchOptions) -> Vec<&'static str> {
    let losses = o
        .losses
        .as_ref()
        .is_some_and(|l| !l.at.is_empty() || l.hazard > 0.0);
    METRICS
        .iter()
        .filter(|d| match d.idle {
            Idle::Never => false,
            Idle::NoTargets => o.targets.is_none(),
            Idle::NoEngagement => o.engage.is_none() || o.targets.is_none(),
            Idle::NoLosses => o.engage.is_none() && !losses,
        })
        .map(|d| d.name)
        .collect()
}

impl<M: LearningMap> SearchSim<M> {
    /// The metrics at the current step: those of [`METRICS`] reported every
    /// step.
    pub fn metrics(&self) -> IndexMap<String, Value> {
        let mut m: IndexMap<String, Value> = METRICS
            .iter()
            .zip(self.metric_list())
            .filter(|(d, _)| d.scope != Scope::Final)
            .map(|(d, v)| (d.name.to_owned(), v.json()))
            .collect();
        self.with_recharges(&mut m);
        m
    }

    /// Recharges so far (landings on a base), where the variant has
    /// `engage.bases`; `None` without (the key is then in no output, so a
    /// scenario without bases reports what it always did).
    pub fn recharges(&self) -> Option<u64> {
        self.objects
            .as_ref()
            .filter(|t| t.has_bases())
            .map(|t| t.recharges().len() as u64)
    }

    /// Adds `recharges` to `m`, where the variant has bases.
    fn with_recharges(&self, m: &mut IndexMap<String, Value>) {
        if let Some(n) = self.recharges() {
            m.insert("recharges".into(), json!(n));
        }
    }

    /// The metrics recorded each step ([`Scope::Series`]), in [`METRICS`]'
    /// order, into `out` (cleared first).
    pub fn series_metrics(&self, out: &mut Vec<(&'static MetricDef, Metric)>) {
        out.clear();
        out.extend(
            METRICS
                .iter()
                .zip(self.metric_list())
                .filter(|(d, _)| d.scope == Scope::Series),
        );
    }

    /// The step of the first real target report (`None` before it, or
    /// without targets).
    pub fn first_detection_step(&self) -> Option<u64> {
        self.objects.as_ref().and_then(|t| t.first_detection_step())
    }

    /// Messages sent so far.
    pub fn messages_sent(&self) -> u64 {
        self.message_counts().0
    }

    /// Messages the channel dropped so far.
    pub fn messages_dropped(&self) -> u64 {
        self.message_counts().1
    }

    /// [`SearchSim::bytes_sent`] per vehicle-step (per vehicle before the
    /// first step).
    pub fn bytes_per_vehicle_step(&self) -> f64 {
        let vehicle_steps = (self.vehicles.len() as f64 * self.step as f64).max(1.0);
        self.bytes_sent() as f64 / vehicle_steps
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
    /// (in all, like the message counts) and `bytes_per_vehicle_step`;
    /// with `engage.bases`, `recharges` last.
    pub fn final_metrics(&self) -> IndexMap<String, Value> {
        let mut m: IndexMap<String, Value> = METRICS
            .iter()
            .zip(self.metric_list())
            .map(|(d, v)| (d.name.to_owned(), v.json()))
            .collect();
        self.with_recharges(&mut m);
        m
    }

    /// [`SearchSim::final_metrics`]' values in its order, into `out` (NaN
    /// where it has null), without building the map: the learning
    /// environment writes them every step.
    pub fn final_metric_values(&self, out: &mut [f64]) {
        for (dst, v) in out.iter_mut().zip(self.metric_list()) {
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
        100.0 * self.uncertainty_sum / self.cells as f64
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
