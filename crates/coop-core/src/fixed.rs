//! Fixed-length number lists, read strictly.
//!
//! TOML's deserializer fills a `[f64; N]` from the first N numbers of a
//! longer array and drops the rest, which would hide a typo such as
//! `weights = [0.5, 0.5, 0, 7]`. These readers (`deserialize_with`) take
//! exactly N numbers and otherwise fail, so the error names the key and
//! its line like any other.

use serde::de::Error;
use serde::{Deserialize, Deserializer};

/// Exactly `N` numbers.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    to_array(Vec::<f64>::deserialize(d)?).map_err(D::Error::custom)
}

/// Exactly `N` numbers, for an optional key (with `#[serde(default)]`:
/// called only when the key is there).
pub fn some_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    array(d).map(Some)
}

/// A list of rows of exactly `N` numbers each.
pub fn rows<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .enumerate()
        .map(|(i, row)| to_array(row).map_err(|m| D::Error::custom(format!("row {i}: {m}"))))
        .collect()
}

/// A list of rows of exactly `N` numbers each, for an optional key.
pub fn some_rows<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    rows(d).map(Some)
}

/// A list of polygons, each a list of rows of exactly `N` numbers.
pub fn polygons<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Vec<Vec<[f64; N]>>, D::Error> {
    Vec::<Vec<Vec<f64>>>::deserialize(d)?
        .into_iter()
        .enumerate()
        .map(|(k, poly)| {
            poly.into_iter()
                .enumerate()
                .map(|(i, row)| {
                    to_array(row)
                        .map_err(|m| D::Error::custom(format!("polygon {k}, row {i}: {m}")))
                })
                .collect()
        })
        .collect()
}

fn to_array<const N: usize>(v: Vec<f64>) -> Result<[f64; N], String> {
    let n = v.len();
    v.try_into()
        .map_err(|_| format!("invalid length {n}, expected {N} numbers"))
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Deserialize, Debug)]
    struct T {
        #[serde(default, deserialize_with = "super::array")]
        a: [f64; 3],
        #[serde(default, deserialize_with = "super::rows")]
        r: Vec<[f64; 2]>,
    }

    fn load(text: &str) -> Result<T, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn exactly_n_numbers_or_an_error() {
        let t = load("a = [1, 2.5, 3]\nr = [[1, 2], [3, 4]]").unwrap();
        assert_eq!(t.a, [1.0, 2.5, 3.0]);
        assert_eq!(t.r, vec![[1.0, 2.0], [3.0, 4.0]]);
        for (text, want) in [
            ("a = [1, 2, 3, 4]", "invalid length 4, expected 3"),
            ("a = [1, 2]", "invalid length 2, expected 3"),
            (
                "r = [[1, 2], [3, 4, 5]]",
                "row 1: invalid length 3, expected 2",
            ),
            ("a = [1, \"x\", 3]", "invalid type"),
        ] {
            let e = load(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
