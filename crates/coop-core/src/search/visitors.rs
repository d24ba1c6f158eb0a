//! Which vehicle visited each cell first: what the `overlap_visits`
//! metric counts against (a visit by any other vehicle is an overlap).
//!
//! Held in the narrowest integer the team's ids fit, a byte a cell for
//! teams of up to 255 vehicles: with the maps held as states
//! ([`crate::map::StateGrid`]) this was the largest thing a simulation
//! held per cell (four bytes), and the cells it touches each step are read
//! from memory in a batch of many copies.

/// Per cell, the id of the first vehicle to visit it, or none.
#[derive(Clone, Debug)]
pub(crate) enum FirstVisitors {
    /// Ids below `u8::MAX`; `u8::MAX` for none.
    Narrow(Vec<u8>),
    /// Ids below `u16::MAX`; `u16::MAX` for none.
    Middle(Vec<u16>),
    /// Any id below `u32::MAX`; `u32::MAX` for none.
    Wide(Vec<u32>),
}

/// What a visit was, for the metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Visit {
    /// The cell's first.
    First,
    /// By the vehicle that visited it first.
    Again,
    /// By another vehicle.
    Overlap,
}

macro_rules! each {
    ($self:expr, $v:ident => $e:expr) => {
        match $self {
            FirstVisitors::Narrow($v) => $e,
            FirstVisitors::Middle($v) => $e,
            FirstVisitors::Wide($v) => $e,
        }
    };
}

impl FirstVisitors {
    /// `cells` cells, none visited, for a team of `vehicles`.
    pub(crate) fn new(cells: usize, vehicles: usize) -> Self {
        if vehicles < usize::from(u8::MAX) {
            Self::Narrow(vec![u8::MAX; cells])
        } else if vehicles < usize::from(u16::MAX) {
            Self::Middle(vec![u16::MAX; cells])
        } else {
            Self::Wide(vec![u32::MAX; cells])
        }
    }

    /// The bytes a cell takes for a team of `vehicles`.
    pub(crate) fn bytes_per_cell(vehicles: usize) -> usize {
        match Self::new(0, vehicles) {
            Self::Narrow(_) => 1,
            Self::Middle(_) => 2,
            Self::Wide(_) => 4,
        }
    }

    /// Records vehicle `id`'s visit of `cell` (`id` below the team's size).
    #[inline]
    pub(crate) fn visit(&mut self, cell: usize, id: usize) -> Visit {
        each!(self, v => visit_in(v, cell, id))
    }

    /// Hints that cells `start..end` will be visited soon.
    #[inline]
    pub(crate) fn prefetch(&self, start: usize, end: usize) {
        each!(self, v => crate::prefetch::prefetch(&v[start..end]))
    }
}

#[inline]
fn visit_in<T: Copy + Eq + Bounded + TryFrom<usize>>(v: &mut [T], cell: usize, id: usize) -> Visit {
    let Ok(id) = T::try_from(id) else {
        unreachable!("the width was chosen for the team's size");
    };
    let f = &mut v[cell];
    if *f == T::NONE {
        *f = id;
        Visit::First
    } else if *f == id {
        Visit::Again
    } else {
        Visit::Overlap
    }
}

/// The "none" marker of each width.
trait Bounded {
    const NONE: Self;
}

impl Bounded for u8 {
    const NONE: Self = u8::MAX;
}

impl Bounded for u16 {
    const NONE: Self = u16::MAX;
}

impl Bounded for u32 {
    const NONE: Self = u32::MAX;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_width_tells_first_visits_from_repeats_and_overlaps() {
        for (vehicles, bytes) in [(5, 1), (254, 1), (255, 2), (500, 2), (65_535, 4)] {
            assert_eq!(FirstVisitors::bytes_per_cell(vehicles), bytes, "{vehicles}");
            let mut f = FirstVisitors::new(10, vehicles);
            let (a, b) = (vehicles - 1, vehicles / 2);
            assert_eq!(f.visit(3, a), Visit::First);
            assert_eq!(f.visit(3, a), Visit::Again);
            assert_eq!(f.visit(3, b), Visit::Overlap);
            assert_eq!(f.visit(4, b), Visit::First);
            assert_eq!(f.visit(4, a), Visit::Overlap);
            assert_eq!(f.visit(4, b), Visit::Again);
        }
    }
}
