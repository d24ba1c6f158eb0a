//! The fixed communication topology: a tree rooted at member 1 in which
//! every other member follows exactly one member, its parent (eq. 15 is the
//! line, parent(i+1) = i). Members are 0-based here and 1-based in scenarios,
//! messages and the chapter.

use serde::{Deserialize, Serialize};

/// The shape of the communication topology.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum TopologyShape {
    /// Member i+1 follows member i (eq. 15).
    #[default]
    Line,
    /// Two lines joined at member 1: members 2 and 3 follow 1, member k follows k - 2.
    V,
    /// Any tree rooted at member 1, given by `parents`.
    Tree,
}

/// Why a topology is not a tree rooted at member 1.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TopologyError {
    /// `shape = "tree"` without `parents`.
    #[error("shape = \"tree\" needs `parents`: the member each of members 2..N follows")]
    MissingParents,
    /// `parents` given for a shape that fixes them.
    #[error("`parents` only applies to shape = \"tree\"")]
    ParentsNotTree,
    /// `parents` has the wrong length.
    #[error("needs one entry per member 2..N: {members} members need {} entries, got {got}", members - 1)]
    ParentsLen {
        /// N.
        members: usize,
        /// Entries given.
        got: usize,
    },
    /// A member follows a member that does not exist.
    #[error("member {member} follows unknown member {parent} (members are 1..={members})")]
    Unknown {
        /// Index into `parents`.
        index: usize,
        /// The follower, 1-based.
        member: usize,
        /// The parent named, 1-based.
        parent: u64,
        /// N.
        members: usize,
    },
    /// Following parents from a member never reaches member 1.
    #[error("members {} follow each other in a cycle and never reach member 1", fmt_members(.members))]
    Cycle {
        /// Index into `parents` of the cycle's first member.
        index: usize,
        /// The members of the cycle, 1-based, in following order.
        members: Vec<usize>,
    },
}

fn fmt_members(m: &[usize]) -> String {
    let mut s: Vec<String> = m.iter().map(|x| x.to_string()).collect();
    if let Some(first) = m.first() {
        s.push(first.to_string());
    }
    s.join(" -> ")
}

impl TopologyError {
    /// The index into `topology.parents` the problem is at, if any.
    pub fn index(&self) -> Option<usize> {
        match self {
            TopologyError::Unknown { index, .. } | TopologyError::Cycle { index, .. } => {
                Some(*index)
            }
            _ => None,
        }
    }
}

/// A tree rooted at member 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    order: Vec<usize>,
    arm: Vec<usize>,
}

impl Topology {
    /// The topology of `n >= 1` members: a line, a V (two lines joined at
    /// member 1: even members on one arm, odd on the other) or a tree given
    /// by `parents[k]`, the 1-based member that member k + 2 follows.
    pub fn new(
        shape: TopologyShape,
        n: usize,
        parents: Option<&[u64]>,
    ) -> Result<Self, TopologyError> {
        let parent: Vec<Option<usize>> = match (shape, parents) {
            (TopologyShape::Tree, None) => return Err(TopologyError::MissingParents),
            (TopologyShape::Line | TopologyShape::V, Some(_)) => {
                return Err(TopologyError::ParentsNotTree)
            }
            (TopologyShape::Line, None) => (0..n).map(|i| i.checked_sub(1)).collect(),
            (TopologyShape::V, None) => (0..n)
                .map(|i| match i {
                    0 => None,
                    1 | 2 => Some(0),
                    _ => Some(i - 2),
                })
                .collect(),
            (TopologyShape::Tree, Some(p)) => {
                if p.len() + 1 != n {
                    return Err(TopologyError::ParentsLen {
                        members: n,
                        got: p.len(),
                    });
                }
                let mut parent = vec![None];
                for (k, &q) in p.iter().enumerate() {
                    if q == 0 || q > n as u64 {
                        return Err(TopologyError::Unknown {
                            index: k,
                            member: k + 2,
                            parent: q,
                            members: n,
                        });
                    }
                    parent.push(Some(q as usize - 1));
                }
                find_cycle(&parent)?;
                parent
            }
        };
        let mut children = vec![Vec::new(); n];
        for (i, p) in parent.iter().enumerate() {
            if let Some(p) = *p {
                children[p].push(i);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut arm = vec![0; n];
        if n > 0 {
            order.push(0);
        }
        let mut k = 0;
        while k < order.len() {
            let u = order[k];
            for (c, &v) in children[u].iter().enumerate() {
                arm[v] = if u == 0 { c } else { arm[u] };
                order.push(v);
            }
            k += 1;
        }
        Ok(Self {
            parent,
            children,
            order,
            arm,
        })
    }

    /// N.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// Whether there are no members.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// The member `i` follows (`None` for member 0).
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.parent[i]
    }

    /// The members following `i`, ascending.
    pub fn children(&self, i: usize) -> &[usize] {
        &self.children[i]
    }

    /// Every member, parents before their followers (breadth first from 0).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Which of member 0's followers member `i` descends from (0 for member 0).
    pub fn arm(&self, i: usize) -> usize {
        self.arm[i]
    }

    /// The links (parent, follower) in follower order 1..N: link k joins
    /// member k + 1 to its parent, and its distance is |e^(k+1)|.
    pub fn links(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (1..self.len()).map(|j| (self.parent[j].expect("only member 0 has no parent"), j))
    }

    /// The largest number of followers of any one member.
    pub fn max_children(&self) -> usize {
        self.children.iter().map(Vec::len).max().unwrap_or(0)
    }
}

fn find_cycle(parent: &[Option<usize>]) -> Result<(), TopologyError> {
    let n = parent.len();
    // 0: unvisited, 1: on the current walk, 2: known to reach member 0.
    let mut state = vec![0u8; n];
    state[0] = 2;
    for start in 1..n {
        let mut walk = Vec::new();
        let mut i = start;
        while state[i] == 0 {
            state[i] = 1;
            walk.push(i);
            i = parent[i].expect("only member 0 has no parent");
        }
        if state[i] == 1 {
            let from = walk.iter().position(|&w| w == i).expect("i is on the walk");
            let cycle = &walk[from..];
            let first = *cycle.iter().min().expect("a cycle has members");
            let at = cycle
                .iter()
                .position(|&c| c == first)
                .expect("first is in it");
            let members: Vec<usize> = cycle[at..]
                .iter()
                .chain(&cycle[..at])
                .map(|c| c + 1)
                .collect();
            return Err(TopologyError::Cycle {
                index: first - 1,
                members,
            });
        }
        for w in walk {
            state[w] = 2;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_v() {
        let l = Topology::new(TopologyShape::Line, 4, None).unwrap();
        assert_eq!(l.links().collect::<Vec<_>>(), [(0, 1), (1, 2), (2, 3)]);
        assert_eq!(l.max_children(), 1);
        assert_eq!(
            Topology::new(TopologyShape::V, 3, None)
                .unwrap()
                .max_children(),
            2
        );
        let v = Topology::new(TopologyShape::V, 6, None).unwrap();
        assert_eq!(
            v.links().collect::<Vec<_>>(),
            [(0, 1), (0, 2), (1, 3), (2, 4), (3, 5)]
        );
        assert_eq!(v.order(), [0, 1, 2, 3, 4, 5]);
        assert_eq!(
            (0..6).map(|i| v.arm(i)).collect::<Vec<_>>(),
            [0, 0, 1, 0, 1, 0]
        );
    }

    #[test]
    fn trees_in_any_id_order() {
        // 2 -> 1, 3 -> 5, 4 -> 2, 5 -> 1
        let t = Topology::new(TopologyShape::Tree, 5, Some(&[1, 5, 2, 1])).unwrap();
        assert_eq!(t.order(), [0, 1, 4, 3, 2]);
        assert_eq!(t.children(0), [1, 4]);
        assert_eq!(t.arm(2), 1);
        assert_eq!(t.arm(3), 0);
    }

    #[test]
    fn bad_trees_are_named() {
        let e = Topology::new(TopologyShape::Tree, 4, Some(&[1, 4, 3])).unwrap_err();
        assert_eq!(
            e,
            TopologyError::Cycle {
                index: 1,
                members: vec![3, 4]
            }
        );
        assert_eq!(
            e.to_string(),
            "members 3 -> 4 -> 3 follow each other in a cycle and never reach member 1"
        );
        let e = Topology::new(TopologyShape::Tree, 3, Some(&[1, 3])).unwrap_err();
        assert_eq!(e.index(), Some(1), "{e}");
        let e = Topology::new(TopologyShape::Tree, 3, Some(&[1, 7])).unwrap_err();
        assert!(matches!(
            e,
            TopologyError::Unknown {
                index: 1,
                parent: 7,
                ..
            }
        ));
        let e = Topology::new(TopologyShape::Tree, 3, Some(&[0, 1])).unwrap_err();
        assert_eq!(e.index(), Some(0));
        assert!(matches!(
            Topology::new(TopologyShape::Tree, 3, Some(&[1])),
            Err(TopologyError::ParentsLen { .. })
        ));
        assert_eq!(
            Topology::new(TopologyShape::Line, 3, Some(&[1, 2])),
            Err(TopologyError::ParentsNotTree)
        );
        assert_eq!(
            Topology::new(TopologyShape::Tree, 3, None),
            Err(TopologyError::MissingParents)
        );
    }
}
