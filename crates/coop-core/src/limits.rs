//! The limits every layer checks against, in one leaf that imports nothing:
//! the most steps and the largest seed a run takes, the most threads, and
//! byte counts in words for the messages that name them.

/// The most steps a run may take: every step's metrics and poses are kept.
pub const MAX_STEPS: u64 = 100_000_000;

/// The largest master seed: every seed a run accepts can be written back
/// into its scenario as a TOML integer (a signed 64-bit value), so a log's
/// stored scenario always loads again.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// The most worker threads a run may ask for.
pub const MAX_THREADS: usize = 1024;

/// Bytes in words: `1.3 GB`, `512 MB`.
pub fn human_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.0} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}
