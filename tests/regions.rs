//! Irregular regions (`region.boundary`, `region.holes`): cells outside do
//! not exist for sensing or metrics, every strategy keeps its vehicles
//! inside the boundary and out of the holes, and the patterns fly lanes
//! clipped to the area.

use crate::common;

use coop_core::geom::Vec2;
use coop_core::map::SearchMap;
use coop_core::search::bound::coverage_bound;
use coop_core::search::SearchSim;
use coop_core::Scenario;

/// A non-convex boundary (a notch cut into the west side, the north-east
/// corner cut off) with one square hole.
const AREA: &str = r#"
boundary = [[0.0, 0.0], [200.0, 0.0], [200.0, 120.0], [110.0, 200.0], [0.0, 200.0], [0.0, 100.0], [60.0, 90.0], [0.0, 70.0]]
holes = [[[120.0, 40.0], [160.0, 40.0], [160.0, 80.0], [120.0, 80.0]]]
"#;

/// A 200 x 200 region with [`AREA`] (or the whole rectangle without
/// `area`), three vehicles from `starts` (or drawn anywhere in the
/// rectangle), every built-in strategy but rollout as a variant, and
/// `extra` TOML appended.
fn scenario(area: bool, starts: Option<&str>, extra: &str) -> coop_core::scenario::SearchOptions {
    // One vehicle a start given, else three drawn.
    let count = starts.map_or(3, |s| s.matches("], [").count() + 1);
    let start = match starts {
        Some(s) => format!("start = {s}"),
        None => "layout = { kind = \"random\", polygon = [[0.0, 0.0], [200.0, 0.0], [200.0, 200.0], [0.0, 200.0]] }".into(),
    };
    let text = format!(
        r#"
kind = "search"
steps = 1
[region]
width = 200.0
height = 200.0
{}
[map]
learning_rate = 0.5
[map.targets]
centers = [[100.0, 150.0], [185.0, 185.0]]
sigma = 800.0
[vehicles]
count = {count}
speed = 2.0
turn_limit_deg = 15.0
headings = 3
swath = 8.0
{start}
[variants.planner]
strategy = "planner"
[variants.zamboni]
strategy = "zamboni"
[variants.lawnmower]
strategy = "lawnmower"
[variants.coverage]
strategy = "coverage"
[variants.random]
strategy = "random"
[variants.greedy]
strategy = "greedy"
{extra}
"#,
        if area { AREA } else { "" }
    );
    match Scenario::load(&text, &[]).expect("valid scenario") {
        Scenario::Search(o) => o,
        Scenario::Swarm(_) => unreachable!(),
    }
}

const VARIANTS: [&str; 6] = [
    "planner",
    "zamboni",
    "lawnmower",
    "coverage",
    "random",
    "greedy",
];

/// Which cells of the 200 x 200 unit grid lie in [`AREA`], by the polygon
/// test on their centres, computed here from the vertices.
fn inside_cells() -> Vec<bool> {
    let boundary = [
        (0.0, 0.0),
        (200.0, 0.0),
        (200.0, 120.0),
        (110.0, 200.0),
        (0.0, 200.0),
        (0.0, 100.0),
        (60.0, 90.0),
        (0.0, 70.0),
    ];
    let in_poly = |x: f64, y: f64, poly: &[(f64, f64)]| {
        let mut inside = false;
        let mut j = poly.len() - 1;
        for i in 0..poly.len() {
            let ((xi, yi), (xj, yj)) = (poly[i], poly[j]);
            if (yi > y) != (yj > y) && x < xi + (y - yi) * (xj - xi) / (yj - yi) {
                inside = !inside;
            }
            j = i;
        }
        inside
    };
    (0..200 * 200)
        .map(|c| {
            let (x, y) = ((c % 200) as f64 + 0.5, (c / 200) as f64 + 0.5);
            let hole = (120.0..160.0).contains(&x) && (40.0..80.0).contains(&y);
            in_poly(x, y, &boundary) && !hole
        })
        .collect()
}

#[test]
fn nothing_outside_is_sensed_or_counted() {
    let o = scenario(
        true,
        Some("[[20.0, 15.0, 90.0], [40.0, 15.0, 90.0], [30.0, 150.0, -90.0]]"),
        "",
    );
    let inside = inside_cells();
    let cells = inside.iter().filter(|&&i| i).count() as f64;
    assert!(cells > 25_000.0 && cells < 34_000.0, "{cells} cells inside");
    for variant in VARIANTS {
        let mut sim = SearchSim::new(&o, variant, 0);
        let mut visits = 0;
        for _ in 0..1500 {
            sim.step();
            for v in &sim.vehicles {
                // Footprints reach over the boundary and the hole; no cell
                // outside is sensed.
                for &c in v.sensed() {
                    assert!(
                        inside[c as usize],
                        "{variant}: vehicle {} sensed cell {c}",
                        v.id
                    );
                }
                visits += v.sensed().len() as u64;
            }
        }
        assert_eq!(
            sim.visits(),
            visits,
            "{variant}: the visits counted are those sensed"
        );
        let map = sim.team_map();
        let mut left = 0.0;
        let mut sensed_inside = 0;
        for (c, &i) in inside.iter().enumerate() {
            let theta = map.certainty(c);
            if i {
                left += 1.0 - theta;
                sensed_inside += usize::from(theta > 0.0);
            } else {
                // Known from the start (1 - p of a zero target field), and
                // never visited: the team map holds exactly its prior.
                assert_eq!(theta, 1.0, "{variant}: cell {c} outside");
            }
        }
        assert!(
            sensed_inside as f64 > 0.3 * cells,
            "{variant}: {sensed_inside} cells inside sensed"
        );
        // The uncertainty is a share of the cells inside, from the team
        // map's own values (the map starts at 1 - p of the target prior).
        let m = sim.metrics();
        let u = m["uncertainty_pct"].as_f64().unwrap();
        assert!(
            (u - 100.0 * left / cells).abs() < 1e-9,
            "{variant}: {u} against {}",
            100.0 * left / cells
        );
        let gain = m["target_gain_pct"].as_f64().unwrap();
        assert!(gain > 1.0 && gain <= 100.0, "{variant}: gain {gain}");
    }
}

#[test]
fn the_bound_counts_only_the_cells_inside() {
    // With nothing known, no visit leaves all of the area uncertain; the
    // rectangle's bound would count the known cells outside and say less.
    let text = |area: bool| {
        let mut o = scenario(area, Some("[[20.0, 15.0, 90.0]]"), "");
        o.map.targets = None;
        o
    };
    let none = coverage_bound(&text(true), 0, None).unwrap();
    assert_eq!(none.uncertainty_pct, 100.0);
    let plain = coverage_bound(&text(false), 300, None).unwrap();
    let area = coverage_bound(&text(true), 300, None).unwrap();
    // The same visits over fewer cells leave a smaller share uncertain.
    assert!(
        area.uncertainty_pct < plain.uncertainty_pct,
        "{} against {}",
        area.uncertainty_pct,
        plain.uncertainty_pct
    );
    let cells = inside_cells().iter().filter(|&&i| i).count() as f64;
    // At a learning rate of 0.5, each of the visits halves a cell once.
    let want = 100.0 * (cells - 0.5 * area.visits as f64) / cells;
    assert!(
        (area.uncertainty_pct - want).abs() < 1e-9,
        "{} vs {want}",
        area.uncertainty_pct
    );
}

/// Steps `variant` of `o` under `seed` for `steps` steps, checking that
/// every pose of every vehicle lies in `a`.
fn flies_inside(
    o: &coop_core::scenario::SearchOptions,
    variant: &str,
    seed: u64,
    steps: usize,
    a: &coop_core::geom::Area,
) {
    let mut sim = SearchSim::new(o, variant, seed);
    for step in 0..steps {
        for v in &sim.vehicles {
            assert!(
                a.contains(v.pose.pos),
                "{variant}, seed {seed}, step {step}: vehicle {} at {:?}",
                v.id,
                v.pose.pos
            );
        }
        sim.step();
    }
}

#[test]
fn every_strategy_stays_inside_over_random_starts() {
    // Starts drawn anywhere in the rectangle (those outside are moved into
    // the area), turned every way by the seed: every pose of every
    // vehicle lies in the area, out of the hole.
    let area = scenario(true, None, "");
    let a = area.region.area().expect("an area");
    for seed in 0..8 {
        for variant in VARIANTS {
            flies_inside(&area, variant, seed, 600, &a);
        }
    }
    // Rollout simulates its base within the same rule (a short horizon,
    // over each pattern and map-aware coverage).
    for base in ["zamboni", "coverage", "planner"] {
        let extra = format!(
            "[variants.rollout]\nstrategy = \"rollout\"\nrollout = {{ base = \"{base}\", horizon = 8 }}\n"
        );
        let o = scenario(true, None, &extra);
        for seed in 0..2 {
            flies_inside(&o, "rollout", seed, 150, &a);
        }
    }
}

#[test]
fn the_patterns_cover_the_area_without_the_cells_outside() {
    // One vehicle flies the zamboni and map-aware coverage over the area:
    // its lanes are clipped, so a pass leaves little of the area unsensed
    // and spends its steps inside (an unclipped pattern presses against
    // the boundary and the hole, and leaves the strips beyond them).
    let mut o = scenario(true, Some("[[20.0, 15.0, 90.0]]"), "");
    o.map.targets = None;
    let inside = inside_cells();
    let cells = inside.iter().filter(|&&i| i).count() as f64;
    // One pass at 16 cells a step, and a half more.
    let steps = (1.5 * cells / 16.0) as usize;
    // Unclipped lanes left 9.2 % (zamboni) and 12.3 % (lawnmower).
    for (variant, most) in [("zamboni", 0.05), ("lawnmower", 0.09), ("coverage", 0.12)] {
        let mut sim = SearchSim::new(&o, variant, 0);
        for _ in 0..steps {
            sim.step();
        }
        let map = sim.team_map();
        let missed = inside
            .iter()
            .enumerate()
            .filter(|&(c, &i)| i && map.certainty(c) == 0.0)
            .count() as f64;
        // `--nocapture` shows the share (docs/framework.md quotes it).
        eprintln!(
            "{variant}: {:.1} % of the area unsensed",
            100.0 * missed / cells
        );
        assert!(
            missed / cells < most,
            "{variant}: {:.1} % of the area never sensed after {steps} steps",
            100.0 * missed / cells
        );
    }
}

#[test]
fn a_run_in_an_area_is_the_same_on_one_and_two_threads() {
    let mut o = scenario(
        true,
        Some("[[20.0, 15.0, 90.0], [40.0, 15.0, 90.0], [30.0, 150.0, -90.0]]"),
        "[comms]\nloss = 0.2\ndelay = 2\n",
    );
    o.steps = 300;
    let s = Scenario::Search(o);
    let one = common::log_and_summary(&s, 3, None, 1);
    assert_eq!(one, common::log_and_summary(&s, 3, None, 2));
    // The scene draws the area: the boundary and the hole, two loops.
    let r = coop_core::run(
        &s,
        &coop_core::RunOptions {
            steps: Some(2),
            log: true,
            ..Default::default()
        },
    )
    .unwrap();
    let scene = &r.variants[0]
        .log
        .iter()
        .find(|m| m.topic == coop_core::record::Topic::Agents)
        .expect("a scene")
        .data;
    let scene: serde_json::Value = serde_json::from_slice(scene).unwrap();
    let area = scene["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == "area")
        .expect("the area entity");
    let loops = area["lines"].as_array().unwrap();
    assert_eq!(loops.len(), 2);
    assert_eq!(loops[0]["points"].as_array().unwrap().len(), 8);
    assert_eq!(loops[1]["points"].as_array().unwrap().len(), 4);
}

#[test]
fn a_start_outside_the_area_is_moved_into_it() {
    // (5, 85) is in the notch; a jitter-free start there begins in the area.
    let o = scenario(true, Some("[[20.0, 15.0, 90.0]]"), "");
    let a = o.region.area().unwrap();
    assert!(!a.contains(Vec2::new(5.0, 85.0)));
    let mut o2 = o.clone();
    o2.vehicles.layout = None;
    o2.vehicles.start = vec![[5.0, 85.0, 0.0]];
    // The scenario check refuses such a start; the engine, given one
    // anyway, moves it in.
    let sim = SearchSim::new(&o2, "zamboni", 0);
    assert!(a.contains(sim.vehicles[0].pose.pos));
}

#[test]
fn the_memory_estimate_counts_the_cells_of_the_area() {
    use coop_core::run::memory_parts;
    let o = scenario(true, Some("[[20.0, 15.0, 90.0]]"), "");
    let cells = 200.0 * 200.0;
    for at_once in [1, 2] {
        let parts = memory_parts(&Scenario::Search(o.clone()), 10, false, at_once);
        let (_, bytes) = parts
            .iter()
            .find(|(name, _)| name.contains("region.boundary"))
            .expect("the mask is counted");
        assert_eq!(*bytes, cells * at_once as f64);
    }
    let plain = scenario(false, Some("[[20.0, 15.0, 90.0]]"), "");
    let parts = memory_parts(&Scenario::Search(plain), 10, false, 1);
    assert!(!parts
        .iter()
        .any(|(name, _)| name.contains("region.boundary")));
}

#[test]
fn a_band_too_narrow_for_the_patterns_lanes_is_still_flown_inside() {
    // A band 34 high, with a 20-unit swath: every lane's stretch, pulled
    // in by half a swath and a turn radius (17.7) at both ends, is empty,
    // but full turns (15.3 across) fit. The patterns fly straight on
    // within the boundary rule instead of steering at nothing.
    let text = r#"
kind = "search"
steps = 400
[region]
width = 200.0
height = 200.0
boundary = [[0.0, 83.0], [200.0, 83.0], [200.0, 117.0], [0.0, 117.0]]
[map]
learning_rate = 0.5
[vehicles]
count = 2
speed = 2.0
turn_limit_deg = 15.0
headings = 3
swath = 20.0
start = [[20.0, 100.0, 0.0], [150.0, 100.0, 180.0]]
[variants.zamboni]
strategy = "zamboni"
[variants.lawnmower]
strategy = "lawnmower"
[variants.coverage]
strategy = "coverage"
"#;
    let Scenario::Search(o) = Scenario::load(text, &[]).unwrap() else {
        unreachable!()
    };
    let a = o.region.area().unwrap();
    for variant in ["zamboni", "lawnmower", "coverage"] {
        let mut sim = SearchSim::new(&o, variant, 0);
        let mut xs = Vec::new();
        for _ in 0..400 {
            sim.step();
            for v in &sim.vehicles {
                assert!(a.contains(v.pose.pos), "{variant}: {:?}", v.pose.pos);
            }
            xs.push(sim.vehicles[0].pose.pos.x);
        }
        // It moves along the band rather than circling where it started.
        let span = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        assert!(
            span > 100.0,
            "{variant}: vehicle 0 spans {span} of the band"
        );
    }
}
