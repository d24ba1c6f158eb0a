//! Reading what a user hands in: a scenario file, capped at
//! [`MAX_SCENARIO_BYTES`] so that `/dev/zero` or a runaway generator is
//! refused at once, and a log, whose magic bytes are checked before the rest
//! is read. The CLI and the wheel (`coop.load`, `coop.read_log`) both read
//! through here.

use std::io::Read;
use std::path::Path;

use coop_core::map::raster::Raster;
pub use coop_core::scenario::MAX_SCENARIO_BYTES;

/// The eight bytes an MCAP file starts with.
const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// The text of the scenario at `path`, or a message saying why not (a
/// missing file, a file over [`MAX_SCENARIO_BYTES`], not UTF-8).
pub fn read_scenario(path: &Path) -> Result<String, String> {
    let cannot = |e: std::io::Error| format!("cannot read scenario {}: {e}", path.display());
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENARIO_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(format!(
            "cannot read scenario {}: it is larger than {} MiB (a scenario is a TOML file \
             of options, not data)",
            path.display(),
            MAX_SCENARIO_BYTES >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|_| {
        format!(
            "cannot read scenario {}: it is not UTF-8 text",
            path.display()
        )
    })
}

/// A data file a scenario names (a raster prior) is refused over this
/// size (1 GiB).
pub const MAX_DATA_BYTES: usize = 1 << 30;

/// A raster already read, by the path it resolved to.
pub type Known = Vec<(String, std::sync::Arc<Raster>)>;

/// How the CLI and the wheel read the data files a scenario names
/// ([`coop_core::scenario::ReadFile`]): a relative path from `base` (the
/// scenario file's folder), resolved to an absolute one, which the resolved
/// scenario then names; a raster in `known` (what a loaded scenario holds,
/// [`coop_core::Scenario::rasters`]) is served as it is, so the variants of
/// one scenario (a sweep's grid points) read, parse and hold it once; any
/// other is read, capped at [`MAX_DATA_BYTES`], and parsed.
pub fn file_reader(
    base: &Path,
    known: Known,
) -> impl Fn(&str) -> Result<(String, std::sync::Arc<Raster>), String> + '_ {
    move |file: &str| {
        let p = Path::new(file);
        let joined = if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
        let path = std::path::absolute(&joined).unwrap_or(joined);
        let shown = path.display().to_string();
        if let Some((_, r)) = known.iter().find(|(k, _)| *k == shown) {
            return Ok((shown, r.clone()));
        }
        let cannot = |e: std::io::Error| format!("cannot read {shown}: {e}");
        let f = std::fs::File::open(&path).map_err(cannot)?;
        let mut bytes = Vec::new();
        f.take(MAX_DATA_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(cannot)?;
        if bytes.len() > MAX_DATA_BYTES {
            return Err(format!(
                "cannot read {shown}: it is larger than {} MiB",
                MAX_DATA_BYTES >> 20
            ));
        }
        let raster = Raster::parse(&bytes, &shown).map_err(|e| format!("{shown}: {e}"))?;
        Ok((shown, std::sync::Arc::new(raster)))
    }
}

/// The folder a scenario at `path` reads its relative data files from.
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Whether the file at `path` starts with MCAP's magic bytes.
pub fn is_mcap(path: &Path) -> bool {
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MCAP_MAGIC.len() as u64).read_to_end(&mut head))
        .is_ok_and(|_| head == MCAP_MAGIC)
}

/// The bytes of the log at `path`, once its first eight bytes show it is
/// an MCAP file (anything else is refused before more is read).
pub fn read_log_file(path: &Path) -> Result<Vec<u8>, String> {
    let cannot = |e: std::io::Error| format!("cannot read {}: {e}", path.display());
    let mut file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::with_capacity(MCAP_MAGIC.len());
    (&mut file)
        .take(MCAP_MAGIC.len() as u64)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes != MCAP_MAGIC {
        return Err(format!(
            "{} is not an MCAP log (it does not start with MCAP's magic bytes)",
            path.display()
        ));
    }
    file.read_to_end(&mut bytes).map_err(cannot)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_inputs_are_refused_after_a_bounded_read() {
        let zero = Path::new("/dev/zero");
        if !zero.exists() {
            return;
        }
        let e = read_scenario(zero).unwrap_err();
        assert!(e.contains("larger than"), "{e}");
        let e = read_log_file(zero).unwrap_err();
        assert!(e.contains("not an MCAP log"), "{e}");
    }

    #[test]
    fn a_known_raster_is_served_without_reading_and_others_are_read_beside_the_scenario() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("p.csv"), "0.25,0.5\n").unwrap();
        let read = file_reader(dir.path(), Vec::new());
        let (path, r) = read("p.csv").unwrap();
        assert!(
            Path::new(&path).is_absolute() && path.ends_with("p.csv"),
            "{path}"
        );
        assert_eq!(r.values, [0.25, 0.5]);
        // A variant of the same scenario gets the same raster, not a copy,
        // even once the file is gone.
        std::fs::remove_file(dir.path().join("p.csv")).unwrap();
        let again = file_reader(dir.path(), vec![(path.clone(), r.clone())]);
        let (p2, r2) = again("p.csv").unwrap();
        assert_eq!(p2, path);
        assert!(std::sync::Arc::ptr_eq(&r, &r2));
        let e = file_reader(dir.path(), Vec::new())("p.csv").unwrap_err();
        assert!(e.contains("cannot read") && e.contains("p.csv"), "{e}");
    }
}
