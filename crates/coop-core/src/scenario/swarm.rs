//! Validation of a swarm scenario (section 5): every impossible value is
//! reported by its key path. The options themselves, with their defaults,
//! are `swarm::options` and the swarm modules; they are re-exported here.
//!
//! Lengths are in one unit of the scenario's choosing (the comfortable
//! distance d is 1 by default); time is counted in time indices t.

use super::error::Checker;
use crate::swarm::initial;
use crate::swarm::leader::LeaderPath;
use crate::swarm::space::dist;
use crate::swarm::stepfn::{StepFnError, StepFunction};
use crate::swarm::topology::Topology;

pub use crate::swarm::formation::FormationShape;
pub use crate::swarm::initial::Generator;
pub use crate::swarm::leader::{LeaderMotion, LeaderOptions};
pub use crate::swarm::options::{
    FormationOptions, InitialOptions, MemberOptions, RecordOptions, SwarmOptions, TopologyOptions,
    VariantOptions,
};
pub use crate::swarm::schedule::AsynchronyMode;
pub use crate::swarm::stepfn::StepKind;
pub use crate::swarm::topology::TopologyShape;

/// Most members a scenario may have.
pub const MAX_MEMBERS: u32 = 1000;
/// Most dimensions a scenario may have.
pub const MAX_DIMENSIONS: u32 = 16;
/// Largest partial-asynchronism bound B.
pub const MAX_BOUND: u64 = 1_000_000;
/// Largest length or coordinate, so that squared distances stay finite.
pub const MAX_LENGTH: f64 = 1e12;

fn check_vector(c: &mut Checker, path: &str, v: &[f64], m: usize) -> bool {
    if v.len() != m {
        c.fail(
            path,
            format!("needs {m} numbers, one per dimension (got {})", v.len()),
        );
        return false;
    }
    if !v.iter().all(|x| x.is_finite()) {
        c.fail(path, format!("must be finite numbers (got {v:?})"));
        return false;
    }
    if v.iter().any(|x| x.abs() > MAX_LENGTH) {
        c.fail(
            path,
            format!("coordinates must be within +-{MAX_LENGTH:e} (got {v:?})"),
        );
        return false;
    }
    true
}

/// `value` must be finite, > 0 and at most [`MAX_LENGTH`]; returns whether it is.
fn length(c: &mut Checker, path: &str, value: f64) -> bool {
    if !positive(c, path, value) {
        return false;
    }
    if value > MAX_LENGTH {
        c.fail(path, format!("must be <= {MAX_LENGTH:e} (got {value})"));
        return false;
    }
    true
}

/// `value` must be finite and > 0; returns whether it is.
fn positive(c: &mut Checker, path: &str, value: f64) -> bool {
    if !c.finite(path, value) {
        return false;
    }
    if value <= 0.0 {
        c.fail(path, format!("must be > 0 (got {value})"));
        return false;
    }
    true
}

/// A key that only means something in another mode must not be given.
fn only_for(c: &mut Checker, path: &str, given: bool, applies: bool, when: &str) -> bool {
    if given && !applies {
        c.fail(path, format!("only applies to {when}"));
        return false;
    }
    true
}

impl SwarmOptions {
    /// Checks every value; each problem names its key path.
    pub fn check(&self, c: &mut Checker) {
        c.at_least_one("steps", self.steps);
        if self.steps > super::search::MAX_STEPS {
            c.fail(
                "steps",
                format!(
                    "must be <= {} (got {})",
                    super::search::MAX_STEPS,
                    self.steps
                ),
            );
        }
        let s = &self.swarm;
        let (n, m) = (s.members as usize, s.dimensions as usize);
        let n_ok = (2..=MAX_MEMBERS).contains(&s.members);
        let m_ok = (1..=MAX_DIMENSIONS).contains(&s.dimensions);
        let body_ok = self.check_body(c);
        let topo = if n_ok {
            self.build_topology()
                .map_err(|e| {
                    let path = match e.index() {
                        Some(i) => format!("topology.parents[{i}]"),
                        None => "topology.parents".to_owned(),
                    };
                    c.fail(path, e.to_string());
                })
                .ok()
        } else {
            None
        };
        let leader_ok = m_ok && self.check_leader(c, m);
        let initial_ok = n_ok && m_ok && self.check_initial(c, n, m);
        if let (Some(topo), true, true, true) = (&topo, body_ok, leader_ok, initial_ok) {
            self.check_layout(c, topo, m);
        }
        c.at_least_one("record.every", self.record.every);
        c.variant_names(self.variants.keys());
        for (name, v) in &self.variants {
            check_variant(c, &format!("variants.{name}"), v);
        }
    }

    /// The `[swarm]` table; whether the layout can be checked against it.
    fn check_body(&self, c: &mut Checker) -> bool {
        let s = &self.swarm;
        let mut ok = true;
        if !(2..=MAX_MEMBERS).contains(&s.members) {
            c.fail(
                "swarm.members",
                format!("N must be in 2..={MAX_MEMBERS} (got {})", s.members),
            );
            ok = false;
        }
        if !(1..=MAX_DIMENSIONS).contains(&s.dimensions) {
            c.fail(
                "swarm.dimensions",
                format!("M must be in 1..={MAX_DIMENSIONS} (got {})", s.dimensions),
            );
            ok = false;
        }
        let (w, eps, d) = (s.radius, s.sensor_range, s.comfortable_distance);
        let w_ok = length(c, "swarm.radius", w);
        let eps_ok = c.finite("swarm.sensor_range", eps);
        if eps_ok && w_ok && eps <= w {
            c.fail(
                "swarm.sensor_range",
                format!("epsilon must be > the radius w = {w} (got {eps})"),
            );
            ok = false;
        }
        let d_ok = length(c, "swarm.comfortable_distance", d);
        if d_ok && eps_ok && d <= eps {
            c.fail(
                "swarm.comfortable_distance",
                format!("d must be > the sensor range epsilon = {eps} (got {d})"),
            );
            ok = false;
        } else if d_ok && w_ok && d <= 2.0 * w {
            c.fail(
                "swarm.comfortable_distance",
                format!(
                    "d must be > 2w = {}, or members at the comfortable distance overlap (got {d})",
                    2.0 * w
                ),
            );
            ok = false;
        }
        ok &= w_ok && eps_ok && d_ok;
        ok &= length(c, "swarm.tolerance", s.tolerance);
        if positive(c, "swarm.dt", s.dt) && s.dt > 1e6 {
            c.fail("swarm.dt", format!("must be <= 1e6 seconds (got {})", s.dt));
        }
        ok
    }

    /// The `[leader]` table; whether it is usable.
    fn check_leader(&self, c: &mut Checker, m: usize) -> bool {
        let l = &self.leader;
        let mut ok = only_for(
            c,
            "leader.velocity",
            l.velocity.is_some(),
            l.motion == LeaderMotion::Velocity,
            "motion = \"velocity\"",
        );
        ok &= only_for(
            c,
            "leader.waypoints",
            l.waypoints.is_some(),
            l.motion == LeaderMotion::Waypoints,
            "motion = \"waypoints\"",
        );
        ok &= length(c, "leader.speed", l.speed);
        match l.motion {
            LeaderMotion::Stationary => {}
            LeaderMotion::Velocity => match &l.velocity {
                None => {
                    c.fail("leader.velocity", "motion = \"velocity\" needs `velocity`");
                    ok = false;
                }
                Some(v) => {
                    if !check_vector(c, "leader.velocity", v, m) {
                        ok = false;
                    } else if v.iter().all(|x| *x == 0.0) {
                        c.fail(
                            "leader.velocity",
                            "must not be zero (use motion = \"stationary\")",
                        );
                        ok = false;
                    }
                }
            },
            LeaderMotion::Waypoints => match &l.waypoints {
                None => {
                    c.fail(
                        "leader.waypoints",
                        "motion = \"waypoints\" needs `waypoints`",
                    );
                    ok = false;
                }
                Some(w) if w.is_empty() || w.len() > 100_000 => {
                    c.fail(
                        "leader.waypoints",
                        format!("needs 1 to 100000 waypoints (got {})", w.len()),
                    );
                    ok = false;
                }
                Some(w) => {
                    for (i, p) in w.iter().enumerate() {
                        ok &= check_vector(c, &format!("leader.waypoints[{i}]"), p, m);
                    }
                }
            },
        }
        ok
    }

    /// The `[initial]` table; whether it is usable.
    fn check_initial(&self, c: &mut Checker, n: usize, m: usize) -> bool {
        let i = &self.initial;
        let walk = i.generator == Generator::Walk;
        let mut ok = only_for(
            c,
            "initial.positions",
            i.positions.is_some(),
            !walk,
            "generator = \"given\"",
        );
        ok &= only_for(
            c,
            "initial.origin",
            i.origin.is_some(),
            walk,
            "generator = \"walk\"",
        );
        let [lo, hi] = i.spacing;
        if !(lo.is_finite() && hi.is_finite()) {
            c.fail(
                "initial.spacing",
                format!("must be finite numbers (got {:?})", i.spacing),
            );
            ok = false;
        } else if lo <= 1.0 {
            c.fail(
                "initial.spacing[0]",
                format!("steps must be longer than d: min must be > 1 (got {lo})"),
            );
            ok = false;
        } else if hi < lo || hi > 1e6 {
            c.fail(
                "initial.spacing[1]",
                format!("max must be in [min = {lo}, 1e6] (got {hi})"),
            );
            ok = false;
        }
        let spread = i.spread_deg;
        if !c.finite("initial.spread_deg", spread) {
            ok = false;
        } else if !(0.0..=60.0).contains(&spread) {
            c.fail(
                "initial.spread_deg",
                format!("must be in [0, 60] degrees (got {spread})"),
            );
            ok = false;
        }
        if let Some(o) = &i.origin {
            ok &= check_vector(c, "initial.origin", o, m);
        }
        if walk {
            return ok;
        }
        let Some(p) = &i.positions else {
            c.fail(
                "initial.positions",
                "generator = \"given\" needs `positions`, one per member",
            );
            return false;
        };
        if p.len() != n {
            c.fail(
                "initial.positions",
                format!(
                    "needs one position per member: {n} members, {} positions",
                    p.len()
                ),
            );
            return false;
        }
        for (k, q) in p.iter().enumerate() {
            ok &= check_vector(c, &format!("initial.positions[{k}]"), q, m);
        }
        if !ok {
            return false;
        }
        let d = self.swarm.comfortable_distance;
        for b in 1..n {
            for a in 0..b {
                let s = dist(&p[a], &p[b]);
                if s <= d {
                    c.fail(
                        format!("initial.positions[{b}]"),
                        format!(
                            "member {} starts {s} from member {}, not more than d = {d} \
                             (section 5 starts every pair more than d apart)",
                            b + 1,
                            a + 1
                        ),
                    );
                    return false;
                }
            }
        }
        true
    }

    /// The key that fixes the topology's shape: `parents` for a tree.
    fn topology_key(&self) -> &'static str {
        match self.topology.shape {
            TopologyShape::Tree => "topology.parents",
            _ => "topology.shape",
        }
    }

    /// That the formation, or the walk, can place this topology.
    fn check_layout(&self, c: &mut Checker, topo: &Topology, m: usize) {
        let s = &self.swarm;
        match self.build_formation(topo) {
            Some(Err(e)) => {
                if self.formation_heading().is_none() {
                    c.fail(
                        "formation.heading",
                        "needed when the leader does not move: there is no direction of travel to trail",
                    );
                } else if e.key().is_empty() {
                    c.fail("formation", e.to_string());
                } else {
                    c.fail(format!("formation.{}", e.key()), e.to_string());
                }
            }
            Some(Ok(_)) => {}
            None if LeaderPath::new(&self.leader).is_mobile() && topo.max_children() > 1 => {
                c.fail(
                    self.topology_key(),
                    "with a moving leader and no formation every member's followers are dragged \
                     into line behind it, where they meet: use a line topology or a [formation]",
                );
            }
            None if self.initial.generator == Generator::Walk => {
                let mobile = LeaderPath::new(&self.leader).is_mobile();
                let spread = self.initial.spread_deg.to_radians();
                let d = s.comfortable_distance;
                if let Err(e) = initial::check(topo, m, d, s.radius, spread, mobile) {
                    c.fail(self.topology_key(), e.to_string());
                }
            }
            None => {}
        }
    }
}

fn check_variant(c: &mut Checker, base: &str, v: &VariantOptions) {
    if let Err(e) = StepFunction::new(v.step, v.beta, v.eta, v.gain) {
        let key = match e {
            StepFnError::Beta(_) => "beta",
            StepFnError::Eta(_) => "eta",
            StepFnError::Gain { .. } => "gain",
            StepFnError::Inequality { .. } if v.gain.is_some() => "gain",
            StepFnError::Inequality { .. } => "beta",
        };
        c.fail(format!("{base}.{key}"), e.to_string());
    }
    if !(1..=MAX_BOUND).contains(&v.bound) {
        c.fail(
            format!("{base}.bound"),
            format!("B must be in 1..={MAX_BOUND} (got {})", v.bound),
        );
    }
    if v.eta.is_finite() && v.eta > MAX_LENGTH {
        c.fail(
            format!("{base}.eta"),
            format!("must be <= {MAX_LENGTH:e} (got {})", v.eta),
        );
    }
    let a = v.delay_scale;
    if positive(c, &format!("{base}.delay_scale"), a) && a > 1e6 {
        c.fail(
            format!("{base}.delay_scale"),
            format!("must be <= 1e6 (got {a})"),
        );
    }
}

#[cfg(test)]
mod tests {
    use crate::Scenario;

    #[test]
    fn resolved_toml_loads_back_to_the_same_scenario() {
        let text = r#"
kind = "swarm"
steps = 20
[swarm]
members = 5
dimensions = 3
[topology]
shape = "tree"
parents = [1, 1, 2, 3]
[leader]
motion = "waypoints"
waypoints = [[5.0, 0.0, 0.0]]
[formation]
shape = "v"
plane = [0.0, 0.0, 1.0]
[variants.a]
gain = 0.9
[variants.b]
step = "g_a"
asynchrony = "total"
"#;
        let a = Scenario::load(text, &[]).unwrap();
        let resolved = a.resolved_toml();
        let b = Scenario::load(&resolved, &[]).unwrap();
        assert_eq!(resolved, b.resolved_toml());
        assert!(resolved.contains("spread_deg = 20.0"), "{resolved}");
        assert!(resolved.contains("delay_scale = 1.0"), "{resolved}");
    }

    #[test]
    fn too_many_steps_are_refused_at_load_naming_the_key_and_line() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/swarm_async.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let at = text.lines().position(|l| l.starts_with("steps =")).unwrap();
        let text = text
            .lines()
            .map(|l| {
                if l.starts_with("steps =") {
                    "steps = 100000001"
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let e = Scenario::load(&text, &[]).unwrap_err();
        assert_eq!(e.problems[0].path, "steps");
        assert_eq!(e.problems[0].line, Some(at + 1));
    }

    #[test]
    fn the_shipped_swarm_scenarios_load() {
        for f in ["swarm_async.toml", "swarm_formation.toml"] {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/").to_owned() + f;
            let text = std::fs::read_to_string(&path).unwrap();
            let s = Scenario::load(&text, &[]).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(s.kind(), "swarm");
        }
    }
}
