//! Generated start poses (`vehicles.layout`): where each kind puts the
//! vehicles, and that a random layout follows the seed.

use crate::common;

use coop_core::search::SearchSim;
use coop_core::Scenario;

fn sim(layout: &str, count: u32, seed: u64) -> SearchSim {
    let text = common::SMALL_SEARCH.replace(
        "start = [[10.0, 30.0, 0.0], [20.0, 25.0, 90.0], [30.0, 40.0, 180.0]]",
        &format!("layout = {layout}"),
    );
    let o = [
        ("vehicles.count", count.to_string()),
        ("vehicles.start_jitter", "0".into()),
        ("vehicles.heading_jitter_deg", "0".into()),
    ]
    .map(|(k, v)| (k.to_string(), v));
    match Scenario::load(&text, &o).unwrap() {
        Scenario::Search(o) => SearchSim::new(&o, "cooperative", seed),
        Scenario::Swarm(_) => unreachable!(),
    }
}

fn poses(s: &SearchSim) -> Vec<[f64; 3]> {
    s.vehicles
        .iter()
        .map(|v| [v.pose.pos.x, v.pose.pos.y, v.pose.heading.to_degrees()])
        .collect()
}

#[test]
fn a_line_spaces_the_vehicles_evenly_ends_included() {
    let s = sim(
        "{ kind = \"line\", from = [10, 5], to = [50, 25], heading_deg = 90 }",
        5,
        0,
    );
    let p = poses(&s);
    for (i, q) in p.iter().enumerate() {
        let t = i as f64 / 4.0;
        assert!((q[0] - (10.0 + 40.0 * t)).abs() < 1e-9, "{q:?}");
        assert!((q[1] - (5.0 + 20.0 * t)).abs() < 1e-9, "{q:?}");
        assert!((q[2] - 90.0).abs() < 1e-9);
    }
}

#[test]
fn a_grid_fills_its_rectangle_one_vehicle_per_cell() {
    let s = sim(
        "{ kind = \"grid\", region = [0, 0, 60, 30], heading_deg = 0 }",
        8,
        0,
    );
    let p = poses(&s);
    // 8 vehicles on 60 x 30: 4 columns of 15, 2 rows of 15, at the centres.
    let mut want = Vec::new();
    for r in 0..2 {
        for c in 0..4 {
            want.push((7.5 + 15.0 * c as f64, 7.5 + 15.0 * r as f64));
        }
    }
    let got: Vec<(f64, f64)> = p.iter().map(|q| (q[0], q[1])).collect();
    assert_eq!(got, want);
}

#[test]
fn a_random_layout_stays_inside_its_polygon_and_follows_the_seed() {
    let tri = "{ kind = \"random\", polygon = [[5, 5], [55, 5], [30, 45]] }";
    let inside = |q: &[f64; 3]| {
        let p = coop_core::geom::Vec2::new(q[0], q[1]);
        let poly = [
            coop_core::geom::Vec2::new(5.0, 5.0),
            coop_core::geom::Vec2::new(55.0, 5.0),
            coop_core::geom::Vec2::new(30.0, 45.0),
        ];
        coop_core::geom::point_in_polygon(p, &poly)
    };
    let a = poses(&sim(tri, 40, 1));
    assert!(a.iter().all(inside));
    assert_eq!(a, poses(&sim(tri, 40, 1)), "the same seed, the same starts");
    let b = poses(&sim(tri, 40, 2));
    assert!(b.iter().all(inside));
    assert_ne!(a, b, "another seed, other starts");
    let headings: Vec<f64> = a.iter().map(|q| q[2]).collect();
    assert!(
        headings.iter().any(|&h| h < -90.0) && headings.iter().any(|&h| h > 90.0),
        "uniform headings: {headings:?}"
    );
}
