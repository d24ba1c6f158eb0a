//! Scenario loading: TOML text (plus `--set` overrides) into a validated
//! [`Scenario`], every problem reported with its key path and line.
//!
//! A scenario says which simulation it is with its top-level `kind`:
//! `"search"` (sections 2-4) or `"swarm"` (section 5).

mod doc;

pub use doc::MAX_KEY_DEPTH;
pub mod error;
pub mod schema;
pub mod search;
pub mod swarm;

pub use error::{Checker, Problem, ScenarioError};
pub use search::SearchOptions;
pub use swarm::SwarmOptions;

use doc::Source;

/// A validated scenario of either kind.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one scenario per run: boxing would buy nothing
pub enum Scenario {
    /// Cooperative search (sections 2-4).
    Search(SearchOptions),
    /// Asynchronous swarm (section 5).
    Swarm(SwarmOptions),
}

/// The kinds a scenario may name.
pub const KINDS: [&str; 2] = ["search", "swarm"];

/// The largest scenario text read, in bytes (1 MiB; the shipped ones are
/// under 5 kB, and 10 000 listed starts take 250 kB): a scenario holds
/// options, and checking one costs about 0.3 s and 120 MB a MiB (measured
/// with 32 000 blackouts), so the limit keeps `validate` within that.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Parses a `--set KEY=VALUE` argument into its key path and raw value.
pub fn parse_override(arg: &str) -> Result<(String, String), ScenarioError> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_owned(), v.trim().to_owned())),
        _ => Err(ScenarioError::one(
            arg,
            "an override must look like KEY.PATH=VALUE",
        )),
    }
}

/// How a scenario's data files are read (`map.prior.file`,
/// `map.targets.file`): the file as the scenario names it, to the path it
/// resolves to (what the resolved scenario then names, so it reloads
/// anywhere) and its raster ([`Raster::parse`] of its bytes), or why not
/// (a message that names the file). The engine reads no file itself: the
/// CLI and the wheel hand one in (`coop_cli::input::file_reader`), which
/// can serve the rasters a scenario already holds ([`Scenario::rasters`])
/// to its variants with other overrides, read and parsed once.
///
/// [`Raster::parse`]: crate::map::raster::Raster::parse
pub type ReadFile<'a> =
    &'a dyn Fn(&str) -> Result<(String, std::sync::Arc<crate::map::raster::Raster>), String>;

impl Scenario {
    /// Loads a scenario from TOML text with `(key.path, value)` overrides;
    /// a scenario that names data files is refused (they are read by
    /// [`Scenario::load_from`]).
    pub fn load(text: &str, overrides: &[(String, String)]) -> Result<Self, ScenarioError> {
        Self::load_from(text, overrides, &|file| {
            Err(format!(
                "cannot read `{file}`: a scenario given as text reads no files (load it from \
                 its file, or give the file's absolute path)"
            ))
        })
    }

    /// [`Scenario::load`], reading the data files it names with `read`.
    pub fn load_from(
        text: &str,
        overrides: &[(String, String)],
        read: ReadFile<'_>,
    ) -> Result<Self, ScenarioError> {
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(ScenarioError::one(
                "",
                format!(
                    "the scenario is {} bytes, over the limit of {} MiB",
                    text.len(),
                    MAX_SCENARIO_BYTES >> 20
                ),
            ));
        }
        let src = Source::new(text, overrides)?;
        let kind = src.top_str("kind");
        let mut scenario = match kind.as_deref() {
            Some("search") => Scenario::Search(src.deserialize::<SearchOptions>()?),
            Some("swarm") => Scenario::Swarm(src.deserialize::<SwarmOptions>()?),
            Some(other) => {
                let mut e = ScenarioError::one(
                    "kind",
                    format!(
                        "unknown kind `{other}`, expected one of {}{}",
                        KINDS.map(|k| format!("`{k}`")).join(", "),
                        error::closest(other, KINDS)
                            .map(|k| format!("; did you mean `{k}`?"))
                            .unwrap_or_default()
                    ),
                );
                e = src.locate(e);
                return Err(e);
            }
            None => {
                let why = if src.has_top("kind") {
                    "must be the string \"search\" or \"swarm\""
                } else {
                    "missing required key: kind = \"search\" or \"swarm\""
                };
                return Err(src.locate(ScenarioError::one("kind", why)));
            }
        };
        let mut c = Checker::default();
        if let Scenario::Search(o) = &mut scenario {
            search::attach_rasters(o, read, &mut c);
        }
        match &scenario {
            Scenario::Search(o) => o.check(&mut c),
            Scenario::Swarm(o) => o.check(&mut c),
        }
        c.finish().map_err(|e| src.locate(e))?;
        Ok(scenario)
    }

    /// The rasters its data files held, by the path each resolved to.
    pub fn rasters(&self) -> Vec<(String, std::sync::Arc<crate::map::raster::Raster>)> {
        let Scenario::Search(o) = self else {
            return Vec::new();
        };
        let prior = o.map.prior.as_ref().map(|r| (&r.file, &r.data));
        let targets = o
            .map
            .targets
            .as_ref()
            .and_then(|t| t.file.as_ref().map(|f| (f, &t.data)));
        let field = o.targets.as_ref().and_then(|t| match &t.motion {
            crate::search::targets::MotionOptions::Drift { field: Some(f), .. } => Some(f),
            _ => None,
        });
        let parts = field
            .into_iter()
            .flat_map(|f| [(&f.east.file, &f.east.data), (&f.north.file, &f.north.data)]);
        prior
            .into_iter()
            .chain(targets)
            .chain(parts)
            .filter_map(|(f, d)| d.clone().map(|d| (f.clone(), d)))
            .collect()
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Scenario::Search(o) => &o.name,
            Scenario::Swarm(o) => &o.name,
        }
    }

    /// Sets the name when the file gave none.
    pub fn set_default_name(&mut self, name: &str) {
        let n = match self {
            Scenario::Search(o) => &mut o.name,
            Scenario::Swarm(o) => &mut o.name,
        };
        if n.is_empty() {
            *n = name.to_owned();
        }
    }

    /// `"search"` or `"swarm"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Scenario::Search(_) => "search",
            Scenario::Swarm(_) => "swarm",
        }
    }

    /// The scenario's default seed.
    pub fn seed(&self) -> u64 {
        match self {
            Scenario::Search(o) => o.seed,
            Scenario::Swarm(o) => o.seed,
        }
    }

    /// The scenario's default step count.
    pub fn steps(&self) -> u64 {
        match self {
            Scenario::Search(o) => o.steps,
            Scenario::Swarm(o) => o.steps,
        }
    }

    /// The variant names, in file order.
    pub fn variant_names(&self) -> Vec<String> {
        match self {
            Scenario::Search(o) => o.variants.keys().cloned().collect(),
            Scenario::Swarm(o) => o.variants.keys().cloned().collect(),
        }
    }

    /// The scenario with every default filled in, as TOML that loads back
    /// to the same scenario.
    pub fn resolved_toml(&self) -> String {
        let r = match self {
            Scenario::Search(o) => toml::to_string(o),
            Scenario::Swarm(o) => toml::to_string(o),
        };
        r.expect("scenario options always serialise to TOML")
    }

    /// [`Scenario::resolved_toml`] with the seed and step count of one run,
    /// so that running the text repeats that run even where `--seed` or
    /// `--steps` changed them.
    pub fn resolved_toml_for(&self, seed: u64, steps: u64) -> String {
        let mut s = self.clone();
        match &mut s {
            Scenario::Search(o) => (o.seed, o.steps) = (seed, steps),
            Scenario::Swarm(o) => (o.seed, o.steps) = (seed, steps),
        }
        s.resolved_toml()
    }
}
