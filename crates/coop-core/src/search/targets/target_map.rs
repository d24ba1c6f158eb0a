//! A vehicle's target map: the probability of a target in each cell,
//! updated by Bayes' rule from every look (a report or none) and spread by
//! diffusion where targets can move.

use crate::map::GridGeometry;

/// The sensor model a look is judged by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor {
    /// P(report | target in the cell).
    pub p_d: f64,
    /// P(report | no target in the cell).
    pub p_fa: f64,
}

impl Sensor {
    /// The probability of a target after one look at a cell that held it
    /// with probability `p`: Bayes' rule, with a report
    /// `p_d p / (p_d p + p_fa (1 - p))`, without one
    /// `(1 - p_d) p / ((1 - p_d) p + (1 - p_fa) (1 - p))`. Where the look
    /// contradicts a certainty (a report from a cell held empty for sure,
    /// say, after its target moved in), the look wins.
    pub fn posterior(self, p: f64, report: bool) -> f64 {
        let (hit, clear) = if report {
            (self.p_d * p, self.p_fa * (1.0 - p))
        } else {
            ((1.0 - self.p_d) * p, (1.0 - self.p_fa) * (1.0 - p))
        };
        let total = hit + clear;
        if total > 0.0 {
            hit / total
        } else if report {
            1.0
        } else {
            0.0
        }
    }
}

/// The probability of a target per cell, row-major like the search map.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetMap {
    p: Vec<f64>,
}

impl TargetMap {
    /// A map holding `p0` in each of `cells` cells.
    pub fn uniform(cells: usize, p0: f64) -> Self {
        Self { p: vec![p0; cells] }
    }

    /// No probability on the cells outside an irregular region (`inside`
    /// false).
    pub fn clear_outside(&mut self, inside: &[bool]) {
        for (p, &i) in self.p.iter_mut().zip(inside) {
            if !i {
                *p = 0.0;
            }
        }
    }

    /// The probabilities, row-major.
    pub fn values(&self) -> &[f64] {
        &self.p
    }

    /// The probability of a target in cell `c`.
    pub fn get(&self, c: usize) -> f64 {
        self.p[c]
    }

    /// One look at cell `c`, with or without a report.
    pub fn look(&mut self, sensor: Sensor, c: usize, report: bool) {
        self.p[c] = sensor.posterior(self.p[c], report);
    }

    /// One step of advection by `shift` (cells, x and y): each cell's
    /// probability moves to where the current carries it, split over the
    /// four cells around that point by area (bilinear), and reflected at
    /// the grid's edges as the targets are, so the total is conserved; a
    /// cell then holds at most 1 (the excess, piling against an edge the
    /// current pushes into, is dropped). `scratch` holds the old values.
    pub fn advect(&mut self, g: &GridGeometry, shift: [f64; 2], scratch: &mut Vec<f64>) {
        if shift == [0.0, 0.0] {
            return;
        }
        self.carry(g, scratch, |_| shift);
    }

    /// [`TargetMap::advect`] with each cell's own shift (`shifts`, cells in
    /// x and y, row-major: a current field): each cell's probability mass
    /// is carried by its cell's shift, so the mass is conserved as there.
    pub fn advect_field(&mut self, g: &GridGeometry, shifts: &[[f64; 2]], scratch: &mut Vec<f64>) {
        self.carry(g, scratch, |at| shifts[at]);
    }

    /// Carries each cell's mass by `shift_of(cell)` cells, split bilinearly
    /// among the four cells around where it lands, reflected at the edges;
    /// a cell's probability is capped at 1 after.
    fn carry(
        &mut self,
        g: &GridGeometry,
        scratch: &mut Vec<f64>,
        shift_of: impl Fn(usize) -> [f64; 2],
    ) {
        scratch.clear();
        scratch.extend_from_slice(&self.p);
        self.p.fill(0.0);
        let (cols, rows) = (g.cols as i64, g.rows as i64);
        // Reflection of an index off the edges (as positions reflect).
        let fold = |i: i64, n: i64| -> usize {
            let period = 2 * n;
            let m = i.rem_euclid(period);
            (if m < n { m } else { period - 1 - m }) as usize
        };
        for r in 0..rows {
            for c in 0..cols {
                let at = (r * cols + c) as usize;
                let v = scratch[at];
                if v == 0.0 {
                    continue;
                }
                let shift = shift_of(at);
                let (sx, sy) = (shift[0].floor(), shift[1].floor());
                let (fx, fy) = (shift[0] - sx, shift[1] - sy);
                let (sx, sy) = (sx as i64, sy as i64);
                for (dc, dr, wt) in [
                    (0, 0, (1.0 - fx) * (1.0 - fy)),
                    (1, 0, fx * (1.0 - fy)),
                    (0, 1, (1.0 - fx) * fy),
                    (1, 1, fx * fy),
                ] {
                    if wt > 0.0 {
                        let (tc, tr) = (fold(c + sx + dc, cols), fold(r + sy + dr, rows));
                        self.p[tr * g.cols + tc] += wt * v;
                    }
                }
            }
        }
        for p in &mut self.p {
            *p = p.min(1.0);
        }
    }

    /// One step of diffusion: every cell moves `rate` of the way toward the
    /// mean of its (up to four) neighbours inside the grid, all at once
    /// (`scratch` holds the old values). `rate` in [0, 1]. Interior rows run
    /// without branches (the compiler vectorises them); edge cells average
    /// the neighbours they have.
    pub fn diffuse(&mut self, g: &GridGeometry, rate: f64, scratch: &mut Vec<f64>) {
        if rate == 0.0 {
            return;
        }
        scratch.clear();
        scratch.extend_from_slice(&self.p);
        let (cols, rows) = (g.cols, g.rows);
        let old = &scratch[..];
        let edge = |r: usize, c: usize| -> f64 {
            let at = r * cols + c;
            let (mut sum, mut n) = (0.0, 0u32);
            if c > 0 {
                sum += old[at - 1];
                n += 1;
            }
            if c + 1 < cols {
                sum += old[at + 1];
                n += 1;
            }
            if r > 0 {
                sum += old[at - cols];
                n += 1;
            }
            if r + 1 < rows {
                sum += old[at + cols];
                n += 1;
            }
            if n == 0 {
                old[at]
            } else {
                old[at] + rate * (sum / f64::from(n) - old[at])
            }
        };
        for r in 0..rows {
            let interior_row = r > 0 && r + 1 < rows && cols > 2;
            if !interior_row {
                for c in 0..cols {
                    self.p[r * cols + c] = edge(r, c);
                }
                continue;
            }
            self.p[r * cols] = edge(r, 0);
            self.p[r * cols + cols - 1] = edge(r, cols - 1);
            let row = r * cols;
            let (up, here, down) = (
                &old[row - cols + 1..row - 1],
                &old[row..row + cols],
                &old[row + cols + 1..row + 2 * cols - 1],
            );
            let out = &mut self.p[row + 1..row + cols - 1];
            for (i, o) in out.iter_mut().enumerate() {
                let x = here[i + 1];
                let mean = (here[i] + here[i + 2] + up[i] + down[i]) * 0.25;
                *o = x + rate * (mean - x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Sensor = Sensor {
        p_d: 0.9,
        p_fa: 0.1,
    };

    #[test]
    fn bayes_by_hand() {
        // p = 0.5: report -> 0.45 / (0.45 + 0.05) = 0.9;
        // none -> 0.05 / (0.05 + 0.45) = 0.1.
        assert!((S.posterior(0.5, true) - 0.9).abs() < 1e-15);
        assert!((S.posterior(0.5, false) - 0.1).abs() < 1e-15);
        // p = 0.01: report -> 0.009 / (0.009 + 0.099) = 1 / 12.
        assert!((S.posterior(0.01, true) - 0.009 / 0.108).abs() < 1e-15);
        // Two misses in a row from 0.5: 0.1, then 0.01 / (0.01 + 0.81).
        let twice = S.posterior(S.posterior(0.5, false), false);
        assert!((twice - 0.01 / 0.82).abs() < 1e-15);
    }

    #[test]
    fn a_perfect_sensor_settles_a_cell_and_a_contradiction_takes_the_look() {
        let perfect = Sensor {
            p_d: 1.0,
            p_fa: 0.0,
        };
        assert_eq!(perfect.posterior(0.3, true), 1.0);
        assert_eq!(perfect.posterior(0.3, false), 0.0);
        // Held empty for sure, yet a report (the target moved in): 1.
        assert_eq!(perfect.posterior(0.0, true), 1.0);
        assert_eq!(perfect.posterior(1.0, false), 0.0);
        // A sensor that cannot tell changes nothing.
        let blind = Sensor {
            p_d: 0.2,
            p_fa: 0.2,
        };
        assert!((blind.posterior(0.37, true) - 0.37).abs() < 1e-15);
        assert!((blind.posterior(0.37, false) - 0.37).abs() < 1e-15);
    }

    #[test]
    fn advection_conserves_the_mass_and_moves_it_by_the_current() {
        let g = GridGeometry::new(40.0, 30.0, 1.0);
        let mut m = TargetMap::uniform(g.len(), 0.0);
        // A blob around cell (10, 12).
        for (dc, dr, v) in [(0, 0, 0.4), (1, 0, 0.2), (0, 1, 0.1), (-1, -1, 0.3)] {
            m.p[(12 + dr) as usize * g.cols + (10 + dc) as usize] = v;
        }
        let centre = |m: &TargetMap| {
            let total: f64 = m.p.iter().sum();
            let (mut x, mut y) = (0.0, 0.0);
            for (i, p) in m.p.iter().enumerate() {
                x += p * (i % g.cols) as f64;
                y += p * (i / g.cols) as f64;
            }
            (total, x / total, y / total)
        };
        let (t0, x0, y0) = centre(&m);
        let mut scratch = Vec::new();
        for _ in 0..8 {
            m.advect(&g, [1.25, -0.5], &mut scratch);
        }
        let (t1, x1, y1) = centre(&m);
        assert!((t1 - t0).abs() < 1e-12, "mass {t0} -> {t1}");
        // Eight steps of (1.25, -0.5) cells: the centre moves (10, -4).
        assert!((x1 - x0 - 10.0).abs() < 1e-9, "{x0} -> {x1}");
        assert!((y1 - y0 + 4.0).abs() < 1e-9, "{y0} -> {y1}");
        // Against an edge the mass reflects and stays.
        for _ in 0..40 {
            m.advect(&g, [0.0, -1.0], &mut scratch);
        }
        let (t2, _, _) = centre(&m);
        assert!((t2 - t0).abs() < 1e-12, "{t2}");
        assert!(m.p[..g.cols].iter().sum::<f64>() > 0.0);
    }

    #[test]
    fn diffusion_moves_each_cell_toward_the_mean_of_its_neighbours() {
        let g = GridGeometry::new(3.0, 3.0, 1.0);
        let mut m = TargetMap::uniform(9, 0.0);
        m.p[4] = 1.0;
        let mut scratch = Vec::new();
        m.diffuse(&g, 0.5, &mut scratch);
        // Centre: 1 + 0.5 (0 - 1) = 0.5. An edge neighbour (three
        // neighbours, one of them the centre): 0.5 * 1/3. Corners: 0.
        assert!((m.get(4) - 0.5).abs() < 1e-15);
        for c in [1, 3, 5, 7] {
            assert!((m.get(c) - 0.5 / 3.0).abs() < 1e-15);
        }
        for c in [0, 2, 6, 8] {
            assert_eq!(m.get(c), 0.0);
        }
        // A zero rate is no step at all.
        let before = m.clone();
        m.diffuse(&g, 0.0, &mut scratch);
        assert_eq!(m, before);
    }

    /// Diffusion cell by cell, with every neighbour test spelled out.
    fn diffuse_naive(p: &[f64], cols: usize, rows: usize, rate: f64) -> Vec<f64> {
        let mut out = p.to_vec();
        for r in 0..rows {
            for c in 0..cols {
                let at = r * cols + c;
                let mut n = Vec::new();
                if c > 0 {
                    n.push(p[at - 1]);
                }
                if c + 1 < cols {
                    n.push(p[at + 1]);
                }
                if r > 0 {
                    n.push(p[at - cols]);
                }
                if r + 1 < rows {
                    n.push(p[at + cols]);
                }
                if !n.is_empty() {
                    let sum: f64 = n.iter().sum();
                    out[at] = p[at] + rate * (sum / n.len() as f64 - p[at]);
                }
            }
        }
        out
    }

    #[test]
    fn the_fast_diffusion_is_the_naive_one_bit_for_bit() {
        let mut rng = crate::rng::Stream::derive(1, "diffuse", 0);
        let mut scratch = Vec::new();
        for (cols, rows) in [(7, 5), (1, 4), (4, 1), (2, 2), (3, 3), (1, 1), (16, 9)] {
            let g = GridGeometry::new(cols as f64, rows as f64, 1.0);
            let mut m = TargetMap::uniform(cols * rows, 0.0);
            for v in &mut m.p {
                *v = rng.uniform();
            }
            for _ in 0..3 {
                let want = diffuse_naive(&m.p, cols, rows, 0.3);
                m.diffuse(&g, 0.3, &mut scratch);
                assert_eq!(m.p, want, "{cols} x {rows}");
            }
        }
    }

    #[test]
    fn a_current_field_carries_each_cell_by_its_own_current_and_keeps_the_mass() {
        let g = GridGeometry::new(40.0, 30.0, 1.0);
        let mut m = TargetMap::uniform(g.len(), 0.0);
        for (i, p) in m.p.iter_mut().enumerate() {
            *p = 0.001 * ((i * 7919) % 101) as f64;
        }
        // The same shift everywhere is the uniform advection, bit for bit.
        let (mut a, mut b) = (m.clone(), m.clone());
        let mut scratch = Vec::new();
        a.advect(&g, [1.25, -0.5], &mut scratch);
        b.advect_field(&g, &vec![[1.25, -0.5]; g.len()], &mut scratch);
        assert_eq!(a.p, b.p);
        // A shear: the west half flows north, the east half south; the
        // mass is kept, and a blob in each half goes its own way.
        let shifts: Vec<[f64; 2]> = (0..g.len())
            .map(|i| {
                if i % g.cols < 20 {
                    [0.0, 0.75]
                } else {
                    [0.0, -0.75]
                }
            })
            .collect();
        let mut blob = TargetMap::uniform(g.len(), 0.0);
        blob.p[10 * g.cols + 5] = 0.5;
        blob.p[20 * g.cols + 30] = 0.25;
        let before: f64 = blob.p.iter().sum();
        for _ in 0..4 {
            blob.advect_field(&g, &shifts, &mut scratch);
        }
        let after: f64 = blob.p.iter().sum();
        assert!((after - before).abs() < 1e-12, "mass {before} -> {after}");
        let centre_y = |cols: std::ops::Range<usize>| {
            let (mut w, mut y) = (0.0, 0.0);
            for (i, p) in blob.p.iter().enumerate() {
                if cols.contains(&(i % g.cols)) {
                    w += p;
                    y += p * (i / g.cols) as f64;
                }
            }
            y / w
        };
        // Four steps of 0.75 cells: 3 cells each way.
        assert!((centre_y(0..20) - 13.0).abs() < 1e-9, "{}", centre_y(0..20));
        assert!(
            (centre_y(20..40) - 17.0).abs() < 1e-9,
            "{}",
            centre_y(20..40)
        );
    }
}
