//! Arrays rebuilt from a coop log's messages: the inverse of the frames
//! that `search/frames.rs` and `swarm/frames.rs` encode, read in one
//! streaming pass with nothing but the decoded numbers kept.
//!
//! - search `trajectories` (N, K, 2) and `headings` (N, K) from each step's
//!   `/VARIANT/agents` scene: positions exact, headings from the logged
//!   quaternion;
//! - `maps` (G, rows, cols), `map_steps` (G) and `final_map` from every
//!   `/VARIANT/search_map` grid, which stores certainty as 8-bit values
//!   (kept as bytes here; [`Grids::to_array`] gives certainty within 1/255
//!   of the run's);
//! - swarm `positions` (N, K, min(M, 3)) and `position_steps` (K) from each
//!   `/VARIANT/swarm` scene, exact.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

use base64::Engine;
use serde::Deserialize;

use super::mcap::{read_log_with, LogContents, LogError};
use super::Array;

#[derive(Deserialize)]
struct Scene<'a> {
    #[serde(default, borrow)]
    entities: Vec<Entity<'a>>,
}

#[derive(Deserialize)]
struct Entity<'a> {
    #[serde(borrow)]
    id: Cow<'a, str>,
    #[serde(default)]
    arrows: Vec<Primitive>,
    #[serde(default)]
    spheres: Vec<Primitive>,
    #[serde(default, borrow)]
    metadata: Vec<KeyValue<'a>>,
}

#[derive(Deserialize)]
struct KeyValue<'a> {
    #[serde(borrow)]
    key: Cow<'a, str>,
    #[serde(borrow)]
    value: Cow<'a, str>,
}

impl Entity<'_> {
    /// The number under metadata `key`.
    fn number(&self, key: &str) -> Option<f64> {
        self.metadata
            .iter()
            .find(|m| m.key == key)
            .and_then(|m| m.value.parse().ok())
    }
}

/// One `/targets` scene: each real target (index, x, y, priority, the step
/// it was first reported at or -1), and every engagement so far (step,
/// vehicle, cell, target or -1).
#[derive(Clone, Debug, Default, PartialEq)]
struct TargetScene {
    time: u64,
    targets: Vec<(usize, [f64; 4])>,
    engagements: Vec<(usize, [f64; 4])>,
}

#[derive(Deserialize)]
struct Primitive {
    pose: Pose,
}

#[derive(Deserialize)]
struct Pose {
    position: Xyz,
    orientation: Quaternion,
}

#[derive(Deserialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize)]
struct Quaternion {
    z: f64,
    w: f64,
}

#[derive(Deserialize)]
struct GridMessage<'a> {
    column_count: usize,
    #[serde(borrow)]
    data: Cow<'a, str>,
}

/// One vehicle or member drawn in one scene: its index and position (and
/// a vehicle's heading).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Drawn {
    index: usize,
    xyz: [f64; 3],
    heading: f64,
}

/// A variant's map grids, as the log stores them: one byte a cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grids {
    /// Rows of each grid.
    pub rows: usize,
    /// Columns of each grid.
    pub cols: usize,
    /// Each grid's log time, ns.
    pub times: Vec<u64>,
    /// Every grid's cells, row-major, one after the other.
    pub bytes: Vec<u8>,
}

impl Grids {
    /// How many grids.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Certainty in [0, 1], shape (grids, rows, cols).
    pub fn to_array(&self) -> Array {
        Array {
            shape: vec![self.len(), self.rows, self.cols],
            data: self.bytes.iter().map(|&b| f64::from(b) / 255.0).collect(),
        }
    }

    /// The last grid, shape (rows, cols).
    pub fn last(&self) -> Option<Array> {
        let cells = self.rows * self.cols;
        let start = self.bytes.len().checked_sub(cells).filter(|_| cells > 0)?;
        Some(Array {
            shape: vec![self.rows, self.cols],
            data: self.bytes[start..]
                .iter()
                .map(|&b| f64::from(b) / 255.0)
                .collect(),
        })
    }

    /// The step of each grid, for a log whose step 0 is at `start_ns`
    /// ([`LogContents::log_start_ns`]) and whose steps are `dt_ns` apart.
    pub fn steps(&self, start_ns: u64, dt_ns: u64) -> Array {
        Array {
            shape: vec![self.len()],
            data: steps_of(&self.times, start_ns, dt_ns),
        }
    }
}

fn steps_of(times: &[u64], start_ns: u64, dt_ns: u64) -> Vec<f64> {
    times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            t.saturating_sub(start_ns)
                .checked_div(dt_ns)
                .unwrap_or(i as u64) as f64
        })
        .collect()
}

/// What one variant's messages hold.
#[derive(Clone, Debug, Default)]
pub struct Decoded {
    /// Each `/agents` scene's vehicles.
    agents: Vec<Vec<Drawn>>,
    /// Each `/swarm` scene's members, and its log time.
    swarm: Vec<Vec<Drawn>>,
    swarm_times: Vec<u64>,
    /// The `/search_map` grids.
    pub grids: Grids,
    /// The `/targets` scenes, in log order.
    targets: Vec<TargetScene>,
}

impl Decoded {
    /// `trajectories` (n, K, 2) and `headings` (n, K), NaN where a vehicle
    /// is not drawn; `None` without `/agents` messages.
    pub fn trajectories(&self, n: usize) -> Option<(Array, Array)> {
        if self.agents.is_empty() {
            return None;
        }
        let k = self.agents.len();
        let mut traj = vec![f64::NAN; n * k * 2];
        let mut head = vec![f64::NAN; n * k];
        for (t, scene) in self.agents.iter().enumerate() {
            for d in scene.iter().filter(|d| d.index < n) {
                let at = d.index * k + t;
                traj[2 * at] = d.xyz[0];
                traj[2 * at + 1] = d.xyz[1];
                head[at] = d.heading;
            }
        }
        Some((
            Array {
                shape: vec![n, k, 2],
                data: traj,
            },
            Array {
                shape: vec![n, k],
                data: head,
            },
        ))
    }

    /// `positions` (n, K, min(m, 3)) and `position_steps` (K), NaN where a
    /// member is not drawn; `None` without `/swarm` messages. Steps count
    /// from `start_ns` in steps of `dt_ns`, as in [`Grids::steps`].
    pub fn positions(
        &self,
        n: usize,
        m: usize,
        start_ns: u64,
        dt_ns: u64,
    ) -> Option<(Array, Array)> {
        if self.swarm.is_empty() {
            return None;
        }
        let k = self.swarm.len();
        let shown = m.min(3);
        let mut pos = vec![f64::NAN; n * k * shown];
        for (t, scene) in self.swarm.iter().enumerate() {
            for d in scene.iter().filter(|d| d.index < n) {
                let at = (d.index * k + t) * shown;
                pos[at..at + shown].copy_from_slice(&d.xyz[..shown]);
            }
        }
        Some((
            Array {
                shape: vec![n, k, shown],
                data: pos,
            },
            Array {
                shape: vec![k],
                data: steps_of(&self.swarm_times, start_ns, dt_ns),
            },
        ))
    }
}

impl Decoded {
    /// The target arrays of a search log with targets: `target_tracks`
    /// (targets x K x 2, K = the `/agents` scenes, each position held from
    /// the `/targets` scene that last drew it: targets are logged when they
    /// move or change), `target_priority`, `target_detected_step` and
    /// `engagements`, as a run gives them; empty without `/targets`.
    pub fn target_arrays(&self, start_ns: u64, dt_ns: u64) -> Vec<(&'static str, Array)> {
        if self.targets.is_empty() {
            return Vec::new();
        }
        // A scene updates the entities it names; the others stay as the
        // scenes before drew them (the first scene, and each while targets
        // move, names every target).
        let count = self
            .targets
            .iter()
            .flat_map(|s| s.targets.iter().map(|t| t.0 + 1))
            .max()
            .unwrap_or(0);
        let k = self.agents.len().max(1);
        let mut tracks = vec![f64::NAN; count * k * 2];
        let mut state: Vec<Option<[f64; 4]>> = vec![None; count];
        let mut engaged: BTreeMap<usize, [f64; 4]> = BTreeMap::new();
        let mut scenes = self.targets.iter().peekable();
        for step in 0..k {
            while let Some(s) = scenes.peek() {
                let at = s
                    .time
                    .saturating_sub(start_ns)
                    .checked_div(dt_ns)
                    .unwrap_or(0);
                if at as usize > step {
                    break;
                }
                s.apply(&mut state, &mut engaged);
                scenes.next();
            }
            for (j, t) in state.iter().enumerate() {
                if let Some(t) = t {
                    let at = (j * k + step) * 2;
                    tracks[at] = t[0];
                    tracks[at + 1] = t[1];
                }
            }
        }
        // Scenes after the last step (none in coop's logs) still count.
        scenes.for_each(|s| s.apply(&mut state, &mut engaged));
        let mut priority = vec![f64::NAN; count];
        let mut detected = vec![-1.0; count];
        for (j, t) in state.iter().enumerate() {
            if let Some(t) = t {
                priority[j] = t[2];
                detected[j] = t[3];
            }
        }
        let engagements: Vec<(usize, [f64; 4])> = engaged.into_iter().collect();
        vec![
            (
                "target_tracks",
                Array {
                    shape: vec![count, k, 2],
                    data: tracks,
                },
            ),
            (
                "target_priority",
                Array {
                    shape: vec![count],
                    data: priority,
                },
            ),
            (
                "target_detected_step",
                Array {
                    shape: vec![count],
                    data: detected,
                },
            ),
            (
                "engagements",
                Array {
                    shape: vec![engagements.len(), 4],
                    data: engagements.iter().flat_map(|e| e.1).collect(),
                },
            ),
        ]
    }
}

impl TargetScene {
    /// Draws this scene over what the scenes before it drew: each target it
    /// names, and each engagement, by index.
    fn apply(&self, state: &mut [Option<[f64; 4]>], engaged: &mut BTreeMap<usize, [f64; 4]>) {
        for (j, t) in &self.targets {
            state[*j] = Some(*t);
        }
        for (i, e) in &self.engagements {
            engaged.insert(*i, *e);
        }
    }
}

/// One `/targets` message as a [`TargetScene`].
fn target_scene(data: &[u8], topic: &str, time: u64) -> Result<TargetScene, LogError> {
    let scene = scene_of(data, topic)?;
    let mut out = TargetScene {
        time,
        ..TargetScene::default()
    };
    let bad = || LogError::NotCoop(format!("bad {topic} message: a target without its numbers"));
    for e in &scene.entities {
        if let Some(j) = index_of(&e.id, "target/") {
            let p = &e.spheres.first().ok_or_else(bad)?.pose.position;
            let priority = e.number("priority").ok_or_else(bad)?;
            let reported = e.number("reported_at").unwrap_or(-1.0);
            out.targets.push((j, [p.x, p.y, priority, reported]));
        } else if let Some(i) = index_of(&e.id, "engagement/") {
            let num = |k: &str| e.number(k).ok_or_else(bad);
            let target = e.number("target").unwrap_or(-1.0);
            out.engagements
                .push((i, [num("step")?, num("vehicle")?, num("cell")?, target]));
        }
    }
    Ok(out)
}

/// The index of an entity `PREFIX{i}` (`vehicle/3`, `member/1`).
fn index_of(id: &str, prefix: &str) -> Option<usize> {
    id.strip_prefix(prefix)?.parse().ok()
}

fn scene_of<'a>(data: &'a [u8], topic: &str) -> Result<Scene<'a>, LogError> {
    serde_json::from_slice(data).map_err(|e| LogError::NotCoop(format!("bad {topic} message: {e}")))
}

/// A cursor over one message's bytes, for [`scan_agents`].
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    /// Skips `lit`, which must come next.
    fn expect(&mut self, lit: &[u8]) -> Option<()> {
        self.b
            .get(self.at..)?
            .starts_with(lit)
            .then(|| self.at += lit.len())
    }

    /// A JSON number, up to the next `,` or `}`.
    fn num(&mut self) -> Option<f64> {
        let rest = self.b.get(self.at..)?;
        let len = rest.iter().position(|&c| c == b',' || c == b'}')?;
        self.at += len;
        std::str::from_utf8(&rest[..len]).ok()?.parse().ok()
    }
}

/// The fast path for coop's own `/agents` scenes, which are mostly lines
/// and texts this reader does not need: each entity `"id":"vehicle/N"` and
/// the pose of its first arrow, found by byte search in the field order
/// the encoder writes (`search/frames.rs`). `None` when a message does not
/// read that way; the caller then parses it in full.
fn scan_agents(data: &[u8]) -> Option<Vec<Drawn>> {
    use memchr::memmem;
    const ID: &[u8] = b"\"id\":\"";
    const ARROWS: &[u8] = b"\"arrows\":[";
    const POSITION: &[u8] = b"{\"pose\":{\"position\":{\"x\":";
    if !data.starts_with(b"{\"deletions\":[],\"entities\":[") {
        return None;
    }
    let ids: Vec<usize> = memmem::find_iter(data, ID).collect();
    let mut out = Vec::new();
    for (k, &start) in ids.iter().enumerate() {
        let end = ids.get(k + 1).copied().unwrap_or(data.len());
        let entity = &data[start + ID.len()..end];
        let close = memchr::memchr(b'"', entity)?;
        let Some(index) = std::str::from_utf8(&entity[..close])
            .ok()?
            .strip_prefix("vehicle/")
        else {
            continue;
        };
        let index: usize = index.parse().ok()?;
        let arrows = memmem::find(entity, ARROWS)? + ARROWS.len();
        if entity.get(arrows) == Some(&b']') {
            continue;
        }
        let mut c = Cursor {
            b: entity,
            at: arrows,
        };
        c.expect(POSITION)?;
        let x = c.num()?;
        c.expect(b",\"y\":")?;
        let y = c.num()?;
        c.expect(b",\"z\":")?;
        let z = c.num()?;
        c.expect(b"},\"orientation\":{\"x\":")?;
        c.num()?;
        c.expect(b",\"y\":")?;
        c.num()?;
        c.expect(b",\"z\":")?;
        let qz = c.num()?;
        c.expect(b",\"w\":")?;
        let qw = c.num()?;
        c.expect(b"}")?;
        out.push(Drawn {
            index,
            xyz: [x, y, z],
            heading: crate::geom::wrap_angle(2.0 * qz.atan2(qw)),
        });
    }
    Some(out)
}

/// The fast path for coop's own `/search_map` grids: the column count and
/// the base64 cells, which the encoder writes last (`record/foxglove.rs`),
/// found without scanning the string twice. `None` when a message does not
/// read that way.
fn scan_grid(data: &[u8]) -> Option<(usize, Cow<'_, [u8]>)> {
    use memchr::memmem;
    const COLUMNS: &[u8] = b"\"column_count\":";
    const DATA: &[u8] = b",\"data\":\"";
    let at = memmem::find(data, COLUMNS)? + COLUMNS.len();
    let mut c = Cursor { b: data, at };
    let columns = c.num()?;
    let start = memmem::rfind(data, DATA)? + DATA.len();
    let cells = data.get(start..)?.strip_suffix(b"\"}")?;
    // A base64 string has no escapes; anything else is for the full parser.
    if memchr::memchr(b'\\', cells).is_some() || columns.fract() != 0.0 || columns < 0.0 {
        return None;
    }
    Some((columns as usize, Cow::Borrowed(cells)))
}

fn parse_agents(data: &[u8], topic: &str) -> Result<Vec<Drawn>, LogError> {
    let scene = scene_of(data, topic)?;
    Ok(scene
        .entities
        .iter()
        .filter_map(|e| {
            let index = index_of(&e.id, "vehicle/")?;
            let p = &e.arrows.first()?.pose;
            let heading = crate::geom::wrap_angle(2.0 * p.orientation.z.atan2(p.orientation.w));
            Some(Drawn {
                index,
                xyz: [p.position.x, p.position.y, p.position.z],
                heading,
            })
        })
        .collect())
}

fn decode_one(
    d: &mut Decoded,
    topic: &str,
    suffix: &str,
    log_time: u64,
    data: &[u8],
) -> Result<(), LogError> {
    match suffix {
        "agents" => {
            let drawn = match scan_agents(data) {
                Some(d) => d,
                None => parse_agents(data, topic)?,
            };
            d.agents.push(drawn);
        }
        "swarm" => {
            let scene = scene_of(data, topic)?;
            let drawn = scene
                .entities
                .iter()
                .filter_map(|e| {
                    // Members are numbered from 1 in the log.
                    let index = index_of(&e.id, "member/")?.checked_sub(1)?;
                    let p = &e.spheres.first()?.pose;
                    Some(Drawn {
                        index,
                        xyz: [p.position.x, p.position.y, p.position.z],
                        heading: f64::NAN,
                    })
                })
                .collect();
            d.swarm.push(drawn);
            d.swarm_times.push(log_time);
        }
        "targets" => d.targets.push(target_scene(data, topic, log_time)?),
        "search_map" => {
            let (c, cells) = match scan_grid(data) {
                Some((c, cells)) => (c, cells),
                None => {
                    let g: GridMessage<'_> = serde_json::from_slice(data)
                        .map_err(|e| LogError::NotCoop(format!("bad {topic} message: {e}")))?;
                    (g.column_count, Cow::Owned(g.data.into_owned().into_bytes()))
                }
            };
            let before = d.grids.bytes.len();
            base64::engine::general_purpose::STANDARD
                .decode_vec(&*cells, &mut d.grids.bytes)
                .map_err(|e| LogError::NotCoop(format!("bad {topic} grid data: {e}")))?;
            let cells = d.grids.bytes.len() - before;
            let fits = c > 0 && cells % c == 0;
            let same = d.grids.is_empty() || (c, cells / c.max(1)) == (d.grids.cols, d.grids.rows);
            if !fits || !same {
                return Err(LogError::NotCoop(format!(
                    "bad {topic} grid: {c} columns, {cells} cells"
                )));
            }
            d.grids.cols = c;
            d.grids.rows = cells / c;
            d.grids.times.push(log_time);
        }
        _ => {}
    }
    Ok(())
}

/// Reads a log and decodes its variants' messages in one pass, by variant
/// name. Nothing else of the messages is kept. `cancel` stops it with
/// [`LogError::Interrupted`].
pub fn read_arrays(
    bytes: &[u8],
    cancel: Option<&AtomicBool>,
) -> Result<(LogContents, BTreeMap<String, Decoded>), LogError> {
    let mut out: BTreeMap<String, Decoded> = BTreeMap::new();
    let contents = read_log_with(bytes, cancel, |m| {
        let topic = m.topic;
        let Some((variant, suffix)) = topic.strip_prefix('/').and_then(|t| t.rsplit_once('/'))
        else {
            return Ok(());
        };
        if !matches!(suffix, "agents" | "swarm" | "search_map" | "targets") {
            return Ok(());
        }
        let d = match out.get_mut(variant) {
            Some(d) => d,
            None => out.entry(variant.to_owned()).or_default(),
        };
        decode_one(d, topic, suffix, m.log_time, m.data)
    })?;
    Ok((contents, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::mcap::write_log;
    use crate::{run, RunOptions, Scenario};

    const SEARCH: &str = r#"
kind = "search"
steps = 12
[region]
width = 40.0
height = 30.0
[map.targets]
centers = [[20.0, 15.0]]
[vehicles]
count = 2
start = [[5.0, 5.0, 0.0], [30.0, 20.0, 90.0]]
[record]
map_every = 4
[variants.a]
strategy = "planner"
[variants.b]
strategy = "random"
"#;

    fn logged(text: &str) -> (crate::record::RunResult, Vec<u8>) {
        logged_scenario(&Scenario::load(text, &[]).unwrap())
    }

    fn logged_scenario(s: &Scenario) -> (crate::record::RunResult, Vec<u8>) {
        let r = run(
            s,
            &RunOptions {
                log: true,
                ..Default::default()
            },
        )
        .unwrap();
        let mut bytes = std::io::Cursor::new(Vec::new());
        write_log(&mut bytes, &r).unwrap();
        (r, bytes.into_inner())
    }

    #[test]
    fn search_arrays_round_trip_through_the_log() {
        let (r, bytes) = logged(SEARCH);
        let (contents, decoded) = read_arrays(&bytes, None).unwrap();
        assert!(contents.messages.is_empty(), "messages are not kept");
        let start = contents.log_start_ns();
        assert_eq!(start, crate::record::foxglove::LOG_START_NS);
        for v in &r.variants {
            let d = &decoded[&v.name];
            let (traj, head) = d.trajectories(2).unwrap();
            assert_eq!(
                traj, v.arrays["trajectories"],
                "{}: positions are exact",
                v.name
            );
            let want = &v.arrays["headings"];
            assert_eq!(head.shape, want.shape);
            for (a, b) in head.data.iter().zip(&want.data) {
                assert!((a - b).abs() < 1e-9, "{}: heading {a} vs {b}", v.name);
            }
            // Grids every 4 steps, 0..=12, within 1/255 of the final map.
            assert_eq!(
                d.grids.steps(start, 1_000_000_000).data,
                [0.0, 4.0, 8.0, 12.0]
            );
            let last = d.grids.last().unwrap();
            let want = &v.arrays["final_map"];
            assert_eq!(last.shape, want.shape);
            let worst = last
                .data
                .iter()
                .zip(&want.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 0.5 / 255.0 + 1e-12, "{}: {worst}", v.name);
            assert_eq!(d.grids.to_array().shape, [4, want.shape[0], want.shape[1]]);
        }
    }

    #[test]
    fn swarm_positions_round_trip_through_the_log() {
        let text =
            "kind = \"swarm\"\nsteps = 6\n[swarm]\nmembers = 4\ndimensions = 2\n[variants.a]\n";
        let (r, bytes) = logged(text);
        let (contents, decoded) = read_arrays(&bytes, None).unwrap();
        let v = &r.variants[0];
        let (pos, steps) = decoded["a"]
            .positions(4, 2, contents.log_start_ns(), 1_000_000_000)
            .unwrap();
        assert_eq!(pos.shape[0..1], [4]);
        assert_eq!(steps.shape, [pos.shape[1]]);
        // The log draws every logged step of the run's positions exactly.
        let want = &v.arrays["positions"];
        assert_eq!(want.shape[0], 4);
        assert_eq!(pos.shape[2], want.shape[2]);
        let k = want.shape[1];
        for (j, &s) in steps.data.iter().enumerate() {
            let s = s as usize;
            for i in 0..4 {
                for c in 0..2 {
                    let got = pos.data[(i * pos.shape[1] + j) * 2 + c];
                    let exp = want.data[(i * k + s) * want.shape[2] + c];
                    assert_eq!(got, exp, "member {i} step {s} axis {c}");
                }
            }
        }
    }

    #[test]
    fn the_fast_scan_reads_what_the_full_parse_reads() {
        for name in ["high_uncertainty_2.toml", "low_uncertainty.toml"] {
            let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(path).unwrap();
            let s = Scenario::load(&text, &[("steps".into(), "30".into())]).unwrap();
            let (r, bytes) = logged_scenario(&s);
            let mut scanned = 0;
            read_log_with(&bytes, None, |m| {
                if m.topic.ends_with("/agents") {
                    let fast = scan_agents(m.data).expect("coop's own scenes take the fast path");
                    assert!(!fast.is_empty());
                    assert_eq!(fast, parse_agents(m.data, m.topic).unwrap(), "{}", m.topic);
                    scanned += 1;
                }
                if m.topic.ends_with("/search_map") {
                    let (c, cells) =
                        scan_grid(m.data).expect("coop's own grids take the fast path");
                    let g: GridMessage<'_> = serde_json::from_slice(m.data).unwrap();
                    assert_eq!((c, &*cells), (g.column_count, g.data.as_bytes()));
                }
                Ok(())
            })
            .unwrap();
            assert_eq!(scanned, 31 * r.variants.len(), "{name}");
        }
        // Anything else goes the long way.
        assert_eq!(scan_agents(b"{\"entities\":[]}"), None);
        let odd = br#"{"deletions":[],"entities":[{"id":"vehicle/0","arrows":[{"pose":{"orientation":{"x":0,"y":0,"z":0,"w":1},"position":{"x":1,"y":2,"z":3}}}]}]}"#;
        assert_eq!(scan_agents(odd), None);
        assert_eq!(
            parse_agents(odd, "/a/agents").unwrap()[0].xyz,
            [1.0, 2.0, 3.0]
        );
    }

    #[test]
    fn a_cancelled_read_stops() {
        let (_, bytes) = logged(SEARCH);
        let cancel = AtomicBool::new(true);
        assert!(matches!(
            read_arrays(&bytes, Some(&cancel)),
            Err(LogError::Interrupted)
        ));
    }
}
