//! A small, allocation-light JSON writer for the per-step log messages,
//! which are written thousands of times per run. Numbers use Rust's
//! shortest round-trip formatting; callers only pass finite values.

use std::fmt::Write;

/// Appends JSON to a `String`.
#[derive(Default)]
pub struct JsonOut {
    /// The text so far.
    pub buf: String,
}

impl JsonOut {
    /// A writer with `cap` bytes reserved.
    pub fn with_capacity(cap: usize) -> Self {
        Self {
            buf: String::with_capacity(cap),
        }
    }

    /// Appends raw JSON text.
    #[inline]
    pub fn raw(&mut self, s: &str) -> &mut Self {
        self.buf.push_str(s);
        self
    }

    /// Appends a finite number (non-finite values become 0).
    #[inline]
    pub fn num(&mut self, x: f64) -> &mut Self {
        let x = if x.is_finite() { x } else { 0.0 };
        let _ = write!(self.buf, "{x}");
        self
    }

    /// Appends an unsigned integer.
    #[inline]
    pub fn int(&mut self, x: u64) -> &mut Self {
        let _ = write!(self.buf, "{x}");
        self
    }

    /// Appends a JSON string (escaped).
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.buf.push('"');
        for ch in s.chars() {
            match ch {
                '"' => self.buf.push_str("\\\""),
                '\\' => self.buf.push_str("\\\\"),
                c if (c as u32) < 0x20 => {
                    let _ = write!(self.buf, "\\u{:04x}", c as u32);
                }
                c => self.buf.push(c),
            }
        }
        self.buf.push('"');
        self
    }

    /// `{"sec":..,"nsec":..}` for `ns` nanoseconds.
    pub fn time(&mut self, ns: u64) -> &mut Self {
        let _ = write!(
            self.buf,
            r#"{{"sec":{},"nsec":{}}}"#,
            ns / 1_000_000_000,
            ns % 1_000_000_000
        );
        self
    }

    /// A foxglove.Pose at (x, y, z) with yaw (radians).
    pub fn pose(&mut self, x: f64, y: f64, z: f64, yaw: f64) -> &mut Self {
        self.raw(r#"{"position":{"x":"#)
            .num(x)
            .raw(r#","y":"#)
            .num(y)
            .raw(r#","z":"#)
            .num(z);
        self.raw(r#"},"orientation":{"x":0,"y":0,"z":"#)
            .num((yaw / 2.0).sin())
            .raw(r#","w":"#)
            .num((yaw / 2.0).cos())
            .raw("}}")
    }

    /// A foxglove.Color.
    pub fn color(&mut self, c: [f64; 4]) -> &mut Self {
        self.raw(r#"{"r":"#)
            .num(c[0])
            .raw(r#","g":"#)
            .num(c[1])
            .raw(r#","b":"#)
            .num(c[2]);
        self.raw(r#","a":"#).num(c[3]).raw("}")
    }

    /// A foxglove.Point3.
    pub fn point(&mut self, x: f64, y: f64, z: f64) -> &mut Self {
        self.raw(r#"{"x":"#)
            .num(x)
            .raw(r#","y":"#)
            .num(y)
            .raw(r#","z":"#)
            .num(z)
            .raw("}")
    }

    /// A foxglove.LinePrimitive through `points` (x, y) at height `z`.
    pub fn line(
        &mut self,
        kind: u8,
        points: impl Iterator<Item = (f64, f64)>,
        z: f64,
        thickness: f64,
        color: [f64; 4],
    ) -> &mut Self {
        self.raw(r#"{"type":"#)
            .int(u64::from(kind))
            .raw(r#","pose":"#)
            .pose(0.0, 0.0, 0.0, 0.0);
        self.raw(r#","thickness":"#)
            .num(thickness)
            .raw(r#","scale_invariant":false,"points":["#);
        for (i, (x, y)) in points.enumerate() {
            if i > 0 {
                self.raw(",");
            }
            self.point(x, y, z);
        }
        self.raw(r#"],"color":"#)
            .color(color)
            .raw(r#","colors":[],"indices":[]}"#)
    }

    /// The start of a foxglove.SceneEntity up to (and including) `"arrows":`.
    pub fn entity_start(&mut self, ns: u64, id: &str, metadata: &[(&str, &str)]) -> &mut Self {
        self.raw(r#"{"timestamp":"#)
            .time(ns)
            .raw(r#","frame_id":"map","id":"#)
            .string(id);
        self.raw(r#","lifetime":{"sec":0,"nsec":0},"frame_locked":false,"metadata":["#);
        for (i, (k, v)) in metadata.iter().enumerate() {
            if i > 0 {
                self.raw(",");
            }
            self.raw(r#"{"key":"#)
                .string(k)
                .raw(r#","value":"#)
                .string(v)
                .raw("}");
        }
        self.raw(r#"],"arrows":"#)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_valid_json() {
        let mut j = JsonOut::default();
        j.raw("[")
            .pose(1.5, -2.0, 0.0, 0.3)
            .raw(",")
            .string("a\"b\\c\n")
            .raw(",")
            .time(1_500_000_000);
        j.raw(",")
            .line(
                0,
                [(0.0, 1.0), (2.0, 3.0)].into_iter(),
                0.5,
                1.0,
                [1.0, 0.0, 0.0, 1.0],
            )
            .raw("]");
        let v: serde_json::Value = serde_json::from_str(&j.buf).unwrap();
        assert_eq!(v[0]["position"]["x"], 1.5);
        assert_eq!(v[1], "a\"b\\c\n");
        assert_eq!(v[2]["nsec"], 500_000_000);
        assert_eq!(v[3]["points"][1]["y"], 3.0);
    }
}
