//! Discrete targets (section 2 of the chapter): targets placed by hand or
//! drawn with the seed, each with a priority, standing still or moving; a
//! sensor that reports a target inside its footprint with probability p_d
//! and a false alarm with probability p_fa per cell-visit; and each
//! vehicle's target map, the probability of a target per cell, updated by
//! Bayes' rule from its own looks.
//!
//! A variant without `[targets]` builds none of this and draws no random
//! number for it, so its results are those of a scenario that never heard
//! of targets.

pub mod options;
pub mod target_map;
pub mod truth;

pub use options::{DrawOptions, MotionOptions, TargetSpec, TargetsOptions};
pub use target_map::{Sensor, TargetMap};
pub use truth::{Target, Truth};

use crate::map::GridGeometry;
use crate::rng::Stream;

/// The targets of one variant in progress and what each vehicle knows of
/// them.
#[derive(Clone, Debug)]
pub struct TargetWorld {
    truth: Truth,
    sensor: Sensor,
    diffusion: f64,
    confirm: f64,
    maps: Vec<TargetMap>,
    /// One detection stream per vehicle, so the draws do not depend on the
    /// order or the threads vehicles decide on.
    streams: Vec<Stream>,
    /// (cell, target) for every target, sorted: which targets a look sees.
    by_cell: Vec<(usize, usize)>,
    /// Per target, the step at which a vehicle first reported it.
    detected_at: Vec<Option<u64>>,
    false_alarms: u64,
    scratch: Vec<f64>,
}

impl TargetWorld {
    /// The targets of `o` for `vehicles` vehicles of variant `variant` under
    /// `seed`; `prior` weighs where drawn targets fall (empty: uniformly).
    pub fn new(
        o: &TargetsOptions,
        g: &GridGeometry,
        prior: &[f64],
        seed: u64,
        variant: &str,
        vehicles: usize,
    ) -> Self {
        let truth = Truth::new(o, g, prior, seed);
        let detected_at = vec![None; truth.targets.len()];
        let mut w = Self {
            truth,
            sensor: Sensor {
                p_d: o.p_d,
                p_fa: o.p_fa,
            },
            diffusion: o.diffusion,
            confirm: o.confirm,
            maps: vec![TargetMap::uniform(g.len(), o.initial_probability); vehicles],
            streams: (0..vehicles)
                .map(|i| Stream::derive(seed, &format!("detect/{variant}"), i as u64))
                .collect(),
            by_cell: Vec::new(),
            detected_at,
            false_alarms: 0,
            scratch: Vec::new(),
        };
        w.index(g);
        w
    }

    fn index(&mut self, g: &GridGeometry) {
        let mut cells = Vec::new();
        self.truth.cells(g, &mut cells);
        self.by_cell.clear();
        self.by_cell
            .extend(cells.into_iter().enumerate().map(|(t, c)| (c, t)));
        self.by_cell.sort_unstable();
    }

    /// Vehicle `i` looks at the cells it sensed (each once) during the
    /// step that completes step `step`: each target in a sensed cell is
    /// reported with probability p_d, each sensed cell without a target
    /// gives a false alarm with probability p_fa, and the vehicle's target
    /// map takes every look by Bayes' rule.
    pub fn look(&mut self, i: usize, sensed: &[u32], step: u64) {
        let rng = &mut self.streams[i];
        let map = &mut self.maps[i];
        for &c in sensed {
            let c = c as usize;
            let from = self.by_cell.partition_point(|&(cell, _)| cell < c);
            let mut report = false;
            let mut any = false;
            for &(cell, t) in &self.by_cell[from..] {
                if cell != c {
                    break;
                }
                any = true;
                if rng.chance(self.sensor.p_d) {
                    report = true;
                    self.detected_at[t].get_or_insert(step);
                }
            }
            if !any && rng.chance(self.sensor.p_fa) {
                report = true;
                self.false_alarms += 1;
            }
            map.look(self.sensor, c, report);
        }
    }

    /// The end of a step: the targets move and, where they can, every
    /// target map diffuses.
    pub fn end_step(&mut self, g: &GridGeometry) {
        if !self.truth.moves() {
            return;
        }
        self.truth.step();
        self.index(g);
        for m in &mut self.maps {
            m.diffuse(g, self.diffusion, &mut self.scratch);
        }
    }

    /// The real targets.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// Vehicle `i`'s target map.
    pub fn map(&self, i: usize) -> &TargetMap {
        &self.maps[i]
    }

    /// How many targets some vehicle has reported.
    pub fn detected(&self) -> u64 {
        self.detected_at.iter().filter(|d| d.is_some()).count() as u64
    }

    /// Per target, the step it was first reported at.
    pub fn detected_at(&self) -> &[Option<u64>] {
        &self.detected_at
    }

    /// Reports from cells without a target, so far.
    pub fn false_alarms(&self) -> u64 {
        self.false_alarms
    }

    /// The step of the first report of a real target.
    pub fn first_detection_step(&self) -> Option<u64> {
        self.detected_at.iter().flatten().min().copied()
    }

    /// The cells vehicle `i` holds a target in with probability at least
    /// `confirm`: its tracks.
    pub fn tracks(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let confirm = self.confirm;
        self.maps[i]
            .values()
            .iter()
            .enumerate()
            .filter(move |(_, &p)| p >= confirm)
            .map(|(c, _)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(p_d: f64, p_fa: f64, list: &[(f64, f64)]) -> (TargetWorld, GridGeometry) {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut o: TargetsOptions = toml::from_str("").unwrap();
        o.p_d = p_d;
        o.p_fa = p_fa;
        o.initial_probability = 0.5;
        o.list = list
            .iter()
            .map(|&(x, y)| TargetSpec {
                x,
                y,
                priority: 1.0,
                velocity: None,
            })
            .collect();
        (TargetWorld::new(&o, &g, &[], 0, "v", 2), g)
    }

    #[test]
    fn a_perfect_sensor_finds_what_it_looks_at_and_nothing_else() {
        let (mut w, _) = world(1.0, 0.0, &[(2.5, 3.5), (7.5, 7.5)]);
        // Cell (2, 3) = 32 holds the first target; 33 and 34 are empty.
        w.look(0, &[32, 33, 34], 4);
        assert_eq!(w.detected(), 1);
        assert_eq!(w.detected_at(), &[Some(4), None]);
        assert_eq!(w.first_detection_step(), Some(4));
        assert_eq!(w.false_alarms(), 0);
        assert_eq!(w.map(0).get(32), 1.0);
        assert_eq!(w.map(0).get(33), 0.0);
        assert_eq!(w.tracks(0).collect::<Vec<_>>(), vec![32]);
        // Vehicle 1 looked nowhere: its map is the prior.
        assert_eq!(w.map(1).get(32), 0.5);
        // A later report keeps the first step.
        w.look(1, &[32], 9);
        assert_eq!(w.detected_at()[0], Some(4));
    }

    #[test]
    fn every_look_at_an_empty_cell_is_a_false_alarm_when_p_fa_is_one() {
        let (mut w, _) = world(0.5, 1.0, &[]);
        w.look(0, &[1, 2, 3], 1);
        w.look(1, &[1], 2);
        assert_eq!(w.false_alarms(), 4);
        assert_eq!(w.detected(), 0);
        assert_eq!(w.first_detection_step(), None);
        // p_fa = 1: a report says nothing, p = 0.5 * 0.5 / (0.25 + 0.5).
        assert!((w.map(0).get(1) - 0.25 / 0.75).abs() < 1e-15);
    }
}
