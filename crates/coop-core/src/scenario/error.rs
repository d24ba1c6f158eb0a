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

/// A key path as a message shows it: control characters (a newline in a
/// quoted key) escaped, so one problem stays on one line.
fn shown(path: &str) -> std::borrow::Cow<'_, str> {
    if path.contains(char::is_control) {
        path.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect::<String>()
            .into()
    } else {
        path.into()
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = shown(&self.path);
        if self.from_override {
            write!(f, "--set {path}: {}", self.message)
        } else {
            match (self.line, self.path.is_empty()) {
                (Some(l), false) => write!(f, "line {l}: {path}: {}", self.message),
                (Some(l), true) => write!(f, "line {l}: {}", self.message),
                (None, false) => write!(f, "{path}: {}", self.message),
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

/// Edit distance between two short words, by characters: insertions,
/// deletions, substitutions and swaps of neighbours (`widht` is one edit
/// from `width`).
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 || j == 0 {
                i + j
            } else {
                let sub = d[(i - 1) * w + j - 1] + usize::from(a[i - 1] != b[j - 1]);
                let mut best = sub.min(d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    best = best.min(d[(i - 2) * w + j - 2] + 1);
                }
                best
            };
        }
    }
    d[a.len() * w + b.len()]
}

/// The candidate closest to `word`, if it is close enough to be a typo of
/// it: at most a third of its characters changed (at least one).
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (distance(&word.to_lowercase(), &c.to_lowercase()), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// A suggestion for serde's `unknown field `x`, expected one of `a`, `b``
/// (or `unknown variant ...`) at `path`: the full key path for a field,
/// the value for a variant.
pub fn did_you_mean(message: &str, path: &str) -> Option<String> {
    let (field, rest) = if let Some(r) = message.strip_prefix("unknown field `") {
        (true, r)
    } else {
        (false, message.strip_prefix("unknown variant `")?)
    };
    let (word, rest) = rest.split_once('`')?;
    let expected = rest
        .split_once("expected one of ")
        .or_else(|| rest.split_once("expected "))?
        .1;
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    let best = closest(word, candidates)?;
    if !field {
        return Some(best.to_owned());
    }
    let parent = path
        .strip_suffix(word)
        .map(|p| p.trim_end_matches('.'))
        .unwrap_or(path);
    Some(if parent.is_empty() {
        best.to_owned()
    } else {
        format!("{parent}.{best}")
    })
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
    /// (`/NAME/agents`) and a column of a table: not empty, without `/`,
    /// white space or control characters.
    pub fn variant_names<'a>(&mut self, names: impl ExactSizeIterator<Item = &'a String>) {
        if names.len() == 0 {
            self.fail("variants", "needs at least one variant");
        }
        for name in names {
            let odd = |c: char| c == '/' || c.is_whitespace() || c.is_control();
            if name.is_empty() || name.contains(odd) {
                self.fail(
                    format!("variants.{name}"),
                    format!(
                        "a variant name must be non-empty, without `/`, white space or control characters (got {name:?})"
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

    /// `value` must be finite and in [lo, hi]; whether it is.
    pub fn within(&mut self, path: &str, value: f64, lo: f64, hi: f64) -> bool {
        if !self.finite(path, value) {
            return false;
        }
        if !(lo..=hi).contains(&value) {
            self.fail(path, format!("must be in [{lo}, {hi}] (got {value})"));
            return false;
        }
        true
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_count_swaps_as_one_edit() {
        assert_eq!(distance("width", "width"), 0);
        assert_eq!(distance("widht", "width"), 1);
        assert_eq!(distance("sped", "speed"), 1);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
    }

    #[test]
    fn suggestions_name_the_full_key_and_only_near_misses() {
        let m = "unknown field `lookahed`, expected one of `lookahead`, `weights`";
        assert_eq!(
            did_you_mean(m, "planner.lookahed").as_deref(),
            Some("planner.lookahead")
        );
        let m = "unknown field `zzz`, expected one of `lookahead`, `weights`";
        assert_eq!(did_you_mean(m, "planner.zzz"), None);
        let m = "unknown variant `Planer`, expected one of `planner`, `random`";
        assert_eq!(
            did_you_mean(m, "variants.a.strategy").as_deref(),
            Some("planner")
        );
        let m = "unknown field `speeed`, expected `speed`";
        assert_eq!(did_you_mean(m, "speeed").as_deref(), Some("speed"));
        assert_eq!(did_you_mean("must be > 0 (got -1)", "x"), None);
    }
}
