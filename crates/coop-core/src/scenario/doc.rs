//! The scenario text as a TOML document: syntax errors with their line,
//! `--set` overrides applied by key path, typed deserialisation that names the
//! failing key, and key-path-to-line lookup for validation errors.

use serde::de::DeserializeOwned;
use toml_edit::{DocumentMut, Item};

use super::error::{Problem, ScenarioError};

/// A scenario's text with its overrides applied.
#[derive(Debug)]
pub struct Source {
    original: toml_edit::Document<String>,
    merged: String,
    overridden: Vec<String>,
}

fn line_at(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Parses one override value as TOML (`3`, `true`, `[1, 2]`, `"x"`); a bare
/// word that is not TOML is taken as a string. A value that starts like a
/// number, an array, a table or a quoted string must be valid TOML: an
/// unclosed `[0.2, 0.3` is an error, not the string "[0.2, 0.3".
fn parse_value(raw: &str) -> Result<toml_edit::Value, String> {
    let probe = format!("v = {raw}");
    let parsed = probe.parse::<DocumentMut>();
    if let Ok(doc) = &parsed {
        if let Some(v) = doc.get("v").and_then(Item::as_value) {
            let mut v = v.clone();
            v.decor_mut().clear();
            return Ok(v);
        }
    }
    let meant_as_toml = raw
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || "[{\"'+-.".contains(c));
    match parsed {
        Err(e) if meant_as_toml => {
            let why = e.message().trim().to_owned();
            Err(format!("`{raw}` is not a TOML value: {why}"))
        }
        _ => Ok(toml_edit::Value::from(raw)),
    }
}

fn set_path(doc: &mut DocumentMut, path: &str, raw: &str) -> Result<(), String> {
    let segs: Vec<&str> = path.split('.').collect();
    if segs.iter().any(|s| s.trim().is_empty()) {
        return Err("is not a valid key path".into());
    }
    let mut item = doc.as_item_mut();
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        if item.is_none() {
            *item = Item::Table(toml_edit::Table::new());
            if let Some(t) = item.as_table_mut() {
                t.set_implicit(true);
            }
        }
        let Some(table) = item.as_table_like_mut() else {
            let parent = segs[..i].join(".");
            return Err(format!("`{parent}` is not a table"));
        };
        if last {
            table.insert(seg, Item::Value(parse_value(raw)?));
            return Ok(());
        }
        if table.get(seg).is_none() {
            let mut t = toml_edit::Table::new();
            t.set_implicit(true);
            table.insert(seg, Item::Table(t));
        }
        item = table.get_mut(seg).expect("inserted above");
    }
    Ok(())
}

impl Source {
    /// Parses `text` and applies `overrides` (`(key.path, toml value)`).
    pub fn new(text: &str, overrides: &[(String, String)]) -> Result<Self, ScenarioError> {
        if text.trim().is_empty() {
            return Err(ScenarioError::one("", "the scenario is empty"));
        }
        let original = toml_edit::Document::parse(text.to_owned()).map_err(|e| {
            let line = e.span().map(|s| line_at(text, s.start));
            ScenarioError {
                problems: vec![Problem {
                    path: String::new(),
                    line,
                    from_override: false,
                    message: format!("TOML syntax error: {}", e.message().trim()),
                }],
            }
        })?;
        let mut doc: DocumentMut = original.clone().into_mut();
        let mut overridden = Vec::new();
        for (path, raw) in overrides {
            set_path(&mut doc, path, raw).map_err(|m| ScenarioError {
                problems: vec![Problem {
                    path: path.clone(),
                    line: None,
                    from_override: true,
                    message: m,
                }],
            })?;
            overridden.push(path.clone());
        }
        Ok(Self {
            original,
            merged: doc.to_string(),
            overridden,
        })
    }

    /// The string value at top-level `key`, if it is one.
    pub fn top_str(&self, key: &str) -> Option<String> {
        let doc: DocumentMut = self.merged.parse().ok()?;
        doc.get(key)?.as_str().map(str::to_owned)
    }

    /// Whether top-level `key` is present at all, whatever its type.
    pub fn has_top(&self, key: &str) -> bool {
        self.merged
            .parse::<DocumentMut>()
            .is_ok_and(|doc| doc.contains_key(key))
    }

    /// The line of `path` in the original text, if the key stands there.
    pub fn line_of(&self, path: &str) -> Option<usize> {
        let mut cur = Cur::Item(self.original.as_item());
        let mut span = None;
        for seg in split_path(path) {
            cur = match seg {
                Seg::Key(k) => {
                    let table = cur.table_like()?;
                    span = table.key(&k).and_then(|key| key.span()).or(span);
                    Cur::Item(table.get(&k)?)
                }
                Seg::Index(i) => match cur {
                    Cur::Item(item) => {
                        if let Some(arr) = item.as_array_of_tables() {
                            let t = arr.get(i)?;
                            span = t.span().or(span);
                            Cur::Table(t)
                        } else {
                            let v = item.as_array()?.get(i)?;
                            span = v.span().or(span);
                            Cur::Value(v)
                        }
                    }
                    Cur::Value(v) => {
                        let v = v.as_array()?.get(i)?;
                        span = v.span().or(span);
                        Cur::Value(v)
                    }
                    Cur::Table(_) => return None,
                },
            };
        }
        span.map(|s| line_at(self.original.raw(), s.start))
    }

    /// Whether `path` (or a parent of it) was set by an override.
    pub fn is_overridden(&self, path: &str) -> bool {
        self.overridden.iter().any(|o| {
            path == o || path.starts_with(&format!("{o}.")) || path.starts_with(&format!("{o}["))
        })
    }

    /// Deserialises the merged text into `T`, naming the failing key.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        let de = toml::Deserializer::parse(&self.merged).map_err(|e| self.toml_error(&e, ""))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = e.path().to_string();
            if path == "." {
                path.clear();
            }
            self.toml_error(e.inner(), &path)
        })
    }

    fn toml_error(&self, e: &toml::de::Error, path: &str) -> ScenarioError {
        let message = e.message().trim().to_owned();
        let mut path = path.to_owned();
        // serde names the struct for unknown and missing fields; name the key.
        for marker in ["unknown field `", "missing field `"] {
            if let Some(rest) = message.strip_prefix(marker) {
                if let Some(field) = rest.split('`').next() {
                    let named = path == field || path.ends_with(&format!(".{field}"));
                    path = if named {
                        path
                    } else if path.is_empty() {
                        field.to_owned()
                    } else {
                        format!("{path}.{field}")
                    };
                }
            }
        }
        let from_override = self.is_overridden(&path);
        let line = if from_override {
            None
        } else {
            self.line_of(&path).or_else(|| {
                // Fall back to the span in the merged text (same text when no overrides).
                if self.overridden.is_empty() {
                    e.span().map(|s| line_at(&self.merged, s.start))
                } else {
                    None
                }
            })
        };
        ScenarioError {
            problems: vec![Problem {
                path,
                line,
                from_override,
                message,
            }],
        }
    }

    /// Fills in the line (or override origin) of every problem.
    pub fn locate(&self, mut err: ScenarioError) -> ScenarioError {
        for p in &mut err.problems {
            if p.line.is_none() && !p.from_override {
                if self.is_overridden(&p.path) {
                    p.from_override = true;
                } else {
                    p.line = self.line_of(&p.path);
                }
            }
        }
        err
    }
}

enum Cur<'a> {
    Item(&'a Item),
    Table(&'a toml_edit::Table),
    Value(&'a toml_edit::Value),
}

impl<'a> Cur<'a> {
    fn table_like(&self) -> Option<&'a dyn toml_edit::TableLike> {
        match *self {
            Cur::Item(i) => i.as_table_like(),
            Cur::Table(t) => Some(t),
            Cur::Value(v) => v.as_inline_table().map(|t| t as &dyn toml_edit::TableLike),
        }
    }
}

enum Seg {
    Key(String),
    Index(usize),
}

/// Splits `a.b[2].c` into keys and indices.
fn split_path(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let mut rest = part;
        if let Some(i) = rest.find('[') {
            out.push(Seg::Key(rest[..i].to_owned()));
            rest = &rest[i..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let end = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(n) = stripped[..end].parse() {
                    out.push(Seg::Index(n));
                }
                rest = stripped.get(end + 1..).unwrap_or("");
            }
        } else {
            out.push(Seg::Key(rest.to_owned()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)] // fields are read through Debug only
    struct Inner {
        speed: f64,
    }
    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)] // fields are read through Debug only
    struct Outer {
        vehicles: Inner,
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let src = Source::new("# c\n[vehicles]\nspeed = 1.0\nspeeed = 2\n", &[]).unwrap();
        let e = src.deserialize::<Outer>().unwrap_err();
        assert_eq!(e.problems[0].path, "vehicles.speeed");
        assert_eq!(e.problems[0].line, Some(4));
    }

    #[test]
    fn wrong_type_is_named_with_its_line() {
        let src = Source::new("[vehicles]\n\nspeed = \"fast\"\n", &[]).unwrap();
        let e = src.deserialize::<Outer>().unwrap_err();
        assert_eq!(e.problems[0].path, "vehicles.speed");
        assert_eq!(e.problems[0].line, Some(3));
    }

    #[test]
    fn syntax_error_has_line() {
        let e = Source::new("a = 1\nb = = 2\n", &[]).unwrap_err();
        assert_eq!(e.problems[0].line, Some(2));
    }

    #[test]
    fn overrides_replace_values_and_are_reported_as_such() {
        let o = vec![("vehicles.speed".to_owned(), "oops".to_owned())];
        let src = Source::new("[vehicles]\nspeed = 1.0\n", &o).unwrap();
        let e = src.deserialize::<Outer>().unwrap_err();
        assert!(e.problems[0].from_override, "{e}");
        let o = vec![("vehicles.speed".to_owned(), "2.5".to_owned())];
        let src = Source::new("[vehicles]\nspeed = 1.0\n", &o).unwrap();
        assert_eq!(src.deserialize::<Outer>().unwrap().vehicles.speed, 2.5);
        let o = vec![("vehicles.speed.x".to_owned(), "1".to_owned())];
        assert!(Source::new("[vehicles]\nspeed = 1.0\n", &o).is_err());
    }
}
