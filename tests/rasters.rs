//! Priors from data (`map.prior = { file }`, `map.targets = { file }`): a
//! raster aligned with the grid gives exactly the map a polygon of the same
//! cells gives; files are read relative to the scenario file, and the
//! resolved scenario (a log's) names them absolutely, so it reruns from
//! anywhere; a missing, malformed, non-finite or out-of-range raster is
//! exit 2 naming the key and the file.

use crate::common;

use std::path::Path;

/// A 2-D float64 `.npy` file of `rows` x `cols` values.
fn npy(path: &Path, rows: usize, cols: usize, v: &[f64]) {
    let r = coop_core::map::raster::Raster {
        rows,
        cols,
        values: v.to_vec(),
    };
    std::fs::write(path, r.to_npy()).unwrap();
}

/// high_uncertainty_2 without its polygons and variants, plus `extra`.
fn scenario(extra: &str) -> String {
    let text = std::fs::read_to_string(common::scenario("high_uncertainty_2.toml")).unwrap();
    let mut out = Vec::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line.starts_with("[[map.polygons]]") || line.starts_with("[variants.");
        }
        if !skip {
            out.push(line);
        }
    }
    format!(
        "{}\n{extra}\n[variants.p]\nstrategy = \"planner\"\n",
        out.join("\n")
    )
}

fn final_json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["variants"].clone()
}

#[test]
fn an_aligned_raster_is_the_polygon_of_its_cells() {
    let dir = common::tempdir();
    // Certainty 1 over x in [40, 80), y in [60, 100): cells 40..80 x 60..100.
    let mut v = vec![0.0; 200 * 200];
    for r in 60..100 {
        for c in 40..80 {
            v[r * 200 + c] = 1.0;
        }
    }
    std::fs::create_dir(dir.path().join("data")).unwrap();
    npy(&dir.path().join("data/prior.npy"), 200, 200, &v);
    let raster = dir.path().join("raster.toml");
    std::fs::write(
        &raster,
        scenario("[map.prior]\nfile = \"data/prior.npy\"\n"),
    )
    .unwrap();
    let polygon = dir.path().join("polygon.toml");
    std::fs::write(
        &polygon,
        scenario("[[map.polygons]]\ncertainty = 1.0\nvertices = [[40, 60], [80, 60], [80, 100], [40, 100]]\n"),
    )
    .unwrap();
    // Run from another folder: the file is found beside the scenario.
    let run = |s: &Path, extra: &[&str]| {
        let mut args = vec!["run", s.to_str().unwrap(), "--steps", "40", "--json"];
        args.extend_from_slice(extra);
        common::coop()
            .args(&args)
            .current_dir("/")
            .output()
            .unwrap()
    };
    let a = final_json(&run(&raster, &[]));
    let b = final_json(&run(&polygon, &[]));
    assert_eq!(a, b);
    // Its log's stored scenario names the raster absolutely and reruns.
    let log = dir.path().join("r.mcap");
    let out = run(&raster, &["-o", log.to_str().unwrap()]);
    assert!(out.status.success());
    let stored = common::coop_run(&["inspect", "--scenario", log.to_str().unwrap()]);
    let text = String::from_utf8(stored.stdout).unwrap();
    let abs = dir.path().join("data/prior.npy");
    assert!(text.contains(&*abs.to_string_lossy()), "{text}");
    std::fs::create_dir(dir.path().join("elsewhere")).unwrap();
    let again = dir.path().join("elsewhere/again.toml");
    std::fs::write(&again, &text).unwrap();
    let c = final_json(&run(&again, &[]));
    assert_eq!(a, c);
}

#[test]
fn a_target_raster_gives_a_target_gain() {
    let dir = common::tempdir();
    let mut rows = Vec::new();
    for r in 0..20 {
        let row: Vec<String> = (0..20)
            .map(|c| {
                if (8..12).contains(&r) && (8..12).contains(&c) {
                    "0.9"
                } else {
                    "0"
                }
                .to_owned()
            })
            .collect();
        rows.push(row.join(","));
    }
    std::fs::write(dir.path().join("p.csv"), rows.join("\n")).unwrap();
    let s = dir.path().join("t.toml");
    std::fs::write(
        &s,
        scenario("[map.targets]\nfile = \"p.csv\"\ncell_size = 10.0\n"),
    )
    .unwrap();
    let v = final_json(&common::coop_run(&[
        "run",
        s.to_str().unwrap(),
        "--steps",
        "30",
        "--json",
    ]));
    let gain = v["p"]["final"]["target_gain_pct"].as_f64().unwrap();
    // The map starts at 1 - p: 0.1 over the 40 x 40 square the raster's
    // cells of 10 put it on (x and y in [80, 120)), 1 elsewhere.
    let read = coop_cli::input::file_reader(dir.path(), Vec::new());
    let text = std::fs::read_to_string(&s).unwrap();
    let loaded = coop_core::Scenario::load_from(&text, &[], &read).unwrap();
    let coop_core::Scenario::Search(o) = &loaded else {
        unreachable!()
    };
    use coop_core::map::SearchMap;
    let map = coop_core::search::SearchSim::new(o, "p", 0)
        .team_map()
        .values()
        .to_vec();
    for (i, &theta) in map.iter().enumerate() {
        let (x, y) = (i % 200, i / 200);
        let inside = (80..120).contains(&x) && (80..120).contains(&y);
        let want = if inside { 1.0 - 0.9 } else { 1.0 };
        assert!((theta - want).abs() < 1e-12, "cell ({x}, {y}): {theta}");
    }
    assert!((0.0..=100.0).contains(&gain), "{gain}");
    // Centres and a file at once are refused.
    std::fs::write(
        &s,
        scenario("[map.targets]\nfile = \"p.csv\"\ncenters = [[10, 10]]\n"),
    )
    .unwrap();
    common::assert_refused(&["validate", s.to_str().unwrap()], "not both");
}

#[test]
fn a_bad_raster_is_exit_2_naming_the_key_and_the_file() {
    let dir = common::tempdir();
    std::fs::write(dir.path().join("nan.csv"), "0,0.5\nnan,1\n").unwrap();
    std::fs::write(dir.path().join("big.csv"), "0,1.5\n").unwrap();
    std::fs::write(dir.path().join("ragged.csv"), "0,1\n0\n").unwrap();
    std::fs::write(dir.path().join("junk.npy"), "not a numpy file").unwrap();
    for (file, says) in [
        ("missing.npy", "No such file"),
        ("nan.csv", "non-finite"),
        ("big.csv", "values must be in [0, 1]"),
        ("ragged.csv", "line 2: 1 values"),
        ("junk.npy", "magic"),
    ] {
        let s = dir.path().join("s.toml");
        std::fs::write(&s, scenario(&format!("[map.prior]\nfile = \"{file}\"\n"))).unwrap();
        let out = common::coop_run(&["validate", s.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("map.prior.file"), "{file}: {err}");
        assert!(err.contains(file), "{file}: {err}");
        assert!(err.contains(says), "{file}: {err}");
        assert!(err.contains("line "), "{file}: the key's line: {err}");
        assert!(!err.contains("panicked"));
    }
    // Given as text (no file to be relative to), a raster is refused too.
    let text = scenario("[map.prior]\nfile = \"nan.csv\"\n");
    let e = coop_core::Scenario::load(&text, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("map.prior.file") && e.contains("reads no files"),
        "{e}"
    );
}

/// `targets.motion.field`: a current read from rasters. A field that is
/// the same everywhere gives exactly the run of that uniform current (the
/// world and the predicted beliefs alike), a field that differs over the
/// region gives another, and a missing part is exit 2 naming its key.
#[test]
fn a_current_field_from_rasters_drifts_the_targets_where_it_flows() {
    let dir = common::tempdir();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    // 20 x 20 cells of 10 units over the 200 x 200 region.
    npy(&dir.path().join("data/east.npy"), 20, 20, &[0.5; 400]);
    npy(&dir.path().join("data/north.npy"), 20, 20, &[0.25; 400]);
    let shear: Vec<f64> = (0..400)
        .map(|i| if i % 20 < 10 { 0.5 } else { -0.5 })
        .collect();
    npy(&dir.path().join("data/shear.npy"), 20, 20, &shear);
    let text = std::fs::read_to_string(common::scenario("search_engage.toml")).unwrap();
    let write = |name: &str, motion: &str| {
        let path = dir.path().join(name);
        let body = text.replace(
            "motion = { kind = \"static\" }",
            &format!("motion = {motion}\npredict = true"),
        );
        assert_ne!(body, text, "test setup: the motion line");
        std::fs::write(&path, body).unwrap();
        path
    };
    let field = |east: &str| {
        format!(
            "{{ kind = \"drift\", current = [0.0, 0.0], diffusion = 0.1, field = {{ east = {{ file = \"data/{east}.npy\", cell_size = 10.0 }}, north = {{ file = \"data/north.npy\", cell_size = 10.0 }} }} }}"
        )
    };
    let uniform = write(
        "uniform.toml",
        "{ kind = \"drift\", current = [0.5, 0.25], diffusion = 0.1 }",
    );
    let even = write("even.toml", &field("east"));
    let sheared = write("shear.toml", &field("shear"));
    let run = |s: &Path| {
        common::coop()
            .args(["run", s.to_str().unwrap(), "--steps", "150", "--json"])
            .output()
            .unwrap()
    };
    let (a, b, c) = (
        final_json(&run(&uniform)),
        final_json(&run(&even)),
        final_json(&run(&sheared)),
    );
    assert_eq!(a, b, "a field the same everywhere is that uniform current");
    assert_ne!(a, c, "a sheared field moves the targets otherwise");
    let missing = write("missing.toml", &field("nowhere"));
    common::assert_refused(
        &["validate", missing.to_str().unwrap()],
        "targets.motion.field.east.file",
    );
}
