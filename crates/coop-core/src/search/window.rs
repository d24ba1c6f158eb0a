//! The pieces of the *ledger* representation of the team's knowledge
//! (`super::knowledge`): where visits commute (a grid map without decay),
//! a vehicle's certainty of a cell is the prior's after as many visits as
//! it has heard of there, so its map is fixed by the batches it has heard
//! ([`super::gossip`]) and its own unsent visits. Nobody keeps it whole:
//!
//! - [`TileIndex`] lists, per tile of [`TILE`] x [`TILE`] cells, the
//!   batches with visits in it (and each batch's cells by tile, as their
//!   place in the tile), so a
//!   vehicle's count of a cell, or of a whole tile, is found from the
//!   batches it heard;
//! - each vehicle keeps a [`Window`]: its map, materialised, over the tiles
//!   its decisions can read (around its position, as far as the planner's
//!   regions reach), with exact per-row prefix sums of the fixed-point
//!   uncertainty ([`crate::map::FIXED_BITS`]), kept up to date as it senses
//!   and hears.
//!
//! Memory is the batches (every visit once), one bit per batch per vehicle,
//! and a few tiles per vehicle: not one map per vehicle.

use crate::map::{to_fixed, GridGeometry, LearningMap, Spans};

/// Side of a tile, cells.
pub const TILE: usize = 32;
const SHIFT: usize = 5;

/// The batches with visits in each tile.
#[derive(Clone, Debug)]
pub struct TileIndex {
    cols: usize,
    rows: usize,
    /// Tiles along x and along y.
    pub nx: usize,
    /// Tiles along y.
    pub ny: usize,
    /// Per tile: (batch, start, end) into that batch's `local` cells.
    per_tile: Vec<Vec<(u32, u32, u32)>>,
    /// Per batch: the box of its cells, (row0, row1, col0, col1), ends exclusive.
    boxes: Vec<(u32, u32, u32, u32)>,
    /// Per batch: (tile, start, end) into `local`, tile by tile.
    tiles: Vec<Vec<(u32, u32, u32)>>,
    /// Per batch: its cells sorted by tile, as (row in tile) * 32 + column
    /// in tile.
    local: Vec<Vec<u16>>,
}

impl TileIndex {
    /// An empty index over `g`.
    pub fn new(g: &GridGeometry) -> Self {
        let (nx, ny) = (g.cols.div_ceil(TILE), g.rows.div_ceil(TILE));
        Self {
            cols: g.cols,
            rows: g.rows,
            nx,
            ny,
            per_tile: vec![Vec::new(); nx * ny],
            boxes: Vec::new(),
            tiles: Vec::new(),
            local: Vec::new(),
        }
    }

    /// The tile of `cell`.
    #[inline]
    pub fn tile_of(&self, cell: u32) -> usize {
        let (r, c) = (cell as usize / self.cols, cell as usize % self.cols);
        (r >> SHIFT) * self.nx + (c >> SHIFT)
    }

    /// Adds batch `id` (ids come in order) with `cells`.
    pub fn add(&mut self, id: u32, cells: &[u32]) {
        debug_assert_eq!(id as usize, self.local.len());
        let mut s: Vec<(u32, u32)> = cells.iter().map(|&c| (self.tile_of(c) as u32, c)).collect();
        s.sort_unstable();
        let mut bx = (u32::MAX, 0, u32::MAX, 0);
        for &(_, c) in &s {
            let (r, col) = (
                (c as usize / self.cols) as u32,
                (c as usize % self.cols) as u32,
            );
            bx = (
                bx.0.min(r),
                bx.1.max(r + 1),
                bx.2.min(col),
                bx.3.max(col + 1),
            );
        }
        let mut start = 0;
        let mut tiles = Vec::new();
        while start < s.len() {
            let t = s[start].0;
            let end = start + s[start..].iter().take_while(|e| e.0 == t).count();
            self.per_tile[t as usize].push((id, start as u32, end as u32));
            tiles.push((t, start as u32, end as u32));
            start = end;
        }
        let mask = TILE - 1;
        self.local.push(
            s.iter()
                .map(|&(_, c)| {
                    let (r, col) = (c as usize / self.cols, c as usize % self.cols);
                    (((r & mask) << SHIFT) | (col & mask)) as u16
                })
                .collect(),
        );
        self.tiles.push(tiles);
        self.boxes.push(bx);
    }

    /// Batch `id`'s box: rows `.0..1`, columns `.2..3`.
    #[inline]
    pub fn box_of(&self, id: u32) -> (u32, u32, u32, u32) {
        self.boxes[id as usize]
    }

    /// How many visits to `cell` are in the batches `heard` accepts.
    pub fn count(&self, cell: u32, heard: impl Fn(u32) -> bool) -> usize {
        let t = self.tile_of(cell);
        let (r, col) = (cell as usize / self.cols, cell as usize % self.cols);
        let want = (((r & (TILE - 1)) << SHIFT) | (col & (TILE - 1))) as u16;
        let mut k = 0;
        for &(b, s, e) in &self.per_tile[t] {
            if heard(b) {
                let cells = &self.local[b as usize][s as usize..e as usize];
                k += cells.iter().filter(|&&c| c == want).count();
            }
        }
        k
    }

    /// Adds one to `counts` (the tile's cells, rows of [`TILE`] cells
    /// whatever the tile's width) for each visit in tile `t` of a batch
    /// `heard` accepts.
    pub fn count_tile(&self, t: usize, heard: impl Fn(u32) -> bool, counts: &mut [u32]) {
        for &(b, s, e) in &self.per_tile[t] {
            if heard(b) {
                for &l in &self.local[b as usize][s as usize..e as usize] {
                    counts[l as usize] += 1;
                }
            }
        }
    }

    /// Tile `t`'s first row and column and its size (edge tiles are smaller).
    pub fn tile_rect(&self, t: usize) -> (usize, usize, usize, usize) {
        let (r0, c0) = ((t / self.nx) * TILE, (t % self.nx) * TILE);
        (r0, c0, TILE.min(self.rows - r0), TILE.min(self.cols - c0))
    }
}

/// Cells in a tile's slot, and prefix-sum entries (a row of `TILE + 1`).
const CELLS: usize = TILE * TILE;
const SUMS: usize = TILE * (TILE + 1);

/// A vehicle's map materialised over the tiles around it: `w` x `w` slots
/// (`w` a power of two), tile (tx, ty) in slot (ty mod w, tx mod w), so a
/// square of `w` tiles a side never puts two tiles in one slot. A tile
/// stays held, and kept current, until a tile of the square needs its slot:
/// a vehicle turning near a tile edge does not materialise it again and
/// again. Each slot's certainties, visit counts and per-row prefix sums of
/// the fixed-point uncertainty sit in three flat arrays (rows of `TILE`
/// cells, and of `TILE + 1` sums), so a region row's sum is one look-up of
/// the slot and two loads.
#[derive(Clone, Debug, Default)]
pub struct Window {
    w: usize,
    /// log2(w).
    shift: u32,
    /// Reach around the position, cells.
    reach: f64,
    /// How far behind the position (against the heading) decisions read.
    behind: f64,
    /// The tile each slot holds (`usize::MAX`: none).
    ids: Vec<usize>,
    /// Each slot's tile: first row, first column, rows, columns.
    geo: Vec<(usize, usize, usize, usize)>,
    count: Vec<u32>,
    theta: Vec<f64>,
    within: Vec<i64>,
    /// The box around every held tile, in cells: rows `.0..1`, columns
    /// `.2..3`.
    held: (usize, usize, usize, usize),
    /// The pose of the last [`Window::ensure`], whose tiles are all held.
    last: Option<(f64, f64, f64)>,
}

impl Window {
    /// A window that holds nothing: every read takes the slow path (for a
    /// vehicle whose strategy does not read its map).
    pub fn none() -> Self {
        Self::default()
    }

    /// A window reaching `reach` cells around the vehicle, and no more than
    /// `behind` cells behind it (against its heading).
    pub fn new(reach: f64, behind: f64) -> Self {
        let w = Self::tiles_across(reach);
        Self {
            w,
            shift: w.trailing_zeros(),
            reach,
            behind,
            ids: vec![usize::MAX; w * w],
            geo: vec![(0, 0, 0, 0); w * w],
            count: Vec::new(),
            theta: Vec::new(),
            within: Vec::new(),
            held: (0, 0, 0, 0),
            last: None,
        }
    }

    /// Tiles across (and down) a window of `reach`: enough for the disc
    /// whatever the vehicle's place within its tile, a power of two.
    pub fn tiles_across(reach: f64) -> usize {
        ((2.0 * reach / TILE as f64).ceil() as usize + 1).next_power_of_two()
    }

    /// Bytes a window of `reach` holds once full: its tiles' counts,
    /// certainties and row sums (20 B a cell).
    pub fn bytes(reach: f64) -> f64 {
        let w = Self::tiles_across(reach) as f64;
        w * w * (TILE * TILE) as f64 * 20.0
    }

    /// The slot of tile column `tx`, row `ty`.
    #[inline]
    fn slot_at(&self, tx: usize, ty: usize) -> usize {
        let mask = self.w - 1;
        ((ty & mask) << self.shift) | (tx & mask)
    }

    /// The slot holding the tile at tile column `tx`, row `ty`, if held.
    #[inline]
    fn held_at(&self, tx: usize, ty: usize, nx: usize) -> Option<usize> {
        if self.w == 0 {
            return None;
        }
        let s = self.slot_at(tx, ty);
        (self.ids[s] == ty * nx + tx).then_some(s)
    }

    /// Materialises the tiles that the window does not hold and that meet
    /// the disc of the reach around (`at_row`, `at_col`) (in cells) no
    /// further than `behind` behind it along `heading` (radians, x along
    /// columns), counting the batches `heard` accepts and the `unsent`
    /// cells.
    #[allow(clippy::too_many_arguments)]
    pub fn ensure<M: LearningMap>(
        &mut self,
        at_row: f64,
        at_col: f64,
        heading: f64,
        prior: &M,
        index: &TileIndex,
        heard: impl Fn(u32) -> bool + Copy,
        unsent: &[u32],
    ) {
        if self.w == 0 || self.last == Some((at_row, at_col, heading)) {
            return;
        }
        self.last = Some((at_row, at_col, heading));
        if self.theta.is_empty() {
            let slots = self.w * self.w;
            self.count = vec![0; slots * CELLS];
            self.theta = vec![0.0; slots * CELLS];
            self.within = vec![0; slots * SUMS];
        }
        let axis = |v: f64, n: usize| {
            let lo = ((v - self.reach).floor().max(0.0) as usize).min(n.saturating_sub(1));
            let hi = ((v + self.reach).floor().max(0.0) as usize).min(n.saturating_sub(1));
            (lo >> SHIFT, (hi >> SHIFT) + 1)
        };
        let (tx0, tx1) = axis(at_col, index.cols);
        let (ty0, ty1) = axis(at_row, index.rows);
        debug_assert!(tx1 - tx0 <= self.w && ty1 - ty0 <= self.w);
        let mut changed = false;
        let (ux, uy) = (heading.cos(), heading.sin());
        let (reach2, behind) = (self.reach * self.reach, self.behind);
        for ty in ty0..ty1 {
            for tx in tx0..tx1 {
                // The tile's cells span [c0, c0 + T] x [r0, r0 + T] (edges).
                let (x0, y0) = ((tx * TILE) as f64, (ty * TILE) as f64);
                let (x1, y1) = (x0 + TILE as f64, y0 + TILE as f64);
                let dx = (x0 - at_col).max(at_col - x1).max(0.0);
                let dy = (y0 - at_row).max(at_row - y1).max(0.0);
                let ahead = (if ux > 0.0 { x1 } else { x0 } - at_col) * ux
                    + (if uy > 0.0 { y1 } else { y0 } - at_row) * uy;
                if dx * dx + dy * dy > reach2 || ahead < -behind {
                    continue;
                }
                let t = ty * index.nx + tx;
                let s = self.slot_at(tx, ty);
                if self.ids[s] != t {
                    self.materialise(s, t, prior, index, heard, unsent);
                    changed = true;
                }
            }
        }
        if changed {
            self.held = (usize::MAX, 0, usize::MAX, 0);
            for (s, &(r0, c0, rows, cols)) in self.geo.iter().enumerate() {
                if self.ids[s] != usize::MAX {
                    self.held = (
                        self.held.0.min(r0),
                        self.held.1.max(r0 + rows),
                        self.held.2.min(c0),
                        self.held.3.max(c0 + cols),
                    );
                }
            }
        }
    }

    /// Tile `t`, materialised into slot `s`.
    fn materialise<M: LearningMap>(
        &mut self,
        s: usize,
        t: usize,
        prior: &M,
        index: &TileIndex,
        heard: impl Fn(u32) -> bool,
        unsent: &[u32],
    ) {
        let (r0, c0, rows, cols) = index.tile_rect(t);
        self.ids[s] = t;
        self.geo[s] = (r0, c0, rows, cols);
        let count = &mut self.count[s * CELLS..(s + 1) * CELLS];
        count.fill(0);
        index.count_tile(t, heard, count);
        let gcols = index.cols;
        for &c in unsent {
            let (r, col) = (c as usize / gcols, c as usize % gcols);
            if (r0..r0 + rows).contains(&r) && (c0..c0 + cols).contains(&col) {
                count[((r - r0) << SHIFT) | (col - c0)] += 1;
            }
        }
        let theta = &mut self.theta[s * CELLS..(s + 1) * CELLS];
        for r in 0..rows {
            let at = (r0 + r) * gcols + c0;
            prior.certainties(at, &mut theta[r * TILE..r * TILE + cols]);
            for c in 0..cols {
                let k = count[r * TILE + c];
                if k > 0 {
                    theta[r * TILE + c] = prior.certainty_after(at + c, k as usize);
                }
            }
        }
        let within = &mut self.within[s * SUMS..(s + 1) * SUMS];
        for r in 0..rows {
            let (t, w) = (
                &theta[r * TILE..r * TILE + cols],
                &mut within[r * (TILE + 1)..r * (TILE + 1) + cols + 1],
            );
            let mut acc = 0;
            w[0] = 0;
            for (wj, &th) in w[1..].iter_mut().zip(t) {
                acc += to_fixed(1.0 - th);
                *wj = acc;
            }
        }
    }

    /// One more visit to the cell (`r`, `c`) of slot `s`'s tile (global
    /// `cell`): its certainty, and the row's prefix sums after it moved by
    /// the change in its fixed-point uncertainty (integers, so exactly the
    /// sums a rebuild gives).
    #[inline]
    fn visit<M: LearningMap>(&mut self, prior: &M, s: usize, cell: usize, r: usize, c: usize) {
        let j = s * CELLS + r * TILE + c;
        let old = self.theta[j];
        let new = prior.certainty_after_next(cell, old, self.count[j] as usize);
        self.theta[j] = new;
        self.count[j] += 1;
        let delta = to_fixed(1.0 - new) - to_fixed(1.0 - old);
        if delta != 0 {
            let cols = self.geo[s].3;
            let row = s * SUMS + r * (TILE + 1);
            for v in &mut self.within[row + c + 1..row + cols + 1] {
                *v += delta;
            }
        }
    }

    /// One more visit to each cell of batch `id` (in `index`) the window
    /// holds, a tile at a time.
    pub fn visit_batch<M: LearningMap>(&mut self, prior: &M, index: &TileIndex, id: u32) {
        if self.w == 0 {
            return;
        }
        let (tiles, local) = (&index.tiles[id as usize], &index.local[id as usize]);
        let gcols = index.cols;
        for &(t, a, b) in tiles {
            let t = t as usize;
            let Some(s) = self.held_at(t % index.nx, t / index.nx, index.nx) else {
                continue;
            };
            let (r0, c0, _, _) = self.geo[s];
            for &l in &local[a as usize..b as usize] {
                let (r, c) = ((l >> SHIFT) as usize, (l as usize) & (TILE - 1));
                self.visit(prior, s, (r0 + r) * gcols + c0 + c, r, c);
            }
        }
    }

    /// One more visit to each cell of `cells` the window holds (sensing
    /// visits by row spans, [`Window::visit_spans`]; this is for tests).
    #[cfg(test)]
    pub fn visit_cells<M: LearningMap>(&mut self, prior: &M, index: &TileIndex, cells: &[u32]) {
        let gcols = index.cols;
        for &cell in cells {
            let (r, col) = (cell as usize / gcols, cell as usize % gcols);
            if let Some(s) = self.held_at(col >> SHIFT, r >> SHIFT, index.nx) {
                let (r0, c0, _, _) = self.geo[s];
                self.visit(prior, s, cell as usize, r - r0, col - c0);
            }
        }
    }

    /// One more visit to each cell of `region`'s row spans the window holds.
    pub fn visit_spans<M: LearningMap>(&mut self, prior: &M, index: &TileIndex, region: &Spans) {
        let gcols = index.cols;
        for (r, a, b) in region.iter() {
            let (mut col, b) = (a as usize, b as usize);
            while col < b {
                let end = b.min(((col >> SHIFT) + 1) << SHIFT);
                if let Some(s) = self.held_at(col >> SHIFT, r >> SHIFT, index.nx) {
                    let (r0, c0, _, _) = self.geo[s];
                    for c in col..end {
                        self.visit(prior, s, r * gcols + c, r - r0, c - c0);
                    }
                }
                col = end;
            }
        }
    }

    /// Whether the box (rows `r0..r1`, columns `c0..c1`) may meet a held
    /// tile (it meets the box around them).
    #[inline]
    pub fn meets(&self, (r0, r1, c0, c1): (u32, u32, u32, u32)) -> bool {
        let (hr0, hr1, hc0, hc1) = self.held;
        (r0 as usize) < hr1 && hr0 < r1 as usize && (c0 as usize) < hc1 && hc0 < c1 as usize
    }

    /// The certainty of the cell at (`row`, `col`) and its visits heard
    /// of, if the window holds it.
    #[inline]
    pub fn certainty(&self, index: &TileIndex, row: usize, col: usize) -> Option<(f64, u32)> {
        let s = self.held_at(col >> SHIFT, row >> SHIFT, index.nx)?;
        let (r0, c0, _, _) = self.geo[s];
        let j = s * CELLS + (row - r0) * TILE + col - c0;
        Some((self.theta[j], self.count[j]))
    }

    /// The fixed-point uncertainty of columns `a..b` of `row`, where the
    /// window holds every tile they cross.
    #[inline]
    pub fn row_sum(&self, index: &TileIndex, row: usize, a: usize, b: usize) -> Option<i64> {
        let mut sum = 0;
        let mut col = a;
        let ty = row >> SHIFT;
        while col < b {
            let s = self.held_at(col >> SHIFT, ty, index.nx)?;
            let (r0, c0, _, cols) = self.geo[s];
            let end = b.min(c0 + cols);
            let w = &self.within[s * SUMS + (row - r0) * (TILE + 1)..];
            sum += w[end - c0] - w[col - c0];
            col = end;
        }
        Some(sum)
    }

    /// Row `r` (tile-local) of tile `t`, if the window holds it.
    pub fn tile_row(&self, t: usize, nx: usize, r: usize) -> Option<&[f64]> {
        let s = self.held_at(t % nx, t / nx, nx)?;
        let cols = self.geo[s].3;
        Some(&self.theta[s * CELLS + r * TILE..s * CELLS + r * TILE + cols])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Grid, SearchMap};
    use crate::rng::Stream;

    /// A window's values and row sums against a dense map of the same
    /// visits, over edge tiles and tile boundaries, as batches are heard,
    /// cells sensed and the window moves.
    #[test]
    fn a_window_holds_exactly_the_dense_map_of_what_was_heard() {
        let g = GridGeometry::new(100.0, 70.0, 1.0);
        let mut rng = Stream::derive(9, "window", 0);
        for lambda in [0.5, 0.3] {
            let theta: Vec<f64> = (0..g.len()).map(|_| rng.range(0.0, 1.0)).collect();
            let prior = Grid::new(g.clone(), theta.clone(), lambda, 0.0);
            let mut dense = Grid::new(g.clone(), theta, lambda, 0.0);
            let mut index = TileIndex::new(&g);
            let mut heard = Vec::new();
            let mut unsent = Vec::new();
            let mut w = Window::new(20.0, 1e9);
            let mut at = (35.0, 40.0);
            for round in 0..30u32 {
                // A batch of 60 visits around a random point; every other
                // one heard.
                let (r0, c0) = (rng.range(0.0, 70.0), rng.range(0.0, 100.0));
                let cells: Vec<u32> = (0..60)
                    .map(|_| {
                        let r = (r0 + rng.range(-6.0, 6.0)).clamp(0.0, 69.0) as usize;
                        let c = (c0 + rng.range(-6.0, 6.0)).clamp(0.0, 99.0) as usize;
                        (r * g.cols + c) as u32
                    })
                    .collect();
                index.add(round, &cells);
                let hear = round % 2 == 0;
                heard.push(hear);
                if hear {
                    for &c in &cells {
                        dense.visit(c as usize);
                    }
                    if w.meets(index.box_of(round)) {
                        w.visit_batch(&prior, &index, round);
                    }
                }
                // Own sensing near the window's centre.
                let own: Vec<u32> = (0..10)
                    .map(|_| {
                        let r = (at.0 + rng.range(-3.0, 3.0)) as usize;
                        let c = (at.1 + rng.range(-3.0, 3.0)) as usize;
                        (r * g.cols + c) as u32
                    })
                    .collect();
                for &c in &own {
                    dense.visit(c as usize);
                }
                w.visit_cells(&prior, &index, &own);
                unsent.extend_from_slice(&own);
                if round % 5 == 4 {
                    at = (rng.range(5.0, 65.0), rng.range(5.0, 95.0));
                }
                let h = heard.clone();
                w.ensure(at.0, at.1, 0.0, &prior, &index, |b| h[b as usize], &unsent);
                let mut held = 0;
                for r in 0..g.rows {
                    for c in 0..g.cols {
                        if let Some((v, _)) = w.certainty(&index, r, c) {
                            assert_eq!(v, dense.certainty(r * g.cols + c), "({r}, {c})");
                            held += 1;
                        }
                    }
                    for (a, b) in [(0, g.cols), (3, 40), (31, 33), (60, 97)] {
                        if let Some(s) = w.row_sum(&index, r, a, b) {
                            let want: i64 = (a..b)
                                .map(|c| to_fixed(1.0 - dense.certainty(r * g.cols + c)))
                                .sum();
                            assert_eq!(s, want, "row {r}, {a}..{b}");
                        }
                    }
                }
                assert!(held >= 1024, "at least a tile: {held}");
                // Every cell within the reach is held.
                let (r0, r1) = (
                    (at.0 - 20.0).max(0.0) as usize,
                    ((at.0 + 20.0) as usize).min(69),
                );
                let (c0, c1) = (
                    (at.1 - 20.0).max(0.0) as usize,
                    ((at.1 + 20.0) as usize).min(99),
                );
                for r in r0..=r1 {
                    for c in c0..=c1 {
                        assert!(
                            w.certainty(&index, r, c).is_some(),
                            "({r}, {c}) near {at:?}"
                        );
                    }
                }
                for cell in (0..g.len() as u32).step_by(37) {
                    let k = index.count(cell, |b| h[b as usize])
                        + unsent.iter().filter(|&&c| c == cell).count();
                    assert_eq!(
                        prior.certainty_after(cell as usize, k),
                        dense.certainty(cell as usize)
                    );
                }
            }
        }
    }
}
