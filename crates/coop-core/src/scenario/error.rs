//! Errors for scenario loading: every problem names its key path and, where
//! the key stands in the scenario text, its line.

use std::fmt;

/// One problem found in a scenario.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// Dotted TOML key path, e.g. `vehicles.speed` or `variants.coop.weights`.
    pub path: String,
    /// 1-based line in the scenario text, when the key stands there.
    pub line: Option<usize>,
    /// Whether the value came from an override (`--set` / `overrides=`).
    pub from_override: bool,
    /// What is wrong, naming the value.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.from_override {
            write!(f, "override {}: {}", self.path, self.message)
        } else {
            match (self.line, self.path.is_empty()) {
                (Some(l), false) => write!(f, "line {l}: {}: {}", self.path, self.message),
                (Some(l), true) => write!(f, "line {l}: {}", self.message),
                (None, false) => write!(f, "{}: {}", self.path, self.message),
                (None, true) => write!(f, "{}", self.message),
            }
        }
    }
}

/// A scenario that cannot run, with every problem found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct ScenarioError {
    /// The problems, in the order they were found (never empty).
    pub problems: Vec<Problem>,
}

impl ScenarioError {
    /// An error with one problem at `path`.
    pub fn one(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            problems: vec![Problem {
                path: path.into(),
                line: None,
                from_override: false,
                message: message.into(),
            }],
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.problems.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{p}")?;
        }
        Ok(())
    }
}

/// Collects validation problems by key path.
#[derive(Default, Debug)]
pub struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    /// Records a problem at `path`.
    pub fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            path: path.into(),
            line: None,
            from_override: false,
            message: message.into(),
        });
    }

    /// `value` must be finite (not NaN or infinite).
    pub fn finite(&mut self, path: &str, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.fail(path, format!("must be a finite number (got {value})"));
            false
        }
    }

    /// `value` must be finite and > 0.
    pub fn positive(&mut self, path: &str, value: f64) {
        if self.finite(path, value) && value <= 0.0 {
            self.fail(path, format!("must be > 0 (got {value})"));
        }
    }

    /// At least one variant, each name usable as the log's topic prefix
    /// (`/NAME/agents`): not empty, without `/` or spaces.
    pub fn variant_names<'a>(&mut self, names: impl ExactSizeIterator<Item = &'a String>) {
        if names.len() == 0 {
            self.fail("variants", "needs at least one variant");
        }
        for name in names {
            if name.is_empty() || name.contains(['/', ' ', '\t']) {
                self.fail(
                    format!("variants.{name}"),
                    format!(
                        "a variant name must be non-empty, without `/` or spaces (got {name:?})"
                    ),
                );
            }
        }
    }

    /// `value` must be finite and >= 0.
    pub fn non_negative(&mut self, path: &str, value: f64) {
        if self.finite(path, value) && value < 0.0 {
            self.fail(path, format!("must be >= 0 (got {value})"));
        }
    }

    /// `value` must be finite and in [lo, hi].
    pub fn within(&mut self, path: &str, value: f64, lo: f64, hi: f64) {
        if self.finite(path, value) && !(lo..=hi).contains(&value) {
            self.fail(path, format!("must be in [{lo}, {hi}] (got {value})"));
        }
    }

    /// An integer that must be >= 1.
    pub fn at_least_one(&mut self, path: &str, value: u64) {
        if value == 0 {
            self.fail(path, "must be >= 1 (got 0)");
        }
    }

    /// Whether nothing has failed so far.
    pub fn is_clean(&self) -> bool {
        self.problems.is_empty()
    }

    /// The collected problems as an error, or `Ok(())`.
    pub fn finish(self) -> Result<(), ScenarioError> {
        if self.problems.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError {
                problems: self.problems,
            })
        }
    }
}
