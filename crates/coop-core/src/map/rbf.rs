//! A search map as a normalised radial-basis-function network (section 2.1).
//!
//! S(x, y; theta) = sum_j theta_j phi_j(x, y), where phi_j is a Gaussian of
//! width sigma at the lattice point c_j, normalised so that the phi_j sum to
//! 1 at every point and cut off beyond `support` sigma. The map is read at
//! the cell centres, like the grid, so the planner, the baselines, the
//! metrics and the logs use it through the same [`SearchMap`] and
//! [`LearningMap`] traits.
//!
//! **Learning.** A visit to the cell at x is the observation S*(x) = 1
//! ("known"). The weights take one step of the gradient rule on the error
//! (S(x) - 1)^2 / 2, normalised per weight by its activation mass
//! M_j = sum over the cells of phi_j:
//!
//! theta_j <- min(1, theta_j + lambda (1 - S(x)) phi_j(x) / M_j)
//!
//! With a piecewise-constant basis (one weight per cell, phi = 1 on it) this
//! is the chapter's theta <- (1 - lambda) theta + lambda exactly; with
//! Gaussians, one pass of the sensor over a weight's whole support moves it
//! about as far as one grid visit moves a cell, and a visit also teaches
//! the neighbouring cells (generalisation). The projection onto [0, 1]
//! keeps the certainty a certainty. Decay scales every weight.
//!
//! **Cost.** The Gaussians and the normalisation are separable, so a cell's
//! phi_j is a column factor times a row factor, and S at a cell is K^2
//! products (K: the lattice points within the support on each axis, 4 to
//! 5 with the defaults). A planning map also keeps S per cell with the
//! grid's per-row prefix sums, recomputed after visits only over the rows
//! and columns they can have changed.

use super::{to_fixed, Grid, GridGeometry, LearningMap, MapOptions, SearchMap, Spans};

/// The RBF lattice's options (`[map.rbf]`), used with `map.kind = "rbf"`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RbfOptions {
    /// Lattice spacing h, region units: one Gaussian per h x h square,
    /// centred in it (default: 2 cells, a quarter of the grid's parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Gaussian width sigma, region units, from spacing / 4 to 4 x spacing
    /// (default: the spacing, so neighbours overlap smoothly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Cut-off radius of each Gaussian, in widths, from 1 to 4 (default: 2;
    /// the Gaussian there is e^-2 = 0.14 of its peak, and normalisation
    /// makes the cut smooth).
    #[serde(default = "d_support")]
    pub support: f64,
}

fn d_support() -> f64 {
    2.0
}

impl Default for RbfOptions {
    fn default() -> Self {
        Self {
            spacing: None,
            width: None,
            support: d_support(),
        }
    }
}

impl RbfOptions {
    /// The lattice spacing on cells of side `cell`.
    pub fn spacing_for(&self, cell: f64) -> f64 {
        self.spacing.unwrap_or(2.0 * cell)
    }

    /// The Gaussian width on cells of side `cell`.
    pub fn width_for(&self, cell: f64) -> f64 {
        self.width.unwrap_or_else(|| self.spacing_for(cell))
    }

    /// Lattice points along an axis of `length` region units.
    pub fn points_along(&self, length: f64, cell: f64) -> u64 {
        let n = (length / self.spacing_for(cell)).ceil();
        if n.is_finite() && n >= 1.0 {
            (n as u64).max(1)
        } else {
            1
        }
    }

    /// Lattice points per axis within the cut-off of a point (the K above).
    pub fn reach(&self, cell: f64) -> u64 {
        let r = self.support * self.width_for(cell) / self.spacing_for(cell);
        if r.is_finite() && r >= 0.0 {
            2 * r.ceil() as u64 + 1
        } else {
            1
        }
    }
}

/// One axis of the lattice: for each cell index along it, the first
/// lattice index of its window and the K normalised factors (zero past the
/// cut-off), and each lattice index's activation mass along the axis.
#[derive(Clone, Debug)]
struct Axis {
    k: usize,
    first: Vec<u32>,
    /// cells x k: phi's factor along this axis.
    w: Vec<f64>,
    /// cells x k: the factor over the lattice point's mass along this axis.
    w_over_m: Vec<f64>,
    /// Per lattice index: its mass along this axis (sum over the cells).
    mass: Vec<f64>,
    /// Per cell: the cells `[lo, hi)` whose windows meet its window (those
    /// whose S a visit to it can change).
    reach: Vec<(u32, u32)>,
}

impl Axis {
    fn new(cells: usize, cell: f64, points: usize, h: f64, sigma: f64, support: f64) -> Self {
        let radius = support * sigma;
        let span = (radius / h).ceil() as usize;
        let k = (2 * span + 1).min(points);
        let mut first = Vec::with_capacity(cells);
        let mut w = vec![0.0; cells * k];
        for i in 0..cells {
            let x = (i as f64 + 0.5) * cell;
            // The lattice point nearest x, then a window of k around it.
            let near = ((x / h - 0.5).round().max(0.0) as usize).min(points - 1);
            let a0 = near.saturating_sub(span).min(points - k);
            first.push(a0 as u32);
            let row = &mut w[i * k..(i + 1) * k];
            let mut total = 0.0;
            for (t, slot) in row.iter_mut().enumerate() {
                let c = (a0 + t) as f64 * h + 0.5 * h;
                let d = x - c;
                if d.abs() <= radius {
                    *slot = (-0.5 * (d / sigma) * (d / sigma)).exp();
                    total += *slot;
                }
            }
            if total > 0.0 {
                row.iter_mut().for_each(|v| *v /= total);
            }
        }
        let mut mass = vec![0.0; points];
        for i in 0..cells {
            for t in 0..k {
                mass[first[i] as usize + t] += w[i * k + t];
            }
        }
        let mut w_over_m = w.clone();
        for i in 0..cells {
            for t in 0..k {
                let m = mass[first[i] as usize + t];
                if m > 0.0 {
                    w_over_m[i * k + t] /= m;
                }
            }
        }
        // Windows are monotone in the cell index.
        let reach = (0..cells)
            .map(|i| {
                let (a0, a1) = (first[i] as usize, first[i] as usize + k);
                let lo = first.partition_point(|&f| (f as usize + k) <= a0);
                let hi = first.partition_point(|&f| (f as usize) < a1);
                (lo as u32, hi as u32)
            })
            .collect();
        Self {
            k,
            first,
            w,
            w_over_m,
            mass,
            reach,
        }
    }

    #[inline]
    fn window(&self, i: usize) -> (usize, &[f64]) {
        (
            self.first[i] as usize,
            &self.w[i * self.k..(i + 1) * self.k],
        )
    }
}

/// A search map of Gaussian radial basis functions on a lattice.
#[derive(Clone, Debug)]
pub struct RbfMap {
    geometry: GridGeometry,
    /// Lattice points along x.
    points_x: usize,
    x: Axis,
    y: Axis,
    /// The weights, row-major over the lattice (`points_x` per row).
    theta: Vec<f64>,
    lambda: f64,
    decay: f64,
    /// For planning: S per cell with per-row prefix sums.
    cache: Option<Grid>,
    /// Per cell row: the columns `[lo, hi)` whose cached S is stale.
    stale: Vec<(u32, u32)>,
    stale_rows: Vec<u32>,
}

impl RbfMap {
    /// The network on `geometry` fitted to the a priori certainties `theta0`
    /// (one per cell): each weight is the activation-weighted mean of the
    /// prior over its support, so a uniform prior is represented exactly and
    /// a polygon's edge is smoothed over about one width.
    pub fn new(
        geometry: GridGeometry,
        theta0: &[f64],
        o: &RbfOptions,
        lambda: f64,
        decay: f64,
    ) -> Self {
        assert_eq!(theta0.len(), geometry.len(), "one certainty per cell");
        let cell = geometry.cell;
        let (h, sigma) = (o.spacing_for(cell), o.width_for(cell));
        let points_x = o.points_along(geometry.width(), cell) as usize;
        let points_y = o.points_along(geometry.height(), cell) as usize;
        let x = Axis::new(geometry.cols, cell, points_x, h, sigma, o.support);
        let y = Axis::new(geometry.rows, cell, points_y, h, sigma, o.support);
        // theta_j = sum_x phi_j(x) theta0(x) / M_j, separably: first along
        // each row, then down the columns.
        let mut along = vec![0.0; geometry.rows * points_x];
        for r in 0..geometry.rows {
            let row = &theta0[r * geometry.cols..(r + 1) * geometry.cols];
            let out = &mut along[r * points_x..(r + 1) * points_x];
            for (i, &t) in row.iter().enumerate() {
                let (a0, w) = x.window(i);
                for (k, &wk) in w.iter().enumerate() {
                    out[a0 + k] += wk * t;
                }
            }
        }
        let mut theta = vec![0.0; points_x * points_y];
        for r in 0..geometry.rows {
            let (b0, w) = y.window(r);
            for (k, &wk) in w.iter().enumerate() {
                let dst = &mut theta[(b0 + k) * points_x..(b0 + k + 1) * points_x];
                for (d, &s) in dst.iter_mut().zip(&along[r * points_x..(r + 1) * points_x]) {
                    *d += wk * s;
                }
            }
        }
        for (j, t) in theta.iter_mut().enumerate() {
            let m = x.mass[j % points_x] * y.mass[j / points_x];
            *t = if m > 0.0 {
                (*t / m).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
        let rows = geometry.rows;
        Self {
            geometry,
            points_x,
            x,
            y,
            theta,
            lambda,
            decay,
            cache: None,
            stale: vec![(0, 0); rows],
            stale_rows: Vec::new(),
        }
    }

    /// The lattice weights, row-major (`lattice().0` per row).
    pub fn weights(&self) -> &[f64] {
        &self.theta
    }

    /// Lattice points along x and y.
    pub fn lattice(&self) -> (usize, usize) {
        (self.points_x, self.theta.len() / self.points_x)
    }

    /// S at cell (`col`, `row`): the inner sum down the lattice rows for
    /// each lattice column, then across, the order [`RbfMap::row_values`]
    /// uses, so both give the same bits.
    #[inline]
    fn at(&self, col: usize, row: usize) -> f64 {
        let (a0, wx) = self.x.window(col);
        let (b0, wy) = self.y.window(row);
        let mut s = 0.0;
        for (ka, &xa) in wx.iter().enumerate() {
            let mut down = 0.0;
            for (kb, &yb) in wy.iter().enumerate() {
                down += yb * self.theta[(b0 + kb) * self.points_x + a0 + ka];
            }
            s += xa * down;
        }
        s.clamp(0.0, 1.0)
    }

    /// S over the cells `lo..hi` of `row`, into `out`.
    fn row_values(&self, row: usize, lo: usize, hi: usize, down: &mut Vec<f64>, out: &mut [f64]) {
        if lo >= hi {
            return;
        }
        let (b0, wy) = self.y.window(row);
        let a_lo = self.x.first[lo] as usize;
        let a_hi = self.x.first[hi - 1] as usize + self.x.k;
        down.clear();
        down.extend((a_lo..a_hi).map(|a| {
            let mut d = 0.0;
            for (kb, &yb) in wy.iter().enumerate() {
                d += yb * self.theta[(b0 + kb) * self.points_x + a];
            }
            d
        }));
        for (i, o) in (lo..hi).zip(out.iter_mut()) {
            let (a0, wx) = self.x.window(i);
            let mut s = 0.0;
            for (ka, &xa) in wx.iter().enumerate() {
                s += xa * down[a0 + ka - a_lo];
            }
            *o = s.clamp(0.0, 1.0);
        }
    }

    /// The weights one visit to (`col`, `row`) steps, a lattice row at a
    /// time: `f(first, e phi_y / M_y, phi_x / M_x, M_x, M_y)` with the row's
    /// first weight index and, along x, the K coefficients and masses. The
    /// step of weight `first + t` is `e_y * c_x[t]`, capped at 1.
    #[inline]
    fn for_each_step_row(
        x: &Axis,
        y: &Axis,
        points_x: usize,
        (col, row): (usize, usize),
        e: f64,
        mut f: impl FnMut(usize, f64, &[f64], &[f64], f64),
    ) {
        let (a0, k) = (x.first[col] as usize, x.k);
        let (b0, ky) = (y.first[row] as usize, y.k);
        let cx = &x.w_over_m[col * k..(col + 1) * k];
        let mx = &x.mass[a0..a0 + k];
        for (kb, &yb) in y.w_over_m[row * ky..(row + 1) * ky].iter().enumerate() {
            if yb != 0.0 {
                f((b0 + kb) * points_x + a0, e * yb, cx, mx, y.mass[b0 + kb]);
            }
        }
    }

    /// Marks the cached S stale wherever a visit to (`col`, `row`) can have
    /// changed it: the supports of the weights it reaches.
    fn mark(&mut self, col: usize, row: usize) {
        if self.cache.is_none() {
            return;
        }
        let (c0, c1) = self.x.reach[col];
        let (r0, r1) = self.y.reach[row];
        let (r0, r1) = (r0 as usize, r1 as usize);
        for r in r0..r1 {
            let s = &mut self.stale[r];
            if s.0 >= s.1 {
                *s = (c0, c1);
                self.stale_rows.push(r as u32);
            } else {
                *s = (s.0.min(c0), s.1.max(c1));
            }
        }
    }
}

impl SearchMap for RbfMap {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    #[inline]
    fn certainty(&self, cell: usize) -> f64 {
        let cols = self.geometry.cols;
        self.at(cell % cols, cell / cols)
    }

    /// The increase of the whole map's certainty, sum_j dtheta_j M_j, that
    /// one visit to `cell` gives now: lambda (1 - S) where no weight reaches
    /// 1, as on the grid, and less where the projection holds one back.
    fn visit_gain(&self, cell: usize) -> f64 {
        let cols = self.geometry.cols;
        let at = (cell % cols, cell / cols);
        let e = self.lambda * (1.0 - self.at(at.0, at.1));
        let mut g = 0.0;
        if e > 0.0 {
            Self::for_each_step_row(
                &self.x,
                &self.y,
                self.points_x,
                at,
                e,
                |j, ey, cx, mx, my| {
                    let theta = &self.theta[j..j + cx.len()];
                    for ((&t, &xa), &m) in theta.iter().zip(cx).zip(mx) {
                        g += ((t + ey * xa).min(1.0) - t) * (m * my);
                    }
                },
            );
        }
        g
    }

    fn uncertainty_fixed(&self, region: &Spans) -> i64 {
        match &self.cache {
            Some(c) if self.stale_rows.is_empty() => c.uncertainty_fixed(region),
            _ => {
                let mut s = 0;
                for (r, a, b) in region.iter() {
                    for c in a as usize..b as usize {
                        s += to_fixed(1.0 - self.at(c, r));
                    }
                }
                s
            }
        }
    }

    /// The sum of each cell's [`SearchMap::visit_gain`], each as if it
    /// were the only visit (a first-order S1 gain: the visits of one
    /// footprint interact through the weights they share).
    fn gain_sum(&self, region: &Spans) -> f64 {
        let cols = self.geometry.cols;
        let mut g = 0.0;
        for (r, a, b) in region.iter() {
            for c in a as usize..b as usize {
                g += self.visit_gain(r * cols + c);
            }
        }
        g
    }

    fn values(&self) -> std::borrow::Cow<'_, [f64]> {
        if let Some(c) = &self.cache {
            if self.stale_rows.is_empty() {
                return std::borrow::Cow::Borrowed(c.values());
            }
        }
        let (cols, rows) = (self.geometry.cols, self.geometry.rows);
        let mut out = vec![0.0; cols * rows];
        let mut down = Vec::new();
        for r in 0..rows {
            self.row_values(r, 0, cols, &mut down, &mut out[r * cols..(r + 1) * cols]);
        }
        out.into()
    }
}

impl LearningMap for RbfMap {
    fn from_prior(geometry: GridGeometry, theta0: Vec<f64>, o: &MapOptions) -> Self {
        RbfMap::new(geometry, &theta0, &o.rbf(), o.learning_rate, o.decay)
    }

    fn for_planning(mut self) -> Self {
        let values = self.values().into_owned();
        self.cache = Some(Grid::new(self.geometry.clone(), values, 0.5, 0.0).with_prefix());
        self
    }

    fn refresh(&mut self) {
        let Some(mut cache) = self.cache.take() else {
            return;
        };
        let cols = self.geometry.cols;
        let mut down = Vec::new();
        let mut row = Vec::new();
        for &r in &self.stale_rows {
            let r = r as usize;
            let (lo, hi) = self.stale[r];
            let (lo, hi) = (lo as usize, hi as usize);
            row.resize(hi - lo, 0.0);
            self.row_values(r, lo, hi, &mut down, &mut row);
            cache.set_span(r * cols + lo, &row);
            self.stale[r] = (0, 0);
        }
        self.stale_rows.clear();
        cache.refresh();
        self.cache = Some(cache);
    }

    fn visit(&mut self, cell: usize) {
        let cols = self.geometry.cols;
        let (col, row) = (cell % cols, cell / cols);
        let e = self.lambda * (1.0 - self.at(col, row));
        if e <= 0.0 {
            return;
        }
        // Every step reads S before the visit (above) and its own weight.
        let mut changed = false;
        let theta = &mut self.theta;
        Self::for_each_step_row(
            &self.x,
            &self.y,
            self.points_x,
            (col, row),
            e,
            |j, ey, cx, _, _| {
                for (t, &xa) in theta[j..j + cx.len()].iter_mut().zip(cx) {
                    let new = (*t + ey * xa).min(1.0);
                    changed |= new != *t;
                    *t = new;
                }
            },
        );
        if changed {
            self.mark(col, row);
        }
    }

    fn decay(&mut self) {
        if self.decay > 0.0 {
            let k = 1.0 - self.decay;
            self.theta.iter_mut().for_each(|t| *t *= k);
            if self.cache.is_some() {
                let cols = self.geometry.cols as u32;
                self.stale_rows.clear();
                for (r, s) in self.stale.iter_mut().enumerate() {
                    *s = (0, cols);
                    self.stale_rows.push(r as u32);
                }
            }
        }
    }

    /// Never: a visit changes the neighbouring cells too, so a cell's
    /// certainty is not a function of its own visits.
    fn visits_commute(&self) -> bool {
        false
    }

    fn certainty_after(&self, cell: usize, visits: usize) -> f64 {
        let mut m = self.clone();
        m.cache = None;
        for _ in 0..visits {
            m.visit(cell);
        }
        m.certainty(cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(w: f64, h: f64, theta0: f64, o: &RbfOptions) -> RbfMap {
        let g = GridGeometry::new(w, h, 1.0);
        let t = vec![theta0; g.len()];
        RbfMap::new(g, &t, o, 0.5, 0.0)
    }

    #[test]
    fn a_one_cell_lattice_with_narrow_gaussians_is_the_grid() {
        // Spacing one cell, width a quarter of it: each cell sees only its
        // own weight, and the rule is theta <- theta + 0.5 (1 - theta).
        let o = RbfOptions {
            spacing: Some(1.0),
            width: Some(0.25),
            support: 2.0,
        };
        let g = GridGeometry::new(6.0, 4.0, 1.0);
        let theta0: Vec<f64> = (0..g.len()).map(|c| (c % 5) as f64 / 8.0).collect();
        let mut rbf = RbfMap::new(g.clone(), &theta0, &o, 0.5, 0.0).for_planning();
        let mut grid = Grid::new(g.clone(), theta0, 0.5, 0.0);
        assert_eq!(rbf.values().into_owned(), grid.values());
        for c in [0, 3, 3, 7, 23, 3, 12, 12, 12] {
            assert_eq!(rbf.visit_gain(c), grid.visit_gain(c));
            rbf.visit(c);
            grid.visit(c);
        }
        rbf.refresh();
        assert_eq!(rbf.values().into_owned(), grid.values());
    }

    #[test]
    fn the_basis_sums_to_one_and_a_uniform_prior_is_exact() {
        let m = map(30.0, 20.0, 0.25, &RbfOptions::default());
        for c in 0..m.geometry.len() {
            assert!((m.certainty(c) - 0.25).abs() < 1e-12, "cell {c}");
        }
        let total: f64 = m.x.mass.iter().sum();
        assert!((total - 30.0).abs() < 1e-9);
    }

    #[test]
    fn a_visit_raises_the_cell_most_and_its_neighbours_less() {
        let mut m = map(40.0, 40.0, 0.0, &RbfOptions::default());
        let c = 20 * 40 + 20;
        let gain = m.visit_gain(c);
        // No weight near 1: the total gain is lambda (1 - S), the grid's.
        assert!((gain - 0.5).abs() < 1e-12, "{gain}");
        let before: f64 = m.values().iter().sum();
        m.visit(c);
        let after = m.values();
        let total: f64 = after.iter().sum();
        assert!((total - before - gain).abs() < 1e-9);
        let s = after[c];
        assert!(s > 0.0 && s < 0.5);
        assert!(after[c + 1] < s && after[c + 1] > 0.0);
        assert!(after[c + 3] < after[c + 1]);
        assert_eq!(after[0], 0.0, "far cells learn nothing");
    }

    #[test]
    fn repeated_visits_converge_to_certainty_and_never_pass_it() {
        let mut m = map(12.0, 12.0, 0.0, &RbfOptions::default());
        let mut last = 0.0;
        for _ in 0..400 {
            for c in 0..m.geometry.len() {
                m.visit(c);
            }
            let s = m.certainty(6 * 12 + 6);
            assert!(s >= last && s <= 1.0);
            last = s;
        }
        assert!(last > 0.999, "{last}");
        assert!(m.weights().iter().all(|&t| (0.0..=1.0).contains(&t)));
    }

    #[test]
    fn the_cached_sums_follow_the_weights() {
        let mut rng = crate::rng::Stream::derive(5, "rbf", 0);
        for (w, h, spacing, width) in [
            (37.0, 23.0, 2.0, 2.0),
            (20.0, 9.0, 3.0, 1.0),
            (9.0, 31.0, 1.5, 4.0),
        ] {
            let o = RbfOptions {
                spacing: Some(spacing),
                width: Some(width),
                support: 2.0,
            };
            let g = GridGeometry::new(w, h, 1.0);
            let theta0: Vec<f64> = (0..g.len()).map(|_| rng.range(0.0, 1.0)).collect();
            let mut m = RbfMap::new(g.clone(), &theta0, &o, 0.5, 0.01).for_planning();
            for round in 0..30 {
                for _ in 0..10 {
                    m.visit(rng.below(g.len() as u64) as usize);
                }
                if round % 7 == 6 {
                    m.decay();
                }
                m.refresh();
                let by_cell: Vec<f64> = (0..g.len()).map(|c| m.certainty(c)).collect();
                assert_eq!(m.values().into_owned(), by_cell);
                let mut r = Spans::default();
                r.start(rng.below(g.rows as u64) as usize);
                for _ in r.row0..g.rows {
                    let a = rng.below(g.cols as u64 + 1) as u32;
                    let b = rng.below(g.cols as u64 + 1) as u32;
                    r.push(a.min(b), a.max(b));
                }
                r.trim();
                let mut scan = 0;
                r.for_each_cell(g.cols, |c| scan += to_fixed(1.0 - m.certainty(c)));
                assert_eq!(m.uncertainty_fixed(&r), scan);
            }
        }
    }

    #[test]
    fn certainty_after_is_the_certainty_visits_give() {
        let mut m = map(16.0, 16.0, 0.3, &RbfOptions::default());
        assert_eq!(m.certainty_after(40, 0), m.certainty(40));
        let after: Vec<f64> = (1..6).map(|k| m.certainty_after(40, k)).collect();
        assert!(
            after.windows(2).all(|w| w[0] < w[1] && w[1] <= 1.0),
            "{after:?}"
        );
        let want = m.certainty_after(40, 3);
        for _ in 0..3 {
            m.visit(40);
        }
        assert_eq!(m.certainty(40), want);
    }
}
