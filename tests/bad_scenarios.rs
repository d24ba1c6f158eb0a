//! Bad input is refused before anything runs: exit code 2 and one message
//! per problem that names the key path (and the line where the key stands),
//! never a panic or a backtrace.

use crate::common;

use coop_core::Scenario;

/// Loads `text` and returns the first problem as (path, line, message).
fn first_problem(text: &str) -> (String, Option<usize>, String) {
    let e = Scenario::load(text, &[]).expect_err("the scenario must be refused");
    let p = &e.problems[0];
    (p.path.clone(), p.line, p.message.clone())
}

fn with(old: &str, new: &str) -> String {
    assert!(
        common::SMALL_SEARCH.contains(old),
        "test setup: `{old}` not in the base scenario"
    );
    common::SMALL_SEARCH.replacen(old, new, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

#[test]
fn the_base_scenario_is_valid() {
    Scenario::load(common::SMALL_SEARCH, &[]).unwrap();
}

#[test]
fn unknown_key_names_the_key_and_its_line() {
    let t = with(
        "learning_rate = 0.5",
        "learning_rate = 0.5\nlearning_rat = 0.5",
    );
    let (path, line, msg) = first_problem(&t);
    assert_eq!(path, "map.learning_rat");
    assert_eq!(line, Some(line_of(&t, "learning_rat =")));
    assert!(msg.contains("unknown field"), "{msg}");
}

#[test]
fn wrong_type_names_the_key_and_its_line() {
    let t = with("count = 3", "count = \"three\"");
    let (path, line, _) = first_problem(&t);
    assert_eq!(path, "vehicles.count");
    assert_eq!(line, Some(line_of(&t, "count = \"three\"")));
}

#[test]
fn missing_required_value_names_the_key() {
    let t = with("count = 3\n", "");
    let (path, _, msg) = first_problem(&t);
    assert_eq!(path, "vehicles.count");
    assert!(msg.contains("missing"), "{msg}");
    let t = common::SMALL_SEARCH.replacen("kind = \"search\"\n", "", 1);
    assert_eq!(first_problem(&t).0, "kind");
}

#[test]
fn impossible_values_name_their_keys_and_lines() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "[variants.cooperative]\nstrategy = \"planner\"",
            "[variants.cooperative]\nstrategy = \"planner\"\nweights = [1.5, -0.25, -0.25]",
            "variants.cooperative.weights[0]",
        ),
        (
            "[variants.cooperative]\nstrategy = \"planner\"",
            "[variants.cooperative]\nstrategy = \"planner\"\nweights = [0.5, 0.5, 0.5]",
            "variants.cooperative.weights",
        ),
        ("count = 3", "count = 3\nspeed = 0.0", "vehicles.speed"),
        ("count = 3", "count = 3\nspeed = -2", "vehicles.speed"),
        ("count = 3", "count = 3\nheadings = 0", "vehicles.headings"),
        ("[comms]\nperiod = 5", "[comms]\nperiod = 0", "comms.period"),
        ("steps = 60", "steps = 0", "steps"),
        ("steps = 60", "steps = 1000000000", "steps"),
        (
            "height = 50.0",
            "height = 50.0\ncell_size = 0.001",
            "region.cell_size",
        ),
        (
            "count = 3",
            "count = 3\nturn_limit_deg = 180",
            "vehicles.turn_limit_deg",
        ),
        (
            "vertices = [[5, 5], [20, 5], [12, 20]]",
            "vertices = [[5, 5], [20, 5]]",
            "map.polygons[0].vertices",
        ),
        (
            "[10.0, 30.0, 0.0]",
            "[100.0, 30.0, 0.0]",
            "vehicles.start[0]",
        ),
        ("width = 60.0", "width = 0.0", "region.width"),
        ("height = 50.0", "height = nan", "region.height"),
        (
            "learning_rate = 0.5",
            "learning_rate = inf",
            "map.learning_rate",
        ),
        ("loss = 0.2", "loss = 1.5", "comms.loss"),
        ("loss = 0.2", "loss = 0.2\nrelay = 17", "comms.relay"),
        ("loss = 0.2", "loss = 0.2\nresync = 2000000", "comms.resync"),
        // Too many numbers are an error, not cut short.
        (
            "[10.0, 30.0, 0.0]",
            "[10.0, 30.0, 0.0, 7.0]",
            "vehicles.start",
        ),
        (
            "vertices = [[5, 5], [20, 5], [12, 20]]",
            "vertices = [[5, 5], [20, 5, 1], [12, 20]]",
            "map.polygons[0].vertices",
        ),
        // A million lanes across 60 units at most (the zamboni pattern).
        ("count = 3", "count = 3\nswath = 1e-300", "vehicles.swath"),
        (
            "certainty = 1.0",
            "certainty = 2.0",
            "map.polygons[0].certainty",
        ),
    ];
    // A polygon of 10 001 vertices (filling would test each cell against each).
    let circle: Vec<String> = (0..10_001)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 10_001.0;
            format!("[{}, {}]", 30.0 + 10.0 * a.cos(), 25.0 + 10.0 * a.sin())
        })
        .collect();
    let big = format!("vertices = [{}]", circle.join(", "));
    let cases: Vec<(&str, &str, &str)> = cases
        .iter()
        .copied()
        .chain([(
            "vertices = [[5, 5], [20, 5], [12, 20]]",
            big.as_str(),
            "map.polygons[0].vertices",
        )])
        .collect();
    for (old, new, key) in &cases {
        let t = with(old, new);
        let (path, line, msg) = first_problem(&t);
        assert_eq!(&path, key, "for `{new}`: {msg}");
        assert!(line.is_some(), "no line for `{key}`");
    }
    // q = 0 with an explicit planner table.
    let t = format!("{}\n[planner]\nlookahead = 0\n", common::SMALL_SEARCH);
    let (path, line, _) = first_problem(&t);
    assert_eq!(path, "planner.lookahead");
    assert_eq!(line, Some(line_of(&t, "lookahead = 0")));
}

#[test]
fn one_bad_value_gives_one_message() {
    // A wrong region used to fail every start pose and the swath as well.
    for (old, new, key) in [
        ("width = 60.0", "width = nan", "region.width"),
        ("width = 60.0", "width = 0.0", "region.width"),
        ("width = 60.0", "width = 1e308", "region.width"),
        (
            "delay_jitter = 3",
            "delay_jitter = 1000001",
            "comms.delay_jitter",
        ),
    ] {
        let e = coop_core::Scenario::load(&with(old, new), &[]).unwrap_err();
        let paths: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(paths, [key], "for `{new}`");
    }
}

#[test]
fn dense_maps_beyond_the_memory_cap_are_refused_naming_the_count() {
    // 8000 x 6000 cells, three vehicles with their own maps (a decaying map
    // on a lossy channel): with prefix sums for the planner, 7 values per
    // cell exceed 2^28.
    let o = |extra: &[(&str, &str)]| {
        let v: Vec<(String, String)> = [
            ("region.width", "8000"),
            ("region.height", "6000"),
            ("comms.loss", "0.1"),
            ("map.decay", "0.001"),
        ]
        .iter()
        .chain(extra)
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        v
    };
    let e = Scenario::load(common::SMALL_SEARCH, &o(&[])).expect_err("over the cap");
    let p = e
        .problems
        .iter()
        .find(|p| p.path == "vehicles.count")
        .expect("the count is named");
    assert!(p.message.contains("prefix sums"), "{}", p.message);
    // Without a planner variant the same maps fit (4 values per cell).
    let baselines = o(&[("variants.cooperative.strategy", "\"zamboni\"")]);
    Scenario::load(common::SMALL_SEARCH, &baselines).expect("within the cap without prefix sums");
    // Without decay the ledger holds the lossy run's knowledge: no cap.
    Scenario::load(common::SMALL_SEARCH, &o(&[("map.decay", "0.0")]))
        .expect("the ledger needs no map per vehicle");
    // A range limit, however large, still keeps per-vehicle maps of a
    // decaying map (only its absence, with no loss or jitter, shares one).
    let ranged = o(&[("comms.loss", "0.0"), ("comms.range", "1e9")]);
    assert!(
        Scenario::load(common::SMALL_SEARCH, &ranged).is_err(),
        "a range limit keeps per-vehicle maps"
    );
}

#[test]
fn toml_syntax_errors_give_the_line() {
    let t = with("count = 3", "count = = 3");
    let (_, line, msg) = first_problem(&t);
    assert_eq!(line, Some(line_of(&t, "count = = 3")));
    assert!(msg.contains("TOML"), "{msg}");
}

#[test]
fn unknown_strategy_and_kind_are_named() {
    let t = with("strategy = \"zamboni\"", "strategy = \"spiral\"");
    assert_eq!(first_problem(&t).0, "variants.standard.strategy");
    let t = with("kind = \"search\"", "kind = \"flock\"");
    assert_eq!(first_problem(&t).0, "kind");
    // A kind of the wrong type is not a missing one.
    let t = with("kind = \"search\"", "kind = 3");
    let (path, line, msg) = first_problem(&t);
    assert_eq!(
        (path.as_str(), line),
        ("kind", Some(line_of(&t, "kind = 3")))
    );
    assert!(msg.contains("must be the string"), "{msg}");
    // A variant name is a topic prefix in the log and a column of the
    // table: not empty, no `/`, white space or control characters.
    for bad in [
        "\"\"",
        "\"a b\"",
        "\"x/y\"",
        "\"a\\nb\"",
        "\"a\\tb\"",
        "\"a\\u0007\"",
    ] {
        let t = with("[variants.cooperative]", &format!("[variants.{bad}]"));
        let (path, _, msg) = first_problem(&t);
        assert!(path.starts_with("variants."), "{bad}: {path}");
        assert!(msg.contains("variant name"), "{bad}: {msg}");
        let shown = Scenario::load(&t, &[]).unwrap_err().to_string();
        assert_eq!(
            shown.lines().count(),
            1,
            "{bad}: one problem, one line: {shown}"
        );
    }
}

#[test]
fn bad_overrides_are_named_as_overrides() {
    let o = vec![("vehicles.speed".to_owned(), "-1".to_owned())];
    let e = Scenario::load(common::SMALL_SEARCH, &o).unwrap_err();
    assert_eq!(e.problems[0].path, "vehicles.speed");
    assert!(e.problems[0].from_override);
    let o = vec![("vehicles.sped".to_owned(), "3".to_owned())];
    let e = Scenario::load(common::SMALL_SEARCH, &o).unwrap_err();
    assert_eq!(e.problems[0].path, "vehicles.sped");
    // A value begun as TOML must be TOML, not quietly a string.
    let o = vec![("planner.weights".to_owned(), "[0.2, 0.3, 0.5".to_owned())];
    let e = Scenario::load(common::SMALL_SEARCH, &o).unwrap_err();
    assert_eq!(e.problems[0].path, "planner.weights");
    assert!(e.problems[0].message.contains("not a TOML value"), "{e}");
    // A bare word still is one.
    let o = vec![(
        "variants.cooperative.strategy".to_owned(),
        "random".to_owned(),
    )];
    assert!(Scenario::load(common::SMALL_SEARCH, &o).is_ok());
}

#[test]
fn the_cli_refuses_bad_files_with_exit_code_2() {
    let dir = common::tempdir();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, with("count = 3", "count = 3\nspeeed = 2")).unwrap();
    let b = bad.to_str().unwrap();
    common::assert_refused(&["run", b], "vehicles.speeed");
    common::assert_refused(&["validate", b], "line ");
    let o = common::coop_run(&["run", b]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "one message: {err}");

    let missing = dir.path().join("missing.toml");
    common::assert_refused(&["run", missing.to_str().unwrap()], "cannot read scenario");
    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "  \n").unwrap();
    common::assert_refused(&["run", empty.to_str().unwrap()], "empty");
    common::assert_refused(
        &["run", dir.path().to_str().unwrap()],
        "cannot read scenario",
    );
    let binary = dir.path().join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x01]).unwrap();
    common::assert_refused(&["run", binary.to_str().unwrap()], "cannot read scenario");

    let good = common::scenario("low_uncertainty.toml");
    let g = good.to_str().unwrap();
    common::assert_refused(&["run", g, "--set", "vehicles.speed=0"], "vehicles.speed");
    common::assert_refused(&["run", g, "--set", "nonsense"], "--set");
    common::assert_refused(&["run", g, "--steps", "0"], "steps");
    common::assert_refused(&["run", g, "--steps", "1000000000"], "steps");
    common::assert_refused(&["run", g, "--threads", "100000"], "threads");
    common::assert_refused(
        &["sweep", g, "--steps", "1000000000", "--seeds", "0..2"],
        "steps",
    );
    common::assert_refused(
        &["run", g, "-o", "/nonexistent-dir/x.mcap"],
        "does not exist",
    );
    common::assert_refused(&["inspect", missing.to_str().unwrap()], "cannot read");
    common::assert_refused(&["inspect", g], "");
}

#[test]
fn overrides_say_they_came_from_set_and_suggest_the_key_meant() {
    let s = common::scenario("low_uncertainty.toml");
    let s = s.to_str().unwrap();
    common::assert_refused(
        &["validate", s, "--set", "plannr.lookahead=2"],
        "--set plannr.lookahead: unknown field `plannr`",
    );
    common::assert_refused(
        &["validate", s, "--set", "plannr.lookahead=2"],
        "did you mean `planner`?",
    );
    common::assert_refused(
        &["run", s, "--set", "planner.lookahed=2"],
        "did you mean `planner.lookahead`?",
    );
    common::assert_refused(
        &[
            "validate",
            s,
            "--set",
            "variants.cooperative.strategy=planer",
        ],
        "did you mean `planner`?",
    );
    // 10 000 segments: refused at once, naming the override, no abort.
    let deep = format!("{}=1", vec!["a"; 10_000].join("."));
    common::assert_refused(
        &["validate", s, "--set", &deep],
        "a key path has at most 16 parts",
    );
    // Numbers index into arrays.
    let o = common::coop_run(&[
        "run",
        s,
        "--steps",
        "2",
        "--json",
        "--set",
        "vehicles.start.0=[30.0, 30.0, 45.0]",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::assert_refused(
        &["validate", s, "--set", "vehicles.start.5=[1, 2, 0]"],
        "has 5 entries",
    );
}

#[test]
fn start_layouts_are_checked_key_by_key() {
    let base = common::SMALL_SEARCH.replace(
        "start = [[10.0, 30.0, 0.0], [20.0, 25.0, 90.0], [30.0, 40.0, 180.0]]",
        "start = []",
    );
    let key_of = |layout: &str, start: &str| {
        let t = base.replace("start = []", &format!("start = {start}\nlayout = {layout}"));
        let e = Scenario::load(&t, &[]).expect_err(layout);
        let paths: Vec<String> = e.problems.iter().map(|p| p.path.clone()).collect();
        paths
    };
    let line = "{ kind = \"line\", from = [0, 0], to = [10, 0], heading_deg = 0 }";
    assert_eq!(key_of(line, "[[1.0, 1.0, 0.0]]"), ["vehicles.layout"]);
    assert_eq!(
        key_of(
            "{ kind = \"line\", from = [0, 0], to = [100, 0], heading_deg = 0 }",
            "[]"
        ),
        ["vehicles.layout.to"]
    );
    assert_eq!(
        key_of("{ kind = \"random\", polygon = [[0, 0], [5, 5]] }", "[]"),
        ["vehicles.layout.polygon"]
    );
    assert_eq!(
        key_of(
            "{ kind = \"random\", polygon = [[0, 0], [5, 5], [10, 10]] }",
            "[]"
        ),
        ["vehicles.layout.polygon"],
        "no area"
    );
    assert_eq!(
        key_of(
            "{ kind = \"grid\", region = [10, 10, 5, 20], heading_deg = 0 }",
            "[]"
        ),
        ["vehicles.layout.region"]
    );
    let spiral = key_of("{ kind = \"spiral\" }", "[]");
    assert_eq!(spiral.len(), 1);
    assert!(spiral[0].starts_with("vehicles.layout"), "{spiral:?}");
    // Neither listed nor generated.
    let e = Scenario::load(&base, &[]).expect_err("no starts");
    assert_eq!(e.problems[0].path, "vehicles.start");
}

#[test]
fn every_problem_of_a_file_is_reported_in_one_run() {
    // Two typos and a wrong type: all three, each with its key and line (only
    // the first was named).
    let dir = common::tempdir();
    let f = dir.path().join("three.toml");
    let text = std::fs::read_to_string(common::scenario("low_uncertainty.toml"))
        .unwrap()
        .replacen("lookahead = 3", "lookahed = 3", 1)
        .replacen("swath = ", "swat = ", 1)
        .replacen("turn_limit_deg = 15.0", "turn_limit_deg = \"wide\"", 1);
    std::fs::write(&f, &text).unwrap();
    let o = common::coop_run(&["validate", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    for (key, needle) in [
        ("vehicles.turn_limit_deg", "turn_limit_deg = \"wide\""),
        ("vehicles.swat", "swat = "),
        ("planner.lookahed", "lookahed = 3"),
    ] {
        let line = text.lines().position(|l| l.contains(needle)).unwrap() + 1;
        assert!(
            lines
                .iter()
                .any(|l| l.contains(&format!("line {line}: {key}"))),
            "{key} at line {line}: {err}"
        );
    }
    assert!(err.contains("expected a number"), "{err}");
    assert!(!err.contains("f64"), "{err}");
}

#[test]
fn a_bad_irregular_region_names_its_key_and_line() {
    // The base region is 60 x 50; each case replaces `height = 50.0` with
    // the region keys it gives.
    let at = |extra: &str| with("height = 50.0", &format!("height = 50.0\n{extra}"));
    for (extra, key, says) in [
        (
            "boundary = [[0, 0], [60, 0], [0, 50], [60, 50]]",
            "region.boundary",
            "not a simple polygon",
        ),
        ("boundary = [[0, 0], [60, 0]]", "region.boundary", "at least 3 vertices"),
        (
            "boundary = [[0, 0], [70, 0], [0, 50]]",
            "region.boundary[1]",
            "outside the region",
        ),
        (
            "boundary = [[0, 0], [30, 0], [60, 0]]",
            "region.boundary",
            "not a simple polygon",
        ),
        (
            "boundary = [[0, 0], [60, 0], [60, 50], [0, 50]]\nholes = [[[50, 10], [70, 10], [60, 20]]]",
            "region.holes[0][1]",
            "outside the region",
        ),
        (
            "boundary = [[0, 0], [40, 0], [40, 50], [0, 50]]\nholes = [[[35, 10], [45, 10], [40, 20]]]",
            "region.holes[0]",
            "must lie inside region.boundary",
        ),
        (
            "holes = [[[40, 10], [50, 10], [50, 20], [40, 20]], [[45, 15], [55, 15], [55, 25]]]",
            "region.holes[1]",
            "overlaps region.holes[0]",
        ),
        (
            "holes = [[[5, 25], [15, 25], [15, 35], [5, 35]]]",
            "vehicles.start[0]",
            "in a hole",
        ),
        (
            "boundary = [[20, 20], [59, 20], [59, 49], [20, 49]]",
            "vehicles.start[0]",
            "outside region.boundary",
        ),
        (
            "boundary = [[0.1, 0.1], [0.4, 0.1], [0.2, 0.4]]",
            "region.boundary",
            "holds no cell centre",
        ),
    ] {
        let t = at(extra);
        let (path, line, message) = first_problem(&t);
        assert_eq!(path, key, "{extra}: {message}");
        assert!(message.contains(says), "{extra}: {message}");
        let first = key.split('[').next().unwrap().rsplit('.').next().unwrap();
        let needle = format!("{first} =");
        if let Some(line) = line {
            assert!(
                t.lines().nth(line - 1).unwrap().contains(&needle),
                "{extra}: line {line} is not the `{needle}` line"
            );
        }
    }
    // An RBF map or a decaying one cannot hold the cells outside.
    let t = with("learning_rate = 0.5", "learning_rate = 0.5\nkind = \"rbf\"");
    let t = t.replace(
        "height = 50.0",
        "height = 50.0\nholes = [[[40, 10], [50, 10], [50, 20]]]",
    );
    let (path, _, message) = first_problem(&t);
    assert_eq!(path, "region.holes");
    assert!(message.contains("map.kind"), "{message}");
}
