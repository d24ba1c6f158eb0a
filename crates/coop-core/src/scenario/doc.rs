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

/// The deepest key path an override may name. The deepest keys of the
/// format (`variants.NAME.planner.weights.S1`, `map.polygons[0].vertices[2]`)
/// are far shallower; the limit keeps a pathological `--set a.a.a...` from
/// building a document of that depth.
pub const MAX_KEY_DEPTH: usize = 16;

/// One segment of an override's key path: `vehicles.start.0`,
/// `vehicles.start[0]`.
#[derive(Clone, Copy)]
enum PathSeg<'a> {
    /// A key; a number indexes when it meets an array.
    Key(&'a str),
    /// `[n]`.
    Index(usize),
}

fn parse_key_path(path: &str) -> Result<Vec<PathSeg<'_>>, String> {
    let bad = || {
        "is not a valid key path (keys joined by `.`, array indices as `.0` or `[0]`)".to_owned()
    };
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.trim().is_empty() && (rest.is_empty() || segs.is_empty()) {
            return Err(bad());
        }
        if !key.is_empty() {
            segs.push(PathSeg::Key(key.trim()));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let (n, after) = r.split_once(']').ok_or_else(bad)?;
            segs.push(PathSeg::Index(n.trim().parse().map_err(|_| bad())?));
            rest = after;
        }
        if !rest.is_empty() {
            return Err(bad());
        }
        if segs.len() > MAX_KEY_DEPTH {
            return Err(format!(
                "is not a scenario key: a key path has at most {MAX_KEY_DEPTH} parts"
            ));
        }
    }
    Ok(segs)
}

fn implicit_table() -> Item {
    let mut t = toml_edit::Table::new();
    t.set_implicit(true);
    Item::Table(t)
}

/// Sets `path` to the TOML value `raw`, creating missing tables and
/// indexing into arrays; returns the path in the form errors name it
/// (`vehicles.start[0]`).
fn set_path(doc: &mut DocumentMut, path: &str, raw: &str) -> Result<String, String> {
    let segs = parse_key_path(path)?;
    let value = parse_value(raw)?;
    let mut named = String::new();
    set_in_item(doc.as_item_mut(), &segs, value, &mut named)?;
    Ok(named)
}

/// The item an override puts into a table: an inline table becomes a
/// table of its own (`[variants.zz]`), so that it stands where a key path
/// spelling of the same value would put it. Written inline it would be
/// printed before the table's sub-tables, and a new variant would come
/// first, not last, depending on how the override was spelled.
fn table_item(value: toml_edit::Value) -> Item {
    match value {
        toml_edit::Value::InlineTable(t) => {
            let mut t = t.into_table();
            t.decor_mut().clear();
            Item::Table(t)
        }
        v => Item::Value(v),
    }
}

/// serde's message with Rust's type names said in words: `expected f64`
/// is `expected a number`, `expected u32` an integer of at least 0.
fn plain_types(message: &str) -> String {
    let mut m = message.to_owned();
    for (rust, words) in [
        ("f64", "a number"),
        ("f32", "a number"),
        ("usize", "an integer >= 0"),
        ("u64", "an integer >= 0"),
        ("u32", "an integer >= 0"),
        ("u16", "an integer >= 0"),
        ("u8", "an integer >= 0"),
        ("i64", "an integer"),
        ("i32", "an integer"),
    ] {
        let from = format!("expected {rust}");
        let mut at = 0;
        while let Some(i) = m[at..].find(&from).map(|i| i + at) {
            let end = i + from.len();
            // `expected u8` is not the start of `expected u8x`.
            if m[end..].starts_with(|c: char| c.is_alphanumeric() || c == '_') {
                at = end;
                continue;
            }
            let to = format!("expected {words}");
            m.replace_range(i..end, &to);
            at = i + to.len();
        }
    }
    m
}

/// The most problems one load reports.
pub const MAX_PROBLEMS: usize = 20;

/// The key a serde error at `path` is about: serde names the struct for
/// unknown and missing fields, so the field is added to the path.
fn named_key(message: &str, path: &str) -> String {
    let mut path = path.to_owned();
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
    path
}

/// `text` without the key at `path` (`a.b[2].c`), or `None` where there is
/// no such key.
fn without_key(text: &str, path: &str) -> Option<String> {
    enum At<'a> {
        Item(&'a mut Item),
        Table(&'a mut toml_edit::Table),
        Value(&'a mut toml_edit::Value),
    }
    let mut doc: DocumentMut = text.parse().ok()?;
    let segs = split_path(path);
    let (last, parents) = segs.split_last()?;
    let mut at = At::Item(doc.as_item_mut());
    for seg in parents {
        at = match (at, seg) {
            (At::Item(Item::Value(v)), seg) => match (v, seg) {
                (toml_edit::Value::Array(a), Seg::Index(n)) => At::Value(a.get_mut(*n)?),
                (toml_edit::Value::InlineTable(t), Seg::Key(k)) => At::Value(t.get_mut(k)?),
                _ => return None,
            },
            (At::Item(Item::ArrayOfTables(a)), Seg::Index(n)) => At::Table(a.get_mut(*n)?),
            (At::Item(i), Seg::Key(k)) => At::Item(i.as_table_like_mut()?.get_mut(k)?),
            (At::Table(t), Seg::Key(k)) => At::Item(t.get_mut(k)?),
            (At::Value(toml_edit::Value::Array(a)), Seg::Index(n)) => At::Value(a.get_mut(*n)?),
            (At::Value(toml_edit::Value::InlineTable(t)), Seg::Key(k)) => At::Value(t.get_mut(k)?),
            _ => return None,
        };
    }
    let gone = match (at, last) {
        (At::Item(Item::Value(toml_edit::Value::Array(a))), Seg::Index(n))
        | (At::Value(toml_edit::Value::Array(a)), Seg::Index(n))
            if *n < a.len() =>
        {
            a.remove(*n);
            true
        }
        (At::Item(Item::ArrayOfTables(a)), Seg::Index(n)) if *n < a.len() => {
            a.remove(*n);
            true
        }
        (At::Item(i), Seg::Key(k)) => i.as_table_like_mut()?.remove(k).is_some(),
        (At::Table(t), Seg::Key(k)) => t.remove(k).is_some(),
        (At::Value(toml_edit::Value::InlineTable(t)), Seg::Key(k)) => t.remove(k).is_some(),
        _ => false,
    };
    gone.then(|| doc.to_string())
}

fn out_of_range(named: &str, n: usize, len: usize) -> String {
    format!("`{named}` has {len} entries: there is no index {n}")
}

fn push_key(named: &mut String, k: &str) {
    if !named.is_empty() {
        named.push('.');
    }
    named.push_str(k);
}

fn set_in_item(
    item: &mut Item,
    segs: &[PathSeg<'_>],
    value: toml_edit::Value,
    named: &mut String,
) -> Result<(), String> {
    let (seg, rest) = segs.split_first().expect("a key path is never empty");
    if item.is_none() {
        *item = implicit_table();
    }
    if let Item::Value(v) = item {
        return set_in_value(v, segs, value, named);
    }
    let index = match *seg {
        PathSeg::Index(n) => Some(n),
        PathSeg::Key(k) if item.is_array_of_tables() => k.parse().ok(),
        PathSeg::Key(_) => None,
    };
    if let Some(n) = index {
        let Some(tables) = item.as_array_of_tables_mut() else {
            return Err(format!("`{named}` is not an array"));
        };
        let len = tables.len();
        let Some(t) = tables.get_mut(n) else {
            return Err(out_of_range(named, n, len));
        };
        named.push_str(&format!("[{n}]"));
        if rest.is_empty() {
            return Err(format!("`{named}` is a table: set one of its keys"));
        }
        let PathSeg::Key(k) = rest[0] else {
            return Err(format!("`{named}` is a table, not an array"));
        };
        push_key(named, k);
        if rest.len() == 1 {
            t.insert(k, table_item(value));
            return Ok(());
        }
        let next = t.entry(k).or_insert_with(implicit_table);
        return set_in_item(next, &rest[1..], value, named);
    }
    let PathSeg::Key(k) = *seg else {
        unreachable!("indices are handled above")
    };
    let parent = named.clone();
    // An inline table goes into a table as a table of its own; inside an
    // inline table it stays inline.
    let into_table = item.is_table();
    let Some(table) = item.as_table_like_mut() else {
        return Err(format!("`{parent}` is not a table"));
    };
    push_key(named, k);
    if rest.is_empty() {
        if into_table {
            // The replaced table's place in the text, if it had one.
            let position = table
                .get(k)
                .and_then(Item::as_table)
                .and_then(|t| t.position());
            let mut new = table_item(value);
            if let (Item::Table(t), Some(p)) = (&mut new, position) {
                t.set_position(p);
            }
            table.insert(k, new);
        } else {
            table.insert(k, Item::Value(value));
        }
        return Ok(());
    }
    if table.get(k).is_none() {
        table.insert(k, implicit_table());
    }
    let next = table.get_mut(k).expect("inserted above");
    set_in_item(next, rest, value, named)
}

fn set_in_value(
    v: &mut toml_edit::Value,
    segs: &[PathSeg<'_>],
    value: toml_edit::Value,
    named: &mut String,
) -> Result<(), String> {
    let (seg, rest) = segs.split_first().expect("a key path is never empty");
    let next = match (v, *seg) {
        (toml_edit::Value::Array(a), PathSeg::Index(n)) => {
            let len = a.len();
            let slot = a.get_mut(n).ok_or_else(|| out_of_range(named, n, len))?;
            named.push_str(&format!("[{n}]"));
            slot
        }
        (toml_edit::Value::Array(a), PathSeg::Key(k)) => {
            let Ok(n) = k.parse::<usize>() else {
                return Err(format!("`{named}` is an array: index it with a number"));
            };
            let len = a.len();
            let slot = a.get_mut(n).ok_or_else(|| out_of_range(named, n, len))?;
            named.push_str(&format!("[{n}]"));
            slot
        }
        (toml_edit::Value::InlineTable(t), PathSeg::Key(k)) => {
            push_key(named, k);
            if rest.is_empty() {
                t.insert(k, value);
                return Ok(());
            }
            t.entry(k)
                .or_insert_with(|| toml_edit::Value::InlineTable(Default::default()))
        }
        (_, PathSeg::Index(_)) => return Err(format!("`{named}` is not an array")),
        (_, PathSeg::Key(_)) => return Err(format!("`{named}` is not a table")),
    };
    if rest.is_empty() {
        let decor = next.decor().clone();
        *next = value;
        *next.decor_mut() = decor;
        return Ok(());
    }
    set_in_value(next, rest, value, named)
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
            let named = set_path(&mut doc, path, raw).map_err(|m| ScenarioError {
                problems: vec![Problem {
                    path: path.clone(),
                    line: None,
                    from_override: true,
                    message: m,
                }],
            })?;
            overridden.push(named);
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

    /// The override behind a problem at `path`: one that set `path` or a
    /// parent of it, or, where `path` is not in the scenario text, one that
    /// named a key below it (`--set plannr.lookahead=2` is behind an
    /// unknown `plannr`).
    pub fn override_behind(&self, path: &str) -> Option<&str> {
        let under = |o: &str, p: &str| {
            o == p || o.starts_with(&format!("{p}.")) || o.starts_with(&format!("{p}["))
        };
        if let Some(o) = self.overridden.iter().find(|o| under(path, o)) {
            return Some(o);
        }
        if path.is_empty() || self.line_of(path).is_some() {
            return None;
        }
        self.overridden
            .iter()
            .find(|o| under(o, path))
            .map(String::as_str)
    }

    /// Deserialises the merged text into `T`, naming every failing key:
    /// serde stops at the first, so each key it fails on is taken out of
    /// the text and the rest read again, up to [`MAX_PROBLEMS`] problems
    /// (a wrong value taken out can leave its key missing: that consequence
    /// is not reported).
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        let mut text = std::borrow::Cow::Borrowed(self.merged.as_str());
        let mut problems: Vec<Problem> = Vec::new();
        let mut removed: Vec<String> = Vec::new();
        loop {
            let (e, key) = match Self::deserialize_text::<T>(&text) {
                Ok(v) if problems.is_empty() => return Ok(v),
                Ok(_) => break,
                Err(e) => e,
            };
            let missing = e.message().trim().starts_with("missing field");
            // A key taken out that was required: take out what holds it too,
            // unreported, and read on.
            let key = if missing && removed.contains(&key) {
                match key.rfind(['.', '[']) {
                    Some(i) => key[..i].to_owned(),
                    None => break,
                }
            } else {
                if !problems.is_empty() && (key.is_empty() || missing || removed.contains(&key)) {
                    break;
                }
                // A span is into the text read: the file's own only before
                // any key was taken out.
                let spans = removed.is_empty();
                problems.extend(self.toml_error(&e, &key, spans).problems);
                if key.is_empty() || missing || problems.len() >= MAX_PROBLEMS {
                    break;
                }
                key
            };
            let Some(next) = without_key(&text, &key) else {
                break;
            };
            removed.push(key);
            text = std::borrow::Cow::Owned(next);
        }
        Err(ScenarioError { problems })
    }

    /// Deserialises `text`, or the error and the key path it names.
    fn deserialize_text<T: DeserializeOwned>(text: &str) -> Result<T, (toml::de::Error, String)> {
        let de = toml::Deserializer::parse(text).map_err(|e| (e, String::new()))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = e.path().to_string();
            if path == "." {
                path.clear();
            }
            let path = named_key(e.inner().message().trim(), &path);
            (e.into_inner(), path)
        })
    }

    /// The problem `e` names at `path` (the key, as [`named_key`] gives it);
    /// `spans`: its span is into the merged text (else the line comes from
    /// the key alone).
    fn toml_error(&self, e: &toml::de::Error, path: &str, spans: bool) -> ScenarioError {
        let message = plain_types(e.message().trim());
        let mut path = path.to_owned();
        let message = match super::error::did_you_mean(&message, &path) {
            Some(hint) => format!("{message}; did you mean `{hint}`?"),
            None => message,
        };
        let behind = self.override_behind(&path).map(str::to_owned);
        let from_override = behind.is_some();
        if let Some(o) = behind.filter(|o| o.len() > path.len()) {
            path = o;
        }
        let line = if from_override {
            None
        } else {
            self.line_of(&path).or_else(|| {
                // Fall back to the span in the merged text (same text when no overrides).
                if self.overridden.is_empty() && spans {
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
                if let Some(o) = self.override_behind(&p.path) {
                    p.from_override = true;
                    if o.len() > p.path.len() {
                        p.path = o.to_owned();
                    }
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

    fn set(text: &str, key: &str, value: &str) -> Result<String, ScenarioError> {
        let o = vec![(key.to_owned(), value.to_owned())];
        Source::new(text, &o).map(|s| s.merged)
    }

    #[test]
    fn every_bad_key_is_named_in_one_load_in_words() {
        let text = "[vehicles]\nsped = 1.0\nspeed = \"x\"\n\n[vehicle]\nspeed = 2\n";
        let e = Source::new(text, &[])
            .unwrap()
            .deserialize::<Outer>()
            .unwrap_err();
        let paths: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(paths, ["vehicles.sped", "vehicles.speed", "vehicle"], "{e}");
        let lines: Vec<Option<usize>> = e.problems.iter().map(|p| p.line).collect();
        assert_eq!(lines, [Some(2), Some(3), Some(5)]);
        assert!(e.problems[1].message.ends_with("expected a number"), "{e}");
        // A wrong value taken out leaves its key missing: not reported.
        let e = Source::new("[vehicles]\nspeed = \"x\"\n", &[])
            .unwrap()
            .deserialize::<Outer>()
            .unwrap_err();
        assert_eq!(e.problems.len(), 1, "{e}");
        // A key missing from the start is reported.
        let e = Source::new("[vehicles]\n", &[])
            .unwrap()
            .deserialize::<Outer>()
            .unwrap_err();
        assert_eq!(e.problems[0].path, "vehicles.speed", "{e}");
    }

    #[test]
    fn a_new_variant_comes_last_however_the_override_spells_it() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/low_uncertainty.toml"
        ))
        .unwrap();
        let names = |key: &str, value: &str| {
            let o = vec![(key.to_owned(), value.to_owned())];
            crate::Scenario::load(&text, &o).unwrap().variant_names()
        };
        let shipped = crate::Scenario::load(&text, &[]).unwrap().variant_names();
        let mut want = shipped.clone();
        want.push("zz".to_owned());
        assert_eq!(names("variants.zz", r#"{ strategy = "random" }"#), want);
        assert_eq!(names("variants.zz.strategy", r#""random""#), want);
        // A shipped variant replaced whole keeps its place, and its value.
        let first = &shipped[0];
        let o = vec![(
            format!("variants.{first}"),
            r#"{ strategy = "random" }"#.to_owned(),
        )];
        let s = crate::Scenario::load(&text, &o).unwrap();
        assert_eq!(s.variant_names(), shipped);
        let crate::Scenario::Search(opts) = s else {
            panic!("a search scenario")
        };
        assert_eq!(
            opts.variants[0].strategy,
            crate::search::options::Strategy::Random
        );
    }

    #[test]
    fn overrides_index_into_arrays_both_ways() {
        let text = "[vehicles]\nstart = [[1, 2], [3, 4]] # two\n\n[[map.polygons]]\nc = 1\n";
        let both = ["vehicles.start.1", "vehicles.start[1]"];
        for key in both {
            let m = set(text, key, "[5, 6]").unwrap();
            assert!(m.contains("start = [[1, 2], [5, 6]] # two"), "{key}: {m}");
        }
        let m = set(text, "vehicles.start[0][1]", "9").unwrap();
        assert!(m.contains("start = [[1, 9], [3, 4]]"), "{m}");
        let m = set(text, "map.polygons.0.c", "7").unwrap();
        assert!(m.contains("c = 7"), "{m}");
        for (key, says) in [
            (
                "vehicles.start.2",
                "`vehicles.start` has 2 entries: there is no index 2",
            ),
            ("vehicles.start.0.x", "`vehicles.start[0]` is an array"),
            (
                "map.polygons[3].c",
                "`map.polygons` has 1 entries: there is no index 3",
            ),
            ("vehicles[0]", "`vehicles` is not an array"),
            ("vehicles.start[x]", "is not a valid key path"),
            ("vehicles..start", "is not a valid key path"),
        ] {
            let e = set(text, key, "1").unwrap_err();
            assert!(e.problems[0].from_override);
            assert_eq!(e.problems[0].path, key);
            assert!(e.to_string().contains(says), "{key}: {e}");
        }
    }

    #[test]
    fn deep_override_keys_are_refused_in_linear_time() {
        let key = vec!["a"; 100_000].join(".");
        let e = set("kind = \"swarm\"\n", &key, "1").unwrap_err();
        assert!(e.to_string().contains("at most 16 parts"), "{e}");
        let key = vec!["a"; MAX_KEY_DEPTH].join(".");
        assert!(set("kind = \"swarm\"\n", &key, "1").is_ok());
    }

    #[test]
    fn an_unknown_table_named_only_by_an_override_is_blamed_on_it() {
        let o = vec![("vehicels.speed".to_owned(), "2".to_owned())];
        let src = Source::new("[vehicles]\nspeed = 1.0\n", &o).unwrap();
        let e = src.deserialize::<Outer>().unwrap_err();
        let p = &e.problems[0];
        assert!(p.from_override);
        assert_eq!(p.path, "vehicels.speed");
        assert!(p.message.ends_with("did you mean `vehicles`?"), "{e}");
        // The same typo in the text is on its line.
        let src = Source::new("[vehicles]\nspeed = 1.0\n[vehicels]\nspeed = 2\n", &[]).unwrap();
        let e = src.deserialize::<Outer>().unwrap_err();
        assert_eq!(
            (e.problems[0].line, e.problems[0].from_override),
            (Some(3), false)
        );
    }
}
