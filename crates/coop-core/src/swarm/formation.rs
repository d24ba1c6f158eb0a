//! Formations (the end of section 5): each follower keeps a fixed distance d
//! and a fixed bearing from the member it follows, instead of any point on
//! the sphere of radius d around it. A line trails its leader at
//! `bearing_deg` off straight behind; a V is two such lines joined at
//! member 1, at +-`half_angle_deg`.
//!
//! The bearings are fixed in the world frame, in the plane spanned by the
//! formation's `heading` and `plane` vectors, so the same formation works in
//! 2-D and in 3-D (and a line in 1-D). For follower j with parent p, the
//! wanted link vector is r^j (from j to p, |r^j| = d) and j's error is
//! |e^j - r^j|, which bounds ||e^j| - d| from above.

use serde::{Deserialize, Serialize};

use super::space::{dist, orthonormalise, unit};
use super::topology::Topology;

/// The formation's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum FormationShape {
    /// Every follower at the same bearing behind its leader.
    Line,
    /// Two lines joined at member 1, one per follower of member 1.
    V,
}

/// Why a formation cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FormationError {
    /// The heading is zero, non-finite or of the wrong length.
    #[error("{0}")]
    Heading(String),
    /// The plane vector is unusable.
    #[error("{0}")]
    Plane(String),
    /// The shape does not fit the dimension or the topology.
    #[error("{0}")]
    Shape(String),
    /// The V half-angle is out of range.
    #[error("must be in (0, 90) degrees (got {0})")]
    HalfAngle(f64),
    /// The line bearing is out of range or needs a plane.
    #[error("{0}")]
    Bearing(String),
    /// Two members' places in the formation overlap.
    #[error("puts members {a} and {b} {dist:.4} apart in formation, closer than 2w = {two_w}")]
    Overlap {
        /// One member, 1-based.
        a: usize,
        /// The other, 1-based.
        b: usize,
        /// Their distance in formation.
        dist: f64,
        /// 2w.
        two_w: f64,
    },
}

impl FormationError {
    /// The key under `formation` the problem is at (empty: the table).
    pub fn key(&self) -> &'static str {
        match self {
            FormationError::Heading(_) => "heading",
            FormationError::Plane(_) => "plane",
            FormationError::Shape(_) => "shape",
            FormationError::HalfAngle(_) => "half_angle_deg",
            FormationError::Bearing(_) => "bearing_deg",
            FormationError::Overlap { .. } => "",
        }
    }
}

/// What a formation needs to know.
#[derive(Clone, Debug)]
pub struct FormationSpec<'a> {
    /// Line or V.
    pub shape: FormationShape,
    /// Direction of travel (length M, any scale).
    pub heading: &'a [f64],
    /// A second direction fixing the formation's plane (length M), if given.
    pub plane: Option<&'a [f64]>,
    /// V half-angle, degrees.
    pub half_angle_deg: f64,
    /// Line bearing off straight behind, degrees.
    pub bearing_deg: f64,
}

/// The wanted link vectors of every follower.
#[derive(Clone, Debug, PartialEq)]
pub struct Formation {
    m: usize,
    /// u^j = -r^j / d per member (zeros for member 0), flat N x M.
    dirs: Vec<f64>,
    d: f64,
}

impl Formation {
    /// The formation `spec` for `topo` in M = `m` dimensions at distance `d`;
    /// fails if two members' places would be closer than 2`w`.
    pub fn new(
        spec: &FormationSpec<'_>,
        topo: &Topology,
        m: usize,
        d: f64,
        w: f64,
    ) -> Result<Self, FormationError> {
        if spec.heading.len() != m {
            return Err(FormationError::Heading(format!(
                "needs {m} numbers, one per dimension (got {})",
                spec.heading.len()
            )));
        }
        let h = unit(spec.heading).ok_or_else(|| {
            FormationError::Heading(format!(
                "must be a finite, non-zero vector (got {:?})",
                spec.heading
            ))
        })?;
        let p = match (m, spec.plane) {
            (1, Some(_)) => {
                return Err(FormationError::Plane(
                    "has no use in 1 dimension: there is no second direction".into(),
                ))
            }
            (1, None) => None,
            (_, Some(v)) => {
                if v.len() != m {
                    return Err(FormationError::Plane(format!(
                        "needs {m} numbers, one per dimension (got {})",
                        v.len()
                    )));
                }
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(FormationError::Plane(format!(
                        "must be finite numbers (got {v:?})"
                    )));
                }
                Some(orthonormalise(v, &[&h]).ok_or_else(|| {
                    FormationError::Plane(format!(
                        "must not be parallel to the heading (got {v:?})"
                    ))
                })?)
            }
            (2, None) => Some(vec![-h[1], h[0]]),
            (_, None) => {
                // The axis least aligned with the heading.
                let k = (0..m)
                    .min_by(|&a, &b| h[a].abs().total_cmp(&h[b].abs()))
                    .expect("m >= 1");
                let mut e = vec![0.0; m];
                e[k] = 1.0;
                Some(orthonormalise(&e, &[&h]).expect("the least aligned axis is independent"))
            }
        };
        let side = |angle_deg: f64, sign: f64| -> Vec<f64> {
            let a = angle_deg.to_radians();
            (0..m)
                .map(|k| -a.cos() * h[k] + sign * a.sin() * p.as_ref().map_or(0.0, |p| p[k]))
                .collect()
        };
        let arms: Vec<Vec<f64>> = match spec.shape {
            FormationShape::Line => {
                let b = spec.bearing_deg;
                if !(b.is_finite() && b.abs() < 90.0) {
                    return Err(FormationError::Bearing(format!(
                        "must be in (-90, 90) degrees (got {b})"
                    )));
                }
                if m == 1 && b != 0.0 {
                    return Err(FormationError::Bearing(format!(
                        "must be 0 in 1 dimension (got {b})"
                    )));
                }
                vec![side(b, 1.0)]
            }
            FormationShape::V => {
                if m == 1 {
                    return Err(FormationError::Shape(
                        "a V needs at least 2 dimensions".into(),
                    ));
                }
                let a = spec.half_angle_deg;
                if !(a.is_finite() && a > 0.0 && a < 90.0) {
                    return Err(FormationError::HalfAngle(a));
                }
                let k = topo.children(0).len();
                if k > 2 {
                    return Err(FormationError::Shape(format!(
                        "a V has two arms, but member 1 leads {k} followers"
                    )));
                }
                vec![side(a, 1.0), side(a, -1.0)]
            }
        };
        let n = topo.len();
        let mut dirs = vec![0.0; n * m];
        for j in 1..n {
            let arm = &arms[topo.arm(j).min(arms.len() - 1)];
            dirs[j * m..(j + 1) * m].copy_from_slice(arm);
        }
        let f = Self { m, dirs, d };
        let slots = f.slots(topo, &vec![0.0; m]);
        for a in 0..n {
            for b in a + 1..n {
                let s = dist(&slots[a * m..(a + 1) * m], &slots[b * m..(b + 1) * m]);
                if s <= 2.0 * w {
                    return Err(FormationError::Overlap {
                        a: a + 1,
                        b: b + 1,
                        dist: s,
                        two_w: 2.0 * w,
                    });
                }
            }
        }
        Ok(f)
    }

    /// u^j: the unit direction from member j's parent to j's place.
    pub fn dir(&self, j: usize) -> &[f64] {
        &self.dirs[j * self.m..(j + 1) * self.m]
    }

    /// r^j: the wanted e^j = x^parent - x^j (length d).
    pub fn link(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.dir(j).iter().map(move |u| -u * self.d)
    }

    /// Every member's place when member 1 stands at `leader`, flat N x M.
    pub fn slots(&self, topo: &Topology, leader: &[f64]) -> Vec<f64> {
        let m = self.m;
        let mut s = vec![0.0; topo.len() * m];
        s[..m].copy_from_slice(leader);
        for &j in &topo.order()[1..] {
            let p = topo.parent(j).expect("followers have a parent");
            for k in 0..m {
                s[j * m + k] = s[p * m + k] + self.d * self.dirs[j * m + k];
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::topology::TopologyShape;

    fn spec(shape: FormationShape, heading: &[f64]) -> FormationSpec<'_> {
        FormationSpec {
            shape,
            heading,
            plane: None,
            half_angle_deg: 30.0,
            bearing_deg: 0.0,
        }
    }

    #[test]
    fn v_in_2d_trails_the_leader() {
        let topo = Topology::new(TopologyShape::V, 5, None).unwrap();
        let f = Formation::new(&spec(FormationShape::V, &[1.0, 0.0]), &topo, 2, 1.0, 0.1).unwrap();
        let s = f.slots(&topo, &[0.0, 0.0]);
        let c = 30f64.to_radians().cos();
        let sn = 30f64.to_radians().sin();
        let want = [
            0.0,
            0.0,
            -c,
            sn,
            -c,
            -sn,
            -2.0 * c,
            2.0 * sn,
            -2.0 * c,
            -2.0 * sn,
        ];
        for (a, b) in s.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{s:?}");
        }
        let r: Vec<f64> = f.link(1).collect();
        assert!((r[0] - c).abs() < 1e-12 && (r[1] + sn).abs() < 1e-12);
    }

    #[test]
    fn v_in_3d_uses_the_plane() {
        let topo = Topology::new(TopologyShape::V, 3, None).unwrap();
        let mut sp = spec(FormationShape::V, &[0.0, 0.0, 2.0]);
        sp.plane = Some(&[1.0, 0.0, 1.0]);
        let f = Formation::new(&sp, &topo, 3, 2.0, 0.1).unwrap();
        let s = f.slots(&topo, &[0.0, 0.0, 0.0]);
        assert!(s[4].abs() < 1e-12 && s[7].abs() < 1e-12, "{s:?}");
        assert!((dist(&s[3..6], &s[6..9]) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn overlapping_and_impossible_formations_fail() {
        let line = Topology::new(TopologyShape::Line, 4, None).unwrap();
        let v = Topology::new(TopologyShape::V, 4, None).unwrap();
        let e = Formation::new(&spec(FormationShape::V, &[1.0]), &line, 1, 1.0, 0.1).unwrap_err();
        assert_eq!(e.key(), "shape");
        let e = Formation::new(&spec(FormationShape::Line, &[0.0, 0.0]), &line, 2, 1.0, 0.1)
            .unwrap_err();
        assert_eq!(e.key(), "heading");
        // A line formation over a V topology puts both arms on the same places.
        let e =
            Formation::new(&spec(FormationShape::Line, &[1.0, 0.0]), &v, 2, 1.0, 0.1).unwrap_err();
        assert!(
            matches!(e, FormationError::Overlap { a: 2, b: 3, .. }),
            "{e}"
        );
        let mut sp = spec(FormationShape::V, &[1.0, 0.0]);
        sp.half_angle_deg = 2.0;
        let e = Formation::new(&sp, &v, 2, 1.0, 0.1).unwrap_err();
        assert_eq!(e.key(), "");
        sp.half_angle_deg = 90.0;
        assert_eq!(
            Formation::new(&sp, &v, 2, 1.0, 0.1).unwrap_err().key(),
            "half_angle_deg"
        );
        sp.half_angle_deg = 30.0;
        sp.plane = Some(&[2.0, 0.0]);
        assert_eq!(
            Formation::new(&sp, &v, 2, 1.0, 0.1).unwrap_err().key(),
            "plane"
        );
    }
}
