//! The chapter's formulas pinned with hand-computed cases, through the
//! public API, and the model's invariants as property tests: certainty stays
//! in [0, 1], vehicles stay in the region, turns stay within the limit.

use crate::common;

use coop_core::geom::{unit, Vec2};
use coop_core::map::{Grid, GridGeometry};
use coop_core::search::cost::c1_cos;
use coop_core::search::rivaling::{KnownPath, RivalingForce};
use coop_core::search::terms::{Term, TermInput, C1};
use coop_core::search::vehicle::{Kinematics, Pose};
use coop_core::{RunOptions, Scenario};
use proptest::prelude::*;

fn chapter_force() -> RivalingForce {
    // k1 = 50, alpha = 1 (the chapter), mu_bar = 40, phi_bar = 60, chi_bar = 30,
    // path 40 ahead and 20 behind (coop's defaults).
    RivalingForce::from_options(&Default::default())
}

#[test]
fn fig_1_6_a2_exerts_a_rivaling_force_on_a1_a3_and_a4_do_not() {
    let f = chapter_force();
    let a1 = (Vec2::new(50.0, 50.0), 30f64.to_radians());
    // A2 ahead of A1 and heading the same way; A3 ahead but crossing at right
    // angles; A4 behind A1, heading the same way.
    let ahead =
        |d: f64, off: f64| a1.0 + unit(a1.1) * d + unit(a1.1 + std::f64::consts::FRAC_PI_2) * off;
    let a2 = KnownPath {
        point: ahead(15.0, 4.0),
        heading: 35f64.to_radians(),
    };
    let a3 = KnownPath {
        point: ahead(15.0, -6.0),
        heading: 120f64.to_radians(),
    };
    let a4 = KnownPath {
        point: ahead(-20.0, 3.0),
        heading: 25f64.to_radians(),
    };
    let f2 = f.force(a1.0, a1.1, &a2);
    assert!(f2.norm() > 0.0);
    assert_eq!(f.force(a1.0, a1.1, &a3), Vec2::zeros());
    assert_eq!(f.force(a1.0, a1.1, &a4), Vec2::zeros());
    assert_eq!(f.total(a1.0, a1.1, [&a2, &a3, &a4]), f2);
    // Eq. 1 by hand: rho is A1's distance to A2's path line.
    let u = unit(a2.heading);
    let rho = (a1.0 - a2.point).perp(&u).abs();
    assert!(
        (f2.norm() - 50.0 * (-rho).exp()).abs() < 1e-12,
        "{} vs {} (rho {rho})",
        f2.norm(),
        50.0 * (-rho).exp()
    );
    // The force points from A2's path toward A1 (A2's path is on A1's left).
    let left = unit(a1.1 + std::f64::consts::FRAC_PI_2);
    assert!(f2.dot(&left) < 0.0);
}

#[test]
fn j_c1_prefers_the_candidate_aligned_with_the_force() {
    // Eq. 6 by hand: |F| = 2, gamma0 = 1, force along +x; candidates at
    // -15, 0 and +15 degrees off a heading of 20 degrees.
    let force = Vec2::new(2.0, 0.0);
    let hs = [5f64, 20.0, 35.0].map(f64::to_radians);
    let raw: Vec<f64> = hs.iter().map(|&h| c1_cos(force, h)).collect();
    let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 100.0, 100.0);
    let map = Grid::new(
        GridGeometry::new(100.0, 100.0, 1.0),
        vec![0.0; 10_000],
        0.5,
        0.0,
    );
    let x = TermInput {
        targets: None,
        kin: &kin,
        map: &map,
        origin: Pose {
            pos: Vec2::new(50.0, 50.0),
            heading: 20f64.to_radians(),
        },
        force,
    };
    let mut j = vec![0.0; 3];
    C1::new(1.0).normalise(&x, &raw, &mut j);
    let raw = hs.map(|h| (2.0 * (h / 2.0).cos()).exp());
    for i in 0..3 {
        assert!((j[i] - raw[i] / raw[0]).abs() < 1e-12);
    }
    assert!(j[0] > j[1] && j[1] > j[2]);
}

#[test]
fn target_gain_is_the_visited_share_of_the_prior() {
    // One vehicle flying straight along y = 25 through a target at (30, 25):
    // it collects p over its 8-wide swath and nothing else.
    let text = r#"
kind = "search"
steps = 20
[region]
width = 60.0
height = 50.0
[map]
learning_rate = 1.0
[map.targets]
centers = [[30.0, 25.0]]
sigma = 10.0
[vehicles]
count = 1
speed = 2.0
start = [[10.0, 25.0, 0.0]]
[variants.straight]
strategy = "planner"
weights = [0.0, 0.0, 1.0]
"#;
    let s = Scenario::load(text, &[]).unwrap();
    let r = coop_core::run(&s, &RunOptions::default()).unwrap();
    let got = r.variants[0].final_metrics["target_gain_pct"]
        .as_f64()
        .unwrap();
    let p = |x: f64, y: f64| (-((x - 30.0).powi(2) + (y - 25.0).powi(2)) / 10.0).exp();
    let (mut total, mut seen) = (0.0, 0.0);
    for iy in 0..50 {
        for ix in 0..60 {
            let (x, y) = (ix as f64 + 0.5, iy as f64 + 0.5);
            total += p(x, y);
            // Swept: x in [10, 50), y in [21, 29).
            if (10.0..50.0).contains(&x) && (21.0..29.0).contains(&y) {
                seen += p(x, y);
            }
        }
    }
    assert!(
        (got - 100.0 * seen / total).abs() < 1e-9,
        "{got} vs {}",
        100.0 * seen / total
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn vehicles_stay_in_bounds_turn_within_limit_and_certainty_stays_in_unit_interval(
        seed in 0u64..1_000_000,
        speed in 0.5f64..4.0,
        turn in 5f64..40.0,
        m in 1u32..6,
        swath in 1.0f64..12.0,
        q in 1u32..5,
        decay in prop_oneof![Just(0.0), 0.0f64..0.05],
    ) {
        let o = vec![
            ("vehicles.speed".to_owned(), speed.to_string()),
            ("vehicles.turn_limit_deg".to_owned(), turn.to_string()),
            ("vehicles.headings".to_owned(), m.to_string()),
            ("vehicles.swath".to_owned(), swath.to_string()),
            ("planner.lookahead".to_owned(), q.to_string()),
            ("map.decay".to_owned(), decay.to_string()),
        ];
        let s = Scenario::load(common::SMALL_SEARCH, &o).unwrap();
        let r = coop_core::run(&s, &RunOptions { seed: Some(seed), steps: Some(40), ..Default::default() }).unwrap();
        for v in &r.variants {
            let t = &v.arrays["trajectories"];
            prop_assert!(t.data.chunks(2).all(|p| (0.0..=60.0).contains(&p[0]) && (0.0..=50.0).contains(&p[1])));
            let h = &v.arrays["headings"];
            let steps = h.shape[1];
            for veh in 0..h.shape[0] {
                for k in 1..steps {
                    let d = coop_core::geom::wrap_angle(h.data[veh * steps + k] - h.data[veh * steps + k - 1]);
                    prop_assert!(d.abs() <= turn.to_radians() + 1e-9, "{}: turn {} > limit", v.name, d.to_degrees());
                }
            }
            prop_assert!(v.arrays["final_map"].data.iter().all(|c| (0.0..=1.0).contains(c)));
            let u = v.final_metrics["uncertainty_pct"].as_f64().unwrap();
            prop_assert!((0.0..=100.0).contains(&u));
        }
    }
}
