//! Hand-computed cases of the target terms SE1, EC1 and E1, and of the
//! goal switch.

use super::*;
use crate::map::{Grid, GridGeometry};
use crate::search::options::CommsOptions;
use crate::search::targets::{
    EngageOptions, Setting, SubGoals, TargetSpec, TargetWorld, TargetsOptions, VehicleTargets,
};

const TEXT: &str = "kind = 'search'\nsteps = 1\n[region]\nwidth = 50\nheight = 50\n\
    [vehicles]\ncount = 2\nstart = [[10.5, 25.5, 0], [40, 40, 0]]\n\
    [planner]\nahead_length = 20\nahead_half_angle_deg = 30\n\
    [targets]\nlist = [{ x = 1, y = 1 }]\n\
    [variants.a]\nstrategy = 'planner'\n";

fn options() -> SearchOptions {
    match crate::Scenario::load(TEXT, &[]).unwrap() {
        crate::Scenario::Search(o) => o,
        _ => unreachable!(),
    }
}

/// Vehicle 0 has looked, with a perfect sensor, at the cells of targets
/// A = (11.5, 25.5), priority 3, and B = (30.5, 34.5), priority 2.
fn world(g: &GridGeometry, engage: Option<&EngageOptions>, goals: SubGoals) -> TargetWorld {
    let mut t: TargetsOptions = toml::from_str("").unwrap();
    t.p_d = 1.0;
    t.p_fa = 0.0;
    t.list = [(11.5, 25.5, 3.0), (30.5, 34.5, 2.0)]
        .iter()
        .map(|&(x, y, priority)| TargetSpec {
            x,
            y,
            priority,
            velocity: None,
        })
        .collect();
    let comms = CommsOptions {
        period: 1,
        ..CommsOptions::default()
    };
    let at = Setting {
        geometry: g,
        swath: 8.0,
        comms: &comms,
        inside: None,
    };
    let mut w = TargetWorld::new(&t, engage, goals, at, &[], 0, "a", 2);
    w.look(0, &[25 * 50 + 11, 34 * 50 + 30], 1);
    w
}

/// The decision every case looks at: a vehicle at (10.5, 25.5) heading
/// east on a 50 x 50 grid, with its three candidates.
struct Decision {
    g: GridGeometry,
    map: Grid,
    kin: Kinematics,
    origin: Pose,
    cands: Vec<Candidate>,
}

impl Decision {
    fn new() -> Self {
        let g = GridGeometry::new(50.0, 50.0, 1.0);
        let map = Grid::new(g.clone(), vec![0.0; g.len()], 0.5, 0.0);
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 50.0, 50.0);
        let origin = Pose {
            pos: crate::geom::Vec2::new(10.5, 25.5),
            heading: 0.0,
        };
        let mut cands = Vec::new();
        kin.candidates(origin, &mut cands);
        Self {
            g,
            map,
            kin,
            origin,
            cands,
        }
    }

    /// What a term sees, knowing `targets` of the targets.
    fn input<'a>(&'a self, targets: Option<&'a VehicleTargets>) -> TermInput<'a> {
        TermInput {
            kin: &self.kin,
            map: &self.map,
            origin: self.origin,
            force: crate::geom::Vec2::zeros(),
            targets,
        }
    }
}

/// Right (-15 degrees), straight, left (+15), by turn.
fn by_turn(cands: &[Candidate], values: &[f64]) -> [f64; 3] {
    let mut v: Vec<(f64, f64)> = cands
        .iter()
        .map(|c| c.turn)
        .zip(values.iter().copied())
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    [v[0].1, v[1].1, v[2].1]
}

#[test]
fn se1_counts_priority_times_probability_of_the_detected_targets_in_reach() {
    let o = options();
    let d = Decision::new();
    let cands = &d.cands;
    let w = world(&d.g, None, SubGoals::default());
    let x = d.input(Some(w.vehicle(0)));
    let mut s = TermScratch::default();
    let mut raw = vec![0.0; 3];
    let mut norm = vec![0.0; 3];
    let se1 = SE1::new(o.vehicles.swath, Triangle::of(&o));
    se1.raw(&x, cands, &mut s, &mut raw);
    // A (3 x 1) is in every sweep rectangle. B (2 x 1) is 26.6 degrees off
    // the straight candidate's axis and 11.4 off the left one's, inside
    // their 30-degree triangles (19.8 ahead of the left apex, within 20),
    // and 44 degrees off the right one's: 3, 5, 5.
    assert_eq!(by_turn(cands, &raw), [3.0, 5.0, 5.0]);
    se1.normalise(&x, &raw, &mut norm);
    assert_eq!(by_turn(cands, &norm), [0.6, 1.0, 1.0]);
    // Vehicle 1 has no reports: zero everywhere, as without targets.
    se1.raw(&d.input(Some(w.vehicle(1))), cands, &mut s, &mut raw);
    assert_eq!(raw, [0.0; 3]);
    se1.raw(&d.input(None), cands, &mut s, &mut raw);
    assert_eq!(raw, [0.0; 3]);
}

#[test]
fn ec1_leaves_out_a_target_another_vehicle_committed_to() {
    let o = options();
    let d = Decision::new();
    let g = &d.g;
    let engage: EngageOptions = toml::from_str("fuel = 10\nreserve = 9").unwrap();
    let goals = SubGoals {
        e1: true,
        ec1: true,
    };
    let mut w = world(g, Some(&engage), goals);
    let far = [
        crate::geom::Vec2::new(40.0, 40.0),
        crate::geom::Vec2::new(40.0, 40.0),
    ];
    // Vehicle 0 broadcasts its looks; vehicle 1, now knowing A and B,
    // reaches its reserve and commits to A (priority 3), and tells 0.
    w.broadcast(1, &far, &[true; 2]);
    w.deliver(1);
    w.after_move(1, far[1], 0.0, 1, g);
    assert_eq!(
        w.vehicle(1).mode(),
        crate::search::targets::Mode::Engaging { cell: 25 * 50 + 11 }
    );
    w.broadcast(2, &far, &[true; 2]);
    w.deliver(2);
    let x = d.input(Some(w.vehicle(0)));
    let mut s = TermScratch::default();
    let mut raw = vec![0.0; 3];
    EC1::new(o.vehicles.swath, Triangle::of(&o)).raw(&x, &d.cands, &mut s, &mut raw);
    // A is left to vehicle 1: only B counts, where it is in reach.
    assert_eq!(by_turn(&d.cands, &raw), [0.0, 2.0, 2.0]);
    SE1::new(o.vehicles.swath, Triangle::of(&o)).raw(&x, &d.cands, &mut s, &mut raw);
    assert_eq!(by_turn(&d.cands, &raw), [3.0, 5.0, 5.0]);
}

#[test]
fn e1_is_the_goal_alone_once_committed() {
    let d = Decision::new();
    let (g, cands) = (&d.g, &d.cands);
    let engage: EngageOptions = toml::from_str("fuel = 10\nreserve = 9").unwrap();
    let mut w = world(
        g,
        Some(&engage),
        SubGoals {
            e1: true,
            ec1: false,
        },
    );
    let o = options();
    let weights = Weights::named([("S1", 0.5), ("SE1", 0.3), ("E1", 0.2)]);
    let obj = Objective::new(&o, &weights);
    assert_eq!(obj.names(), ["S1", "SE1", "E1"]);
    let mut e = Evaluation::default();
    {
        // Searching: E1 is zero and J the weighted sum of S1 and SE1.
        obj.evaluate(&d.input(Some(w.vehicle(0))), cands, true, &mut e);
        for j in 0..3 {
            assert_eq!(e.norm[2 * 3 + j], 0.0);
            assert_eq!(e.scores[j], 0.5 * e.norm[j] + 0.3 * e.norm[3 + j]);
        }
    }
    // At its reserve vehicle 0 commits to A, the higher priority.
    w.after_move(0, d.origin.pos, 0.0, 1, g);
    assert_eq!(w.vehicle(0).goal(), Some(g.center(25 * 50 + 11)));
    obj.evaluate(&d.input(Some(w.vehicle(0))), cands, false, &mut e);
    // A is 1 ahead: the straight candidate (at 12.5) passes 1 from it, the
    // turning ones 0.93 beyond and 0.52 off it: straight is closest (1),
    // the two turns equally far (0); J is E1 alone.
    let dist: Vec<f64> = cands
        .iter()
        .map(|c| (c.pose.pos - g.center(25 * 50 + 11)).norm())
        .collect();
    let [r, s, l] = by_turn(cands, &dist);
    assert!((r - l).abs() < 1e-12 && s < r);
    assert_eq!(by_turn(cands, &e.scores), [0.0, 1.0, 0.0]);
}
