//! A small, allocation-light JSON writer for the per-step log messages,
//! which are written thousands of times per run. Numbers are written as
//! Rust's `Display` writes them (the shortest digits that round-trip, never
//! an exponent); callers only pass finite values.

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

    /// Appends a finite number (non-finite values become 0), as `{x}` writes it.
    #[inline]
    pub fn num(&mut self, x: f64) -> &mut Self {
        let x = if x.is_finite() { x } else { 0.0 };
        push_num(&mut self.buf, x);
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

    /// A foxglove.LinePrimitive through `points` (x, y) at height `z`, with
    /// the colour as [`JsonOut::color`] writes it.
    pub fn line(
        &mut self,
        kind: u8,
        points: impl Iterator<Item = (f64, f64)>,
        z: f64,
        thickness: f64,
        color: &str,
    ) -> &mut Self {
        self.line_start(kind, thickness);
        let mut zs = String::new();
        push_num(&mut zs, z);
        for (i, (x, y)) in points.enumerate() {
            if i > 0 {
                self.raw(",");
            }
            push_point(&mut self.buf, x, y, &zs);
        }
        self.line_end().raw(color).raw(LINE_TAIL)
    }

    /// As [`JsonOut::line`], with the points already written as JSON
    /// (Point3 objects separated by commas, as [`push_point`] writes them)
    /// and the colour as [`JsonOut::color`] writes it.
    pub fn line_json(&mut self, kind: u8, points: &str, thickness: f64, color: &str) -> &mut Self {
        self.line_start(kind, thickness)
            .raw(points)
            .line_end()
            .raw(color)
            .raw(LINE_TAIL)
    }

    fn line_start(&mut self, kind: u8, thickness: f64) -> &mut Self {
        self.raw(r#"{"type":"#)
            .int(u64::from(kind))
            .raw(r#","pose":"#)
            .raw(IDENTITY_POSE)
            .raw(r#","thickness":"#)
            .num(thickness)
            .raw(r#","scale_invariant":false,"points":["#)
    }

    fn line_end(&mut self) -> &mut Self {
        self.raw(r#"],"color":"#)
    }

    /// The start of a foxglove.SceneEntity up to (and including) `"arrows":`;
    /// `frame` is the frame's name as a JSON string (quoted and escaped).
    pub fn entity_start(
        &mut self,
        ns: u64,
        frame: &str,
        id: &str,
        metadata: &[(&str, &str)],
    ) -> &mut Self {
        self.raw(r#"{"timestamp":"#)
            .time(ns)
            .raw(r#","frame_id":"#)
            .raw(frame)
            .raw(r#","id":"#)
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

/// `pose(0, 0, 0, 0)` as [`JsonOut::pose`] writes it.
const IDENTITY_POSE: &str =
    r#"{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}}"#;

/// What follows a line primitive's colour.
const LINE_TAIL: &str = r#","colors":[],"indices":[]}"#;

/// Appends the foxglove.Point3 (`x`, `y`, z) to `buf`, `z` already as text.
pub(crate) fn push_point(buf: &mut String, x: f64, y: f64, z: &str) {
    buf.push_str(r#"{"x":"#);
    push_num(buf, if x.is_finite() { x } else { 0.0 });
    buf.push_str(r#","y":"#);
    push_num(buf, if y.is_finite() { y } else { 0.0 });
    buf.push_str(r#","z":"#);
    buf.push_str(z);
    buf.push('}');
}

/// Appends finite `x` to `buf` exactly as `write!(buf, "{x}")` does, several
/// times faster.
///
/// zmij (Schubfach) finds the shortest digits that round-trip and, of those,
/// the closest to `x`, as std does; where two are equally close the two
/// break the tie differently, so std writes those. Where zmij writes no
/// exponent (1e-5 <= |x| < 1e16) its text is std's but for a trailing `.0`
/// on whole numbers; values it writes with an exponent take std's path too.
#[inline]
pub(crate) fn push_num(buf: &mut String, x: f64) {
    let mut b = zmij::Buffer::new();
    let s = b.format_finite(x);
    if s.as_bytes().contains(&b'e') || may_tie(x, s) {
        let _ = write!(buf, "{x}");
    } else {
        buf.push_str(s.strip_suffix(".0").unwrap_or(s));
    }
}

/// Whether `x`, written as `s` (no exponent) with the shortest digits, could
/// lie exactly halfway between two candidates of that length.
///
/// Two candidates of n significant digits both round to `x` only where their
/// spacing is at most ulp(x) < 2.3e-16 |x|, so n >= 16; and `x` is halfway
/// between them only where its exact decimal expansion has n + 1 digits. With
/// x = m 2^q (m odd) that expansion has -q decimals (none for q >= 0, so at
/// most 16 digits below 1e16), and at most 4 zeros after the point for |x| >=
/// 1e-5: n + 1 <= 18 digits need -q <= 22.
#[inline]
fn may_tie(x: f64, s: &str) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let q = e + m.trailing_zeros() as i32;
    if !(-22..0).contains(&q) {
        return false;
    }
    let digits = s
        .bytes()
        .filter(u8::is_ascii_digit)
        .skip_while(|&d| d == b'0')
        .count();
    digits >= 16
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `push_num` against std's `Display` on `n` values of each kind.
    fn compare_with_std(n: usize) {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let unit = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64;
        let check = |v: f64| {
            if !v.is_finite() {
                return;
            }
            let mut s = String::new();
            push_num(&mut s, v);
            assert_eq!(s, format!("{v}"), "bits {:#x}", v.to_bits());
        };
        for v in [
            0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.3, 1e-5, 9.99e-6, 1e15, 1e16, 1e21, 1e300,
        ] {
            check(v);
            check(f64::from_bits(v.to_bits() + 1));
            check(f64::from_bits(v.to_bits().saturating_sub(1)));
        }
        // Exact ties between two 17-digit candidates, where zmij and std differ.
        for v in [
            100.0 + 2f64.powi(-15),
            1e14 + 0.125,
            1e13 + 0.0625,
            f64::from_bits(0xc30c_9bbd_e3da_0f6a),
        ] {
            check(v);
        }
        for v in [f64::MIN_POSITIVE, f64::MAX, f64::EPSILON, 5e-324] {
            check(v);
            check(-v);
        }
        for _ in 0..n {
            // Any finite bit pattern, region coordinates, unit-circle values,
            // short decimals, whole numbers and tiny values.
            check(f64::from_bits(next()));
            check(400.0 * unit(next()) - 100.0);
            check((6.3 * unit(next())).sin());
            let r = next();
            check((r % 100_000) as f64 / 10f64.powi((r >> 40) as i32 % 8));
            check((next() >> 12) as f64);
            check(f64::from_bits(next() % (1u64 << 62)) * 1e-300);
            // Short dyadic fractions m 2^q, the only values that can tie.
            let r = next();
            let q = (r % 23) as i32;
            check((r >> (11 + (r >> 59))) as f64 * 2f64.powi(-q));
        }
    }

    #[test]
    fn numbers_are_written_as_display_writes_them() {
        compare_with_std(200_000);
    }

    #[test]
    #[ignore = "long: 20 million values of each kind"]
    fn numbers_are_written_as_display_writes_them_long() {
        compare_with_std(20_000_000);
    }

    #[test]
    fn shortcuts_write_what_the_general_writers_do() {
        let mut j = JsonOut::default();
        j.pose(0.0, 0.0, 0.0, 0.0);
        assert_eq!(j.buf, IDENTITY_POSE);
        let pts = [(1.5, -2.25), (0.1, 1e-7)];
        let mut c = JsonOut::default();
        c.color([0.9, 0.1, 0.0, 1.0]);
        let mut a = JsonOut::default();
        a.line(1, pts.iter().copied(), 0.2, 0.4, &c.buf);
        let mut text = String::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            push_point(&mut text, x, y, "0.2");
        }
        let mut b = JsonOut::default();
        b.line_json(1, &text, 0.4, &c.buf);
        assert_eq!(a.buf, b.buf);
        // A point as `num` writes each coordinate.
        assert!(
            a.buf.contains(r#"{"x":0.1,"y":0.0000001,"z":0.2}"#),
            "{}",
            a.buf
        );
        assert!(a.buf.contains(
            r#""pose":{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}}"#
        ));
    }

    #[test]
    fn writes_valid_json() {
        let mut j = JsonOut::default();
        j.raw("[")
            .pose(1.5, -2.0, 0.0, 0.3)
            .raw(",")
            .string("a\"b\\c\n")
            .raw(",")
            .time(1_500_000_000);
        let mut red = JsonOut::default();
        red.color([1.0, 0.0, 0.0, 1.0]);
        j.raw(",")
            .line(0, [(0.0, 1.0), (2.0, 3.0)].into_iter(), 0.5, 1.0, &red.buf)
            .raw("]");
        let v: serde_json::Value = serde_json::from_str(&j.buf).unwrap();
        assert_eq!(v[0]["position"]["x"], 1.5);
        assert_eq!(v[1], "a\"b\\c\n");
        assert_eq!(v[2]["nsec"], 500_000_000);
        assert_eq!(v[3]["points"][1]["y"], 3.0);
    }
}
