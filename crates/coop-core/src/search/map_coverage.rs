//! Map-aware coverage (`strategy = "coverage"`): the patterns' lanes and
//! turns, flown where the vehicle's own map says there is work.
//!
//! - **Sectors by work.** The region is cut into one sector per vehicle
//!   still flying, by id: vertical strips, or for a team too large for
//!   strips (one [`MAX_STRIP_ASPECT`] times as tall as wide) a grid of
//!   rows of sectors. Each cut falls where the work before it is nearest
//!   its share: the uncertainty on the vehicle's map outside what it
//!   already knows (cells whose certainty is under `skip_known`). At the
//!   start every vehicle has the same prior, so the sectors tile the
//!   region. When a loss becomes known (at once on an ideal channel, else
//!   when the lost vehicle's message is due and does not come,
//!   `comms.delay` later) the survivors lay their sectors again from their
//!   maps: the strategy re-divides by itself.
//! - **Lanes and stretches.** A sector holds vertical lanes one lane
//!   spacing apart (at most a swath, as the patterns lay them), cut into
//!   stretches of about `stretch` metres between turn bands at the
//!   sector's top and bottom (half a swath and a turn radius deep).
//! - **Passes.** A pass flies every stretch of the sector with work in it:
//!   mean certainty under `skip_known` (or, once all of the sector is
//!   known to that, any uncertainty left), and not more than a visit ahead
//!   of the most uncertain such stretch ([`AHEAD`]), so each pass evens the
//!   map out and a known region is never flown on purpose. Stretches with
//!   work are joined along a lane into segments, across gaps of at most a
//!   swath. Once the turn bands lag the lanes ([`EDGE_LAG`]), a pass also
//!   flies a run along the sector's bottom and top edges.
//! - **Order.** A pass's segments are flown in the order and directions of
//!   a short tour ([`tour`]): the travel between segments is the shortest
//!   Dubins path with its turns inside the region, and the tour is the
//!   better of the nearest-neighbour order and the zamboni's lane order,
//!   each improved by 2-opt and or-opt moves. Lanes closer than a turn
//!   diameter are then interleaved as the zamboni's are.
//! - **Teammates.** Before flying a segment the vehicle checks its map: a
//!   segment whose uncertainty has halved since the pass was planned (a
//!   teammate flew it), or that a teammate is flying (its last plan point
//!   heard lies on the segment, heading along it), is dropped. The plan
//!   points travel through the comms model, so the strategy stays
//!   decentralised.
//!
//! The vehicle follows its path by the patterns' pure pursuit
//! ([`super::coverage`]). It draws no random numbers.

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::sync::Arc;

use crate::geom::{heading_of, Area, Vec2};
use crate::map::{SearchMap, Spans};

use super::coverage::{
    dubins_leg, dubins_within, zamboni_order, Route, Seg, Within, MAX_PASSES_A_STEP,
};
use super::policy::{Context, Move, Policy};
use super::rivaling::KnownPath;
use super::sensor::sweep_spans;
use super::vehicle::Pose;

/// A stretch whose mean uncertainty is at most this share of the most
/// uncertain open stretch's (more than a visit ahead of it, at the
/// chapter's learning rate of 0.5) waits for a later pass; 0.45 rather than
/// 0.5, so a half-known region is flown with the unknown one around it
/// rather than flown around (each split lane costs two more turns).
const AHEAD: f64 = 0.45;

/// The edge runs are flown where the band's mean uncertainty exceeds the
/// open stretches' mean by this factor: not on the first pass, whose turns
/// sense much of the band, but once the band lags the lanes.
const EDGE_LAG: f64 = 1.2;

/// Most blocks the sectors are laid on: a larger map is read one cell a
/// block (a 4000 x 4000 map in blocks of 8 x 8 cells).
const WORK_CELLS: usize = 1 << 18;

/// A strip of the region for each vehicle while it is at most this many
/// times as tall as it is wide; a grid of sectors beyond (a large team).
const MAX_STRIP_ASPECT: f64 = 8.0;

/// The `lane` of a segment along the sector's bottom or top edge.
const EDGE: usize = usize::MAX;

/// Steps without progress along the path after which the vehicle drops it
/// and chooses again from where it is (the boundary rule kept it off a
/// turn).
const STUCK_STEPS: u32 = 8;

/// A piece of work: a straight run from `a` to `b` (or back), sensed
/// `width` wide. A run of stretches `lo..hi` along lane `lane`, or a run
/// along the region's bottom or top edge (`lane` is then [`EDGE`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    a: Vec2,
    b: Vec2,
    width: f64,
    lane: usize,
    lo: usize,
    hi: usize,
    /// Its mean uncertainty when the pass was planned.
    u0: f64,
}

/// One vehicle's map-aware coverage.
#[derive(Clone, Debug)]
pub struct MapCoverage {
    /// The region's width and height.
    region: (f64, f64),
    swath: f64,
    /// Turn radius of the reference path (0 without a turn limit).
    radius: f64,
    lookahead: f64,
    skip_known: f64,
    /// Lane ends: stretches run between these heights (the sector's).
    y_lo: f64,
    y_hi: f64,
    /// This vehicle's rank among those still flying, and their number.
    rank: usize,
    of: usize,
    /// The sector's lane centres, left to right, and their spacing (empty
    /// until the first decision, and again after a regroup).
    lanes: Vec<f64>,
    spacing: f64,
    /// The sector's edges: left, right, bottom, top.
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    /// The stretch length asked for.
    stretch: f64,
    /// The stretches a lane is cut into, and their length.
    pieces: usize,
    piece: f64,
    /// The pass's segments not yet flown, in order, and whether each is
    /// flown up (+y).
    todo: VecDeque<(Segment, bool)>,
    route: Route,
    /// The pose the path built so far ends at.
    end: Option<Pose>,
    spans: Spans,
    /// In an irregular region: the area, and per stretch (lane-major)
    /// whether a vehicle can fly its middle along the lane: in the area,
    /// with a full-turn circle beside it inside (one it cannot is never
    /// flown).
    area: Option<Arc<Area>>,
    in_area: Vec<bool>,
}

impl MapCoverage {
    /// Map-aware coverage for vehicle `rank` of `of` over a region `width` x
    /// `height`, a sensor `swath` wide, turns of radius `turn_radius`,
    /// steps of `step`, with the options' `skip_known` and `stretch`.
    #[allow(clippy::too_many_arguments)] // the pattern's geometry, named at the call
    pub fn new(
        width: f64,
        height: f64,
        swath: f64,
        turn_radius: f64,
        step: f64,
        skip_known: f64,
        stretch: f64,
        rank: usize,
        of: usize,
    ) -> Self {
        let radius = if turn_radius.is_finite() {
            turn_radius
        } else {
            0.0
        };
        Self {
            region: (width, height),
            swath,
            radius,
            lookahead: step,
            skip_known,
            y_lo: 0.0,
            y_hi: height,
            rank,
            of: of.max(1),
            lanes: Vec::new(),
            spacing: swath,
            x0: 0.0,
            x1: width,
            y0: 0.0,
            y1: height,
            stretch,
            pieces: 1,
            piece: height,
            todo: VecDeque::new(),
            route: Route::default(),
            end: None,
            spans: Spans::default(),
            area: None,
            in_area: Vec::new(),
        }
    }

    /// The same in the irregular region `area` (`None`: the rectangle).
    pub fn in_area(mut self, area: Option<Arc<Area>>) -> Self {
        self.area = area;
        self
    }

    /// Where the Dubins paths' turning circles must lie.
    fn within(&self) -> Within<'_> {
        Within {
            w: self.region.0,
            h: self.region.1,
            area: self.area.as_deref(),
        }
    }

    /// The sector's lanes, left to right (empty before the first move).
    pub fn lanes(&self) -> &[f64] {
        &self.lanes
    }

    /// The heights between which lanes are flown.
    pub fn lane_ends(&self) -> (f64, f64) {
        (self.y_lo, self.y_hi)
    }

    /// The uncertainty of `map` left to do, on a grid of blocks of
    /// `stride` x `stride` cells (one cell in each read where the stride
    /// is over 1, so a large map costs a bounded number of reads): that of
    /// the cells under `skip_known` certainty, or of every cell where none
    /// is under it. Row-major, with its width and the stride.
    fn work_grid(&self, map: &dyn SearchMap) -> (Vec<f64>, usize, usize) {
        let g = map.geometry();
        let (cols, rows) = (g.cols, g.rows);
        let stride = ((g.len() as f64 / WORK_CELLS as f64).sqrt().ceil() as usize).max(1);
        let (bc, br) = (cols.div_ceil(stride), rows.div_ceil(stride));
        let mut open = vec![0.0; bc * br];
        let mut all = vec![0.0; bc * br];
        let mut add = |i: usize, theta: f64| {
            let u = 1.0 - theta;
            all[i] += u;
            if theta < self.skip_known {
                open[i] += u;
            }
        };
        if stride == 1 {
            let mut row = vec![0.0; cols];
            for r in 0..rows {
                map.certainties(r * cols, &mut row);
                for (c, &theta) in row.iter().enumerate() {
                    add(r * cols + c, theta);
                }
            }
        } else {
            for r in 0..br {
                for c in 0..bc {
                    add(r * bc + c, map.certainty(r * stride * cols + c * stride));
                }
            }
        }
        let work = if open.iter().sum::<f64>() > 0.0 {
            open
        } else {
            all
        };
        (work, bc, stride)
    }

    /// Lays this vehicle's sector, by the work on `map`: one vertical strip
    /// per vehicle while a strip is at most [`MAX_STRIP_ASPECT`] times as
    /// tall as it is wide, else a grid of about square sectors (rows of
    /// sectors, each row cut into columns). Each cut falls where the work
    /// before it is nearest its share, every sector at least one block.
    fn lay_sector(&mut self, map: &dyn SearchMap) {
        let g = map.geometry();
        let (w, h) = self.region;
        let (work, bc, stride) = self.work_grid(map);
        let br = work.len() / bc.max(1);
        let of = self.of;
        // Sectors per row, bottom to top.
        let per_row: Vec<usize> = if (of as f64) <= MAX_STRIP_ASPECT * w / h {
            vec![of]
        } else {
            let cols = ((of as f64 * w / h).sqrt().round() as usize).clamp(1, of);
            let rows = of.div_ceil(cols);
            (0..rows)
                .map(|k| {
                    if k + 1 < rows {
                        cols
                    } else {
                        of - cols * (rows - 1)
                    }
                })
                .collect()
        };
        let row_sums: Vec<f64> = (0..br)
            .map(|r| work[r * bc..(r + 1) * bc].iter().sum())
            .collect();
        let rows = split(&row_sums, &per_row);
        // This vehicle's row and column.
        let (mut k, mut j) = (0, self.rank.min(of - 1));
        while j >= per_row[k] {
            j -= per_row[k];
            k += 1;
        }
        let (r0, r1) = (rows[k], rows[k + 1]);
        let col_sums: Vec<f64> = (0..bc)
            .map(|c| (r0..r1).map(|r| work[r * bc + c]).sum())
            .collect();
        let cols = split(&col_sums, &vec![1; per_row[k]]);
        let block = g.cell * stride as f64;
        let x0 = block * cols[j] as f64;
        let x1 = (block * cols[j + 1] as f64).min(w);
        let y0 = block * r0 as f64;
        let y1 = (block * r1 as f64).min(h);
        (self.x0, self.x1, self.y0, self.y1) = (x0, x1, y0, y1);
        let width = (x1 - x0).max(1e-9);
        let count = ((width / self.swath).ceil() as usize).max(1);
        self.spacing = width / count as f64;
        self.lanes = (0..count)
            .map(|i| x0 + self.spacing * (i as f64 + 0.5))
            .collect();
        // Lane ends half a swath and a quarter turn inside the sector, so a
        // turn between lanes a turn diameter apart senses its edge.
        let margin = self.swath / 2.0 + self.radius + 1e-6;
        (self.y_lo, self.y_hi) = if 2.0 * margin < y1 - y0 {
            (y0 + margin, y1 - margin)
        } else {
            ((y0 + y1) / 2.0, (y0 + y1) / 2.0)
        };
        self.pieces = (((self.y_hi - self.y_lo) / self.stretch).round() as usize).max(1);
        self.piece = (self.y_hi - self.y_lo) / self.pieces as f64;
        self.todo.clear();
        self.in_area.clear();
        if let Some(a) = &self.area {
            // Flyable: the middle in the area, with a full-turn circle
            // beside it inside the area and the rectangle (the boundary
            // rule, for a vehicle flying along the lane).
            let r = self.radius;
            let within = Within {
                w: self.region.0,
                h: self.region.1,
                area: Some(a),
            };
            let fits = |c: Vec2| within.fits(c, r);
            for &x in &self.lanes {
                for j in 0..self.pieces {
                    let mid = Vec2::new(x, self.y_lo + self.piece * (j as f64 + 0.5));
                    let side = Vec2::new(r, 0.0);
                    self.in_area
                        .push(a.contains(mid) && (fits(mid - side) || fits(mid + side)));
                }
            }
        }
    }

    /// The uncertainty sum and cell count of stretches `lo..hi` of lane
    /// `lane` on `map`.
    fn stretch_u(&mut self, map: &dyn SearchMap, lane: usize, lo: usize, hi: usize) -> (f64, f64) {
        let x = self.lanes[lane];
        let a = Vec2::new(x, self.y_lo + self.piece * lo as f64);
        let b = Vec2::new(x, self.y_lo + self.piece * hi as f64);
        sweep_spans(map.geometry(), a, b, self.spacing, &mut self.spans);
        let cells = self.spans.cell_count() as f64;
        (map.uncertainty_sum(&self.spans), cells)
    }

    /// The mean uncertainty of a segment on `map` (0 where it holds no
    /// cell).
    fn mean_u(&mut self, map: &dyn SearchMap, s: Segment) -> f64 {
        sweep_spans(map.geometry(), s.a, s.b, s.width, &mut self.spans);
        let n = self.spans.cell_count() as f64;
        let u = map.uncertainty_sum(&self.spans);
        if n > 0.0 {
            u / n
        } else {
            0.0
        }
    }

    /// Plans a pass over the sector from `map`, flown from `from`: the
    /// segments with work in them, in the order of [`tour`].
    fn plan_pass(&mut self, map: &dyn SearchMap, from: Pose) {
        let (lanes, pieces) = (self.lanes.len(), self.pieces);
        // Mean uncertainty of every stretch, and whether it has work: mean
        // certainty under `skip_known`, or, where no stretch has, any
        // uncertainty left.
        let mut u = vec![0.0; lanes * pieces];
        let mut open = vec![false; lanes * pieces];
        for l in 0..lanes {
            for j in 0..pieces {
                let (s, n) = self.stretch_u(map, l, j, j + 1);
                let m = if n > 0.0 { s / n } else { 0.0 };
                u[l * pieces + j] = m;
                open[l * pieces + j] = n > 0.0 && 1.0 - m < self.skip_known;
            }
        }
        // In an irregular region, a stretch a vehicle cannot fly along the
        // lane (`in_area`) is never flown.
        let flyable = |k: usize| self.in_area.get(k).copied().unwrap_or(true);
        for (k, o) in open.iter_mut().enumerate() {
            *o = *o && flyable(k);
        }
        if !open.iter().any(|&o| o) {
            for (k, (o, &m)) in open.iter_mut().zip(&u).enumerate() {
                *o = m > 0.0 && flyable(k);
            }
        }
        // A stretch more than a visit ahead of the most uncertain open one
        // waits for a later pass: each pass evens the map out.
        let top = u
            .iter()
            .zip(&open)
            .filter(|(_, &o)| o)
            .map(|(&m, _)| m)
            .fold(0.0, f64::max);
        let (sum, count) = u
            .iter()
            .zip(&open)
            .filter(|(_, &o)| o)
            .fold((0.0, 0usize), |(a, n), (&m, _)| (a + m, n + 1));
        let mean = if count > 0 { sum / count as f64 } else { 0.0 };
        for (o, &m) in open.iter_mut().zip(&u) {
            *o = *o && m > AHEAD * top;
        }
        // Runs along each lane, joined across gaps of at most a swath.
        let join = (self.swath / self.piece).floor() as usize;
        let mut runs = Vec::new();
        for l in 0..lanes {
            let row = &open[l * pieces..(l + 1) * pieces];
            let mut j = 0;
            let mut run: Option<(usize, usize)> = None;
            while j < pieces {
                if !row[j] {
                    j += 1;
                    continue;
                }
                let start = j;
                while j < pieces && row[j] {
                    j += 1;
                }
                // Never joined across a stretch outside the area.
                let bridge =
                    (run.map_or(start, |(_, h)| h)..start).all(|k| flyable(l * pieces + k));
                run = match run {
                    Some((lo, hi)) if start - hi <= join && bridge => Some((lo, j)),
                    Some((lo, hi)) => {
                        runs.push((l, lo, hi));
                        Some((start, j))
                    }
                    None => Some((start, j)),
                };
            }
            if let Some((lo, hi)) = run {
                runs.push((l, lo, hi));
            }
        }
        let mut segments: Vec<Segment> = runs
            .into_iter()
            .map(|(lane, lo, hi)| {
                let x = self.lanes[lane];
                let mut s = Segment {
                    a: Vec2::new(x, self.y_lo + self.piece * lo as f64),
                    b: Vec2::new(x, self.y_lo + self.piece * hi as f64),
                    width: self.spacing,
                    lane,
                    lo,
                    hi,
                    u0: 0.0,
                };
                s.u0 = self.mean_u(map, s);
                s
            })
            .collect();
        // The bands beyond the lane ends, which otherwise only the turns
        // sense: a run along the sector's bottom and top edge, half a
        // swath in, where the band lags the lanes (its mean uncertainty
        // over the open stretches' by [`EDGE_LAG`]).
        {
            let w = self.region.0;
            let (x0, x1) = (self.x0.max(self.radius), self.x1.min(w - self.radius));
            let half = self.swath / 2.0;
            if x1 - x0 >= self.piece && self.y_lo > self.y0 + half {
                for y in [self.y0 + half, self.y1 - half] {
                    let mut s = Segment {
                        a: Vec2::new(x0, y),
                        b: Vec2::new(x1, y),
                        width: self.swath,
                        lane: EDGE,
                        lo: 0,
                        hi: 0,
                        u0: 0.0,
                    };
                    s.u0 = self.mean_u(map, s);
                    if s.u0 > EDGE_LAG * mean && s.u0 > 0.0 {
                        segments.push(s);
                    }
                }
            }
        }
        let ends: Vec<[(Pose, Pose); 2]> = segments
            .iter()
            .map(|&s| [self.ends(s, true), self.ends(s, false)])
            .collect();
        // The zamboni's order of the lanes (every lane change at least a
        // turn diameter wide), each lane's segments bottom to top: the
        // tour's other starting order.
        let gap = ((2.0 * self.radius / self.spacing).ceil() as usize).max(1);
        let rank: Vec<usize> = {
            let order = zamboni_order(lanes, gap);
            let mut rank = vec![0; lanes];
            for (k, &l) in order.iter().enumerate() {
                rank[l] = k;
            }
            rank
        };
        let mut pattern: Vec<usize> = (0..segments.len()).collect();
        pattern.sort_by_key(|&i| {
            let s = &segments[i];
            (rank.get(s.lane).copied().unwrap_or(usize::MAX), s.lo)
        });
        let order = tour(from, &ends, &pattern, |a, b| self.travel(a, b));
        self.todo = order.into_iter().map(|(i, up)| (segments[i], up)).collect();
    }

    /// The start and end poses of segment `s` flown up (+y) or down.
    fn ends(&self, s: Segment, up: bool) -> (Pose, Pose) {
        let (from, to) = if up { (s.a, s.b) } else { (s.b, s.a) };
        let heading = heading_of(to - from);
        (Pose { pos: from, heading }, Pose { pos: to, heading })
    }

    /// The length of the shortest turn-straight-turn path from `a` to `b`
    /// with both turns inside the region; without one, the straight line
    /// twice over and a full turn (the boundary rule will bend it).
    fn travel(&self, a: Pose, b: Pose) -> f64 {
        let mut scratch = Vec::new();
        dubins_within(a, b, self.radius, Some(self.within()), &mut scratch)
            .unwrap_or_else(|| 2.0 * (b.pos - a.pos).norm() + 2.0 * PI * self.radius)
    }

    /// Whether a teammate's plan point `k` lies on segment `s`, heading
    /// along its lane.
    fn flown_by(&self, s: Segment, k: &KnownPath) -> bool {
        let ab = s.b - s.a;
        let len = ab.norm();
        if len == 0.0 {
            return false;
        }
        let along = (k.point - s.a).dot(&ab) / len;
        let across = (k.point - s.a).perp(&ab).abs() / len;
        across <= s.width / 2.0
            && (0.0..=len).contains(&along)
            && (k.heading - heading_of(ab)).cos().abs() > 0.9
    }

    /// The pass's next segment flown from `from`: its start and end poses.
    /// A segment whose uncertainty has halved since the pass was planned,
    /// or that a teammate is flying, is dropped; with none left, the next
    /// pass is planned.
    fn choose(
        &mut self,
        from: Pose,
        map: &dyn SearchMap,
        others: &[KnownPath],
    ) -> Option<(Pose, Pose)> {
        for _ in 0..2 {
            while let Some((s, up)) = self.todo.pop_front() {
                let flown = others.iter().any(|k| self.flown_by(s, k));
                if !flown && self.mean_u(map, s) > 0.5 * s.u0 {
                    return Some(self.ends(s, up));
                }
            }
            self.plan_pass(map, from);
        }
        None
    }

    /// Chooses the next move: builds the path a segment at a time from the
    /// vehicle's map, and follows it.
    fn next_move(&mut self, ctx: &Context<'_>) -> Pose {
        let (kin, pose) = (ctx.kin, ctx.pose);
        if self.lanes.is_empty() {
            self.lay_sector(ctx.map);
        }
        let reach = self.lookahead + 4.0 * kin.step;
        if self.route.stuck > STUCK_STEPS {
            self.route = Route::default();
            self.end = None;
        }
        for _ in 0..MAX_PASSES_A_STEP {
            if self.end.is_some() && self.route.end >= self.route.progress + reach {
                break;
            }
            let from = self.end.unwrap_or(pose);
            let Some((start, stop)) = self.choose(from, ctx.map, ctx.others) else {
                break;
            };
            let before = self.route.end;
            let within = Within {
                w: self.region.0,
                h: self.region.1,
                area: self.area.as_deref(),
            };
            dubins_leg(from, start, self.radius, within, &mut self.route.buf);
            self.route.buf.push(Seg::Line {
                a: start.pos,
                b: stop.pos,
            });
            self.route.push();
            self.end = Some(stop);
            if self.route.end - before <= 1e-9 {
                // Nothing to fly (a region with no room): stop building.
                break;
            }
        }
        self.route
            .steer(kin, pose, ctx.candidates, self.lookahead, reach)
    }
}

impl Policy for MapCoverage {
    fn decide(&mut self, ctx: &mut Context<'_>) -> Move {
        Move::Pose(self.next_move(ctx))
    }

    fn reads_others(&self) -> bool {
        true
    }

    fn regroup(&mut self, rank: usize, of: usize) {
        // The sector is laid again from the map at the next decision; the
        // segment being flown is finished first.
        self.rank = rank;
        self.of = of.max(1);
        self.lanes.clear();
        self.todo.clear();
    }
}

/// Cuts `weights` (blocks in a row) into parts of `shares` blocks' worth
/// each: the boundaries, from 0 to `weights.len()`, each where the weight
/// before it is nearest its share of the whole, every part at least one
/// block where there are blocks enough (evenly by count where there is no
/// weight).
fn split(weights: &[f64], shares: &[usize]) -> Vec<usize> {
    let n = weights.len();
    let parts = shares.len();
    let total: f64 = weights.iter().sum();
    let all: usize = shares.iter().sum::<usize>().max(1);
    let mut out = vec![0; parts + 1];
    let mut before = 0;
    let mut acc = 0.0;
    let mut c = 0;
    for k in 1..parts {
        before += shares[k - 1];
        let at = if total > 0.0 {
            let want = total * before as f64 / all as f64;
            // The boundary nearer the share: before or after block c.
            while c < n && acc + weights[c] < want {
                acc += weights[c];
                c += 1;
            }
            if c < n && want - acc > acc + weights[c] - want {
                c + 1
            } else {
                c
            }
        } else {
            n * before / all
        };
        // Room for every part: at least one block each.
        out[k] = at.clamp((out[k - 1] + 1).min(n), n.saturating_sub(parts - k));
    }
    out[parts] = n;
    out
}

/// Most segments whose order a pass improves by 2-opt and or-opt moves;
/// beyond it the nearest-neighbour order is flown (a round of moves costs
/// the cube of the count).
const MAX_TOUR_IMPROVED: usize = 120;

/// An order (and direction) in which to fly segments from `from`: `ends`
/// holds each segment's start and end poses flown up and flown down,
/// `dist` the travel between two poses. The nearest-neighbour tour,
/// improved by 2-opt (reversing a run) and or-opt (moving one segment)
/// while either shortens it, each order flown in its best directions (a
/// dynamic programme over the two directions of each segment).
/// Deterministic: moves are tried in a fixed order and the first that
/// shortens the tour by more than a micrometre is taken.
fn tour(
    from: Pose,
    ends: &[[(Pose, Pose); 2]],
    pattern: &[usize],
    dist: impl Fn(Pose, Pose) -> f64,
) -> Vec<(usize, bool)> {
    let n = ends.len();
    if n == 0 {
        return Vec::new();
    }
    // Travel from the start, and from each end to each start.
    let d0: Vec<[f64; 2]> = ends
        .iter()
        .map(|e| [dist(from, e[0].0), dist(from, e[1].0)])
        .collect();
    let link = |i: usize, a: usize, j: usize, b: usize| dist(ends[i][a].1, ends[j][b].0);
    // The nearest-neighbour order.
    let mut seq = Vec::with_capacity(n);
    let mut used = vec![false; n];
    let mut at: Option<(usize, usize)> = None;
    for _ in 0..n {
        let mut best: Option<(f64, usize, usize)> = None;
        for j in (0..n).filter(|&j| !used[j]) {
            for (b, &from_start) in d0[j].iter().enumerate() {
                let d = match at {
                    None => from_start,
                    Some((i, a)) => link(i, a, j, b),
                };
                if best.map_or(true, |(bd, _, _)| d < bd) {
                    best = Some((d, j, b));
                }
            }
        }
        let Some((_, j, b)) = best else { break };
        used[j] = true;
        seq.push(j);
        at = Some((j, b));
    }
    if n > MAX_TOUR_IMPROVED {
        return directions(&seq, &d0, link).1;
    }
    // Every link, once.
    let mut m = vec![0.0; n * 2 * n * 2];
    for i in 0..n {
        for a in 0..2 {
            for j in (0..n).filter(|&j| j != i) {
                for b in 0..2 {
                    m[((i * 2 + a) * n + j) * 2 + b] = link(i, a, j, b);
                }
            }
        }
    }
    let cost = |i: usize, a: usize, j: usize, b: usize| m[((i * 2 + a) * n + j) * 2 + b];
    // Both starting orders improved; the shorter kept (the first on a tie).
    let mut kept: Option<(f64, Vec<usize>)> = None;
    for start in [seq, pattern.to_vec()] {
        let (len, order) = improve(start, &d0, cost);
        if kept.as_ref().map_or(true, |(k, _)| len < *k) {
            kept = Some((len, order));
        }
    }
    let (_, seq) = kept.expect("two orders were improved");
    directions(&seq, &d0, cost).1
}

/// `seq` improved by 2-opt and or-opt moves while one shortens it, with
/// its length.
fn improve(
    mut seq: Vec<usize>,
    d0: &[[f64; 2]],
    cost: impl Fn(usize, usize, usize, usize) -> f64 + Copy,
) -> (f64, Vec<usize>) {
    let n = seq.len();
    let mut best = directions(&seq, d0, cost).0;
    let mut trial = Vec::with_capacity(n);
    // Each accepted move shortens the tour; the rounds are bounded all the
    // same.
    for _round in 0..n * n {
        let mut better = false;
        // 2-opt: reverse seq[i..=j].
        'two: for i in 0..n {
            for j in i + 1..n {
                trial.clear();
                trial.extend_from_slice(&seq[..i]);
                trial.extend(seq[i..=j].iter().rev());
                trial.extend_from_slice(&seq[j + 1..]);
                let c = directions(&trial, d0, cost).0;
                if c < best - 1e-6 {
                    std::mem::swap(&mut seq, &mut trial);
                    best = c;
                    better = true;
                    break 'two;
                }
            }
        }
        if better {
            continue;
        }
        // Or-opt: move seq[i] to position k.
        'or: for i in 0..n {
            for k in (0..n).filter(|&k| k != i) {
                trial.clear();
                trial.extend_from_slice(&seq);
                let x = trial.remove(i);
                trial.insert(k, x);
                let c = directions(&trial, d0, cost).0;
                if c < best - 1e-6 {
                    std::mem::swap(&mut seq, &mut trial);
                    best = c;
                    better = true;
                    break 'or;
                }
            }
        }
        if !better {
            break;
        }
    }
    (best, seq)
}

/// The best directions to fly `seq` in: its length, and the order with
/// each segment's direction (true: up), by a dynamic programme over the
/// two directions of each segment.
fn directions(
    seq: &[usize],
    d0: &[[f64; 2]],
    link: impl Fn(usize, usize, usize, usize) -> f64,
) -> (f64, Vec<(usize, bool)>) {
    let n = seq.len();
    if n == 0 {
        return (0.0, Vec::new());
    }
    // f[k][b]: the shortest way to have flown seq[..=k] with seq[k] in
    // direction b; back[k][b]: the direction of seq[k - 1] on it.
    let mut f = vec![[0.0f64; 2]; n];
    let mut back = vec![[0usize; 2]; n];
    f[0] = d0[seq[0]];
    for k in 1..n {
        let (i, j) = (seq[k - 1], seq[k]);
        for b in 0..2 {
            let c0 = f[k - 1][0] + link(i, 0, j, b);
            let c1 = f[k - 1][1] + link(i, 1, j, b);
            (f[k][b], back[k][b]) = if c1 < c0 { (c1, 1) } else { (c0, 0) };
        }
    }
    let mut b = usize::from(f[n - 1][1] < f[n - 1][0]);
    let len = f[n - 1][b];
    let mut out = vec![(0, true); n];
    for k in (0..n).rev() {
        out[k] = (seq[k], b == 0);
        b = back[k][b];
    }
    (len, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Grid, GridGeometry, LearningMap, MapOptions};

    fn grid(theta: impl Fn(f64, f64) -> f64) -> Grid {
        let g = GridGeometry::new(200.0, 200.0, 1.0);
        let theta0 = (0..g.len())
            .map(|c| {
                let (r, col) = (c / g.cols, c % g.cols);
                theta(col as f64 + 0.5, r as f64 + 0.5)
            })
            .collect();
        Grid::from_prior(g, theta0, &MapOptions::default())
    }

    fn coverage(rank: usize, of: usize) -> MapCoverage {
        let r = 2.0 / (2.0 * 7.5f64.to_radians().sin());
        MapCoverage::new(200.0, 200.0, 8.0, r, 2.0, 0.9, 4.0, rank, of)
    }

    #[test]
    fn sectors_tile_the_region_and_share_the_work() {
        // Known on the left half: the sectors crowd into the right half.
        let map = grid(|x, _| if x < 100.0 { 1.0 } else { 0.0 });
        let mut edges = Vec::new();
        for rank in 0..4 {
            let mut c = coverage(rank, 4);
            c.lay_sector(&map);
            let (a, b) = (
                c.lanes[0] - c.spacing / 2.0,
                c.lanes[c.lanes.len() - 1] + c.spacing / 2.0,
            );
            assert!(c.spacing <= 8.0 + 1e-9);
            edges.push((a, b));
        }
        assert!(edges[0].0.abs() < 1e-9 && (edges[3].1 - 200.0).abs() < 1e-9);
        for w in edges.windows(2) {
            assert!((w[0].1 - w[1].0).abs() < 1e-9, "{edges:?}");
        }
        // The first sector spans the known half and a quarter of the rest.
        assert!((edges[0].1 - 125.0).abs() <= 1.0, "{edges:?}");
        for (a, b) in &edges[1..] {
            assert!((b - a - 25.0).abs() <= 1.0, "{edges:?}");
        }
    }

    #[test]
    fn a_pass_skips_known_stretches_and_splits_lanes_around_them() {
        // A block known to 0.95 across the middle of every lane, from y 80
        // to 130, half known (under `skip_known`) on the right.
        let map = grid(|x, y| {
            if (80.0..130.0).contains(&y) {
                if x < 150.0 {
                    0.95
                } else {
                    0.5
                }
            } else {
                0.0
            }
        });
        let mut c = coverage(0, 1);
        c.lay_sector(&map);
        let from = Pose {
            pos: Vec2::new(20.0, 20.0),
            heading: 1.0,
        };
        c.plan_pass(&map, from);
        let mut seen = vec![0; c.lanes.len()];
        for (s, _) in c.todo.iter().filter(|(s, _)| s.lane != EDGE) {
            seen[s.lane] += 1;
            let x = c.lanes[s.lane];
            let lo = c.y_lo + c.piece * s.lo as f64;
            let hi = c.y_lo + c.piece * s.hi as f64;
            if x < 150.0 - 4.0 {
                // No segment reaches more than a stretch into the block.
                assert!(
                    hi <= 80.0 + c.piece + 1e-9 || lo >= 130.0 - c.piece - 1e-9,
                    "{x}: {lo}..{hi}"
                );
            } else if x > 150.0 + 4.0 {
                // Half known: flown straight through.
                assert!(lo < 80.0 && hi > 130.0, "{x}: {lo}..{hi}");
            }
            assert!(s.u0 > 0.5);
        }
        for (l, &x) in c.lanes.iter().enumerate() {
            if x < 150.0 - 4.0 {
                assert_eq!(seen[l], 2, "lane {x} is split around the block");
            } else if x > 150.0 + 4.0 {
                assert_eq!(seen[l], 1, "lane {x} is flown whole");
            }
        }
    }

    #[test]
    fn the_tour_is_no_longer_than_nearest_neighbour_and_flies_every_segment() {
        let mut c = coverage(0, 1);
        let map = grid(|x, y| {
            if (x - 60.0).powi(2) + (y - 120.0).powi(2) < 900.0 {
                1.0
            } else {
                0.0
            }
        });
        c.lay_sector(&map);
        let from = Pose {
            pos: Vec2::new(20.0, 20.0),
            heading: 1.0,
        };
        c.plan_pass(&map, from);
        let order: Vec<(Segment, bool)> = c.todo.iter().copied().collect();
        let mut lanes: Vec<(usize, usize)> = order.iter().map(|(s, _)| (s.lane, s.lo)).collect();
        lanes.sort_unstable();
        lanes.dedup();
        assert_eq!(lanes.len(), order.len(), "each segment once");
        let length = |o: &[(Segment, bool)]| {
            let mut at = from;
            let mut sum = 0.0;
            for &(s, up) in o {
                let (a, b) = c.ends(s, up);
                sum += c.travel(at, a);
                at = b;
            }
            sum
        };
        // The plain nearest-neighbour order, in the tour's own terms.
        let mut left: Vec<Segment> = order.iter().map(|(s, _)| *s).collect();
        let mut nn = Vec::new();
        let mut at = from;
        while !left.is_empty() {
            let (k, up) = (0..left.len())
                .flat_map(|k| [(k, true), (k, false)])
                .min_by(|x, y| {
                    let d = |(k, up): (usize, bool)| c.travel(at, c.ends(left[k], up).0);
                    d(*x).total_cmp(&d(*y))
                })
                .unwrap();
            let s = left.remove(k);
            at = c.ends(s, up).1;
            nn.push((s, up));
        }
        assert!(length(&order) <= length(&nn) + 1e-6);
    }
}
