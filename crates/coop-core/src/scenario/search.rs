//! Checking a search scenario (sections 2-4 of the chapter). The option
//! types live with their domain ([`crate::search::options`],
//! [`crate::map::MapOptions`], [`crate::search::rivaling::RivalingOptions`])
//! and are re-exported here.

use super::error::Checker;
use crate::geom::{point_in_polygon, polygon_area2, Vec2};

pub use crate::map::{MapKind, MapOptions, PolygonOptions, RbfOptions, TargetOptions};
pub use crate::search::options::*;
pub use crate::search::rivaling::RivalingOptions;

pub use crate::limits::MAX_STEPS;

/// The most map cells a region may have.
pub const MAX_CELLS: u64 = 1 << 26;

/// The most map values all vehicles' maps may hold together when each
/// vehicle keeps its own dense map (a lossy, ranged, jittered or decaying
/// run; an ideal channel shares one map, see `search::knowledge`). A
/// planner variant's map counts twice: it also keeps prefix sums.
pub const MAX_MAP_VALUES: u64 = 1 << 28;

/// The most discrete targets a scenario may place.
pub const MAX_TARGETS: u64 = 100_000;

/// Most vertices of an a priori polygon.
const MAX_POLYGON_VERTICES: usize = 10_000;

/// Most sensor lanes (swaths) across the region: the zamboni pattern holds
/// one per lane, and a narrower swath than this is no sensor.
const MAX_LANES: f64 = 1e6;

/// The weights `w` at `path`: known term names; sub-goal weights in
/// [0, 1] summing to 1; penalties (the turn term) >= 0.
fn check_weights(c: &mut Checker, path: &str, w: &Weights, o: &SearchOptions) {
    use crate::search::terms::{names, PENALTIES, TARGET_TERMS};
    let mut ok = true;
    let mut sum = 0.0;
    let mut subgoals = 0;
    for (i, (name, x)) in w.iter().enumerate() {
        let p = if w.is_shorthand() {
            format!("{path}[{i}]")
        } else {
            format!("{path}.{name}")
        };
        if !names().any(|n| n == name) {
            c.fail(
                &p,
                format!(
                    "unknown term `{name}`, expected one of {}",
                    names().collect::<Vec<_>>().join(", ")
                ),
            );
            ok = false;
        } else if TARGET_TERMS.contains(&name) && o.targets.is_none() {
            c.fail(
                &p,
                format!("`{name}` reads the targets, but the scenario has no [targets] table"),
            );
            ok = false;
        } else if name == "E1" && o.engage.is_none() {
            c.fail(
                &p,
                "`E1` follows a fuel budget, but the scenario has no [engage] table",
            );
            ok = false;
        } else if !c.finite(&p, x) {
            ok = false;
        } else if PENALTIES.contains(&name) {
            if x < 0.0 {
                c.fail(&p, format!("a penalty weight must be >= 0 (got {x})"));
                ok = false;
            }
        } else if !(0.0..=1.0).contains(&x) {
            c.fail(&p, format!("weights must be in [0, 1] (got {x})"));
            ok = false;
        } else {
            sum += x;
            subgoals += 1;
        }
    }
    if ok && subgoals == 0 {
        let goals: Vec<&str> = crate::search::terms::names()
            .filter(|n| !crate::search::terms::PENALTIES.contains(n))
            .collect();
        let (last, rest) = goals.split_last().expect("the registry has sub-goals");
        c.fail(
            path,
            format!(
                "needs at least one sub-goal weight ({} or {last})",
                rest.join(", ")
            ),
        );
    } else if ok && (sum - 1.0).abs() > 1e-9 {
        c.fail(path, format!("weights must sum to 1 (got {sum})"));
    }
}

impl SearchOptions {
    /// Checks every value; each problem names its key path.
    pub fn check(&self, c: &mut Checker) {
        check_steps(self, c);
        let region_ok = check_region(self, c);
        check_map(self, c);
        check_vehicles(self, c, region_ok);
        check_planner(self, c);
        check_rivaling(self, c);
        check_comms(self, c);
        check_targets(self, c, region_ok);
        check_engage(self, c);
        check_losses(self, c);
        check_record_and_variants(self, c);
        check_area(self, c, region_ok);
    }
}

fn check_steps(o: &SearchOptions, c: &mut Checker) {
    c.at_least_one("steps", o.steps);
    if o.steps > MAX_STEPS {
        c.fail("steps", format!("must be <= {MAX_STEPS} (got {})", o.steps));
    }
}

/// The region; whether it is sound enough to check other values against.
fn check_region(o: &SearchOptions, c: &mut Checker) -> bool {
    let r = &o.region;
    c.positive("region.width", r.width);
    c.positive("region.height", r.height);
    c.positive("region.cell_size", r.cell_size);
    if let Some(g) = r.origin {
        if c.finite("region.origin.lat", g.lat) && g.lat.abs() >= 90.0 {
            c.fail(
                "region.origin.lat",
                format!(
                    "must be strictly between -90 and 90 degrees (got {})",
                    g.lat
                ),
            );
        }
        c.within("region.origin.lon", g.lon, -180.0, 180.0);
    }
    // Each side first; the map's size and memory only for a sound region,
    // and nothing else is checked against one that is not.
    let mut region_ok = c.is_clean();
    if region_ok {
        for (key, len) in [("region.width", r.width), ("region.height", r.height)] {
            let n = len / r.cell_size;
            if (n - n.round()).abs() > 1e-6 || n.round() < 1.0 {
                region_ok = false;
                c.fail(
                    key,
                    format!(
                        "must be a whole number of cells of size {} (got {len})",
                        r.cell_size
                    ),
                );
            } else if n.round() > 1e5 {
                region_ok = false;
                c.fail(
                    key,
                    format!("is more than 100000 cells (got {n:.3e} cells)"),
                );
            }
        }
    }
    if region_ok {
        let cells = (r.width / r.cell_size).round() * (r.height / r.cell_size).round();
        if cells > MAX_CELLS as f64 {
            c.fail(
                "region.cell_size",
                format!("gives {cells} map cells; at most {MAX_CELLS} are supported"),
            );
        } else if crate::search::sim::Representation::of(o)
            == crate::search::sim::Representation::Dense
        {
            // A planner's map also keeps one prefix sum per cell.
            let plans = o.variants.values().any(|v| v.strategy.reads_map());
            let per_map = if plans { 2.0 } else { 1.0 };
            if cells * (f64::from(o.vehicles.count) * per_map + 1.0) > MAX_MAP_VALUES as f64 {
                c.fail(
                    "vehicles.count",
                    format!(
                        "{} vehicles each keep their own {cells}-cell map{} (a decaying map, an RBF map or vehicles' own priors, on a channel that is not ideal): more than {MAX_MAP_VALUES} map values in all",
                        o.vehicles.count,
                        if plans { " and its prefix sums" } else { "" }
                    ),
                );
            }
        }
    }
    region_ok
}

/// Most vertices an irregular region has, boundary and holes together
/// (the check that no two edges cross compares every pair).
const MAX_AREA_VERTICES: usize = 4096;

/// Most holes (a log names each ring's outline topic by a byte).
const MAX_HOLES: usize = 254;

/// An irregular region (`region.boundary`, `region.holes`): each polygon
/// simple, inside the rectangle, the holes inside the boundary and apart;
/// at least one cell in it; and the starts, listed targets and bases in it.
fn check_area(o: &SearchOptions, c: &mut Checker, region_ok: bool) {
    let r = &o.region;
    if r.boundary.is_none() && r.holes.is_empty() {
        return;
    }
    let key = if r.boundary.is_some() {
        "region.boundary"
    } else {
        "region.holes"
    };
    if o.map.kind == MapKind::Rbf {
        c.fail(
            key,
            "an irregular region needs map.kind = \"grid\" (an RBF map's certainty is smooth across its edge)",
        );
    }
    if o.map.decay > 0.0 {
        c.fail(
            key,
            "an irregular region does not work with map.decay yet (the cells outside would decay)",
        );
    }
    let total =
        r.boundary.as_ref().map_or(0, Vec::len) + r.holes.iter().map(Vec::len).sum::<usize>();
    if total > MAX_AREA_VERTICES {
        c.fail(
            key,
            format!("an irregular region may have at most {MAX_AREA_VERTICES} vertices in all (got {total})"),
        );
        return;
    }
    if r.holes.len() > MAX_HOLES {
        c.fail(
            "region.holes",
            format!("at most {MAX_HOLES} holes (got {})", r.holes.len()),
        );
        return;
    }
    let mut polys: Vec<(String, Vec<Vec2>)> = Vec::new();
    let mut sound = region_ok;
    let mut polygon =
        |key: String, vs: &[[f64; 2]], c: &mut Checker| {
            if vs.len() < 3 {
                c.fail(
                    &key,
                    format!("a polygon needs at least 3 vertices (got {})", vs.len()),
                );
                return false;
            }
            let mut ok = true;
            for (j, v) in vs.iter().enumerate() {
                for (k, x) in v.iter().enumerate() {
                    ok &= c.finite(&format!("{key}[{j}][{k}]"), *x);
                }
            }
            if !ok {
                return false;
            }
            if let Some((j, v)) = vs.iter().enumerate().find(|(_, v)| {
                !((0.0..=r.width).contains(&v[0]) && (0.0..=r.height).contains(&v[1]))
            }) {
                if region_ok {
                    c.fail(
                        format!("{key}[{j}]"),
                        format!(
                            "lies outside the region [0, {}] x [0, {}] (got [{}, {}])",
                            r.width, r.height, v[0], v[1]
                        ),
                    );
                }
                return false;
            }
            let poly: Vec<Vec2> = vs.iter().map(|v| Vec2::new(v[0], v[1])).collect();
            if let Some((a, b)) = first_crossing(&poly, &poly) {
                c.fail(
                    &key,
                    format!("is not a simple polygon: edges {a} and {b} cross"),
                );
                return false;
            }
            if polygon_area2(&poly).abs() <= 0.0 {
                c.fail(&key, "encloses no area");
                return false;
            }
            polys.push((key, poly));
            true
        };
    if let Some(b) = &r.boundary {
        sound &= polygon("region.boundary".into(), b, c);
    }
    for (i, h) in r.holes.iter().enumerate() {
        sound &= polygon(format!("region.holes[{i}]"), h, c);
    }
    if !sound {
        return;
    }
    // The holes inside the boundary (the rectangle without one), apart
    // from it and from each other.
    let outer: Vec<Vec2> = match &r.boundary {
        Some(_) => polys[0].1.clone(),
        None => vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(r.width, 0.0),
            Vec2::new(r.width, r.height),
            Vec2::new(0.0, r.height),
        ],
    };
    let holes = &polys[usize::from(r.boundary.is_some())..];
    for (k, (key, h)) in holes.iter().enumerate() {
        if first_crossing(h, &outer).is_some() || !h.iter().all(|&v| point_in_polygon(v, &outer)) {
            c.fail(
                key,
                format!(
                    "must lie inside {} (a hole is a no-fly zone within the region)",
                    if r.boundary.is_some() {
                        "region.boundary"
                    } else {
                        "the region"
                    }
                ),
            );
            return;
        }
        for (other_key, g) in &holes[..k] {
            if first_crossing(h, g).is_some()
                || point_in_polygon(h[0], g)
                || point_in_polygon(g[0], h)
            {
                c.fail(key, format!("overlaps {other_key}: holes must lie apart"));
                return;
            }
        }
    }
    let area = r.area().expect("a boundary or holes");
    if region_ok {
        let g = crate::map::GridGeometry::new(r.width, r.height, r.cell_size);
        if !crate::map::prior::area_mask(&g, &area).contains(&true) {
            c.fail(
                key,
                format!("holds no cell centre of the {}-unit grid", r.cell_size),
            );
            return;
        }
    }
    let outside = |x: f64, y: f64| !area.contains(Vec2::new(x, y));
    let in_rect = |x: f64, y: f64| (0.0..=r.width).contains(&x) && (0.0..=r.height).contains(&y);
    let say = if r.boundary.is_some() {
        "lies outside region.boundary or in a hole"
    } else {
        "lies in a hole (region.holes)"
    };
    if o.vehicles.layout.is_none() {
        for (i, s) in o.vehicles.start.iter().enumerate() {
            if in_rect(s[0], s[1]) && outside(s[0], s[1]) {
                c.fail(
                    format!("vehicles.start[{i}]"),
                    format!("{say} (got ({}, {}))", s[0], s[1]),
                );
            }
        }
    }
    if let Some(t) = &o.targets {
        for (i, s) in t.list.iter().enumerate() {
            if s.x.is_finite() && s.y.is_finite() && in_rect(s.x, s.y) && outside(s.x, s.y) {
                c.fail(
                    format!("targets.list[{i}]"),
                    format!("{say} (got ({}, {}))", s.x, s.y),
                );
            }
        }
    }
    if let Some(e) = &o.engage {
        for (i, b) in e.bases.iter().enumerate() {
            if b.iter().all(|x| x.is_finite()) && in_rect(b[0], b[1]) && outside(b[0], b[1]) {
                c.fail(
                    format!("engage.bases[{i}]"),
                    format!("{say} (got [{}, {}])", b[0], b[1]),
                );
            }
        }
    }
}

/// The first pair of edges (by index) of `a` and `b` that cross or touch,
/// where `a` and `b` are the same polygon leaving out neighbouring edges
/// (which share a vertex) unless they fold back over each other.
fn first_crossing(a: &[Vec2], b: &[Vec2]) -> Option<(usize, usize)> {
    let same = std::ptr::eq(a, b);
    let (n, m) = (a.len(), b.len());
    let orient = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp(&(r - p));
    let on = |p: Vec2, q: Vec2, r: Vec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let cross = |p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2| {
        let (d1, d2) = (orient(q1, q2, p1), orient(q1, q2, p2));
        let (d3, d4) = (orient(p1, p2, q1), orient(p1, p2, q2));
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
            && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        {
            return true;
        }
        (d1 == 0.0 && on(q1, q2, p1))
            || (d2 == 0.0 && on(q1, q2, p2))
            || (d3 == 0.0 && on(p1, p2, q1))
            || (d4 == 0.0 && on(p1, p2, q2))
    };
    for i in 0..n {
        let (p1, p2) = (a[i], a[(i + 1) % n]);
        let start = if same { i + 1 } else { 0 };
        for j in start..m {
            let (q1, q2) = (b[j], b[(j + 1) % m]);
            if same && (j == i + 1 || (i == 0 && j == m - 1)) {
                // Neighbours share a vertex: they fold back only when
                // collinear and pointing back over each other.
                let (u, v) = if j == i + 1 {
                    (p2 - p1, q2 - q1)
                } else {
                    (q2 - q1, p2 - p1)
                };
                if u.perp(&v) == 0.0 && u.dot(&v) < 0.0 {
                    return Some((i, j));
                }
                continue;
            }
            if cross(p1, p2, q1, q2) {
                return Some((i, j));
            }
        }
    }
    None
}

/// A start layout's points, each finite and inside the region.
fn check_layout(
    l: &crate::search::options::StartLayout,
    r: &crate::search::options::RegionOptions,
    region_ok: bool,
    c: &mut Checker,
) {
    use crate::search::options::StartLayout;
    let inside = |x: f64, y: f64| (0.0..=r.width).contains(&x) && (0.0..=r.height).contains(&y);
    let point = |key: &str, p: [f64; 2], c: &mut Checker| {
        if !p.iter().all(|x| x.is_finite()) {
            c.fail(key, format!("must be finite numbers (got {p:?})"));
        } else if region_ok && !inside(p[0], p[1]) {
            c.fail(
                key,
                format!(
                    "lies outside the region [0, {}] x [0, {}] (got ({}, {}))",
                    r.width, r.height, p[0], p[1]
                ),
            );
        }
    };
    match l {
        StartLayout::Line {
            from,
            to,
            heading_deg,
        } => {
            point("vehicles.layout.from", *from, c);
            point("vehicles.layout.to", *to, c);
            c.finite("vehicles.layout.heading_deg", *heading_deg);
        }
        StartLayout::Grid {
            region: [x0, y0, x1, y1],
            heading_deg,
        } => {
            point("vehicles.layout.region", [*x0, *y0], c);
            point("vehicles.layout.region", [*x1, *y1], c);
            if !(x1 > x0 && y1 > y0) {
                c.fail(
                    "vehicles.layout.region",
                    format!("needs x0 < x1 and y0 < y1 (got [{x0}, {y0}, {x1}, {y1}])"),
                );
            }
            c.finite("vehicles.layout.heading_deg", *heading_deg);
        }
        StartLayout::Random {
            polygon,
            heading_deg,
        } => {
            if polygon.len() < 3 {
                c.fail(
                    "vehicles.layout.polygon",
                    format!("needs at least 3 vertices (got {})", polygon.len()),
                );
            }
            for (i, p) in polygon.iter().enumerate() {
                point(&format!("vehicles.layout.polygon[{i}]"), *p, c);
            }
            let area: f64 = (0..polygon.len())
                .map(|i| {
                    let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
                    a[0] * b[1] - b[0] * a[1]
                })
                .sum::<f64>()
                / 2.0;
            if polygon.len() >= 3 && (area.abs() <= 1e-9 || area.is_nan()) {
                c.fail("vehicles.layout.polygon", "encloses no area");
            }
            if let Some(h) = heading_deg {
                c.finite("vehicles.layout.heading_deg", *h);
            }
        }
    }
}

fn check_map(o: &SearchOptions, c: &mut Checker) {
    let m = &o.map;
    if c.finite("map.learning_rate", m.learning_rate)
        && !(m.learning_rate > 0.0 && m.learning_rate <= 1.0)
    {
        c.fail(
            "map.learning_rate",
            format!("must be in (0, 1] (got {})", m.learning_rate),
        );
    }
    if c.finite("map.decay", m.decay) && !(0.0..1.0).contains(&m.decay) {
        c.fail("map.decay", format!("must be in [0, 1) (got {})", m.decay));
    }
    c.within("map.initial_certainty", m.initial_certainty, 0.0, 1.0);
    for (i, p) in m.polygons.iter().enumerate() {
        check_polygon(&format!("map.polygons[{i}]"), p, c);
    }
    check_rbf(o, c);
    if let Some(r) = &m.prior {
        check_raster("map.prior", r, c);
    }
    if let Some(t) = &m.targets {
        match (t.centers.is_empty(), t.raster()) {
            (true, None) => c.fail(
                "map.targets.centers",
                "needs at least one centre (or a `file` of target probabilities)",
            ),
            (false, Some(_)) => c.fail(
                "map.targets.file",
                "a target prior is `centers` or a `file`, not both",
            ),
            (_, Some(r)) => check_raster("map.targets", &r, c),
            (false, None) => {}
        }
        if t.raster().is_none() && (t.cell_size.is_some() || t.origin.is_some()) {
            c.fail(
                "map.targets",
                "`cell_size` and `origin` place a `file` of target probabilities: give the file",
            );
        }
        for (j, v) in t.centers.iter().enumerate() {
            for (k, x) in v.iter().enumerate() {
                c.finite(&format!("map.targets.centers[{j}][{k}]"), *x);
            }
        }
        c.positive("map.targets.sigma", t.sigma);
    }
}

/// A raster prior: its placement, and its values in [0, 1] (certainties,
/// or target probabilities).
fn check_raster(key: &str, r: &crate::map::RasterOptions, c: &mut Checker) {
    if let Some(s) = r.cell_size {
        c.positive(&format!("{key}.cell_size"), s);
    }
    if let Some(o) = r.origin {
        c.finite(&format!("{key}.origin[0]"), o[0]);
        c.finite(&format!("{key}.origin[1]"), o[1]);
    }
    if let Some(d) = &r.data {
        if let Some(i) = d.values.iter().position(|v| !(0.0..=1.0).contains(v)) {
            c.fail(
                format!("{key}.file"),
                format!(
                    "{}: values must be in [0, 1]; row {}, column {} is {}",
                    r.file,
                    i / d.cols,
                    i % d.cols,
                    d.values[i]
                ),
            );
        }
    }
}

/// `[map.rbf]`: only with `map.kind = "rbf"`; a spacing that gives a
/// lattice the map limit allows, a width that reaches every cell.
fn check_rbf(o: &SearchOptions, c: &mut Checker) {
    let m = &o.map;
    if m.kind != MapKind::Rbf {
        if m.rbf.is_some() {
            c.fail(
                "map.rbf",
                "is for `map.kind = \"rbf\"` (the map is a grid): set the kind, or remove the table",
            );
        }
        return;
    }
    let r = m.rbf();
    let cell = o.region.cell_size;
    let mut sound = true;
    if let Some(h) = r.spacing {
        sound &= c.finite("map.rbf.spacing", h);
        if h.is_finite() && h <= 0.0 {
            c.fail("map.rbf.spacing", format!("must be > 0 (got {h})"));
            sound = false;
        }
    }
    if let Some(w) = r.width {
        sound &= c.finite("map.rbf.width", w);
    }
    sound &= c.within("map.rbf.support", r.support, 1.0, 4.0);
    if !(sound && cell > 0.0 && cell.is_finite()) {
        return;
    }
    let (h, w) = (r.spacing_for(cell), r.width_for(cell));
    if !(w >= h / 4.0 && w <= 4.0 * h) {
        c.fail(
            if r.width.is_some() { "map.rbf.width" } else { "map.rbf.spacing" },
            format!(
                "the Gaussian width must be from a quarter of the lattice spacing to four times it \
                 (got width {w}, spacing {h}): narrower leaves cells no basis function, wider costs \
                 (width / spacing)^2 products a cell"
            ),
        );
        return;
    }
    let points =
        r.points_along(o.region.width, cell) as f64 * r.points_along(o.region.height, cell) as f64;
    if points > MAX_CELLS as f64 {
        c.fail(
            "map.rbf.spacing",
            format!(
                "gives a lattice of {points:.3e} weights per map (about {} for each of the {} \
                 vehicles' maps and the team's); at most {MAX_CELLS} are supported: use a larger spacing",
                crate::run::human_bytes((8.0 * points) as u64),
                o.vehicles.count
            ),
        );
    }
}

/// One polygon of a priori knowledge at key path `base`.
fn check_polygon(base: &str, p: &PolygonOptions, c: &mut Checker) {
    c.within(&format!("{base}.certainty"), p.certainty, 0.0, 1.0);
    if p.vertices.len() < 3 {
        c.fail(
            format!("{base}.vertices"),
            format!(
                "a polygon needs at least 3 vertices (got {})",
                p.vertices.len()
            ),
        );
        return;
    }
    if p.vertices.len() > MAX_POLYGON_VERTICES {
        // Filling tests every cell of the box against every edge.
        c.fail(
            format!("{base}.vertices"),
            format!(
                "a polygon may have at most {MAX_POLYGON_VERTICES} vertices (got {})",
                p.vertices.len()
            ),
        );
        return;
    }
    let mut finite = true;
    for (j, v) in p.vertices.iter().enumerate() {
        for (k, x) in v.iter().enumerate() {
            finite &= c.finite(&format!("{base}.vertices[{j}][{k}]"), *x);
        }
    }
    if finite {
        let poly: Vec<Vec2> = p.vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect();
        if polygon_area2(&poly).abs() < 1e-12 {
            c.fail(format!("{base}.vertices"), "the polygon has zero area");
        }
    }
}

fn check_vehicles(o: &SearchOptions, c: &mut Checker, region_ok: bool) {
    let v = &o.vehicles;
    let r = &o.region;
    c.at_least_one("vehicles.count", u64::from(v.count));
    c.positive("vehicles.speed", v.speed);
    c.positive("vehicles.dt", v.dt);
    if c.finite("vehicles.turn_limit_deg", v.turn_limit_deg)
        && !(0.0..180.0).contains(&v.turn_limit_deg)
    {
        c.fail(
            "vehicles.turn_limit_deg",
            format!("must be in [0, 180) (got {})", v.turn_limit_deg),
        );
    }
    c.at_least_one("vehicles.headings", u64::from(v.headings));
    if v.headings > 64 {
        c.fail(
            "vehicles.headings",
            format!("must be <= 64 (got {})", v.headings),
        );
    }
    c.positive("vehicles.swath", v.swath);
    let swaths: Vec<(String, f64)> = match &v.swaths {
        Some(list) => list
            .iter()
            .enumerate()
            .map(|(i, &w)| (format!("vehicles.swaths[{i}]"), w))
            .collect(),
        None => vec![("vehicles.swath".to_owned(), v.swath)],
    };
    for (key, w) in swaths {
        if region_ok && w > 0.0 && w.is_finite() {
            // The zamboni pattern keeps one lane per swath across the region.
            let least = r.width / MAX_LANES;
            if w < least {
                c.fail(
                    key,
                    format!(
                        "must be at least region.width / {MAX_LANES} = {least} \
                         (at most {MAX_LANES} sensor lanes across the region; got {w:?})"
                    ),
                );
            }
        }
    }
    c.non_negative("vehicles.start_jitter", v.start_jitter);
    c.within(
        "vehicles.heading_jitter_deg",
        v.heading_jitter_deg,
        0.0,
        180.0,
    );
    if let Some(layout) = &v.layout {
        if !v.start.is_empty() {
            c.fail(
                "vehicles.layout",
                "generates the starts: leave out `vehicles.start`, or this",
            );
        }
        check_layout(layout, r, region_ok, c);
    } else if v.count > 0 && v.start.len() != v.count as usize {
        c.fail(
            "vehicles.start",
            format!(
                "needs one [x, y, heading_deg] per vehicle: {} vehicles, {} starts",
                v.count,
                v.start.len()
            ),
        );
    }
    if let Some(p) = &v.comms_period {
        if v.count > 0 && p.len() != v.count as usize {
            c.fail(
                "vehicles.comms_period",
                format!(
                    "needs one period per vehicle: {} vehicles, {} periods",
                    v.count,
                    p.len()
                ),
            );
        }
        for (i, &k) in p.iter().enumerate() {
            if k == 0 || k > 1_000_000 {
                c.fail(
                    format!("vehicles.comms_period[{i}]"),
                    format!("must be in 1..=1000000 steps (got {k})"),
                );
            }
        }
    }
    for (key, list) in [
        ("vehicles.speeds", &v.speeds),
        ("vehicles.swaths", &v.swaths),
    ] {
        let Some(list) = list else { continue };
        if v.count > 0 && list.len() != v.count as usize {
            c.fail(
                key,
                format!(
                    "needs one value per vehicle: {} vehicles, {} values",
                    v.count,
                    list.len()
                ),
            );
        }
        for (i, &x) in list.iter().enumerate() {
            c.positive(&format!("{key}[{i}]"), x);
        }
    }
    if v.decision_period == 0 || v.decision_period > 1_000_000 {
        c.fail(
            "vehicles.decision_period",
            format!("must be in 1..=1000000 steps (got {})", v.decision_period),
        );
    }
    for (i, p) in v.priors.iter().enumerate() {
        let base = format!("vehicles.priors[{i}]");
        if p.vehicle >= v.count {
            c.fail(
                format!("{base}.vehicle"),
                format!(
                    "is not a vehicle: vehicles are 0..{} (got {})",
                    v.count, p.vehicle
                ),
            );
        }
        for (j, poly) in p.polygons.iter().enumerate() {
            check_polygon(&format!("{base}.polygons[{j}]"), poly, c);
        }
    }
    // Against a region that is itself wrong, every start would fail too.
    for (i, s) in v.start.iter().enumerate() {
        let p = format!("vehicles.start[{i}]");
        if s.iter().all(|x| x.is_finite()) {
            if region_ok && (!(0.0..=r.width).contains(&s[0]) || !(0.0..=r.height).contains(&s[1]))
            {
                c.fail(
                    &p,
                    format!(
                        "starts outside the region [0, {}] x [0, {}] (got ({}, {}))",
                        r.width, r.height, s[0], s[1]
                    ),
                );
            }
        } else {
            c.fail(&p, format!("must be finite numbers (got {s:?})"));
        }
    }
}

fn check_planner(o: &SearchOptions, c: &mut Checker) {
    let pl = &o.planner;
    if pl.lookahead == 0 {
        c.fail("planner.lookahead", "q must be >= 1 (got 0)");
    } else if pl.lookahead > 1000 {
        c.fail(
            "planner.lookahead",
            format!("must be <= 1000 (got {})", pl.lookahead),
        );
    }
    check_weights(c, "planner.weights", &pl.weights, o);
    c.non_negative("planner.ahead_length", pl.ahead_length);
    if c.finite("planner.ahead_half_angle_deg", pl.ahead_half_angle_deg)
        && !(0.0..90.0).contains(&pl.ahead_half_angle_deg)
    {
        c.fail(
            "planner.ahead_half_angle_deg",
            format!("must be in [0, 90) (got {})", pl.ahead_half_angle_deg),
        );
    }
    c.non_negative("planner.turn_penalty", pl.turn_penalty);
    if pl.weights.get("turn").is_some() && pl.turn_penalty != 0.0 {
        c.fail(
            "planner.turn_penalty",
            "the weights name `turn` too: give the turn penalty in one place",
        );
    }
}

fn check_rivaling(o: &SearchOptions, c: &mut Checker) {
    let rv = &o.rivaling;
    c.positive("rivaling.k1", rv.k1);
    c.positive("rivaling.alpha", rv.alpha);
    c.positive("rivaling.gamma0", rv.gamma0);
    c.non_negative("rivaling.max_distance", rv.max_distance);
    c.within("rivaling.max_bearing_deg", rv.max_bearing_deg, 0.0, 180.0);
    c.within(
        "rivaling.max_heading_diff_deg",
        rv.max_heading_diff_deg,
        0.0,
        90.0,
    );
    c.non_negative("rivaling.path_ahead", rv.path_ahead);
    c.non_negative("rivaling.path_behind", rv.path_behind);
}

fn check_comms(o: &SearchOptions, c: &mut Checker) {
    let cm = &o.comms;
    if cm.period == 0 {
        c.fail("comms.period", "T_c must be >= 1 step (got 0)");
    }
    c.within("comms.loss", cm.loss, 0.0, 1.0);
    if let Some(range) = cm.range {
        c.positive("comms.range", range);
    }
    for (i, b) in cm.blackouts.iter().enumerate() {
        if b.to < b.from {
            c.fail(
                format!("comms.blackouts[{i}].to"),
                format!(
                    "the window ends before it starts (from = {}, to = {})",
                    b.from, b.to
                ),
            );
        }
        if let Some(r) = b.region {
            let finite = r.iter().all(|x| x.is_finite());
            if !finite || r[0] >= r[2] || r[1] >= r[3] {
                c.fail(
                    format!("comms.blackouts[{i}].region"),
                    format!("must be [x0, y0, x1, y1] with x0 < x1 and y0 < y1 (got {r:?})"),
                );
            }
        }
    }
    if cm.relay > 16 {
        c.fail(
            "comms.relay",
            format!("must be in 0..=16 hops (got {})", cm.relay),
        );
    }
    if cm.resync > 1_000_000 {
        c.fail(
            "comms.resync",
            format!("must be in 0..=1000000 messages (got {})", cm.resync),
        );
    }
    for (key, steps) in [
        ("comms.delay", cm.delay),
        ("comms.delay_jitter", cm.delay_jitter),
    ] {
        if steps > 1_000_000 {
            c.fail(key, format!("must be <= 1000000 steps (got {steps})"));
        }
    }
}

fn check_targets(o: &SearchOptions, c: &mut Checker, region_ok: bool) {
    use crate::search::targets::MotionOptions;
    let Some(t) = &o.targets else { return };
    let r = &o.region;
    let p_ok =
        c.within("targets.p_d", t.p_d, 0.0, 1.0) & c.within("targets.p_fa", t.p_fa, 0.0, 1.0);
    if p_ok && t.p_d <= t.p_fa {
        c.fail(
            "targets.p_d",
            format!(
                "must exceed targets.p_fa, or a report says nothing (got p_d = {}, p_fa = {})",
                t.p_d, t.p_fa
            ),
        );
    }
    if c.finite("targets.initial_probability", t.initial_probability)
        && !(t.initial_probability > 0.0 && t.initial_probability < 1.0)
    {
        c.fail(
            "targets.initial_probability",
            format!(
                "must be in (0, 1): a target map at 0 or 1 never changes (got {})",
                t.initial_probability
            ),
        );
    }
    c.within("targets.diffusion", t.diffusion, 0.0, 1.0);
    if c.finite("targets.confirm", t.confirm) && !(t.confirm > 0.0 && t.confirm <= 1.0) {
        c.fail(
            "targets.confirm",
            format!("must be in (0, 1] (got {})", t.confirm),
        );
    }
    let moving = match t.motion {
        MotionOptions::Static => false,
        MotionOptions::ConstantVelocity { speed } => {
            c.non_negative("targets.motion.speed", speed);
            true
        }
        MotionOptions::RandomWalk { sigma } => {
            c.non_negative("targets.motion.sigma", sigma);
            false
        }
        MotionOptions::Drift {
            current, diffusion, ..
        } => {
            c.finite("targets.motion.current[0]", current[0]);
            c.finite("targets.motion.current[1]", current[1]);
            c.non_negative("targets.motion.diffusion", diffusion);
            false
        }
    };
    if t.predict && !matches!(t.motion, MotionOptions::Drift { .. }) {
        c.fail(
            "targets.predict",
            "predicts drifting targets: give `motion = { kind = \"drift\", current = [vx, vy] }`",
        );
    }
    for (i, s) in t.list.iter().enumerate() {
        let base = format!("targets.list[{i}]");
        let x_ok = c.finite(&format!("{base}.x"), s.x);
        let y_ok = c.finite(&format!("{base}.y"), s.y);
        if region_ok
            && x_ok
            && y_ok
            && !((0.0..=r.width).contains(&s.x) && (0.0..=r.height).contains(&s.y))
        {
            c.fail(
                &base,
                format!(
                    "lies outside the region [0, {}] x [0, {}] (got ({}, {}))",
                    r.width, r.height, s.x, s.y
                ),
            );
        }
        c.positive(&format!("{base}.priority"), s.priority);
        if let Some(v) = s.velocity {
            if !moving {
                c.fail(
                    format!("{base}.velocity"),
                    "a velocity needs targets.motion = { kind = \"constant_velocity\", speed = .. }",
                );
            }
            for (k, x) in v.iter().enumerate() {
                c.finite(&format!("{base}.velocity[{k}]"), *x);
            }
        }
    }
    let drawn = t.draw.as_ref().map_or(0, |d| u64::from(d.count));
    if let Some(d) = &t.draw {
        c.at_least_one("targets.draw.count", u64::from(d.count));
        let [lo, hi] = d.priority;
        c.positive("targets.draw.priority[0]", lo);
        c.positive("targets.draw.priority[1]", hi);
        if lo.is_finite() && hi.is_finite() && lo > hi {
            c.fail(
                "targets.draw.priority",
                format!("needs lo <= hi (got [{lo}, {hi}])"),
            );
        }
    } else if t.list.is_empty() {
        c.fail(
            "targets",
            "places no target: give `targets.list` or `targets.draw`",
        );
    }
    let count = t.list.len() as u64 + drawn;
    if count > MAX_TARGETS {
        c.fail(
            if drawn > 0 {
                "targets.draw.count"
            } else {
                "targets.list"
            },
            format!("at most {MAX_TARGETS} targets are supported (got {count})"),
        );
    }
    if region_ok {
        let cells = (r.width / r.cell_size).round() * (r.height / r.cell_size).round();
        let values = cells * f64::from(o.vehicles.count);
        if values > MAX_MAP_VALUES as f64 {
            c.fail(
                "targets",
                format!(
                    "{} vehicles each keep a target map of {cells} cells: \
                     {values:.3e} values, more than {MAX_MAP_VALUES} (about {:.1} GB)",
                    o.vehicles.count,
                    values * 8.0 / 1e9
                ),
            );
        }
    }
}

fn check_losses(o: &SearchOptions, c: &mut Checker) {
    let Some(l) = &o.losses else { return };
    c.within("losses.hazard", l.hazard, 0.0, 1.0);
    for (i, a) in l.at.iter().enumerate() {
        if a.vehicle >= o.vehicles.count {
            c.fail(
                format!("losses.at[{i}].vehicle"),
                format!(
                    "no vehicle {} (vehicle ids are 0..{})",
                    a.vehicle, o.vehicles.count
                ),
            );
        }
        // A loss after the last step never happens: `--steps` and
        // `--set steps=` can shorten a run without rewriting its losses, and
        // the scenario stored with the run then loads back as it ran.
        if a.step == 0 || a.step > MAX_STEPS {
            c.fail(
                format!("losses.at[{i}].step"),
                format!("must be in 1..={MAX_STEPS} (got {})", a.step),
            );
        }
    }
}

fn check_engage(o: &SearchOptions, c: &mut Checker) {
    let Some(e) = &o.engage else { return };
    if o.targets.is_none() {
        c.fail("engage", "engagement needs targets: add a [targets] table");
    }
    c.non_negative("engage.fuel", e.fuel);
    c.non_negative("engage.burn", e.burn);
    c.non_negative("engage.turn_burn", e.turn_burn);
    c.non_negative("engage.reserve", e.reserve);
    if let Some(r) = e.radius {
        c.positive("engage.radius", r);
    }
    if let Some(r) = e.track {
        c.non_negative("engage.track", r);
    }
    if let Some(p) = e.shared_priority {
        c.positive("engage.shared_priority", p);
    }
    let (w, h) = (o.region.width, o.region.height);
    for (i, b) in e.bases.iter().enumerate() {
        let key = format!("engage.bases[{i}]");
        let ok = c.finite(&format!("{key}[0]"), b[0]) && c.finite(&format!("{key}[1]"), b[1]);
        if ok && !((0.0..=w).contains(&b[0]) && (0.0..=h).contains(&b[1])) {
            c.fail(
                key,
                format!(
                    "must lie in the region, [0, {w}] x [0, {h}] (got [{}, {}])",
                    b[0], b[1]
                ),
            );
        }
    }
    match (e.bases.is_empty(), e.recharge_steps) {
        (false, None) => c.fail(
            "engage.recharge_steps",
            "is needed with engage.bases: the steps a vehicle spends recharging on a base",
        ),
        (false, Some(0)) => c.fail("engage.recharge_steps", "must be >= 1 (got 0)"),
        (true, Some(_)) => c.fail(
            "engage.recharge_steps",
            "recharges on a base: give engage.bases = [[x, y], ...]",
        ),
        _ => {}
    }
}

fn check_record_and_variants(o: &SearchOptions, c: &mut Checker) {
    c.at_least_one("record.map_every", o.record.map_every);
    c.variant_names(o.variants.keys());
    for (name, var) in &o.variants {
        if let Some(w) = &var.weights {
            check_weights(c, &format!("variants.{name}.weights"), w, o);
        }
        use crate::search::options::Strategy;
        if let Some(r) = &var.rollout {
            let key = format!("variants.{name}.rollout");
            if var.strategy != Strategy::Rollout {
                c.fail(
                    key.clone(),
                    format!(
                        "sets a rollout's options: this variant's strategy is `{}`, not `rollout`",
                        var.strategy.name()
                    ),
                );
            }
            if matches!(r.base, Strategy::Rollout | Strategy::External) {
                c.fail(
                    format!("{key}.base"),
                    format!(
                        "a rollout's base is a strategy the engine runs alone, not `{}`: one of {}",
                        r.base.name(),
                        Strategy::ALL
                            .iter()
                            .filter(|s| s.built_in())
                            .map(|s| format!("`{}`", s.name()))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
        }
        if let Some(cov) = &var.coverage {
            let key = format!("variants.{name}.coverage");
            if var.base() != Strategy::Coverage {
                c.fail(
                    key.clone(),
                    format!(
                        "sets map-aware coverage's options: this variant's strategy is `{}`{}, not `coverage` (or a rollout over it)",
                        var.strategy.name(),
                        if var.strategy == Strategy::Rollout {
                            format!(" over `{}`", var.base().name())
                        } else {
                            String::new()
                        }
                    ),
                );
            }
            let skip = format!("{key}.skip_known");
            if c.finite(&skip, cov.skip_known) && !(cov.skip_known > 0.0 && cov.skip_known <= 1.0) {
                c.fail(skip, format!("must be in (0, 1] (got {})", cov.skip_known));
            }
            let stretch = format!("{key}.stretch");
            let cell = o.region.cell_size;
            if c.finite(&stretch, cov.stretch) && cov.stretch < cell {
                c.fail(
                    stretch,
                    format!(
                        "must be at least region.cell_size, {cell} (a shorter stretch sees the same cells; got {})",
                        cov.stretch
                    ),
                );
            }
        }
        if var.redivide
            && !matches!(
                var.base(),
                Strategy::Zamboni | Strategy::Lawnmower | Strategy::Coverage
            )
        {
            c.fail(
                format!("variants.{name}.redivide"),
                format!(
                    "re-divides a pattern's sectors: this variant's strategy is `{}`{}, not `zamboni`, `lawnmower` or `coverage` (or a rollout over one)",
                    var.strategy.name(),
                    if var.strategy == Strategy::Rollout {
                        format!(" over `{}`", var.base().name())
                    } else {
                        String::new()
                    }
                ),
            );
        }
    }
}

/// Reads the rasters `o` names (`map.prior.file`, `map.targets.file`) with
/// `read`: each file's path becomes the one it resolved to, its values the
/// raster's; a file that cannot be read or parsed is a problem naming the
/// key and the file.
pub(super) fn attach_rasters(o: &mut SearchOptions, read: super::ReadFile<'_>, c: &mut Checker) {
    use crate::map::raster::Raster;
    use std::sync::Arc;
    let mut one = |key: &str, file: &mut String, data: &mut Option<Arc<Raster>>| match read(file) {
        Ok((path, raster)) => {
            *file = path;
            *data = Some(raster);
        }
        Err(e) => c.fail(format!("{key}.file"), e),
    };
    if let Some(r) = &mut o.map.prior {
        one("map.prior", &mut r.file, &mut r.data);
    }
    if let Some(t) = &mut o.map.targets {
        if let Some(f) = &mut t.file {
            one("map.targets", f, &mut t.data);
        }
    }
    if let Some(t) = &mut o.targets {
        if let crate::search::targets::MotionOptions::Drift { field: Some(f), .. } = &mut t.motion {
            one(
                "targets.motion.field.east",
                &mut f.east.file,
                &mut f.east.data,
            );
            one(
                "targets.motion.field.north",
                &mut f.north.file,
                &mut f.north.data,
            );
        }
    }
}
