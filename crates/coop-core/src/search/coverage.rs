//! The standard coverage patterns of section 4.2's comparison: the zamboni
//! pattern (Ablavsky and Snorrason, 2000) and the plain lawnmower
//! (boustrophedon), each flown in one vertical sector per vehicle.
//!
//! Both lay lanes one lane spacing apart (the sector width over
//! `ceil(sector width / swath)` lanes, so at most one swath) and differ in
//! the order the lanes are flown:
//!
//! - **zamboni**: lanes are interleaved so that every lane change spans at
//!   least a turn diameter D = 2 mu T_m / (2 sin(theta_m / 2)): out on lane
//!   i, back on lane i + h, out on lane i + 1, ... ([`zamboni_order`]). The
//!   turn between two passes is then a quarter turn, a straight stretch
//!   along the top or bottom of the sector and a quarter turn: no loops.
//! - **lawnmower**: adjacent lanes in order. One lane spacing is less than
//!   D, so each turn is a loop (turn away, turn back over the top, and onto
//!   the next lane), which flies extra ground and leaves a hole inside each
//!   loop: the price of the simple pattern.
//!
//! The vehicle follows the pattern's reference path (lanes, and arcs of the
//! turn radius between them) by pure pursuit, **steering continuously**
//! within +-theta_m: each step it turns toward a carrot a little way down
//! the path, by at most theta_m, at constant speed. Quantised to the m
//! candidate headings it could not hold a lane on centre: with 15 degree
//! steps from a jittered start heading it settles a unit or two beside the
//! lane, and the strips at the sector borders are never sensed. Every move
//! obeys the boundary rule; where the pursuit move would break it, the
//! feasible turn closest to it is taken, and with none the kinematics'
//! fallback. The pattern first flies a Dubins path (turn, straight, turn)
//! from the start onto its first lane, then flies the lane order for as
//! long as the run lasts: the zamboni round and round (every lane once a
//! cycle), the lawnmower back and forth. It draws no random numbers.
//!
//! In an irregular region (`region.boundary`, `region.holes`) the sectors
//! hold equal areas of it ([`area_sectors`]), and each lane is clipped to
//! the stretches of its line inside the area, each end that meets an edge
//! pulled in by the margin a rectangle's lane ends keep. A pass flies its
//! lane's stretches in its direction, and every change between stretches
//! is the shortest Dubins path whose turning circles lie in the area (any
//! turn-straight-turn path where none does: the boundary rule bends it).
//! A path the boundary rule keeps the vehicle off for [`STUCK_STEPS`] is
//! given up from the piece it is on.

use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::Arc;

use crate::geom::{heading_of, unit, wrap_angle, Area, Vec2};

use super::vehicle::{Candidate, Kinematics, Pose};

/// Most passes appended to the path in one step.
pub(super) const MAX_PASSES_A_STEP: usize = 8;

/// In an irregular region, steps without progress along the path after
/// which the pattern drops the piece it is on (the boundary rule kept the
/// vehicle off it): twice a full turn's steps at the chapter's limits.
const STUCK_STEPS: u32 = 48;

/// The `n` equal-area sectors of `area` across a region `width` wide: the
/// `n + 1` sector edges, from 0 to `width`, each where the area's extent
/// to its left (summed over 1024 columns) is nearest its share.
pub fn area_sectors(area: &Area, width: f64, n: usize) -> Vec<f64> {
    const COLUMNS: usize = 1024;
    let n = n.max(1);
    let dx = width / COLUMNS as f64;
    let mut col = Vec::new();
    let mut cum = Vec::with_capacity(COLUMNS + 1);
    cum.push(0.0);
    for i in 0..COLUMNS {
        area.column((i as f64 + 0.5) * dx, &mut col);
        let len: f64 = col.iter().map(|(a, b)| b - a).sum();
        cum.push(cum[i] + len);
    }
    let total = cum[COLUMNS];
    let mut edges = vec![0.0];
    for k in 1..n {
        let want = total * k as f64 / n as f64;
        // The first column edge whose area to its left reaches the share,
        // interpolated within the column.
        let j = cum.partition_point(|&c| c < want).clamp(1, COLUMNS);
        let (a, b) = (cum[j - 1], cum[j]);
        let f = if b > a { (want - a) / (b - a) } else { 0.0 };
        let x = ((j - 1) as f64 + f) * dx;
        edges.push(x.max(*edges.last().expect("an edge")));
    }
    edges.push(width);
    edges
}

/// Sector `rank` of `of` across a region `width` wide, as (left, right):
/// equal strips, or in an irregular region strips of equal area.
pub fn sector_bounds(area: Option<&Area>, width: f64, rank: usize, of: usize) -> (f64, f64) {
    match area {
        Some(a) => {
            let edges = area_sectors(a, width, of);
            (edges[rank], edges[rank + 1])
        }
        None => {
            let sector = width / of.max(1) as f64;
            (sector * rank as f64, sector * (rank + 1) as f64)
        }
    }
}

/// Which order the lanes are flown in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaneOrder {
    /// Interleaved: every lane change at least a turn diameter wide.
    Zamboni,
    /// Adjacent lanes in order (boustrophedon).
    Lawnmower,
}

/// The zamboni order of `n` lanes when a turn spans at least `gap` lanes.
///
/// Lanes are cut into blocks of `2 * gap` or a few more (the last block
/// takes an odd remainder). A block of 2h lanes is flown h-1, 2h-1, h-2,
/// 2h-2, ..., 0, h and one of 2h+1 lanes h, 2h, h-1, 2h-1, ..., 1, h+1, 0:
/// inside a block every lane change spans h or h + 1 lanes, and from one
/// block to the next at least h. So with n >= 2 gap every change spans at
/// least `gap` lanes; with fewer lanes the widest possible changes (n / 2
/// lanes, rounded down) are flown.
pub fn zamboni_order(n: usize, gap: usize) -> Vec<usize> {
    let gap = gap.max(1);
    let mut order = Vec::with_capacity(n);
    if n == 0 {
        return order;
    }
    // Blocks of 2 gap lanes; the rest is spread two lanes at a time over
    // them, and a last odd lane goes to the last block.
    let blocks = (n / gap.saturating_mul(2)).max(1);
    let base = if n >= gap.saturating_mul(2) {
        2 * gap
    } else {
        n
    };
    let rest = n - base * blocks;
    let (pairs, odd) = (rest / 2, rest % 2);
    let mut start = 0;
    for b in 0..blocks {
        let mut size = base + 2 * (pairs / blocks + usize::from(b < pairs % blocks));
        if b + 1 == blocks {
            size += odd;
        }
        let h = size / 2;
        if size % 2 == 0 {
            for j in 0..h {
                order.push(start + h - 1 - j);
                order.push(start + 2 * h - 1 - j);
            }
        } else {
            for j in 0..h {
                order.push(start + h - j);
                order.push(start + 2 * h - j);
            }
            order.push(start);
        }
        start += size;
    }
    debug_assert_eq!(start, n);
    order
}

/// One piece of a reference path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Seg {
    /// From `a` to `b`.
    Line { a: Vec2, b: Vec2 },
    /// Around `c` at radius `r`, from angle `a0`, turning `sweep` radians
    /// (positive: counter-clockwise, a left turn).
    Arc {
        c: Vec2,
        r: f64,
        a0: f64,
        sweep: f64,
    },
}

impl Seg {
    fn len(&self) -> f64 {
        match *self {
            Seg::Line { a, b } => (b - a).norm(),
            Seg::Arc { r, sweep, .. } => r * sweep.abs(),
        }
    }

    fn point(&self, t: f64) -> Vec2 {
        let len = self.len();
        let f = if len > 0.0 {
            (t / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        match *self {
            Seg::Line { a, b } => a + (b - a) * f,
            Seg::Arc { c, r, a0, sweep } => c + unit(a0 + sweep * f) * r,
        }
    }

    /// The distance along the piece of its point closest to `p`.
    fn project(&self, p: Vec2) -> f64 {
        match *self {
            Seg::Line { a, b } => {
                let ab = b - a;
                let len2 = ab.norm_squared();
                if len2 == 0.0 {
                    0.0
                } else {
                    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) * len2.sqrt()
                }
            }
            Seg::Arc { c, r, a0, sweep } => {
                let d = p - c;
                if d.norm_squared() == 0.0 || sweep == 0.0 {
                    return 0.0;
                }
                let rel = (sweep.signum() * (heading_of(d) - a0)).rem_euclid(TAU);
                if rel <= sweep.abs() {
                    rel * r
                } else {
                    // Past the end or before the start: the nearer end.
                    let (s, e) = (self.point(0.0), self.point(self.len()));
                    if (p - s).norm_squared() <= (p - e).norm_squared() {
                        0.0
                    } else {
                        self.len()
                    }
                }
            }
        }
    }
}

/// The pieces of a path in the frame where it starts at the origin heading
/// +y, mapped by `x -> o.x + sx x`, `y -> o.y + sy y` (a mirror image where
/// a sign is negative).
struct Frame {
    o: Vec2,
    sx: f64,
    sy: f64,
}

impl Frame {
    fn point(&self, x: f64, y: f64) -> Vec2 {
        Vec2::new(self.o.x + self.sx * x, self.o.y + self.sy * y)
    }

    fn arc(&self, cx: f64, cy: f64, r: f64, a0: f64, sweep: f64) -> Seg {
        Seg::Arc {
            c: self.point(cx, cy),
            r,
            a0: (self.sy * a0.sin()).atan2(self.sx * a0.cos()),
            sweep: sweep * self.sx * self.sy,
        }
    }
}

/// The turn from the end of a pass at `from` to the start of the next pass
/// at `to` (same y), flown beyond the lane ends on side `sy` (+1 above).
/// `r` is the turn radius. Wide lane changes (at least 2r) are a quarter
/// turn, a straight stretch and a quarter turn; narrower ones a loop of
/// three arcs: away from the next lane, back over the top, onto it.
fn turn(from: Vec2, to: Vec2, r: f64, sy: f64, out: &mut Vec<Seg>) {
    let dx = to.x - from.x;
    let f = Frame {
        o: from,
        sx: if dx < 0.0 { -1.0 } else { 1.0 },
        sy,
    };
    let d = dx.abs();
    if r <= 0.0 {
        out.push(Seg::Line { a: from, b: to });
    } else if d >= 2.0 * r {
        out.push(f.arc(r, 0.0, r, PI, -FRAC_PI_2));
        out.push(Seg::Line {
            a: f.point(r, r),
            b: f.point(d - r, r),
        });
        out.push(f.arc(d - r, 0.0, r, FRAC_PI_2, -FRAC_PI_2));
    } else {
        let (cx, cy, phi) = loop_geometry(d, r);
        out.push(f.arc(-r, 0.0, r, 0.0, phi));
        out.push(f.arc(cx, cy, r, PI + phi, -(PI + 2.0 * phi)));
        out.push(f.arc(d + r, 0.0, r, PI - phi, phi));
    }
}

/// The middle circle's centre of a loop turn across `d` < 2r, and the
/// angle phi each outer arc turns.
fn loop_geometry(d: f64, r: f64) -> (f64, f64, f64) {
    let half = d / 2.0 + r;
    let cy = (4.0 * r * r - half * half).max(0.0).sqrt();
    (d / 2.0, cy, cy.atan2(half))
}

/// How far beyond the lane end a turn across `d` reaches, radius `r`.
fn turn_extent(d: f64, r: f64) -> f64 {
    if d >= 2.0 * r {
        r
    } else {
        let (_, cy, _) = loop_geometry(d, r);
        cy + r
    }
}

/// Where a Dubins path's turning circles must lie: the `w` x `h`
/// rectangle, and in it the irregular region `area` where there is one.
#[derive(Clone, Copy, Debug)]
pub(super) struct Within<'a> {
    pub(super) w: f64,
    pub(super) h: f64,
    pub(super) area: Option<&'a Area>,
}

impl Within<'_> {
    /// Whether the circle of radius `r` around `c` lies where it must.
    pub(super) fn fits(&self, c: Vec2, r: f64) -> bool {
        c.x - r >= 0.0
            && c.x + r <= self.w
            && c.y - r >= 0.0
            && c.y + r <= self.h
            && self.area.map_or(true, |a| a.circle_inside(c, r))
    }
}

/// The leg from `p0` to `p1`: the shortest Dubins path with its turning
/// circles `within`, or where there is none any turn-straight-turn path
/// (the boundary rule will bend it).
pub(super) fn dubins_leg(p0: Pose, p1: Pose, r: f64, within: Within<'_>, out: &mut Vec<Seg>) {
    if dubins(p0, p1, r, Some(within), true, out).is_none() {
        dubins_csc(p0, p1, r, out);
    }
}

/// The shortest turn-straight-turn (Dubins CSC) path from `p0` to `p1`
/// with turns of radius `r`.
pub(super) fn dubins_csc(p0: Pose, p1: Pose, r: f64, out: &mut Vec<Seg>) {
    if dubins(p0, p1, r, None, false, out).is_none() {
        out.push(Seg::Line {
            a: p0.pos,
            b: p1.pos,
        });
    }
}

/// The shortest Dubins path from `p0` to `p1` (turn-straight-turn, or
/// three turns: the shortest of the six words) whose turning circles lie
/// inside the region `within`, appended to `out`; its length, or `None`
/// where there is none. An arc within a nanoradian of a full turn is no
/// turn (the words' rounding).
pub(super) fn dubins_within(
    p0: Pose,
    p1: Pose,
    r: f64,
    within: Option<Within<'_>>,
    out: &mut Vec<Seg>,
) -> Option<f64> {
    dubins(p0, p1, r, within, true, out)
}

/// The shortest CSC path whose two turning circles lie inside `within`
/// (any circles with `None`), and with `full` also CCC (with arcs of almost
/// a full turn taken as none), as [`dubins_within`].
fn dubins(
    p0: Pose,
    p1: Pose,
    r: f64,
    within: Option<Within<'_>>,
    full: bool,
    out: &mut Vec<Seg>,
) -> Option<f64> {
    let inside = |c: Vec2| within.map_or(true, |w| w.fits(c, r));
    let mut best: Option<(f64, [Seg; 3])> = None;
    for s0 in [1.0, -1.0] {
        for s1 in [1.0, -1.0] {
            let c0 = p0.pos + unit(p0.heading + s0 * FRAC_PI_2) * r;
            let c1 = p1.pos + unit(p1.heading + s1 * FRAC_PI_2) * r;
            if !(inside(c0) && inside(c1)) {
                continue;
            }
            let d = c1 - c0;
            let dn = d.norm();
            let psi = if s0 == s1 {
                heading_of(d)
            } else {
                if dn < 2.0 * r {
                    continue;
                }
                let l = (dn * dn - 4.0 * r * r).sqrt();
                heading_of(d) + s0 * (2.0 * r).atan2(l)
            };
            let t0 = c0 + unit(psi - s0 * FRAC_PI_2) * r;
            let t1 = c1 + unit(psi - s1 * FRAC_PI_2) * r;
            let arc = |c: Vec2, from: Vec2, to: Vec2, s: f64| arc_between(c, r, from, to, s, full);
            let segs = [
                arc(c0, p0.pos, t0, s0),
                Seg::Line { a: t0, b: t1 },
                arc(c1, t1, p1.pos, s1),
            ];
            let len: f64 = segs.iter().map(Seg::len).sum();
            if best.as_ref().map_or(true, |(l, _)| len < *l) {
                best = Some((len, segs));
            }
        }
    }
    if full && r > 0.0 {
        // Three turns (LRL, RLR): the middle circle touches both end
        // circles, on either side of the line between them.
        for s in [1.0, -1.0] {
            let c0 = p0.pos + unit(p0.heading + s * FRAC_PI_2) * r;
            let c1 = p1.pos + unit(p1.heading + s * FRAC_PI_2) * r;
            let d = c1 - c0;
            let dn = d.norm();
            if !(inside(c0) && inside(c1)) || dn >= 4.0 * r || dn == 0.0 {
                continue;
            }
            let h = (4.0 * r * r - dn * dn / 4.0).sqrt();
            let normal = Vec2::new(-d.y, d.x) / dn;
            for side in [1.0, -1.0] {
                let cm = c0 + d / 2.0 + normal * (side * h);
                if !inside(cm) {
                    continue;
                }
                let t0 = (c0 + cm) / 2.0;
                let t1 = (cm + c1) / 2.0;
                let segs = [
                    arc_between(c0, r, p0.pos, t0, s, true),
                    arc_between(cm, r, t0, t1, -s, true),
                    arc_between(c1, r, t1, p1.pos, s, true),
                ];
                let len: f64 = segs.iter().map(Seg::len).sum();
                if best.as_ref().map_or(true, |(l, _)| len < *l) {
                    best = Some((len, segs));
                }
            }
        }
    }
    best.map(|(len, segs)| {
        out.extend(segs);
        len
    })
}

/// The arc around `c` (radius `r`) from `from` to `to`, turning left for
/// `s` = 1 and right for -1; with `snap`, one within a nanoradian of a
/// full turn is no turn.
fn arc_between(c: Vec2, r: f64, from: Vec2, to: Vec2, s: f64, snap: bool) -> Seg {
    let a0 = heading_of(from - c);
    let mut turn = (s * (heading_of(to - c) - a0)).rem_euclid(TAU);
    if snap && turn > TAU - 1e-9 {
        turn = 0.0;
    }
    Seg::Arc {
        c,
        r,
        a0,
        sweep: s * turn,
    }
}

/// One vehicle's coverage pattern over its sector.
#[derive(Clone, Debug)]
pub struct Coverage {
    /// Lane centre x positions, in flying order.
    lanes: Vec<f64>,
    /// Lane ends: passes run between these two heights.
    y_lo: f64,
    y_hi: f64,
    /// Turn radius of the reference path.
    radius: f64,
    /// Pure-pursuit look-ahead along the path: one step, so the vehicle
    /// settles on a lane within a step or two of a turn.
    lookahead: f64,
    /// The reference path ahead.
    route: Route,
    /// Position in the lane order, the direction it is walked in, and
    /// whether the next pass flies up (+y).
    at: usize,
    forward: bool,
    /// Whether the order repeats from its first lane (the zamboni, where
    /// that change is wide enough) or walks back (the lawnmower).
    cyclic: bool,
    up: bool,
    started: bool,
    stalled: bool,
    /// What built it, to build it again over another sector ([`Coverage::regroup`]).
    order: LaneOrder,
    height: f64,
    swath: f64,
    turn_radius: f64,
    step: f64,
    /// The region's width, which sectors divide.
    region_width: f64,
    /// In an irregular region: the area, each lane's stretches inside it
    /// (by lane order, bottom to top), the pose the path built so far
    /// ends at.
    area: Option<Arc<Area>>,
    stretches: Vec<Vec<(f64, f64)>>,
    end_pose: Option<Pose>,
}

/// A reference path built piece by piece and followed by pure pursuit.
#[derive(Clone, Debug, Default)]
pub(super) struct Route {
    /// The path ahead, and the distance along the whole path at which its
    /// first piece starts.
    segs: VecDeque<Seg>,
    start: f64,
    /// Distance along the path of the point the vehicle was last nearest.
    pub(super) progress: f64,
    /// The path's length so far (where the next piece will start).
    pub(super) end: f64,
    /// Pieces to append ([`Route::push`]).
    pub(super) buf: Vec<Seg>,
    /// Steps in a row whose progress along the path was under a quarter
    /// step (the boundary rule keeping the vehicle off it).
    pub(super) stuck: u32,
}

impl Route {
    /// Appends the pieces in `buf`.
    pub(super) fn push(&mut self) {
        for s in self.buf.drain(..) {
            self.end += s.len();
            self.segs.push_back(s);
        }
    }

    /// The point `s` along the path (which must hold it).
    fn point_at(&self, s: f64) -> Vec2 {
        let mut at = self.start;
        for seg in &self.segs {
            let len = seg.len();
            if s <= at + len {
                return seg.point(s - at);
            }
            at += len;
        }
        self.segs
            .back()
            .map_or(Vec2::zeros(), |seg| seg.point(seg.len()))
    }

    /// The move from `pose` toward a carrot `lookahead` down the path from
    /// the nearest point within `reach` of the last one: at most the turn
    /// limit, obeying the boundary rule (the feasible turn nearest the
    /// wanted one, else the kinematics' fallback).
    pub(super) fn steer(
        &mut self,
        kin: &Kinematics,
        pose: Pose,
        cands: &[Candidate],
        lookahead: f64,
        reach: f64,
    ) -> Pose {
        // The nearest point of the path within reach of the last one.
        let (lo, hi) = (self.progress, self.progress + reach);
        let mut best = (f64::INFINITY, self.progress);
        let mut at = self.start;
        for seg in &self.segs {
            let len = seg.len();
            if at + len >= lo && at <= hi {
                let t = seg
                    .project(pose.pos)
                    .clamp(lo - at, hi - at)
                    .clamp(0.0, len);
                let d = (seg.point(t) - pose.pos).norm_squared();
                if d < best.0 {
                    best = (d, at + t);
                }
            }
            at += len;
            if at > hi {
                break;
            }
        }
        let before = self.progress;
        self.progress = best.1.max(self.progress);
        if self.progress - before < kin.step / 4.0 {
            self.stuck += 1;
        } else {
            self.stuck = 0;
        }
        while let Some(first) = self.segs.front() {
            let len = first.len();
            if self.start + len < self.progress - kin.step {
                self.start += len;
                self.segs.pop_front();
            } else {
                break;
            }
        }
        let carrot = self.point_at(self.progress + lookahead);
        let want = wrap_angle(heading_of(carrot - pose.pos) - pose.heading);
        kin.turn_toward(pose, want, cands)
    }
}

impl Coverage {
    /// The pattern for the sector [x0, x1] of a region `height` high, for a
    /// sensor `swath` wide and turns of radius `turn_radius`.
    pub fn new(
        order: LaneOrder,
        x0: f64,
        x1: f64,
        height: f64,
        swath: f64,
        turn_radius: f64,
        step: f64,
    ) -> Self {
        let radius = if turn_radius.is_finite() {
            turn_radius
        } else {
            0.0
        };
        let width = x1 - x0;
        let count = ((width / swath).ceil() as usize).max(1);
        let spacing = width / count as f64;
        let idx: Vec<usize> = match order {
            LaneOrder::Lawnmower => (0..count).collect(),
            LaneOrder::Zamboni => {
                // Saturating: a turn far wider than the sector makes one
                // block of every lane.
                let gap = ((2.0 * radius / spacing).ceil() as usize).max(1);
                zamboni_order(count, gap)
            }
        };
        let lanes: Vec<f64> = idx
            .iter()
            .map(|&i| x0 + spacing * (i as f64 + 0.5))
            .collect();
        // Lane ends leave room for the tallest turn, with its outer edge
        // half a swath inside the region so the turns sense the border.
        let extent = lanes
            .windows(2)
            .map(|w| turn_extent((w[1] - w[0]).abs(), radius))
            .fold(
                if lanes.len() == 1 {
                    turn_extent(0.0, radius)
                } else {
                    0.0
                },
                f64::max,
            );
        // The zamboni repeats its order, so every lane is flown once a
        // cycle; where the change from the last lane back to the first is
        // under a turn diameter (one block of an even count), and for the
        // lawnmower, the order is walked back and forth instead.
        let cyclic = order == LaneOrder::Zamboni
            && lanes.len() > 2
            && (lanes[lanes.len() - 1] - lanes[0]).abs() >= 2.0 * radius;
        let extent = if cyclic {
            extent.max(turn_extent(
                (lanes[lanes.len() - 1] - lanes[0]).abs(),
                radius,
            ))
        } else {
            extent
        };
        let margin = swath / 2.0 + extent + 1e-6;
        let (y_lo, y_hi) = if 2.0 * margin <= height {
            (margin, height - margin)
        } else {
            (height / 2.0, height / 2.0)
        };
        Self {
            lanes,
            y_lo,
            y_hi,
            radius,
            lookahead: step,
            route: Route::default(),
            at: 0,
            forward: true,
            cyclic,
            up: true,
            started: false,
            stalled: false,
            order,
            height,
            swath,
            turn_radius,
            step,
            region_width: x1,
            area: None,
            stretches: Vec::new(),
            end_pose: None,
        }
    }

    /// The pattern in the irregular region `area`: each lane clipped to the
    /// stretches of its line in it (ends that meet an edge pulled in by the
    /// lane ends' margin), the passes joined by Dubins paths.
    pub fn in_area(mut self, area: Option<Arc<Area>>) -> Self {
        let Some(a) = area else {
            return self;
        };
        let margin = self.swath / 2.0 + self.radius + 1e-6;
        let mut col = Vec::new();
        self.stretches = self
            .lanes
            .iter()
            .map(|&x| {
                a.column(x, &mut col);
                col.iter()
                    .filter_map(|&(lo, hi)| {
                        // Within the rectangle's lane ends; an end that
                        // meets the boundary or a hole pulled in.
                        let lo = if lo <= 1e-9 {
                            self.y_lo
                        } else {
                            (lo + margin).max(self.y_lo)
                        };
                        let hi = if hi >= self.height - 1e-9 {
                            self.y_hi
                        } else {
                            (hi - margin).min(self.y_hi)
                        };
                        (hi > lo).then_some((lo, hi))
                    })
                    .collect()
            })
            .collect();
        self.area = Some(a);
        self
    }

    /// Says the region is `width` wide (the sectors' total, for
    /// [`Coverage::regroup`]; the sector's right edge by default).
    pub fn in_region(mut self, width: f64) -> Self {
        self.region_width = width;
        self
    }

    /// Flies the pattern over sector `rank` of `of` equal vertical sectors
    /// of the region from now on, from where the vehicle is (a Dubins path
    /// onto its first lane, as at the start).
    pub fn regroup(&mut self, rank: usize, of: usize) {
        let (x0, x1) = sector_bounds(self.area.as_deref(), self.region_width, rank, of);
        *self = Coverage::new(
            self.order,
            x0,
            x1,
            self.height,
            self.swath,
            self.turn_radius,
            self.step,
        )
        .in_region(self.region_width)
        .in_area(self.area.clone());
    }

    /// The lane centre x positions in flying order (for tests and docs).
    pub fn lane_order(&self) -> &[f64] {
        &self.lanes
    }

    /// The heights between which the lanes are flown.
    pub fn lane_ends(&self) -> (f64, f64) {
        (self.y_lo, self.y_hi)
    }

    /// Moves `at` to the next lane of the order: round again from the
    /// first lane, or back and forth.
    fn advance(&mut self) {
        let n = self.lanes.len();
        if n < 2 {
            return;
        }
        if self.cyclic {
            self.at = (self.at + 1) % n;
        } else if self.forward {
            if self.at + 1 < n {
                self.at += 1;
            } else {
                self.forward = false;
                self.at -= 1;
            }
        } else if self.at > 0 {
            self.at -= 1;
        } else {
            self.forward = true;
            self.at += 1;
        }
    }

    /// In an irregular region, appends the next lane's stretches in the
    /// pass's direction, each reached by a Dubins path (a lane with none is
    /// passed over, at most a round of lanes a call).
    fn extend_in_area(&mut self, from: Pose) {
        let area = self.area.clone().expect("an area");
        let mut end = self.end_pose.unwrap_or(from);
        for _ in 0..self.lanes.len().max(1) {
            let x = self.lanes[self.at];
            let mut runs = self.stretches[self.at].clone();
            if !self.up {
                runs.reverse();
            }
            let heading = if self.up { FRAC_PI_2 } else { -FRAC_PI_2 };
            for &(lo, hi) in &runs {
                let (a, b) = if self.up { (lo, hi) } else { (hi, lo) };
                let start = Pose {
                    pos: Vec2::new(x, a),
                    heading,
                };
                let within = Within {
                    w: self.region_width,
                    h: self.height,
                    area: Some(&area),
                };
                dubins_leg(end, start, self.radius, within, &mut self.route.buf);
                self.route.buf.push(Seg::Line {
                    a: start.pos,
                    b: Vec2::new(x, b),
                });
                end = Pose {
                    pos: Vec2::new(x, b),
                    heading,
                };
            }
            self.advance();
            self.up = !self.up;
            if !runs.is_empty() {
                break;
            }
        }
        self.end_pose = Some(end);
        self.route.push();
    }

    /// Appends the current pass and the turn onto the next.
    fn extend(&mut self) {
        let x = self.lanes[self.at];
        let (a, b) = if self.up {
            (self.y_lo, self.y_hi)
        } else {
            (self.y_hi, self.y_lo)
        };
        self.route.buf.push(Seg::Line {
            a: Vec2::new(x, a),
            b: Vec2::new(x, b),
        });
        self.advance();
        let next = self.lanes[self.at];
        let sy = if self.up { 1.0 } else { -1.0 };
        turn(
            Vec2::new(x, b),
            Vec2::new(next, b),
            self.radius,
            sy,
            &mut self.route.buf,
        );
        self.up = !self.up;
        self.route.push();
    }

    /// Chooses the next move and advances along the pattern.
    pub fn next_move(&mut self, kin: &Kinematics, pose: Pose, cands: &[Candidate]) -> Pose {
        if self.area.is_some() {
            return self.next_move_in_area(kin, pose, cands);
        }
        if !self.started {
            self.started = true;
            // The first pass flies away from the nearer lane end.
            self.up = pose.pos.y <= (self.y_lo + self.y_hi) / 2.0;
            let start = Pose {
                pos: Vec2::new(self.lanes[0], if self.up { self.y_lo } else { self.y_hi }),
                heading: if self.up { FRAC_PI_2 } else { -FRAC_PI_2 },
            };
            dubins_csc(pose, start, self.radius, &mut self.route.buf);
            self.route.push();
        }
        let reach = self.lookahead + 4.0 * kin.step;
        // A bounded number of passes a step: with a step longer than many
        // lanes (or a pattern of zero length) the carrot waits at the end
        // of what is built instead of the loop running on.
        for _ in 0..MAX_PASSES_A_STEP {
            if self.stalled || self.route.end >= self.route.progress + reach {
                break;
            }
            let before = self.route.end;
            self.extend();
            // A pass and turn of no length (one lane, no room, no turning)
            // will never lengthen the path: stop building it.
            self.stalled = self.route.end - before <= 1e-9;
        }
        self.route.steer(kin, pose, cands, self.lookahead, reach)
    }
}

impl Coverage {
    /// [`Coverage::next_move`] in an irregular region.
    fn next_move_in_area(&mut self, kin: &Kinematics, pose: Pose, cands: &[Candidate]) -> Pose {
        if !self.started {
            self.started = true;
            // The first pass flies away from the nearer end of its lane's
            // stretches.
            let lane = &self.stretches[0];
            if let (Some(&(lo, _)), Some(&(_, hi))) = (lane.first(), lane.last()) {
                self.up = pose.pos.y <= (lo + hi) / 2.0;
            }
        }
        let reach = self.lookahead + 4.0 * kin.step;
        if self.route.stuck > STUCK_STEPS {
            // The boundary rule keeps the vehicle off this piece: give it
            // up, and fly on to the next from where the vehicle is.
            self.route = Route::default();
            self.end_pose = None;
        }
        for _ in 0..MAX_PASSES_A_STEP {
            if self.stalled
                || (self.end_pose.is_some() && self.route.end >= self.route.progress + reach)
            {
                break;
            }
            let before = self.route.end;
            self.extend_in_area(pose);
            self.stalled = self.route.end - before <= 1e-9;
        }
        if self.route.segs.is_empty() {
            // No lane of the sector has a stretch wide enough to fly (a
            // sliver of the area): straight on, within the boundary rule.
            return kin.turn_toward(pose, 0.0, cands);
        }
        self.route.steer(kin, pose, cands, self.lookahead, reach)
    }
}

impl super::policy::Policy for Coverage {
    fn decide(&mut self, ctx: &mut super::policy::Context<'_>) -> super::policy::Move {
        super::policy::Move::Pose(self.next_move(ctx.kin, ctx.pose, ctx.candidates))
    }

    fn regroup(&mut self, rank: usize, of: usize) {
        Coverage::regroup(self, rank, of);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zamboni_order_visits_every_lane_once_with_wide_changes() {
        for n in 1..80 {
            for gap in 1..8 {
                let order = zamboni_order(n, gap);
                let mut seen = order.clone();
                seen.sort_unstable();
                assert_eq!(seen, (0..n).collect::<Vec<_>>(), "n {n}, gap {gap}");
                let least = order
                    .windows(2)
                    .map(|w| w[0].abs_diff(w[1]))
                    .min()
                    .unwrap_or(usize::MAX);
                let want = if n >= 2 * gap { gap } else { n / 2 };
                assert!(least >= want, "n {n}, gap {gap}: {order:?}");
            }
        }
    }
}

#[cfg(test)]
mod flight {
    use super::*;

    /// Flies one vehicle's pattern over the sector [x0, x1] of a 200 x 200
    /// region from `start`, returning its poses.
    pub(super) fn fly(
        order: LaneOrder,
        x0: f64,
        x1: f64,
        start: Pose,
        steps: usize,
    ) -> (Coverage, Vec<Pose>) {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
        let mut c = Coverage::new(order, x0, x1, 200.0, 8.0, kin.turn_radius, kin.step);
        let mut pose = start;
        let mut poses = vec![pose];
        let mut cands = Vec::new();
        for _ in 0..steps {
            kin.candidates(pose, &mut cands);
            let next = c.next_move(&kin, pose, &cands);
            let turn = wrap_angle(next.heading - pose.heading).abs();
            assert!(turn <= kin.turn_limit + 1e-12, "turned {turn}");
            assert!(((next.pos - pose.pos).norm() - kin.step).abs() < 1e-9);
            assert!(kin.feasible(next), "{next:?} breaks the boundary rule");
            pose = next;
            poses.push(pose);
        }
        (c, poses)
    }

    #[test]
    fn lanes_are_flown_on_centre_and_turns_obey_the_limits() {
        // Two sectors of the two-vehicle study and one of the five-vehicle
        // study; `fly` checks every move against the turn limit, the speed
        // and the boundary rule.
        for (x0, x1, sx) in [(0.0, 40.0, 20.0), (0.0, 100.0, 30.0), (100.0, 200.0, 35.0)] {
            let start = Pose {
                pos: Vec2::new(sx, 15.0),
                heading: 60f64.to_radians(),
            };
            let (c, poses) = fly(LaneOrder::Zamboni, x0, x1, start, 2000);
            let (lo, hi) = c.lane_ends();
            let lanes = c.lane_order().to_vec();
            let mut passes = 0;
            let mut worst = 0.0f64;
            let mut was_on_lane = false;
            for p in &poses {
                let vertical = (p.heading.abs() - FRAC_PI_2).abs() < 0.3;
                // 10 units (five steps) into the pass, and 10 short of its
                // end, where the turn begins.
                let inside = p.pos.y > lo + 10.0 && p.pos.y < hi - 10.0;
                if vertical && inside {
                    let e = lanes
                        .iter()
                        .map(|x| (p.pos.x - x).abs())
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(e);
                    passes += usize::from(!was_on_lane);
                    was_on_lane = true;
                } else {
                    was_on_lane = false;
                }
            }
            assert!(worst <= 0.1, "sector {x0}-{x1}: {worst} off centre");
            // Every pass of 2000 steps flown: lanes of 176.7 and turns of
            // about 30 units take some 105 steps each.
            assert!(passes >= 17, "sector {x0}-{x1}: {passes} passes");
        }
    }

    #[test]
    fn degenerate_patterns_end_each_step() {
        // A step far longer than the region, no turning at all, a swath
        // taller than the region: each move still comes back (it used to
        // be possible to loop forever extending a path of zero length).
        for (speed, limit, m, swath) in [
            (1e15, 15.0, 3, 8.0),
            (2.0, 0.0, 3, 8.0),
            (2.0, 15.0, 1, 500.0),
            (2.0, 0.0, 1, 500.0),
        ] {
            let kin = Kinematics::new(speed, 1.0, f64::to_radians(limit), m, 200.0, 200.0);
            for order in [LaneOrder::Zamboni, LaneOrder::Lawnmower] {
                let mut c =
                    Coverage::new(order, 0.0, 200.0, 200.0, swath, kin.turn_radius, kin.step);
                let mut pose = Pose {
                    pos: Vec2::new(100.0, 100.0),
                    heading: 1.0,
                };
                let mut cands = Vec::new();
                for _ in 0..50 {
                    kin.candidates(pose, &mut cands);
                    pose = c.next_move(&kin, pose, &cands);
                    assert!(pose.pos.x.is_finite() && pose.pos.y.is_finite());
                }
                assert!(c.route.segs.len() < 1000, "the path ahead stays bounded");
            }
        }
    }

    #[test]
    fn the_lawnmower_flies_adjacent_lanes_with_loop_turns() {
        let kin = Kinematics::new(2.0, 1.0, 15f64.to_radians(), 3, 200.0, 200.0);
        let c = Coverage::new(
            LaneOrder::Lawnmower,
            0.0,
            40.0,
            200.0,
            8.0,
            kin.turn_radius,
            kin.step,
        );
        assert_eq!(c.lane_order(), [4.0, 12.0, 20.0, 28.0, 36.0]);
        // The loop over a one-lane change reaches cy + r above the lane end,
        // with cy from two tangent circles: (d/2 + r)^2 + cy^2 = (2r)^2.
        let r = kin.turn_radius;
        let cy = (4.0 * r * r - (4.0 + r).powi(2)).sqrt();
        assert!((200.0 - c.lane_ends().1 - (4.0 + cy + r)).abs() < 1e-5);
        let start = Pose {
            pos: Vec2::new(4.0, 10.0),
            heading: FRAC_PI_2,
        };
        // fly() checks the turn limit and the boundary rule on every move.
        let (_, poses) = fly(LaneOrder::Lawnmower, 0.0, 40.0, start, 600);
        let top = poses.iter().map(|p| p.pos.y).fold(0.0, f64::max);
        assert!(
            top > 194.0 && top < 200.0,
            "the loops reach the top band: {top}"
        );
    }
}
