//! What an environment is built with (`EnvConfig`, the reward, what to do
//! with infeasible actions) and why it refuses a call (`EnvError`).

use super::*;

/// What the team is rewarded for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reward {
    /// The step's reduction of the team's uncertainty, percentage points.
    Uncertainty,
    /// The step's gain in target probability found, percentage points.
    TargetGain,
}

impl Reward {
    /// `uncertainty` or `target_gain`.
    pub fn name(self) -> &'static str {
        match self {
            Reward::Uncertainty => "uncertainty",
            Reward::TargetGain => "target_gain",
        }
    }
}

/// What a masked (infeasible) candidate given as an action does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Infeasible {
    /// The vehicle flies the feasible candidate nearest in turn to it
    /// (ties to the smaller turn, then the earlier index): any action in
    /// `Discrete(m)` is a move, as samplers that ignore the mask expect.
    Nearest,
    /// The step is refused, naming the agent.
    Error,
}

/// The parts of an observation a step computes and writes (`observe=`):
/// the candidates' cost terms and the planner's choice are most of a
/// step's cost and are computed only when asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Observe {
    /// The rotated map patch (`map`).
    pub map: bool,
    /// The pose (`pose`).
    pub pose: bool,
    /// The known others (`others`, `others_mask`).
    pub others: bool,
    /// The candidates' cost terms (`raw_terms`, `terms`).
    pub terms: bool,
    /// The feasible candidates (`action_mask`).
    pub action_mask: bool,
    /// The planner's choice (`planner_action`, from the terms).
    pub planner_action: bool,
}

impl Observe {
    /// Every part, by the name `observe=` gives it, in the observation's
    /// order.
    pub const NAMES: &'static [&'static str] = &[
        "map",
        "pose",
        "others",
        "terms",
        "action_mask",
        "planner_action",
    ];

    /// Every part: the default.
    pub const ALL: Observe = Observe {
        map: true,
        pose: true,
        others: true,
        terms: true,
        action_mask: true,
        planner_action: true,
    };

    /// The parts named in `names` (each of [`Observe::NAMES`]), or the
    /// first unknown name.
    pub fn from_names<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Self, String> {
        let mut o = Observe {
            map: false,
            pose: false,
            others: false,
            terms: false,
            action_mask: false,
            planner_action: false,
        };
        for name in names {
            match name {
                "map" => o.map = true,
                "pose" => o.pose = true,
                "others" => o.others = true,
                "terms" => o.terms = true,
                "action_mask" => o.action_mask = true,
                "planner_action" => o.planner_action = true,
                other => {
                    return Err(format!(
                        "`observe`: unknown part {other:?}; the parts are {}",
                        Self::NAMES.join(", ")
                    ))
                }
            }
        }
        Ok(o)
    }

    /// Whether the candidates' terms must be computed (for themselves or
    /// for the planner's choice).
    pub fn needs_terms(self) -> bool {
        self.terms || self.planner_action
    }
}

/// How an environment is built: its observations, reward and episodes.
#[derive(Clone, Debug)]
pub struct EnvConfig {
    /// Cells per side of the map patch (P).
    pub patch: usize,
    /// Metres between patch cells.
    pub patch_cell: f64,
    /// Rows of `others` (K).
    pub max_others: usize,
    /// Only plan points within this distance (metres) are observed.
    pub others_range: f64,
    /// What the team is rewarded for.
    pub reward: Reward,
    /// What an infeasible candidate given as an action does.
    pub infeasible: Infeasible,
    /// Per vehicle: a built-in strategy that moves it (it takes no
    /// actions), or `None` for a vehicle that learns.
    pub strategies: Vec<Option<Strategy>>,
    /// Steps per episode.
    pub steps: u64,
    /// Where each episode's MCAP log goes, if anywhere.
    pub log_dir: Option<PathBuf>,
    /// The parts each step observes.
    pub observe: Observe,
}

/// Patch side by default: the and the benchmark's 11 x 11.
pub const DEFAULT_PATCH: usize = 11;
/// The largest patch side (a 255 x 255 patch per vehicle is already 260 kB).
pub const MAX_PATCH: usize = 255;

impl EnvConfig {
    /// The defaults for `o`: an 11 x 11 patch at the map's resolution, every
    /// other vehicle observed within the channel's range (anywhere on an
    /// unranged channel), the target gain where the map has a target prior
    /// and the uncertainty otherwise, every vehicle learning, the
    /// scenario's steps, no logs.
    pub fn new(o: &SearchOptions) -> Self {
        let n = o.vehicles.count as usize;
        Self {
            patch: DEFAULT_PATCH,
            patch_cell: o.region.cell_size,
            max_others: n.saturating_sub(1),
            others_range: o.comms.range.unwrap_or(f64::INFINITY),
            reward: if o.map.targets.is_some() {
                Reward::TargetGain
            } else {
                Reward::Uncertainty
            },
            infeasible: Infeasible::Nearest,
            strategies: vec![None; n],
            steps: o.steps,
            log_dir: None,
            observe: Observe::ALL,
        }
    }

    /// Checks the values against `o`, naming the option at fault.
    pub fn check(&self, o: &SearchOptions) -> Result<(), String> {
        let n = o.vehicles.count as usize;
        if self.patch == 0 || self.patch > MAX_PATCH {
            return Err(format!(
                "`patch` must be in 1..={MAX_PATCH} cells (got {})",
                self.patch
            ));
        }
        if !(self.patch_cell.is_finite() && self.patch_cell > 0.0) {
            return Err(format!(
                "`patch_cell` must be a positive distance in metres (got {})",
                self.patch_cell
            ));
        }
        if self.max_others > n.saturating_sub(1) {
            return Err(format!(
                "`max_others` must be at most {} (the other vehicles; got {})",
                n.saturating_sub(1),
                self.max_others
            ));
        }
        if self.others_range.is_nan() || self.others_range < 0.0 {
            return Err(format!(
                "`others_range` must be a distance >= 0 in metres (got {})",
                self.others_range
            ));
        }
        if self.strategies.len() != n {
            return Err(format!(
                "{} strategies for {n} vehicles",
                self.strategies.len()
            ));
        }
        if let Some(i) = self
            .strategies
            .iter()
            .position(|s| *s == Some(Strategy::External))
        {
            return Err(format!(
                "`builtin`: vehicle_{i} cannot be left to `external` (it has no strategy of its own)"
            ));
        }
        if self.steps == 0 || self.steps > crate::limits::MAX_STEPS {
            return Err(format!(
                "`steps` must be in 1..={} (got {})",
                crate::limits::MAX_STEPS,
                self.steps
            ));
        }
        if self.reward == Reward::TargetGain && o.map.targets.is_none() {
            return Err(
                "`reward` = \"target_gain\" needs a target prior (`map.targets`); \
                 this scenario has none: use \"uncertainty\""
                    .into(),
            );
        }
        Ok(())
    }
}

/// Why an environment refused a call.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// Bad actions: nothing was stepped. Names the copy (in a batch), the
    /// step and the agent.
    #[error("{}step {step}, {}: {message}", env.map_or(String::new(), |e| format!("env {e}, ")), agent.as_deref().unwrap_or("actions"))]
    Action {
        /// The copy, in a batch.
        env: Option<usize>,
        /// The step being decided.
        step: u64,
        /// The agent at fault (`vehicle_i`), if one is.
        agent: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A bad option or a refused set-up (seed, memory, threads).
    #[error("{0}")]
    Setup(String),
    /// An episode's log could not be written.
    #[error("writing the episode log {path}: {message}")]
    Log {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

impl From<RunError> for EnvError {
    fn from(e: RunError) -> Self {
        EnvError::Setup(e.to_string())
    }
}
