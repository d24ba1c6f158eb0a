//! The coverage bound: the best any strategy could do on a scenario's map,
//! with no kinematics and no overlap.
//!
//! Each vehicle senses `swath x speed x dt / cell^2` cells a step (the
//! area its sensor sweeps: 16 for the chapter's vehicles). Give every one
//! of those `visits` to any cell, as a perfect allocator would: a visit
//! multiplies a cell's uncertainty `1 - theta` by `1 - lambda` (the map's
//! learning rule, [`crate::map::Grid::learned`]), so the k-th visit to a
//! cell of prior uncertainty u removes `lambda (1 - lambda)^(k-1) u`.
//! These gains fall with k for every cell, so taking the largest gains
//! first, over all cells, is optimal: the least uncertainty any run of
//! `steps` steps can leave is the prior's less the `visits` largest gains.
//! The bound is exact for the grid map without decay; decay and losses
//! only make a run worse, so it is a bound for them too.
//!
//! For the target gain (the probability mass of cells some vehicle has
//! sensed, whatever the number of visits), the best is the mass of the
//! `visits` most probable cells.

use crate::map::SearchMap;

use super::options::SearchOptions;
use super::sim::Prior;

/// What no strategy can beat on a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The least uncertainty, % of the region, after the run's steps.
    pub uncertainty_pct: f64,
    /// The most target-prior mass sensed, % (`None` without a target
    /// prior).
    pub target_gain_pct: Option<f64>,
    /// Cell visits the team senses in all: the budget allocated.
    pub visits: u64,
}

/// The visits the team senses in `steps` steps: each vehicle's swath times
/// its step length over the cell's area, a step.
pub fn visits(o: &SearchOptions, steps: u64) -> u64 {
    let v = &o.vehicles;
    let cell2 = o.region.cell_size * o.region.cell_size;
    let per_step: f64 = (0..v.count as usize)
        .map(|i| v.swath_of(i) * v.speed_of(i) * v.dt / cell2)
        .sum();
    (per_step * steps as f64).round() as u64
}

/// The bound of `o` over `steps` steps, or [`crate::map::prior::Cancelled`]
/// once `cancel` is set (the prior of a large map takes seconds).
pub fn coverage_bound(
    o: &SearchOptions,
    steps: u64,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Bound, crate::map::prior::Cancelled> {
    let prior = Prior::<crate::map::Grid>::new(o, cancel)?;
    let budget = visits(o, steps);
    let map = prior.map();
    // In an irregular region, only its cells (the target field is zero
    // outside it).
    let inside = prior.inside();
    let u0: Vec<f64> = (0..map.geometry().len())
        .filter(|&c| inside.map_or(true, |m| m[c]))
        .map(|c| 1.0 - map.certainty(c))
        .collect();
    let lambda = map.learning_rate();
    let left = least_uncertainty(&u0, lambda, budget);
    let cells = u0.len() as f64;
    let target_gain_pct = o.map.targets.as_ref().map(|_| {
        let mut p = prior.target_p().to_vec();
        let total: f64 = p.iter().sum();
        let k = (budget as usize).min(p.len());
        if k < p.len() {
            p.select_nth_unstable_by(k, |a, b| b.total_cmp(a));
        }
        let best: f64 = p[..k].iter().sum();
        if total > 0.0 {
            100.0 * best / total
        } else {
            0.0
        }
    });
    Ok(Bound {
        uncertainty_pct: 100.0 * left / cells,
        target_gain_pct,
        visits: budget,
    })
}

/// The least total uncertainty `budget` visits can leave on cells of
/// uncertainties `u0`, a visit multiplying one by `1 - lambda`.
pub fn least_uncertainty(u0: &[f64], lambda: f64, budget: u64) -> f64 {
    let r = 1.0 - lambda;
    let total: f64 = u0.iter().sum();
    if budget == 0 || lambda.is_nan() || lambda <= 0.0 || total <= 0.0 {
        return total;
    }
    if r <= 0.0 {
        // One visit clears a cell: clear the `budget` most uncertain.
        let mut u = u0.to_vec();
        let k = (budget as usize).min(u.len());
        if k < u.len() {
            u.select_nth_unstable_by(k, |a, b| b.total_cmp(a));
        }
        return u[k..].iter().sum();
    }
    // Visits with a gain of at least `tau` to a cell of uncertainty u: the
    // k-th (k >= 1) gains lambda r^(k-1) u.
    let count = |tau: f64| -> u64 {
        u0.iter()
            .map(|&u| {
                let g = lambda * u;
                if g < tau || g <= 0.0 {
                    0
                } else {
                    ((g / tau).ln() / (1.0 / r).ln()).floor() as u64 + 1
                }
            })
            .fold(0u64, u64::saturating_add)
    };
    // count(hi) <= budget < count(lo): above the largest gain, none; at
    // a vanishing one, more than the budget (or every visit fits).
    let mut hi = 2.0 * lambda * u0.iter().copied().fold(0.0, f64::max);
    let mut lo = hi * 1e-300;
    if count(lo) <= budget {
        // Every visit worth anything fits: all the gains above lo.
        hi = lo;
    } else {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if count(mid) <= budget {
                hi = mid;
            } else {
                lo = mid;
            }
            if hi - lo <= hi * 1e-15 {
                break;
            }
        }
    }
    // Every visit of gain >= hi is taken; the rest of the budget goes to
    // the largest next gains (each below hi).
    let mut left = 0.0;
    let mut next = Vec::new();
    let mut used = 0u64;
    for &u in u0 {
        let g = lambda * u;
        let k = if g < hi || g <= 0.0 {
            0
        } else {
            ((g / hi).ln() / (1.0 / r).ln()).floor() as u64 + 1
        };
        used += k;
        let after = u * r.powi(k.min(i32::MAX as u64) as i32);
        left += after;
        next.push(lambda * after);
    }
    let extra = budget.saturating_sub(used) as usize;
    if extra > 0 {
        let k = extra.min(next.len());
        if k < next.len() {
            next.select_nth_unstable_by(k, |a, b| b.total_cmp(a));
        }
        left -= next[..k].iter().sum::<f64>();
    }
    left.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::least_uncertainty;

    /// The greedy allocation, one visit at a time to the cell whose next
    /// visit gains most: optimal, since each cell's gains fall.
    fn by_heap(u0: &[f64], lambda: f64, budget: u64) -> f64 {
        let mut u = u0.to_vec();
        for _ in 0..budget {
            let (i, _) = u
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .expect("cells");
            u[i] *= 1.0 - lambda;
        }
        u.iter().sum()
    }

    #[test]
    fn the_bound_is_the_greedy_allocations() {
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for (cells, lambda, budget) in [
            (50, 0.5, 0),
            (50, 0.5, 7),
            (50, 0.5, 400),
            (80, 0.3, 123),
            (30, 1.0, 20),
            (30, 1.0, 45),
            (64, 0.9, 64),
        ] {
            // Some cells known (0), some at a few shared levels (ties).
            let u0: Vec<f64> = (0..cells)
                .map(|i| match i % 4 {
                    0 => 0.0,
                    1 => 0.5,
                    _ => next(),
                })
                .collect();
            let want = by_heap(&u0, lambda, budget);
            let got = least_uncertainty(&u0, lambda, budget);
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want),
                "{cells} {lambda} {budget}: {got} vs {want}"
            );
        }
    }
}
