//! A region of the grid as one interval of columns per row.
//!
//! The planner's regions (the sweep rectangle of S1, the triangle of S2) and
//! a sensor's footprint are convex, so the cells whose centres they contain
//! form one run of columns in each row. Held this way a region sum is two
//! prefix-sum look-ups per row ([`super::Grid`]), and two regions intersect
//! row by row without enumerating cells.

use std::ops::Range;

/// Rows `row0..row0 + cols.len()`, each with the columns `[a, b)` inside.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Spans {
    /// First row.
    pub row0: usize,
    /// Per row from `row0`: the columns `[a, b)` inside (`a == b`: none;
    /// `a` is then any column up to the grid's width).
    pub cols: Vec<(u32, u32)>,
    /// At most the smallest column of any span (meaningless when empty):
    /// the columns `col_lo..col_hi` hold every cell inside, and may hold
    /// more (the row pass of the planner's regions counts empty rows' ends).
    pub col_lo: u32,
    /// At least one past the largest column of any span.
    pub col_hi: u32,
}

// By hand so that `clone_from` reuses the row buffer (the derived one
// allocates a new one): recycled spans are refilled every step.
impl Clone for Spans {
    fn clone(&self) -> Self {
        Self {
            row0: self.row0,
            cols: self.cols.clone(),
            col_lo: self.col_lo,
            col_hi: self.col_hi,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.row0 = source.row0;
        self.cols.clone_from(&source.cols);
        self.col_lo = source.col_lo;
        self.col_hi = source.col_hi;
    }
}

impl Spans {
    /// Empties the region, keeping its buffer.
    pub fn clear(&mut self) {
        self.row0 = 0;
        self.cols.clear();
        self.col_lo = u32::MAX;
        self.col_hi = 0;
    }

    /// Starts a region at `row0` (after [`Spans::clear`]).
    #[cfg(test)] // regions are built by the row passes; tests build them by hand
    pub fn start(&mut self, row0: usize) {
        self.clear();
        self.row0 = row0;
    }

    /// Appends the next row's columns `[a, b)`. Empty rows before the first
    /// non-empty one are not stored (the region starts one row later).
    #[cfg(test)]
    pub fn push(&mut self, a: u32, b: u32) {
        if a < b {
            self.col_lo = self.col_lo.min(a);
            self.col_hi = self.col_hi.max(b);
            self.cols.push((a, b));
        } else if self.cols.is_empty() {
            self.row0 += 1;
        } else {
            self.cols.push((0, 0));
        }
    }

    /// Makes `cols`, one entry per row from `row0` on with every empty row
    /// as some `(a, a)`, a region whose non-empty rows lie within the
    /// columns `col_lo..col_hi`: empty rows at both ends are dropped.
    pub(crate) fn finish(&mut self, row0: usize, col_lo: u32, col_hi: u32) {
        let Some(first) = self.cols.iter().position(|&(a, b)| a < b) else {
            self.clear();
            return;
        };
        let last = self.cols.iter().rposition(|&(a, b)| a < b).unwrap_or(first);
        self.cols.truncate(last + 1);
        if first > 0 {
            self.cols.copy_within(first.., 0);
            self.cols.truncate(last + 1 - first);
        }
        self.row0 = row0 + first;
        self.col_lo = col_lo;
        self.col_hi = col_hi;
        debug_assert!(self.cols.iter().all(|&(a, b)| a <= b));
        debug_assert!(self.iter().all(|(_, a, b)| col_lo <= a && b <= col_hi));
    }

    /// Drops empty rows at the end, so `rows()` is tight.
    #[cfg(test)]
    pub fn trim(&mut self) {
        while self.cols.last().is_some_and(|&(a, b)| a >= b) {
            self.cols.pop();
        }
        if self.cols.is_empty() {
            self.clear();
        }
    }

    /// The rows the region spans.
    pub fn rows(&self) -> Range<usize> {
        self.row0..self.row0 + self.cols.len()
    }

    /// Whether no cell is inside.
    pub fn is_empty(&self) -> bool {
        self.cols.iter().all(|&(a, b)| a >= b)
    }

    /// Number of cells inside.
    pub fn cell_count(&self) -> usize {
        self.cols.iter().map(|&(a, b)| (b - a) as usize).sum()
    }

    /// `(row, a, b)` for every non-empty row, in row order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, u32, u32)> + '_ {
        let r0 = self.row0;
        self.cols
            .iter()
            .enumerate()
            .filter(|(_, &(a, b))| a < b)
            .map(move |(i, &(a, b))| (r0 + i, a, b))
    }

    /// Calls `f` with the row-major index of every cell inside, in order.
    pub fn for_each_cell(&self, grid_cols: usize, mut f: impl FnMut(usize)) {
        for (r, a, b) in self.iter() {
            let base = r * grid_cols;
            for c in a..b {
                f(base + c as usize);
            }
        }
    }

    /// The columns `[a, b)` of row `row` (empty outside the region).
    #[inline]
    pub fn span(&self, row: usize) -> (u32, u32) {
        match row.checked_sub(self.row0) {
            Some(i) if i < self.cols.len() => self.cols[i],
            _ => (0, 0),
        }
    }

    /// Whether the cell at (`row`, `col`) is inside.
    #[inline]
    pub fn contains(&self, row: usize, col: u32) -> bool {
        let (a, b) = self.span(row);
        a <= col && col < b
    }

    /// Whether the bounding boxes of the two regions meet.
    #[inline]
    pub fn boxes_meet(&self, other: &Spans) -> bool {
        let (r, s) = (self.rows(), other.rows());
        r.start < s.end
            && s.start < r.end
            && self.col_lo < other.col_hi
            && other.col_lo < self.col_hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trim_counts_and_membership() {
        let mut s = Spans::default();
        s.start(3);
        s.push(5, 5);
        s.push(2, 6);
        s.push(4, 5);
        s.push(9, 1);
        s.trim();
        assert_eq!(s.rows(), 4..6);
        assert_eq!(s.cell_count(), 5);
        assert!(s.contains(4, 2) && s.contains(5, 4));
        assert!(!s.contains(5, 5) && !s.contains(3, 5) && !s.contains(6, 2));
        assert_eq!((s.col_lo, s.col_hi), (2, 6));
        let mut cells = Vec::new();
        s.for_each_cell(10, |c| cells.push(c));
        assert_eq!(cells, vec![42, 43, 44, 45, 54]);
        let mut far = Spans::default();
        far.start(4);
        far.push(6, 9);
        far.trim();
        assert!(!s.boxes_meet(&far), "columns 6.. lie right of 2..6");
        far.start(4);
        far.push(5, 9);
        far.trim();
        assert!(s.boxes_meet(&far));
        let mut none = Spans::default();
        none.start(2);
        none.push(3, 3);
        none.trim();
        assert!(none.is_empty() && none.cols.is_empty());
    }

    #[test]
    fn clone_from_refills_the_buffer_in_place() {
        let mut src = Spans::default();
        src.start(4);
        for (a, b) in [(2, 5), (1, 6), (3, 4)] {
            src.push(a, b);
        }
        let mut dst = Spans::default();
        dst.cols.reserve(16);
        let buffer = dst.cols.as_ptr();
        dst.clone_from(&src);
        assert_eq!(dst, src);
        assert_eq!(dst.cols.as_ptr(), buffer, "the row buffer is reused");
        assert_eq!(src.clone(), src);
    }
}
