//! SE1 (Search-Engagement): follow the path that covers the
//! highest-priority detected targets.

use crate::map::Spans;
use crate::search::sensor::{sweep_spans, triangle_spans_axis};
use crate::search::targets::VehicleTargets;
use crate::search::vehicle::Candidate;

use super::{by_max, Term, TermInput, TermScratch, Triangle};

/// J_SE1: raw, the sum over the detected targets (the cells the vehicle
/// has had reports from, its own or heard) that the candidate's sweep
/// rectangle or its S2 triangle ahead covers, of priority x the target
/// map's probability there; normalised by the maximum, as S1 and S2 are.
/// Zero for every candidate where no detected target is in reach.
#[derive(Clone, Debug)]
pub struct SE1 {
    pub(super) swath: f64,
    pub(super) length: f64,
    pub(super) tan_half: f64,
}

impl SE1 {
    /// With the vehicles' swath and the planner's S2 triangle.
    pub fn new(swath: f64, ahead: Triangle) -> Self {
        Self {
            swath,
            length: ahead.length,
            tan_half: ahead.tan_half,
        }
    }

    /// The raw values, skipping the targets `skip` names (EC1 passes the
    /// ones left to other vehicles).
    pub(super) fn cover(
        &self,
        x: &TermInput<'_>,
        cands: &[Candidate],
        s: &mut TermScratch,
        out: &mut [f64],
        skip: impl Fn(&VehicleTargets, u32, f64) -> bool,
    ) {
        let Some(known) = x.targets else {
            out.fill(0.0);
            return;
        };
        let g = x.map.geometry();
        let cols = g.cols;
        for (c, o) in cands.iter().zip(out) {
            *o = 0.0;
            if known.reported().is_empty() {
                continue;
            }
            sweep_spans(g, x.origin.pos, c.pose.pos, self.swath, &mut s.extra);
            triangle_spans_axis(
                g,
                c.pose.pos,
                c.dir,
                self.length,
                self.tan_half,
                &mut s.region,
            );
            for &(cell, priority) in known.reported() {
                let (row, col) = (cell as usize / cols, cell % cols as u32);
                if !(covers(&s.extra, row, col) || covers(&s.region, row, col)) {
                    continue;
                }
                if skip(known, cell, priority) {
                    continue;
                }
                *o += priority * known.map().get(cell as usize);
            }
        }
    }
}

fn covers(s: &Spans, row: usize, col: u32) -> bool {
    !s.is_empty() && s.rows().contains(&row) && s.contains(row, col)
}

impl Term for SE1 {
    fn name(&self) -> &'static str {
        "SE1"
    }

    fn raw(&self, x: &TermInput<'_>, cands: &[Candidate], s: &mut TermScratch, out: &mut [f64]) {
        self.cover(x, cands, s, out, |_, _, _| false);
    }

    fn normalise(&self, _: &TermInput<'_>, raw: &[f64], out: &mut [f64]) {
        by_max(raw, out);
    }
}
