//! The targets as they really are: positions, priorities and motion. Every
//! variant of a scenario sees the same targets move the same way (their
//! streams are named without the variant): the search is one-sided, the
//! targets do not react to the vehicles.

use crate::geom::Vec2;
use crate::map::GridGeometry;
use crate::rng::Stream;

use super::options::{MotionOptions, TargetsOptions};

/// One target.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Where it is now.
    pub pos: Vec2,
    /// Its priority (> 0).
    pub priority: f64,
    /// Its velocity per step (constant-velocity motion; zero otherwise).
    pub velocity: Vec2,
}

/// Every target of a run, and how they move.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The targets: the listed ones in order, then the drawn ones.
    pub targets: Vec<Target>,
    motion: MotionOptions,
    /// With a current field: each cell's current (region units per step),
    /// and the grid it is on.
    field: Option<(std::sync::Arc<Vec<[f64; 2]>>, GridGeometry)>,
    width: f64,
    height: f64,
    rng: Stream,
}

impl Truth {
    /// The targets of `o` under master seed `seed`; `prior` weighs the
    /// cells drawn targets fall in (the target prior's field), or is empty
    /// for a uniform draw.
    pub fn new(o: &TargetsOptions, g: &GridGeometry, prior: &[f64], seed: u64) -> Self {
        let mut draw = Stream::derive(seed, "targets/draw", 0);
        let speed = match o.motion {
            MotionOptions::ConstantVelocity { speed } => speed,
            _ => 0.0,
        };
        let moving = matches!(o.motion, MotionOptions::ConstantVelocity { .. });
        let heading = |given: Option<[f64; 2]>, draw: &mut Stream| -> Vec2 {
            match (moving, given) {
                (false, _) => Vec2::zeros(),
                (true, Some(v)) => Vec2::new(v[0], v[1]),
                (true, None) => {
                    let a = draw.range(0.0, std::f64::consts::TAU);
                    Vec2::new(speed * a.cos(), speed * a.sin())
                }
            }
        };
        let mut targets: Vec<Target> = o
            .list
            .iter()
            .map(|t| Target {
                pos: Vec2::new(t.x, t.y),
                priority: t.priority,
                velocity: heading(t.velocity, &mut draw),
            })
            .collect();
        if let Some(d) = &o.draw {
            let cumulative = Cumulative::new(prior, g.len());
            for _ in 0..d.count {
                let cell = cumulative.pick(&mut draw);
                let (ix, iy) = (cell % g.cols, cell / g.cols);
                let pos = Vec2::new(
                    (ix as f64 + draw.uniform()) * g.cell,
                    (iy as f64 + draw.uniform()) * g.cell,
                );
                let [lo, hi] = d.priority;
                let priority = draw.range(lo, hi + 1.0).floor().clamp(lo, hi);
                targets.push(Target {
                    pos,
                    priority,
                    velocity: heading(None, &mut draw),
                });
            }
        }
        Self {
            targets,
            motion: o.motion.clone(),
            field: match &o.motion {
                MotionOptions::Drift {
                    current,
                    field: Some(f),
                    ..
                } => f
                    .on(g, *current)
                    .map(|v| (std::sync::Arc::new(v), g.clone())),
                _ => None,
            },
            width: g.width(),
            height: g.height(),
            rng: Stream::derive(seed, "targets/motion", 0),
        }
    }

    /// Whether the targets move.
    pub fn moves(&self) -> bool {
        self.motion != MotionOptions::Static
    }

    /// Moves every target one step.
    pub fn step(&mut self) {
        let (w, h) = (self.width, self.height);
        match self.motion {
            MotionOptions::Static => {}
            MotionOptions::ConstantVelocity { .. } => {
                for t in &mut self.targets {
                    let (x, vx) = reflect(t.pos.x + t.velocity.x, t.velocity.x, w);
                    let (y, vy) = reflect(t.pos.y + t.velocity.y, t.velocity.y, h);
                    t.pos = Vec2::new(x, y);
                    t.velocity = Vec2::new(vx, vy);
                }
            }
            MotionOptions::RandomWalk { sigma } => {
                for t in &mut self.targets {
                    let dx = sigma * self.rng.normal();
                    let dy = sigma * self.rng.normal();
                    t.pos = Vec2::new(
                        reflect(t.pos.x + dx, 0.0, w).0,
                        reflect(t.pos.y + dy, 0.0, h).0,
                    );
                }
            }
            MotionOptions::Drift {
                current, diffusion, ..
            } => {
                for t in &mut self.targets {
                    // The current of the cell it is in, with a field.
                    let current = match &self.field {
                        Some((v, g)) => v[cell_of(g, t.pos)],
                        None => current,
                    };
                    let (dx, dy) = if diffusion > 0.0 {
                        (diffusion * self.rng.normal(), diffusion * self.rng.normal())
                    } else {
                        (0.0, 0.0)
                    };
                    t.pos = Vec2::new(
                        reflect(t.pos.x + current[0] + dx, 0.0, w).0,
                        reflect(t.pos.y + current[1] + dy, 0.0, h).0,
                    );
                }
            }
        }
    }

    /// The cell each target is in now.
    pub fn cells(&self, g: &GridGeometry, out: &mut Vec<usize>) {
        out.clear();
        out.extend(self.targets.iter().map(|t| cell_of(g, t.pos)));
    }
}

/// The cell holding `p` (a point on the far edge belongs to the last cell).
pub fn cell_of(g: &GridGeometry, p: Vec2) -> usize {
    let ix = ((p.x / g.cell) as usize).min(g.cols - 1);
    let iy = ((p.y / g.cell) as usize).min(g.rows - 1);
    iy * g.cols + ix
}

/// `x` folded back into [0, len] at the edges it crossed, and the velocity
/// `v` reversed for each crossing.
fn reflect(mut x: f64, mut v: f64, len: f64) -> (f64, f64) {
    // A step longer than the region folds more than once.
    for _ in 0..64 {
        if x < 0.0 {
            x = -x;
            v = -v;
        } else if x > len {
            x = 2.0 * len - x;
            v = -v;
        } else {
            break;
        }
    }
    (x.clamp(0.0, len), v)
}

/// Cells weighted by a field, for drawing (uniform without one).
struct Cumulative {
    sums: Vec<f64>,
    cells: usize,
}

impl Cumulative {
    fn new(weights: &[f64], cells: usize) -> Self {
        let mut total = 0.0;
        let sums: Vec<f64> = weights
            .iter()
            .map(|w| {
                total += w.max(0.0);
                total
            })
            .collect();
        let usable = total > 0.0 && total.is_finite();
        Self {
            sums: if usable { sums } else { Vec::new() },
            cells,
        }
    }

    fn pick(&self, rng: &mut Stream) -> usize {
        match self.sums.last() {
            None => rng.below(self.cells as u64) as usize,
            Some(&total) => {
                let u = rng.uniform() * total;
                self.sums.partition_point(|&s| s <= u).min(self.cells - 1)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::targets::options::{DrawOptions, TargetSpec};

    fn options(motion: MotionOptions) -> TargetsOptions {
        toml::from_str::<TargetsOptions>("")
            .map(|mut o| {
                o.motion = motion;
                o
            })
            .unwrap()
    }

    #[test]
    fn reflection_folds_back_and_turns_the_velocity() {
        assert_eq!(reflect(-1.5, -2.0, 10.0), (1.5, 2.0));
        assert_eq!(reflect(11.0, 3.0, 10.0), (9.0, -3.0));
        assert_eq!(reflect(4.0, 1.0, 10.0), (4.0, 1.0));
        // Past both edges: 25 -> -5 -> 5, two reversals.
        assert_eq!(reflect(25.0, 1.0, 10.0), (5.0, 1.0));
    }

    #[test]
    fn constant_velocity_by_hand_and_the_same_targets_for_the_same_seed() {
        let g = GridGeometry::new(10.0, 10.0, 1.0);
        let mut o = options(MotionOptions::ConstantVelocity { speed: 1.0 });
        o.list.push(TargetSpec {
            x: 9.0,
            y: 5.0,
            priority: 2.0,
            velocity: Some([1.5, 0.0]),
        });
        o.draw = Some(DrawOptions {
            count: 3,
            priority: [1.0, 3.0],
        });
        let mut t = Truth::new(&o, &g, &[], 7);
        assert_eq!(t.targets.len(), 4);
        t.step();
        // 9 + 1.5 = 10.5 -> 9.5, heading back.
        assert_eq!(t.targets[0].pos, Vec2::new(9.5, 5.0));
        assert_eq!(t.targets[0].velocity, Vec2::new(-1.5, 0.0));
        for d in &t.targets[1..] {
            assert!((d.velocity.norm() - 1.0).abs() < 1e-12);
            assert!([1.0, 2.0, 3.0].contains(&d.priority));
        }
        let again = Truth::new(&o, &g, &[], 7);
        let other = Truth::new(&o, &g, &[], 8);
        assert_eq!(again.targets[1..], Truth::new(&o, &g, &[], 7).targets[1..]);
        assert_ne!(again.targets[1..], other.targets[1..]);
    }

    #[test]
    fn drawn_targets_fall_only_where_the_prior_has_weight() {
        let g = GridGeometry::new(4.0, 4.0, 1.0);
        let mut o = options(MotionOptions::Static);
        o.draw = Some(DrawOptions {
            count: 50,
            priority: [1.0, 1.0],
        });
        let mut prior = vec![0.0; 16];
        prior[5] = 1.0;
        prior[10] = 3.0;
        let t = Truth::new(&o, &g, &prior, 1);
        let mut cells = Vec::new();
        t.cells(&g, &mut cells);
        assert!(cells.iter().all(|&c| c == 5 || c == 10));
        let in10 = cells.iter().filter(|&&c| c == 10).count();
        assert!(in10 > 25, "three times the weight, {in10} of 50");
        assert!(t.targets.iter().all(|x| x.priority == 1.0));
    }

    #[test]
    fn a_random_walk_stays_in_the_region() {
        let g = GridGeometry::new(5.0, 5.0, 1.0);
        let mut o = options(MotionOptions::RandomWalk { sigma: 3.0 });
        o.draw = Some(DrawOptions {
            count: 10,
            priority: [1.0, 3.0],
        });
        let mut t = Truth::new(&o, &g, &[], 3);
        let start = t.targets.clone();
        for _ in 0..100 {
            t.step();
            for x in &t.targets {
                assert!((0.0..=5.0).contains(&x.pos.x) && (0.0..=5.0).contains(&x.pos.y));
            }
        }
        assert_ne!(start, t.targets);
    }

    #[test]
    fn a_drift_carries_targets_with_the_current() {
        let g = GridGeometry::new(200.0, 200.0, 1.0);
        let mut o = options(MotionOptions::Drift {
            current: [0.5, -0.25],
            diffusion: 0.0,
            field: None,
        });
        o.list = vec![TargetSpec {
            x: 50.0,
            y: 150.0,
            priority: 1.0,
            velocity: None,
        }];
        let mut t = Truth::new(&o, &g, &[], 3);
        for _ in 0..40 {
            t.step();
        }
        let p = t.targets[0].pos;
        assert!(
            (p.x - 70.0).abs() < 1e-9 && (p.y - 140.0).abs() < 1e-9,
            "{p}"
        );
        // With diffusion it wanders about the same drift, inside the region.
        o.motion = MotionOptions::Drift {
            current: [0.5, -0.25],
            diffusion: 1.0,
            field: None,
        };
        let mut t = Truth::new(&o, &g, &[], 3);
        for _ in 0..40 {
            t.step();
        }
        let q = t.targets[0].pos;
        assert!(q != p && (q - p).norm() < 30.0, "{q} vs {p}");
    }

    #[test]
    fn a_current_field_moves_each_target_by_the_current_where_it_is() {
        use crate::map::raster::Raster;
        use crate::map::RasterOptions;
        use std::sync::Arc;
        // 20 x 20 raster cells of 10 units: east 1 in the western half, 0
        // in the eastern; north -0.5 everywhere.
        let raster = |f: &dyn Fn(usize) -> f64| RasterOptions {
            file: "x.npy".into(),
            cell_size: Some(10.0),
            origin: None,
            data: Some(Arc::new(Raster {
                rows: 20,
                cols: 20,
                values: (0..400).map(|i| f(i % 20)).collect(),
            })),
        };
        let g = GridGeometry::new(200.0, 200.0, 1.0);
        let mut o = options(MotionOptions::Drift {
            current: [0.0, 0.0],
            diffusion: 0.0,
            field: Some(super::super::options::CurrentField {
                east: raster(&|c| if c < 10 { 1.0 } else { 0.0 }),
                north: raster(&|_| -0.5),
            }),
        });
        o.list = [20.0, 150.0]
            .iter()
            .map(|&x| TargetSpec {
                x,
                y: 150.0,
                priority: 1.0,
                velocity: None,
            })
            .collect();
        let mut t = Truth::new(&o, &g, &[], 3);
        for _ in 0..40 {
            t.step();
        }
        // The western target went 40 east and 20 south; the eastern one 20
        // south only.
        let (a, b) = (t.targets[0].pos, t.targets[1].pos);
        assert!(
            (a.x - 60.0).abs() < 1e-9 && (a.y - 130.0).abs() < 1e-9,
            "{a}"
        );
        assert!(
            (b.x - 150.0).abs() < 1e-9 && (b.y - 130.0).abs() < 1e-9,
            "{b}"
        );
        // Carried into the still half, it stops going east.
        for _ in 0..100 {
            t.step();
        }
        let a = t.targets[0].pos;
        assert!((a.x - 100.0).abs() <= 1.0, "{a}");
    }
}
