//! Which of the three representations holds a variant's knowledge (one
//! shared map, the ledger, or a dense map per vehicle): one choice,
//! [`Representation::choose`].

use super::*;

/// Whether every vehicle's map is the shared map plus its own pending
/// visits: an ideal channel (no loss, range limit, jitter or blackout), no
/// decay, a grid map (an RBF visit changes the cells around it too) and one
/// prior for all (no `vehicles.priors`).
pub fn shared_knowledge_applies(o: &SearchOptions) -> bool {
    let c = &o.comms;
    o.map.kind == MapKind::Grid
        && o.vehicles.priors.is_empty()
        && c.loss == 0.0
        && c.range.is_none()
        && c.delay_jitter == 0
        && c.blackouts.is_empty()
        && c.relay == 0
        && c.resync == 0
        && c.share_maps
        && o.map.decay == 0.0
}

/// The three ways a team's knowledge is held (`search/knowledge.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Representation {
    /// One shared map of delivered visits, plus each vehicle's pending ones.
    Shared,
    /// The ledger of sensed batches, with each vehicle's window.
    Ledger,
    /// A dense map per vehicle.
    Dense,
}

impl Representation {
    /// `shared`, `ledger` or `dense`.
    pub fn name(self) -> &'static str {
        match self {
            Representation::Shared => "shared",
            Representation::Ledger => "ledger",
            Representation::Dense => "dense",
        }
    }

    /// The one choice: under [`Knowledge::Auto`], one shared map where
    /// [`shared_knowledge_applies`] and visits commute; otherwise the ledger
    /// where visits commute (a grid map without decay), every vehicle has the
    /// same prior and dense maps would hold more than [`DENSE_UP_TO`]
    /// vehicle-cells; otherwise a dense map per vehicle. `Knowledge::Ledger`
    /// and `Knowledge::Dense` force the second and the third where they apply.
    pub fn choose(o: &SearchOptions, knowledge: Knowledge, visits_commute: bool) -> Self {
        if knowledge == Knowledge::Auto && shared_knowledge_applies(o) && visits_commute {
            return Representation::Shared;
        }
        let ledger = o.vehicles.priors.is_empty()
            && visits_commute
            && match knowledge {
                Knowledge::Auto => vehicle_cells(o) > DENSE_UP_TO,
                Knowledge::Ledger => true,
                Knowledge::Dense => false,
            };
        if ledger {
            Representation::Ledger
        } else {
            Representation::Dense
        }
    }

    /// What this representation holds for a run of `o` of `steps` steps,
    /// beyond the team's map (for the memory estimate): each file's own
    /// count; the shared one's pending visits are a few footprints a
    /// vehicle, counted with its state.
    pub fn bytes(self, o: &SearchOptions, steps: f64) -> f64 {
        let v = &o.vehicles;
        let r = &o.region;
        let n = f64::from(v.count);
        let cells = (r.width / r.cell_size).round() * (r.height / r.cell_size).round();
        match self {
            Representation::Shared => 0.0,
            Representation::Dense => {
                let plans = o.variants.values().any(|v| v.strategy.reads_map());
                crate::search::knowledge::dense::bytes(n, cells, plans)
            }
            Representation::Ledger => {
                let visits = v.speed * v.dt * v.swath / (r.cell_size * r.cell_size);
                let period = o.comms.period.max(1) as f64;
                let (reach, _) = map_reach(o);
                crate::search::knowledge::ledger::bytes(n, cells, reach, visits, period, steps)
            }
        }
    }

    /// How a run of `o` holds the team's knowledge (`Knowledge::Auto`), from
    /// its options alone: visits commute on a grid map without decay.
    pub fn of(o: &SearchOptions) -> Self {
        let commute = o.map.kind == MapKind::Grid && o.map.decay == 0.0;
        Self::choose(o, Knowledge::Auto, commute)
    }
}

/// How far around a vehicle's plan origin, in cells, its decisions read
/// its map, and how far behind it (against its heading): the planner's q
/// moves of look-ahead (the longest step of any vehicle), then the S2
/// triangle's far corners and half the widest swath, with two cells to
/// spare; behind, half a swath and two cells (its moves turn at most q
/// theta_m, under 90 degrees, so they only go ahead). The ledger
/// materialises each vehicle's map this far (`crate::search::window`), and
/// the memory estimate counts that window; a read beyond is exact too,
/// only slower. The one reach formula.
pub fn map_reach(o: &SearchOptions) -> (f64, f64) {
    let v = &o.vehicles;
    let (mut step, mut swath) = (0.0, 0.0);
    for i in 0..v.count as usize {
        step = f64::max(step, v.speed_of(i) * v.dt);
        swath = f64::max(swath, v.swath_of(i));
    }
    let q = f64::from(o.planner.lookahead);
    let half = o.planner.ahead_half_angle_deg.to_radians();
    let s2 = o.planner.ahead_length / half.cos().max(0.05);
    let cell = o.region.cell_size;
    (
        (q * step + s2 + swath / 2.0) / cell + 2.0,
        (swath / 2.0) / cell + 2.0,
    )
}

/// [`Representation::of`]`(o)`, by name.
pub fn knowledge_for(o: &SearchOptions) -> &'static str {
    Representation::of(o).name()
}

/// How vehicles store what they know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knowledge {
    /// A shared map plus pending visits where that is exact; else the
    /// ledger where it applies and dense maps would be large; else dense
    /// maps ([`knowledge_for`]).
    Auto,
    /// The ledger wherever it applies (visits commute, one prior), on any
    /// channel and team; else dense maps (to test it).
    Ledger,
    /// One dense map per vehicle, always (the reference for tests).
    Dense,
}

/// Vehicle-cells (vehicles x map cells) up to which [`Knowledge::Auto`]
/// keeps dense maps rather than the ledger: 2^19, at most 8 MB of maps and
/// prefix sums. Below it dense maps stay in cache and cost less than the
/// ledger's windows (5 vehicles on 200 x 200 with loss 0.2: 0.04 s against
/// 0.06 s; the two are even at about 5 x 300 x 300; docs/performance.md).
pub const DENSE_UP_TO: f64 = (1u64 << 19) as f64;

/// Vehicles x map cells of `o`.
fn vehicle_cells(o: &SearchOptions) -> f64 {
    let r = &o.region;
    f64::from(o.vehicles.count) * (r.width / r.cell_size).round() * (r.height / r.cell_size).round()
}
