//! A uniform-grid spatial index over the plan points the team knows, so
//! that the rivaling force (eqs. 1-2) looks only at vehicles that can pass
//! condition 1 (within mu_bar) instead of at every pair: O(N · neighbours)
//! per step instead of O(N²). Candidates come back sorted by vehicle id, so
//! the force sums in the same order as a scan of every vehicle and the
//! result is bit-for-bit the same.

use crate::geom::Vec2;

use super::rivaling::KnownPath;

/// Buckets of side >= mu_bar over the region.
#[derive(Clone, Debug, Default)]
pub struct PathIndex {
    cell: f64,
    cols: usize,
    rows: usize,
    buckets: Vec<Vec<u32>>,
    /// Whether the last rebuild saw at most [`SCAN_UP_TO`] known points:
    /// then `all` lists them, which is cheaper than visiting nine buckets
    /// and sorting, and the buckets are not used.
    scan: bool,
    /// Every known id, in order, when `scan`.
    all: Vec<u32>,
}

/// Known points up to which [`PathIndex::near`] lists them all.
const SCAN_UP_TO: usize = 16;

impl PathIndex {
    /// An index over [0, width] x [0, height] for neighbours within `radius`.
    pub fn new(width: f64, height: f64, radius: f64) -> Self {
        // At most 4096 x 4096 buckets; a bucket is never narrower than the radius.
        let cell = radius.max(width / 4096.0).max(height / 4096.0).max(1e-9);
        let cols = ((width / cell).ceil() as usize).max(1);
        let rows = ((height / cell).ceil() as usize).max(1);
        Self {
            cell,
            cols,
            rows,
            buckets: vec![Vec::new(); cols * rows],
            scan: true,
            all: Vec::new(),
        }
    }

    fn bucket_of(&self, p: Vec2) -> (usize, usize) {
        let x = ((p.x / self.cell).floor().max(0.0) as usize).min(self.cols - 1);
        let y = ((p.y / self.cell).floor().max(0.0) as usize).min(self.rows - 1);
        (x, y)
    }

    /// Rebuilds the index from the known plan points (by vehicle id).
    pub fn rebuild(&mut self, known: &[Option<KnownPath>]) {
        self.all.clear();
        self.all.extend(
            known
                .iter()
                .enumerate()
                .filter(|(_, k)| k.is_some())
                .map(|(id, _)| id as u32),
        );
        self.scan = self.all.len() <= SCAN_UP_TO;
        if self.scan {
            return;
        }
        self.all.clear();
        self.buckets.iter_mut().for_each(Vec::clear);
        for (id, k) in known.iter().enumerate() {
            if let Some(k) = k {
                let (x, y) = self.bucket_of(k.point);
                self.buckets[y * self.cols + x].push(id as u32);
            }
        }
    }

    /// The ids of every known point within one bucket of `p` (a superset of
    /// those within the radius; every known point when there are few),
    /// sorted, without `skip`.
    pub fn near(&self, p: Vec2, skip: usize, out: &mut Vec<u32>) {
        out.clear();
        if self.scan {
            out.extend(self.all.iter().filter(|&&id| id as usize != skip));
            return;
        }
        let (bx, by) = self.bucket_of(p);
        for y in by.saturating_sub(1)..=(by + 1).min(self.rows - 1) {
            for x in bx.saturating_sub(1)..=(bx + 1).min(self.cols - 1) {
                out.extend(
                    self.buckets[y * self.cols + x]
                        .iter()
                        .filter(|&&id| id as usize != skip),
                );
            }
        }
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    #[test]
    fn finds_every_point_within_the_radius() {
        let mut rng = Stream::derive(1, "index", 0);
        let mut index = PathIndex::new(500.0, 300.0, 40.0);
        // Many points (the buckets), few (the list of all), then many again.
        for n in [300, 12, 0, 20, 300] {
            check(&mut rng, &mut index, n);
        }
    }

    fn check(rng: &mut Stream, index: &mut PathIndex, n: usize) {
        let known: Vec<Option<KnownPath>> = (0..n)
            .map(|i| {
                (i % 7 != 0).then(|| KnownPath {
                    point: Vec2::new(rng.range(0.0, 500.0), rng.range(0.0, 300.0)),
                    heading: 0.0,
                })
            })
            .collect();
        index.rebuild(&known);
        let mut out = Vec::new();
        for probe in 0..50 {
            let p = Vec2::new(rng.range(0.0, 500.0), rng.range(0.0, 300.0));
            index.near(p, probe, &mut out);
            assert!(out.windows(2).all(|w| w[0] < w[1]), "sorted, no duplicates");
            assert!(
                out.iter().all(|&id| id as usize != probe
                    && known.get(id as usize).is_some_and(Option::is_some)),
                "only known points, not the probe's own"
            );
            for (id, k) in known.iter().enumerate() {
                if let Some(k) = k {
                    if id != probe && (k.point - p).norm() <= 40.0 {
                        assert!(out.contains(&(id as u32)), "{id} missing");
                    }
                }
            }
        }
    }
}
