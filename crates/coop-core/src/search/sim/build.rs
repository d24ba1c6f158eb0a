//! Setting a variant up: the prior map (`Prior`, made once and cloned for
//! each copy of a batch) and [`Setup`], whose build makes the
//! vehicles, their policies, kinematics and terms, and the team's knowledge.

use std::sync::Arc;

use super::*;

/// The part of a variant's set-up that no seed changes: the target field
/// and the prior map (the polygons drawn, and with `planning` its planning
/// sums too).
#[derive(Clone, Debug)]
pub struct Prior<M> {
    target_p: Vec<f64>,
    map: M,
    planning: Option<M>,
    /// In an irregular region: the area, and which cells lie in it.
    area: Option<Arc<crate::geom::Area>>,
    inside: Option<Arc<Vec<bool>>>,
}

impl<M: LearningMap> Prior<M> {
    /// The prior of `o`'s map, stopping soon after `cancel` is set.
    pub fn new(
        o: &SearchOptions,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Self, prior::Cancelled> {
        let geometry = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
        let mut target_p = prior::target_field(&geometry, &o.map, cancel)?;
        let area = o.region.area().map(Arc::new);
        let inside = area
            .as_ref()
            .map(|a| Arc::new(prior::area_mask(&geometry, a)));
        if let Some(m) = &inside {
            // No target lies outside: the field is the area's.
            mask_out(&mut target_p, m, 0.0);
        }
        let mut theta0 = prior::initial_certainty(&geometry, &o.map, &target_p, cancel)?;
        if let Some(m) = &inside {
            // Cells outside are known, and never sensed.
            mask_out(&mut theta0, m, settled_certainty::<M>(&geometry, &o.map));
        }
        let map = M::from_prior(geometry, theta0, &o.map);
        // Read only with a target prior: otherwise all zeros, and not kept
        // (a sim's sums over it are then 0 either way).
        let target_p = if o.map.targets.is_some() {
            target_p
        } else {
            Vec::new()
        };
        Ok(Self {
            target_p,
            map,
            planning: None,
            area,
            inside,
        })
    }

    /// In an irregular region, which cells lie in it (`None`: all).
    pub fn inside(&self) -> Option<&[bool]> {
        self.inside.as_deref().map(Vec::as_slice)
    }

    /// The prior map (every vehicle's, and the team's, at step 0).
    pub fn map(&self) -> &M {
        &self.map
    }

    /// The target field, per cell (empty without a target prior).
    pub fn target_p(&self) -> &[f64] {
        &self.target_p
    }

    /// The same, keeping the planning map built too (for sims that read
    /// region sums: cloned, it saves their set-up the prefix sums).
    pub fn with_planning(mut self) -> Self {
        self.planning = Some(self.map.clone().for_planning());
        self
    }
}

impl Prior<AnyMap> {
    /// Whether the map is held as states ([`Prior::for_batch`]).
    pub fn is_compact(&self) -> bool {
        matches!(self.map, AnyMap::States(_))
    }

    /// The prior for many copies of one scenario whose vehicles read region
    /// sums (the learning environment's): held as [`AnyMap::compact`]
    /// makes it where it can be, each copy then a fraction of the memory
    /// with the same bits (and the map its own planning map); else with
    /// the planning map built ([`Prior::with_planning`]).
    pub fn for_batch(self) -> Self {
        match self.map.compact() {
            map @ AnyMap::States(_) => Self {
                target_p: self.target_p,
                map,
                planning: None,
                area: self.area,
                inside: self.inside,
            },
            map => Self { map, ..self }.with_planning(),
        }
    }
}

/// How a variant is set up: [`SearchSim::setup`] (or [`Setup::new`] for
/// maps of a kind `M` of the caller's choice), then what differs from the
/// defaults, then [`Setup::build`]. The defaults: [`Knowledge::Auto`],
/// vehicles moved by their own strategy (not driven), no cancel flag, the
/// prior made from `o`.
#[must_use]
pub struct Setup<'a, M> {
    o: &'a SearchOptions,
    variant: &'a str,
    seed: u64,
    knowledge: Knowledge,
    driven: bool,
    cancel: Option<&'a std::sync::atomic::AtomicBool>,
    prior: Option<Prior<M>>,
    steps: Option<u64>,
}

impl<'a, M: LearningMap> Setup<'a, M> {
    /// The variant `variant` of `o` under master seed `seed`, on maps of
    /// kind `M`.
    pub fn new(o: &'a SearchOptions, variant: &'a str, seed: u64) -> Self {
        Self {
            o,
            variant,
            seed,
            knowledge: Knowledge::Auto,
            driven: false,
            cancel: None,
            prior: None,
            steps: None,
        }
    }

    /// The run's length (default: `o.steps`): where a rollout's `horizon =
    /// "end"` stops.
    pub fn steps(mut self, steps: u64) -> Self {
        self.steps = Some(steps);
        self
    }

    /// How vehicles store what they know.
    pub fn knowledge(mut self, knowledge: Knowledge) -> Self {
        self.knowledge = knowledge;
        self
    }

    /// With `driven`, moves come from outside ([`SearchSim::step_with`]).
    pub fn driven(mut self, driven: bool) -> Self {
        self.driven = driven;
        self
    }

    /// Stops with [`prior::Cancelled`] soon after `cancel` is set
    /// ([`Setup::try_build`]): the set-up of a large map (its prior,
    /// polygons and sums) takes seconds, and Ctrl-C must not wait for it.
    pub fn cancel(mut self, cancel: Option<&'a std::sync::atomic::AtomicBool>) -> Self {
        self.cancel = cancel;
        self
    }

    /// From `prior` (made for the same options): many episodes of one
    /// scenario (the learning environment's) make their map once.
    pub fn prior(mut self, prior: Prior<M>) -> Self {
        self.prior = Some(prior);
        self
    }

    /// The variant, set up.
    ///
    /// # Panics
    /// With a cancel flag ([`Setup::try_build`] is for that).
    pub fn build(self) -> SearchSim<M> {
        assert!(self.cancel.is_none(), "a cancellable set-up uses try_build");
        self.try_build().expect("no cancel flag")
    }

    /// The variant, set up, or [`prior::Cancelled`] once the cancel flag is
    /// set.
    pub fn try_build(mut self) -> Result<SearchSim<M>, prior::Cancelled> {
        let prior = match self.prior.take() {
            Some(p) => p,
            None => Prior::new(self.o, self.cancel)?,
        };
        SearchSim::build_from(self, prior)
    }
}

impl<M: LearningMap> SearchSim<M> {
    /// Makes the vehicles, their policies, kinematics and terms, and the
    /// team's knowledge, from `prior`.
    fn build_from(setup: Setup<'_, M>, prior: Prior<M>) -> Result<Self, prior::Cancelled> {
        let Setup {
            o,
            variant,
            seed,
            knowledge,
            driven,
            cancel,
            steps,
            ..
        } = setup;
        let stop = || stop_if(cancel);
        let v = &o.vehicles;
        let n = v.count as usize;
        let turn_limit = v.turn_limit_deg.to_radians();
        let area = prior.area.clone();
        let kin_at = |speed: f64| {
            Kinematics::new(
                speed,
                v.dt,
                turn_limit,
                v.headings as usize,
                o.region.width,
                o.region.height,
            )
            .with_area(area.clone())
        };
        // Specialised agents: vehicle i sees the scenario with its own speed
        // and swath (its kinematics, its terms, its coverage lanes).
        let own: Vec<SearchOptions> = if v.differ() {
            (0..n)
                .map(|i| {
                    let mut oi = o.clone();
                    oi.vehicles.speed = v.speed_of(i);
                    oi.vehicles.swath = v.swath_of(i);
                    oi
                })
                .collect()
        } else {
            Vec::new()
        };
        let geometry = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
        let Prior {
            target_p,
            map: prior_map,
            planning: planned,
            inside,
            ..
        } = prior;
        let var = &o.variants[variant];
        let weights = var.weights.as_ref().unwrap_or(&o.planner.weights);
        let spec_of = |oi: &SearchOptions| Spec {
            kin: kin_at(oi.vehicles.speed),
            swath: oi.vehicles.swath,
            objective: Objective::new(oi, weights),
        };
        let specs: Vec<Spec> = if own.is_empty() {
            vec![spec_of(o)]
        } else {
            own.iter().map(spec_of).collect()
        };
        stop()?;
        let team = prior_map.clone();
        // A rollout on each vehicle's own knowledge replaces every map of
        // its copies by one vehicle's: it needs a map per vehicle (every
        // representation is exact, so this changes no result).
        let own_view = var.strategy == Strategy::Rollout
            && var
                .rollout
                .as_ref()
                .is_some_and(|r| r.knowledge == super::rollout::RolloutKnowledge::Own);
        let knowledge = if own_view {
            Knowledge::Dense
        } else {
            knowledge
        };
        let representation = Representation::choose(o, knowledge, prior_map.visits_commute());
        let c = &o.comms;
        let strategy = var.base();
        let reads_map = driven || strategy.reads_map();
        let maps = Maps {
            prior: prior_map,
            planned,
            geometry: &geometry,
            target_p: &target_p,
            inside: inside.as_deref().map(Vec::as_slice),
        };
        let knowledge = team_knowledge(o, representation, maps, reads_map, seed, cancel)?;
        let starts = v.starts(seed);
        let coverage = var.coverage.clone().unwrap_or_default();
        let vehicles = (0..n)
            .map(|i| {
                let pose = start_pose(o, area.as_deref(), seed, i, starts[i]);
                let spec = &specs[if own.is_empty() { 0 } else { i }];
                let (kin, oi) = (&spec.kin, own.get(i).unwrap_or(o));
                let policy = strategies::build(strategy, oi, &spec.objective, kin, i, &coverage);
                let q = if driven {
                    o.planner.lookahead as usize
                } else {
                    policy.lookahead()
                };
                let rng = Stream::derive(seed, &format!("random/{variant}"), i as u64);
                Vehicle::new(i, pose, kin, q, policy, rng, driven, strategy)
            })
            .collect();
        stop()?;
        // The map's own values: an RBF network's fit of the prior is smooth.
        let uncertainty_sum = team.uncertainty_total();
        let target_total: f64 = target_p.iter().sum();
        // Drawn targets fall in the area: uniformly over its cells, without
        // a target prior.
        let in_area: Vec<f64> = match (&inside, o.map.targets.is_some()) {
            (Some(m), false) => m.iter().map(|&i| f64::from(u8::from(i))).collect(),
            _ => Vec::new(),
        };
        let objects = o.targets.as_ref().map(|t| {
            let prior: &[f64] = if o.map.targets.is_some() {
                &target_p
            } else {
                &in_area
            };
            let names = specs[0].objective.names();
            // Only a policy that follows J can follow E1's goal.
            let follows_j = matches!(strategy, Strategy::Planner | Strategy::External) || driven;
            let goals = SubGoals {
                e1: follows_j && names.contains(&"E1"),
                ec1: follows_j && names.contains(&"EC1"),
            };
            let at = Setting {
                geometry: &geometry,
                swath: v.swath,
                comms: &o.comms,
                inside: inside.as_deref().map(Vec::as_slice),
            };
            TargetWorld::new(t, o.engage.as_ref(), goals, at, prior, seed, variant, n)
        });
        Ok(Self {
            params: Params {
                specs,
                decision_period: v.decision_period,
                rivaling: RivalingForce::from_options(&o.rivaling),
                periods: v.comms_period.clone().unwrap_or_else(|| vec![c.period; n]),
                driven,
                external: strategy == Strategy::External,
                coverage: coverage.clone(),
                inside: inside.clone(),
                // Map-aware coverage re-divides by itself.
                redivide: (var.redivide || strategy == Strategy::Coverage).then(|| {
                    let ideal = c.loss == 0.0
                        && c.range.is_none()
                        && c.delay_jitter == 0
                        && c.blackouts.is_empty()
                        && c.relay == 0
                        && c.resync == 0;
                    (ideal && c.delay == 0, c.delay)
                }),
            },
            first_visitor: FirstVisitors::new(geometry.len(), n),
            cells: inside
                .as_ref()
                .map_or(geometry.len(), |m| m.iter().filter(|&&i| i).count()),
            geometry,
            vehicles,
            team,
            knowledge,
            decay: o.map.decay,
            uncertainty_sum,
            target_p,
            target_total,
            has_targets: o.map.targets.is_some(),
            objects,
            flying: vec![true; n],
            loss_at: loss_steps(o),
            notices: Vec::new(),
            hazard: o.losses.as_ref().map_or(0.0, |l| l.hazard),
            hazard_streams: (0..n)
                .map(|i| Stream::derive(seed, "losses", i as u64))
                .collect(),
            step: 0,
            begun: false,
            visits: 0,
            overlap_visits: 0,
            gain: 0.0,
            rollout: (var.strategy == Strategy::Rollout).then(|| super::rollout::Rollout {
                options: var.rollout.clone().unwrap_or_default(),
                end: steps.unwrap_or(o.steps),
                best: vec![None; n],
                last: None,
            }),
        })
    }
}

/// Vehicle `i`'s start pose: its start, moved within `start_jitter` and
/// turned within `heading_jitter_deg` by its own stream, clamped into the
/// region.
fn start_pose(
    o: &SearchOptions,
    area: Option<&crate::geom::Area>,
    seed: u64,
    i: usize,
    s: [f64; 3],
) -> Pose {
    let v = &o.vehicles;
    let mut jitter = Stream::derive(seed, "start", i as u64);
    let (dx, dy) = jitter.in_disc(v.start_jitter);
    let dh = if v.heading_jitter_deg > 0.0 {
        jitter.range(-v.heading_jitter_deg, v.heading_jitter_deg)
    } else {
        0.0
    };
    let pos = Vec2::new(
        (s[0] + dx).clamp(0.0, o.region.width),
        (s[1] + dy).clamp(0.0, o.region.height),
    );
    // In an irregular region, into the area (a start is checked to lie in
    // it; its jitter may not).
    let pos = area.map_or(pos, |a| a.clamp(pos));
    Pose {
        pos,
        heading: crate::geom::wrap_angle((s[2] + dh).to_radians()),
    }
}

/// Each vehicle's own prior map (specialised agents, `vehicles.priors`): a
/// vehicle with its own polygons starts from the common prior with them
/// drawn over it; the others from `planning` itself.
fn own_prior_maps<M: LearningMap>(
    o: &SearchOptions,
    geometry: &GridGeometry,
    target_p: &[f64],
    inside: Option<&[bool]>,
    planning: &M,
    reads_map: bool,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Vec<M>, prior::Cancelled> {
    let v = &o.vehicles;
    let n = v.count as usize;
    let mut maps = Vec::with_capacity(n);
    for i in 0..n {
        let mut own = v
            .priors
            .iter()
            .filter(|p| p.vehicle as usize == i)
            .peekable();
        if own.peek().is_none() {
            maps.push(planning.clone());
            continue;
        }
        let mut mo = o.map.clone();
        mo.polygons
            .extend(own.flat_map(|p| p.polygons.iter().cloned()));
        let mut theta = prior::initial_certainty(geometry, &mo, target_p, cancel)?;
        if let Some(m) = inside {
            // The common prior's value outside (see `Prior::new`).
            mask_out(&mut theta, m, settled_certainty::<M>(geometry, &o.map));
        }
        let m = M::from_prior(geometry.clone(), theta, &o.map);
        maps.push(if reads_map { m.for_planning() } else { m });
    }
    Ok(maps)
}

/// The certainty a visit leaves as it is, which the cells outside an
/// irregular region start at: 1, or where the learning rule rounds 1 away,
/// the value it settles on (found on a one-cell map of the same options),
/// so a vehicle's own map (which senses its whole footprint) holds the
/// same bits there as the team's (which senses none of it).
fn settled_certainty<M: LearningMap>(g: &GridGeometry, o: &crate::map::MapOptions) -> f64 {
    let one = M::from_prior(GridGeometry::new(g.cell, g.cell, g.cell), vec![1.0], o);
    let mut settled = 1.0;
    for k in 1..=64 {
        let next = one.certainty_after(0, k);
        if next == settled {
            break;
        }
        settled = next;
    }
    settled
}

/// `values` with every cell outside the area (`inside` false) set to `to`.
fn mask_out(values: &mut [f64], inside: &[bool], to: f64) {
    for (v, &i) in values.iter_mut().zip(inside) {
        if !i {
            *v = to;
        }
    }
}

/// The prior a team's knowledge starts from.
struct Maps<'a, M> {
    prior: M,
    /// The prior with planning sums, where it was made once for a batch.
    planned: Option<M>,
    geometry: &'a GridGeometry,
    target_p: &'a [f64],
    inside: Option<&'a [bool]>,
}

/// The team's knowledge in `representation`, from the prior (with planning
/// sums where its vehicles read the map: `reads_map`).
fn team_knowledge<M: LearningMap>(
    o: &SearchOptions,
    representation: Representation,
    maps: Maps<'_, M>,
    reads_map: bool,
    seed: u64,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<TeamKnowledge<M>, prior::Cancelled> {
    let (n, c, v) = (o.vehicles.count as usize, &o.comms, &o.vehicles);
    let Maps {
        prior: prior_map,
        planned,
        geometry,
        target_p,
        inside,
    } = maps;
    let stop = || stop_if(cancel);
    Ok(if representation == Representation::Ledger {
        // The ledger reads the prior itself, without planning sums.
        let comms = Comms::from_options(c, Stream::derive(seed, "comms", 0));
        TeamKnowledge::ledger(
            n,
            prior_map,
            Gossip::new(n, comms, c),
            reads_map.then(|| map_reach(o)),
            o.rivaling.max_distance,
        )
    } else {
        let planning = match (reads_map, planned) {
            (true, Some(p)) => p,
            (true, None) => prior_map.for_planning(),
            (false, _) => prior_map,
        };
        stop()?;
        if representation == Representation::Shared {
            TeamKnowledge::shared(
                n,
                planning,
                PathIndex::new(o.region.width, o.region.height, o.rivaling.max_distance),
                c.delay,
            )
        } else {
            let comms = Comms::from_options(c, Stream::derive(seed, "comms", 0));
            let comms = Gossip::new(n, comms, c);
            if v.priors.is_empty() {
                TeamKnowledge::dense(n, planning, comms)
            } else {
                let maps =
                    own_prior_maps(o, geometry, target_p, inside, &planning, reads_map, cancel)?;
                TeamKnowledge::dense_each(maps, comms)
            }
        }
    })
}

/// Per vehicle, the first step at whose end `losses.at` loses it.
fn loss_steps(o: &SearchOptions) -> Vec<Option<u64>> {
    (0..o.vehicles.count as usize)
        .map(|i| {
            o.losses.as_ref().and_then(|l| {
                l.at.iter()
                    .filter(|a| a.vehicle as usize == i)
                    .map(|a| a.step)
                    .min()
            })
        })
        .collect()
}

/// [`prior::Cancelled`] once `cancel` is set: set-up checks it between its
/// phases.
fn stop_if(cancel: Option<&std::sync::atomic::AtomicBool>) -> Result<(), prior::Cancelled> {
    match cancel {
        Some(c) if c.load(std::sync::atomic::Ordering::Relaxed) => Err(prior::Cancelled),
        _ => Ok(()),
    }
}
