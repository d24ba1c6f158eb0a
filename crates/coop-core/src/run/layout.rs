//! A Foxglove layout for a scenario's logs: one 3D panel that shows every
//! variant side by side (the frames [`super::foxglove::frame_offsets`]
//! places in the root frame, with each variant's vehicles, trails, plans
//! and search map, or its swarm), and plot panels of the variants' metrics
//! over time, one line per variant. Import it in Foxglove with Layouts >
//! Import from file; it refers to topics by name, so it fits every log of
//! the scenario (any seed or step count) and of any scenario whose variants
//! have the same names.
//!
//! The JSON is the layout file Foxglove exports (`configById`, `layout`,
//! `globalVariables`, `userNodes`, `playbackConfig`), with panel ids of the
//! form `TYPE!name`.

use serde_json::{json, Map, Value};

use crate::map::GridGeometry;
use crate::record::foxglove::{frame_offsets, root_frame};
use crate::scenario::Scenario;

/// A Foxglove message path for `field` of `topic`: the topic as is where
/// it is plain (`/a_b-1/metrics`), quoted otherwise.
fn path(topic: &str, field: &str) -> String {
    let plain = topic
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '_' | '-'));
    if plain {
        format!("{topic}.{field}")
    } else {
        let quoted = topic.replace('\\', "\\\\").replace('"', "\\\"");
        format!("\"{quoted}\".{field}")
    }
}

/// A plot panel of `field` of every variant's `/VARIANT/metrics`.
fn plot(title: &str, names: &[String], field: &str) -> Value {
    let paths: Vec<Value> = names
        .iter()
        .map(|n| {
            json!({
                "value": path(&format!("/{n}/metrics"), field),
                "label": n,
                "enabled": true,
                "timestampMethod": "receiveTime",
            })
        })
        .collect();
    json!({
        "title": title,
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": true,
        "isSynced": true,
        "xAxisVal": "timestamp",
        "sidebarDimension": 240,
    })
}

/// The Foxglove layout for `scenario`'s logs.
pub fn foxglove_layout(scenario: &Scenario) -> Value {
    let names = scenario.variant_names();
    let mut topics = Map::new();
    let mut plots: Vec<(String, Value)> = Vec::new();
    // The scenes' extent in the root frame, for the camera: search regions
    // side by side, or (swarms, whose extent the run decides) the origin.
    let (center, extent) = match scenario {
        Scenario::Search(o) => {
            let g = GridGeometry::new(o.region.width, o.region.height, o.region.cell_size);
            let (w, h) = (g.cols as f64 * g.cell, g.rows as f64 * g.cell);
            let offsets = frame_offsets(&vec![Some([0.0, 0.0, w, h]); names.len()]);
            let right = offsets.last().map_or(w, |o| o[0] + w);
            for n in &names {
                topics.insert(format!("/{n}/agents"), json!({"visible": true}));
                topics.insert(
                    format!("/{n}/search_map"),
                    json!({
                        "visible": true,
                        "colorField": "certainty",
                        "colorMode": "colormap",
                        "colorMap": "turbo",
                        "minValue": 0,
                        "maxValue": 255,
                    }),
                );
                if o.targets.is_some() {
                    topics.insert(format!("/{n}/targets"), json!({"visible": true}));
                    // Off at first: it would hide the search map beneath it.
                    topics.insert(
                        format!("/{n}/target_map"),
                        json!({
                            "visible": false,
                            "colorField": "target_probability",
                            "colorMode": "colormap",
                            "colorMap": "turbo",
                            "minValue": 0,
                            "maxValue": 255,
                        }),
                    );
                }
            }
            plots.push((
                "Plot!uncertainty".into(),
                plot("Uncertainty (%)", &names, "uncertainty_pct"),
            ));
            if o.map.targets.is_some() {
                plots.push((
                    "Plot!target_gain".into(),
                    plot("Target gain (%)", &names, "target_gain_pct"),
                ));
            }
            plots.push((
                "Plot!overlap".into(),
                plot("Overlap (%)", &names, "overlap_pct"),
            ));
            if o.targets.is_some() {
                plots.push((
                    "Plot!targets_detected".into(),
                    plot("Targets detected", &names, "targets_detected"),
                ));
                plots.push((
                    "Plot!targets_engaged".into(),
                    plot("Targets engaged", &names, "targets_engaged"),
                ));
            }
            ([right / 2.0, h / 2.0], right.max(h))
        }
        Scenario::Swarm(o) => {
            for n in &names {
                topics.insert(format!("/{n}/swarm"), json!({"visible": true}));
            }
            plots.push(("Plot!V".into(), plot("V(t)", &names, "V")));
            plots.push((
                "Plot!max_error".into(),
                plot("Largest error", &names, "max_error"),
            ));
            let d = o.swarm.comfortable_distance;
            ([0.0, 0.0], 30.0 * d * names.len().max(1) as f64)
        }
    };
    let three_d = json!({
        "cameraState": {
            "perspective": true,
            "distance": extent,
            "phi": 30.0,
            "thetaOffset": 0.0,
            "target": [0.0, 0.0, 0.0],
            "targetOffset": [center[0], center[1], 0.0],
            "targetOrientation": [0.0, 0.0, 0.0, 1.0],
            "fovy": 45.0,
            "near": 0.01 * extent,
            "far": 20.0 * extent,
        },
        "followMode": "follow-none",
        "followTf": root_frame(&names),
        "scene": {},
        "transforms": {},
        "topics": topics,
        "layers": {},
    });
    let mut config = Map::new();
    config.insert("3D!scene".into(), three_d);
    // On the Earth: a Map panel over the region's centre, as wide as it,
    // drawing every vehicle's fixes (its default: every LocationFix topic).
    let map = match scenario {
        Scenario::Search(o) => o.region.origin.map(|g| {
            let (w, h) = (o.region.width, o.region.height);
            let c = g.frame().to_geodetic(w / 2.0, h / 2.0);
            // Web-map zoom z shows 40 075 km cos(lat) / 2^z across 256 px;
            // about 4 such tiles across the panel.
            let across = 4.0 * w.max(h);
            let zoom = (40_075_016.0 * c.lat.to_radians().cos() / across)
                .log2()
                .clamp(1.0, 20.0)
                .floor();
            json!({
                "center": {"lat": c.lat, "lon": c.lon},
                "zoomLevel": zoom,
                "layer": "map",
                "disabledTopics": [],
                "followTopic": "",
            })
        }),
        Scenario::Swarm(_) => None,
    };
    let scene = match map {
        Some(m) => {
            config.insert("map!geo".into(), m);
            json!({"first": "3D!scene", "second": "map!geo", "direction": "column", "splitPercentage": 60})
        }
        None => json!("3D!scene"),
    };
    // The plots stack in a column, halves split in turn.
    let mut column: Option<Value> = None;
    for (id, _) in plots.iter().rev() {
        column = Some(match column {
            None => json!(id),
            Some(below) => json!({"first": id, "second": below, "direction": "column"}),
        });
    }
    for (id, p) in plots {
        config.insert(id, p);
    }
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {
            "first": scene,
            "second": column.unwrap_or(json!("3D!scene")),
            "direction": "row",
            "splitPercentage": 62,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_with_odd_characters_are_quoted() {
        assert_eq!(path("/a_b-1/metrics", "V"), "/a_b-1/metrics.V");
        assert_eq!(path("/a.b/metrics", "V"), "\"/a.b/metrics\".V");
        assert_eq!(path("/a\"b/metrics", "V"), "\"/a\\\"b/metrics\".V");
    }

    #[test]
    fn a_region_on_the_earth_gets_a_map_panel_over_its_centre() {
        let text = "kind = \"search\"\nsteps = 5\n[region]\nwidth = 2000.0\nheight = 1000.0\n\
             [vehicles]\ncount = 1\nstart = [[5.0, 5.0, 0.0]]\n\
             [variants.one]\nstrategy = \"random\"\n";
        let off = foxglove_layout(&Scenario::load(text, &[]).unwrap());
        assert!(off["configById"].get("map!geo").is_none());
        assert_eq!(off["layout"]["first"], "3D!scene");
        let set = [(
            "region.origin".to_owned(),
            "{ lat = 60.0, lon = 10.0 }".to_owned(),
        )];
        let on = foxglove_layout(&Scenario::load(text, &set).unwrap());
        let m = &on["configById"]["map!geo"];
        // The centre is 1000 m east and 500 m north of the origin.
        let (lat, lon) = (
            m["center"]["lat"].as_f64().unwrap(),
            m["center"]["lon"].as_f64().unwrap(),
        );
        assert!((lat - (60.0 + 500.0 / 111_412.0)).abs() < 1e-5, "{lat}");
        assert!((lon - (10.0 + 1000.0 / 55_800.0)).abs() < 1e-4, "{lon}");
        // Four region widths, 8 km, at 60 degrees north: 40 075 km cos 60 /
        // 8 km is 2^11.3, so zoom 11.
        assert_eq!(m["zoomLevel"], 11.0);
        assert_eq!(on["layout"]["first"]["second"], "map!geo");
    }

    #[test]
    fn the_layout_shows_every_variant_and_refers_only_to_its_panels() {
        let s = Scenario::load(
            "kind = \"search\"\nsteps = 5\n[region]\nwidth = 50.0\nheight = 30.0\n\
             [vehicles]\ncount = 1\nstart = [[5.0, 5.0, 0.0]]\n\
             [variants.one]\nstrategy = \"random\"\n[variants.two]\nstrategy = \"random\"\n",
            &[],
        )
        .unwrap();
        let l = foxglove_layout(&s);
        let topics = &l["configById"]["3D!scene"]["topics"];
        for n in ["one", "two"] {
            assert_eq!(topics[format!("/{n}/agents")]["visible"], true);
            assert_eq!(topics[format!("/{n}/search_map")]["visible"], true);
        }
        let paths: Vec<&str> = l["configById"]["Plot!uncertainty"]["paths"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["value"].as_str().unwrap())
            .collect();
        assert_eq!(
            paths,
            [
                "/one/metrics.uncertainty_pct",
                "/two/metrics.uncertainty_pct"
            ]
        );
        // No targets: no target gain plot.
        assert!(l["configById"].get("Plot!target_gain").is_none());
        // Every panel the tree names is configured, and every configured
        // panel is in the tree.
        fn leaves<'a>(v: &'a Value, out: &mut Vec<&'a str>) {
            match v {
                Value::String(s) => out.push(s),
                _ => {
                    leaves(&v["first"], out);
                    leaves(&v["second"], out);
                }
            }
        }
        let mut named = Vec::new();
        leaves(&l["layout"], &mut named);
        named.sort_unstable();
        let mut configured: Vec<&str> = l["configById"]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        configured.sort_unstable();
        assert_eq!(named, configured);
        // The camera looks at the middle of the two regions side by side
        // (50 wide, 5 apart: 0..105).
        let offset = &l["configById"]["3D!scene"]["cameraState"]["targetOffset"];
        assert_eq!(offset[0], 52.5);
        assert_eq!(offset[1], 15.0);
    }
}
