//! A region placed on the Earth (`region.origin`): the log carries each
//! vehicle's `foxglove.LocationFix` every step, on a topic of its own, and
//! the region's four corners at step 0; the fixes are the run's positions
//! on the tangent plane (back to metres within a micrometre); the result
//! has the trajectories in latitude and longitude; a region off the map
//! logs none of it, and a latitude at a pole is refused naming the key.

use crate::common;

use coop_core::geo::{EnuFrame, Geodetic};
use coop_core::record::mcap::{read_log, write_log};
use coop_core::{RunOptions, Scenario};
use serde_json::Value;

fn run(origin: Option<&str>) -> (coop_core::record::RunResult, Vec<u8>) {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_2.toml")).unwrap();
    let set: Vec<(String, String)> = origin
        .map(|o| vec![("region.origin".to_owned(), o.to_owned())])
        .unwrap_or_default();
    let s = Scenario::load(&text, &set).unwrap();
    let r = coop_core::run(
        &s,
        &RunOptions {
            steps: Some(12),
            threads: 1,
            log: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    write_log(&mut buf, &r).unwrap();
    (r, buf.into_inner())
}

#[test]
fn a_region_on_the_earth_logs_each_vehicles_fix_and_its_corners() {
    let (r, bytes) = run(Some("{ lat = -33.86, lon = 151.21 }"));
    let frame = EnuFrame::new(-33.86, 151.21);
    let log = read_log(&bytes, true).unwrap();
    assert!(log.schemas.contains_key("foxglove.LocationFix"));
    for v in &r.variants {
        let traj = &v.arrays["trajectories"];
        let latlon = &v.arrays["trajectories_latlon"];
        assert_eq!(latlon.shape, traj.shape);
        let (n, k) = (traj.shape[0], traj.shape[1]);
        for i in 0..n {
            let topic = format!("/{}/fix/{i}", v.name);
            let c = log
                .channels
                .iter()
                .position(|c| c.topic == topic)
                .unwrap_or_else(|| panic!("no {topic}"));
            assert_eq!(log.channels[c].schema, "foxglove.LocationFix");
            let fixes: Vec<Value> = log
                .messages
                .iter()
                .filter(|m| m.channel == c)
                .map(|m| serde_json::from_slice(&m.data).unwrap())
                .collect();
            assert_eq!(fixes.len(), k, "{topic}: a fix a step");
            for (step, f) in fixes.iter().enumerate() {
                let at = 2 * (i * k + step);
                let (x, y) = (traj.data[at], traj.data[at + 1]);
                let g = Geodetic {
                    lat: f["latitude"].as_f64().unwrap(),
                    lon: f["longitude"].as_f64().unwrap(),
                    alt: f["altitude"].as_f64().unwrap(),
                };
                assert_eq!((g.lat, g.lon), (latlon.data[at], latlon.data[at + 1]));
                let [bx, by, up] = frame.to_plane(g);
                assert!(
                    (bx - x).abs() < 1e-6 && (by - y).abs() < 1e-6,
                    "{topic} {step}"
                );
                assert!(up.abs() < 1e-6);
                let heading = f["heading"].as_f64().unwrap();
                assert!((0.0..std::f64::consts::TAU).contains(&heading));
            }
        }
        // The corners, counter-clockwise from the origin, at step 0.
        for (c, (x, y)) in [(0.0, 0.0), (200.0, 0.0), (200.0, 200.0), (0.0, 200.0)]
            .into_iter()
            .enumerate()
        {
            let topic = format!("/{}/outline/{c}", v.name);
            let ch = log
                .channels
                .iter()
                .position(|ch| ch.topic == topic)
                .unwrap();
            let ms: Vec<_> = log.messages.iter().filter(|m| m.channel == ch).collect();
            assert_eq!(ms.len(), 1);
            let f: Value = serde_json::from_slice(&ms[0].data).unwrap();
            let g = frame.to_geodetic(x, y);
            assert_eq!(f["latitude"].as_f64().unwrap(), g.lat);
            assert_eq!(f["longitude"].as_f64().unwrap(), g.lon);
        }
    }
}

#[test]
fn a_region_off_the_map_logs_no_fix() {
    let (r, bytes) = run(None);
    let log = read_log(&bytes, false).unwrap();
    assert!(!log.schemas.contains_key("foxglove.LocationFix"));
    assert!(log.channels.iter().all(|c| !c.topic.contains("/fix/")));
    assert!(r
        .variants
        .iter()
        .all(|v| !v.arrays.contains_key("trajectories_latlon")));
}

#[test]
fn an_origin_at_a_pole_or_past_the_date_line_is_refused_naming_the_key() {
    for (origin, key) in [
        ("{ lat = 90, lon = 0 }", "region.origin.lat"),
        ("{ lat = -95, lon = 0 }", "region.origin.lat"),
        ("{ lat = 10, lon = 181 }", "region.origin.lon"),
    ] {
        let out = common::coop_run(&[
            "validate",
            common::scenario("high_uncertainty_2.toml")
                .to_str()
                .unwrap(),
            "--set",
            &format!("region.origin={origin}"),
        ]);
        assert_eq!(out.status.code(), Some(2), "{origin}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(key), "{origin}: {err}");
    }
}
