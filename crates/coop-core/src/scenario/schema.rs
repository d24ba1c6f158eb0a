//! The scenario format as a JSON Schema (draft 07, which TOML editors such
//! as Taplo and Even Better TOML read), derived from the option types serde
//! loads scenarios into, so it lists exactly the keys, types and defaults
//! [`super::Scenario::load`] accepts. Value checks that span keys (weights
//! that sum to 1, a start per vehicle) stay in the loader; the schema holds
//! the per-key ones.

use serde_json::{json, Value};

use super::{SearchOptions, SwarmOptions};

/// The JSON Schema of a scenario file of either kind.
pub fn json_schema() -> Value {
    let mut generator = schemars::generate::SchemaSettings::draft07().into_generator();
    let search = generator.subschema_for::<SearchOptions>();
    let swarm = generator.subschema_for::<SwarmOptions>();
    let mut defs = serde_json::Map::new();
    for (name, schema) in generator.take_definitions(true) {
        defs.insert(name, schema);
    }
    // `kind` picks the variant of the file.
    for (def, kind) in [("SearchOptions", "search"), ("SwarmOptions", "swarm")] {
        if let Some(k) = defs
            .get_mut(def)
            .and_then(|d| d.get_mut("properties"))
            .and_then(|p| p.get_mut("kind"))
        {
            let description = k.get("description").cloned().unwrap_or(Value::Null);
            *k = json!({"description": description, "const": kind});
        }
    }
    json!({
        "$schema": "http://json-schema.org/draft-07/schema#",
        "title": "coop scenario",
        "description": "A coop scenario (TOML): `kind = \"search\"` (cooperative search, sections 2-4 of the chapter) or `kind = \"swarm\"` (asynchronous swarms, section 5). Reference: docs/scenarios.md.",
        "type": "object",
        "required": ["kind"],
        "oneOf": [search.to_value(), swarm.to_value()],
        "definitions": defs,
    })
}

/// The definition a property refers to (directly, through `allOf`, or as
/// the non-null arm of an `anyOf`), by name.
fn referenced(prop: &Value) -> Option<&str> {
    fn name(v: &Value) -> Option<&str> {
        v.get("$ref")
            .and_then(Value::as_str)
            .and_then(|r| r.strip_prefix("#/definitions/"))
    }
    name(prop).or_else(|| {
        ["allOf", "anyOf"]
            .iter()
            .find_map(|k| prop.get(*k)?.as_array()?.iter().find_map(name))
    })
}

/// One line of text: newlines (from wrapped doc comments) as spaces, and
/// `|` escaped for a table cell.
fn cell(text: &str) -> String {
    text.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('|', "\\|")
}

/// The enum values of definition `def`, if it is a choice of constants.
fn choices(def: &Value) -> Option<Vec<(String, String)>> {
    def.get("oneOf")?
        .as_array()?
        .iter()
        .map(|v| {
            let c = v.get("const")?;
            let d = v.get("description").and_then(Value::as_str).unwrap_or("");
            Some((c.to_string(), cell(d)))
        })
        .collect()
}

/// A property's type, as a reader would say it.
fn type_of(prop: &Value, defs: &serde_json::Map<String, Value>) -> String {
    if let Some(c) = prop.get("const") {
        return format!("`{c}`");
    }
    if let Some(name) = referenced(prop) {
        let def = &defs[name];
        if let Some(cs) = choices(def) {
            return cs
                .iter()
                .map(|(c, _)| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(" \\| ");
        }
        if name == "Weights" {
            return "table or [w1, w2, w3]".into();
        }
        return "table".into();
    }
    let ty = match prop.get("type") {
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .filter(|t| *t != "null")
            .collect::<Vec<_>>()
            .join(" or "),
        _ => String::new(),
    };
    match ty.as_str() {
        "array" => {
            let items = prop.get("items").cloned().unwrap_or(Value::Null);
            let n = prop
                .get("minItems")
                .filter(|n| prop.get("maxItems") == Some(*n));
            let inner = type_of(&items, defs);
            match n {
                Some(n) => format!("[{n} x {inner}]"),
                None => format!("array of {inner}"),
            }
        }
        "object" => "table".into(),
        "" => "any".into(),
        t => t.into(),
    }
}

/// A default value as TOML would write it (JSON is close enough for
/// scalars and arrays; tables are described in their own section).
fn default_of(prop: &Value) -> String {
    match prop.get("default") {
        None | Some(Value::Null) => String::new(),
        Some(Value::Object(_)) => String::new(),
        Some(v) => format!("`{}`", cell(&v.to_string())),
    }
}

/// The sections of table `def` at key path `path` (`""` at the top), in
/// the order its keys come, each a Markdown table of its scalar keys.
fn section(
    out: &mut String,
    header: &str,
    kind: &str,
    def: &Value,
    path: &str,
    defs: &serde_json::Map<String, Value>,
) {
    use std::fmt::Write;
    let _ = writeln!(out, "\n### {header}\n");
    if let Some(d) = def.get("description").and_then(Value::as_str) {
        let _ = writeln!(out, "{}\n", cell(d));
    }
    let required: Vec<&str> = def
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let empty = serde_json::Map::new();
    let props = def
        .get("properties")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let mut nested = Vec::new();
    let _ = writeln!(out, "| key | type | default | description |");
    let _ = writeln!(out, "|---|---|---|---|");
    for (key, prop) in props {
        let full = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        let table = referenced(prop).filter(|n| defs[*n].get("properties").is_some());
        let items = prop.get("items").and_then(referenced);
        let map_of = prop.get("additionalProperties").and_then(referenced);
        let description = prop
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or("");
        let heading = match (table, items, map_of) {
            (Some(_), _, _) => Some(format!("`[{full}]`{kind}")),
            (_, Some(_), _) => Some(format!("`[[{full}]]`{kind}")),
            (_, _, Some(_)) => Some(format!("`[{full}.NAME]`{kind}")),
            _ => None,
        };
        let ty = match (&heading, items, map_of) {
            (Some(h), Some(_), _) => format!("array of tables, [below](#{})", anchor(h)),
            (Some(h), _, Some(_)) => format!("tables by name, [below](#{})", anchor(h)),
            (Some(h), _, _) => format!("table, [below](#{})", anchor(h)),
            _ => type_of(prop, defs),
        };
        let needed = if required.contains(&key.as_str()) {
            "**required**".to_owned()
        } else {
            default_of(prop)
        };
        let _ = writeln!(out, "| `{key}` | {ty} | {needed} | {} |", cell(description));
        if let (Some(h), Some(name)) = (heading, table.or(items).or(map_of)) {
            let path = if map_of.is_some() {
                format!("{full}.NAME")
            } else {
                full
            };
            nested.push((h, name, path));
        }
        if let Some(cs) = referenced(prop).and_then(|n| choices(&defs[n])) {
            for (c, d) in cs {
                let _ = writeln!(out, "| | `{key} = {c}` | | {d} |");
            }
        }
    }
    for (header, name, full) in nested {
        section(out, &header, kind, &defs[name], &full, defs);
    }
}

/// The anchor GitHub gives a heading: lower case, spaces as hyphens,
/// other punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_ascii_alphanumeric() || matches!(c, '_' | '-') => {
                Some(c.to_ascii_lowercase())
            }
            _ => None,
        })
        .collect()
}

/// The scenario reference, as Markdown: every key of each kind with its
/// type, default and description, from [`json_schema`]. docs/scenarios.md
/// is this text (a test keeps it so).
pub fn reference_markdown() -> String {
    let schema = json_schema();
    let defs = schema["definitions"].as_object().expect("definitions");
    let mut out = String::from(
        "<!-- Generated by `coop schema --markdown` from the option types; do not edit. -->\n\
         # Scenario reference\n\n\
         Every key a scenario file may hold, for each `kind`, with its type, its \
         default and what it means. The same types give `coop schema`, a JSON \
         Schema that TOML editors (Taplo, Even Better TOML) use for completion \
         and checking: put `#:schema ./schema.json` (a path or URL to the \
         output of `coop schema`) on a scenario's first line, as the shipped \
         scenarios do. Checks that span several keys (weights that sum to 1, a \
         start pose per vehicle, memory limits) are made by `coop validate`, \
         which names the key and line of each problem.\n\n\
         Where the chapter leaves a value open, the shipped scenarios choose it \
         with a comment and docs/modelling.md and docs/swarm.md justify it.\n",
    );
    // The registries' own lists, so that a new strategy or term is named
    // here without an edit of this file.
    let strategies: Vec<String> = crate::search::options::Strategy::ALL
        .iter()
        .map(|s| format!("`{}`", s.name()))
        .collect();
    let terms: Vec<String> = crate::search::terms::names()
        .map(|t| format!("`{t}`"))
        .collect();
    out.push_str(&format!(
        "\nA search variant's `strategy` is one of {}. The cost terms a `weights` \
         table may name are {}.\n",
        strategies.join(", "),
        terms.join(", ")
    ));
    // Swarm sections say so in their headings, which keeps their anchors
    // apart from the search sections of the same name.
    for (title, def, kind) in [
        (
            "Search scenarios (`kind = \"search\"`)",
            "SearchOptions",
            "",
        ),
        (
            "Swarm scenarios (`kind = \"swarm\"`)",
            "SwarmOptions",
            " (swarm)",
        ),
    ] {
        out.push_str(&format!("\n## {title}\n"));
        section(
            &mut out,
            &format!("Top-level keys{kind}"),
            kind,
            &defs[def],
            "",
            defs,
        );
    }
    out
}
