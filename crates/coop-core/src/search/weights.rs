//! The weights of J's terms, keyed by term name.
//!
//! In TOML either a table, `weights = { S1 = 0.25, S2 = 0.5, C1 = 0.25 }`,
//! or the chapter's shorthand `weights = [w1, w2, w3]` for S1, S2 and C1.
//! A term a table does not name has no weight and is not computed. The
//! names are checked against [`super::terms::REGISTRY`] when the scenario is.

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The names the shorthand `[w1, w2, w3]` gives its weights.
pub const SHORTHAND: [&str; 3] = ["S1", "S2", "C1"];

/// Weights by term name, in the order written.
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    entries: Vec<(String, f64)>,
    /// Written as `[w1, w2, w3]` (and written back so).
    shorthand: bool,
}

impl Default for Weights {
    /// The chapter's weights (section 4.2): [0.3125, 0.375, 0.3125].
    fn default() -> Self {
        Self::shorthand([0.3125, 0.375, 0.3125])
    }
}

impl Weights {
    /// `[w1, w2, w3]` for S1, S2, C1.
    pub fn shorthand(w: [f64; 3]) -> Self {
        Self {
            entries: SHORTHAND
                .iter()
                .zip(w)
                .map(|(n, w)| ((*n).to_owned(), w))
                .collect(),
            shorthand: true,
        }
    }

    /// Weights by name, in this order.
    pub fn named<S: Into<String>>(entries: impl IntoIterator<Item = (S, f64)>) -> Self {
        Self {
            entries: entries.into_iter().map(|(n, w)| (n.into(), w)).collect(),
            shorthand: false,
        }
    }

    /// The weight of term `name`, if named.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.entries.iter().find(|(n, _)| n == name).map(|e| e.1)
    }

    /// Every (name, weight), in the order written.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.entries.iter().map(|(n, w)| (n.as_str(), *w))
    }

    /// Whether they were written as `[w1, w2, w3]`.
    pub fn is_shorthand(&self) -> bool {
        self.shorthand
    }
}

impl Serialize for Weights {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.shorthand {
            let mut seq = s.serialize_seq(Some(self.entries.len()))?;
            for (_, w) in &self.entries {
                seq.serialize_element(w)?;
            }
            seq.end()
        } else {
            let mut map = s.serialize_map(Some(self.entries.len()))?;
            for (n, w) in &self.entries {
                map.serialize_entry(n, w)?;
            }
            map.end()
        }
    }
}

impl<'de> Deserialize<'de> for Weights {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(WeightsVisitor)
    }
}

impl schemars::JsonSchema for Weights {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Weights".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names: Vec<&str> = crate::search::terms::names().collect();
        let description = format!(
            "The cost terms' weights: a table by term name ({}), or the chapter's shorthand \
             [w1, w2, w3] for S1, S2, C1",
            names.join(", ")
        );
        schemars::json_schema!({
            "description": description,
            "oneOf": [
                {
                    "type": "array",
                    "items": {"type": "number", "minimum": 0},
                    "minItems": 3,
                    "maxItems": 3
                },
                {
                    "type": "object",
                    "propertyNames": {"enum": names},
                    "additionalProperties": {"type": "number", "minimum": 0}
                }
            ]
        })
    }
}

struct WeightsVisitor;

impl<'de> Visitor<'de> for WeightsVisitor {
    type Value = Weights;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table of weights by term name, or [w1, w2, w3] for S1, S2, C1")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Weights, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            v.push(x);
        }
        let n = v.len();
        let w: [f64; 3] = v.try_into().map_err(|_| {
            de::Error::custom(format!(
                "invalid length {n}, expected 3 numbers [S1, S2, C1] (or a table of weights by term name)"
            ))
        })?;
        Ok(Weights::shorthand(w))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Weights, A::Error> {
        let mut entries = Vec::new();
        while let Some((k, v)) = map.next_entry::<String, f64>()? {
            entries.push((k, v));
        }
        Ok(Weights::named(entries))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize, Serialize, Debug)]
    struct T {
        w: Weights,
    }

    #[test]
    fn table_or_three_numbers_and_written_back_the_same_way() {
        let t: T = toml::from_str("w = [0.2, 0.3, 0.5]").unwrap();
        assert!(t.w.is_shorthand());
        assert_eq!(t.w.get("S2"), Some(0.3));
        assert_eq!(serde_json::to_string(&t).unwrap(), r#"{"w":[0.2,0.3,0.5]}"#);
        let t: T = toml::from_str("w = { C1 = 0.5, S1 = 0.5, turn = 0.1 }").unwrap();
        assert!(!t.w.is_shorthand());
        assert_eq!(t.w.get("S1"), Some(0.5));
        assert_eq!(t.w.get("S2"), None);
        let names: Vec<&str> = t.w.iter().map(|e| e.0).collect();
        assert_eq!(names, ["C1", "S1", "turn"]);
        assert_eq!(
            serde_json::to_string(&t).unwrap(),
            r#"{"w":{"C1":0.5,"S1":0.5,"turn":0.1}}"#
        );
        for (text, want) in [
            ("w = [0.5, 0.5]", "invalid length 2, expected 3"),
            ("w = [0.2, 0.2, 0.2, 0.4]", "invalid length 4, expected 3"),
            ("w = { S1 = \"x\" }", "invalid type"),
            ("w = 3", "a table of weights by term name"),
        ] {
            let e = toml::from_str::<T>(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
