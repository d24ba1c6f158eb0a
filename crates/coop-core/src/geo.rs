//! Geographic coordinates for a region placed on the Earth
//! (`region.origin = { lat, lon }`).
//!
//! The region's plane is the local east-north-up (ENU) tangent plane of the
//! WGS 84 ellipsoid at the origin: x east, y north, in metres, (0, 0) at
//! the origin on the ellipsoid. A point of the plane is turned into
//! latitude, longitude and ellipsoidal height exactly (ENU to Earth-centred
//! Earth-fixed coordinates, then Bowring's closed form with Newton steps),
//! and back ([`EnuFrame::to_plane`]), so the round trip is exact to
//! rounding (tested: under a micrometre over 50 km).
//!
//! What the plane is not: the ground. A point at distance d from the origin
//! lies d^2 / (2 R) above the ellipsoid (R about 6371 km): 3 mm at 200 m,
//! 7.8 cm at 1 km, 7.8 m at 10 km; that height is the fix's altitude. The
//! horizontal positions are the ellipsoid's points under the plane's
//! (orthographic), so a distance d on the plane is R sin(s / R) for a
//! ground distance s: shorter by s^3 / (6 R^2), 4 mm at 10 km and 0.5 m at
//! 50 km. For the regions coop searches (hundreds of metres to tens of
//! kilometres) both are far below a cell.

/// WGS 84 semi-major axis, metres.
const A: f64 = 6_378_137.0;
/// WGS 84 flattening.
const F: f64 = 1.0 / 298.257_223_563;

/// Latitude, longitude (degrees) and ellipsoidal height (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geodetic {
    /// Degrees north.
    pub lat: f64,
    /// Degrees east.
    pub lon: f64,
    /// Metres above the WGS 84 ellipsoid.
    pub alt: f64,
}

/// The ENU tangent plane at an origin on the ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnuFrame {
    origin: [f64; 3],
    /// Rows: east, north, up, as ECEF unit vectors.
    axes: [[f64; 3]; 3],
}

fn e2() -> f64 {
    F * (2.0 - F)
}

/// The ECEF position of a geodetic point.
fn ecef(g: Geodetic) -> [f64; 3] {
    let (lat, lon) = (g.lat.to_radians(), g.lon.to_radians());
    let n = A / (1.0 - e2() * lat.sin().powi(2)).sqrt();
    [
        (n + g.alt) * lat.cos() * lon.cos(),
        (n + g.alt) * lat.cos() * lon.sin(),
        (n * (1.0 - e2()) + g.alt) * lat.sin(),
    ]
}

/// The geodetic point of an ECEF position (Bowring's closed form, refined
/// by Newton steps on the latitude until it no longer moves).
fn geodetic(p: [f64; 3]) -> Geodetic {
    let [x, y, z] = p;
    let e2 = e2();
    let b = A * (1.0 - F);
    let ep2 = (A * A - b * b) / (b * b);
    let r = x.hypot(y);
    let lon = y.atan2(x);
    let theta = (z * A).atan2(r * b);
    let mut lat = (z + ep2 * b * theta.sin().powi(3)).atan2(r - e2 * A * theta.cos().powi(3));
    for _ in 0..4 {
        let n = A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        let h = if lat.cos().abs() > 1e-12 {
            r / lat.cos() - n
        } else {
            z.abs() - b
        };
        let next = z.atan2(r * (1.0 - e2 * n / (n + h)));
        if next == lat {
            break;
        }
        lat = next;
    }
    let n = A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
    let alt = if lat.cos().abs() > 1e-12 {
        r / lat.cos() - n
    } else {
        z.abs() - b
    };
    Geodetic {
        lat: lat.to_degrees(),
        lon: lon.to_degrees(),
        alt,
    }
}

impl EnuFrame {
    /// The tangent plane at latitude `lat`, longitude `lon` (degrees), on
    /// the ellipsoid.
    pub fn new(lat: f64, lon: f64) -> Self {
        let origin = ecef(Geodetic { lat, lon, alt: 0.0 });
        let (la, lo) = (lat.to_radians(), lon.to_radians());
        let (sla, cla, slo, clo) = (la.sin(), la.cos(), lo.sin(), lo.cos());
        EnuFrame {
            origin,
            axes: [
                [-slo, clo, 0.0],
                [-sla * clo, -sla * slo, cla],
                [cla * clo, cla * slo, sla],
            ],
        }
    }

    /// The geodetic point of the plane's (x east, y north), metres.
    pub fn to_geodetic(&self, x: f64, y: f64) -> Geodetic {
        let [e, n, _] = self.axes;
        let p = [
            self.origin[0] + x * e[0] + y * n[0],
            self.origin[1] + x * e[1] + y * n[1],
            self.origin[2] + x * e[2] + y * n[2],
        ];
        geodetic(p)
    }

    /// Plane points `[x0, y0, x1, y1, ...]` as `[lat0, lon0, lat1, lon1,
    /// ...]` (degrees): a trajectory in latitude and longitude.
    pub fn latlon(&self, xy: &[f64]) -> Vec<f64> {
        xy.chunks_exact(2)
            .flat_map(|p| {
                let g = self.to_geodetic(p[0], p[1]);
                [g.lat, g.lon]
            })
            .collect()
    }

    /// The plane's (x east, y north, up) of a geodetic point: the inverse
    /// of [`EnuFrame::to_geodetic`] (up is 0 for the plane's own points).
    pub fn to_plane(&self, g: Geodetic) -> [f64; 3] {
        let p = ecef(g);
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        [dot(self.axes[0]), dot(self.axes[1]), dot(self.axes[2])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_round_trips_through_latitude_and_longitude() {
        for &(lat, lon) in &[(0.0, 0.0), (43.6, -70.2), (-33.9, 151.2), (78.2, 15.6)] {
            let f = EnuFrame::new(lat, lon);
            let o = f.to_geodetic(0.0, 0.0);
            assert!((o.lat - lat).abs() < 1e-12 && (o.lon - lon).abs() < 1e-12);
            assert!(o.alt.abs() < 1e-6, "{}", o.alt);
            for &(x, y) in &[
                (200.0, 0.0),
                (0.0, 200.0),
                (-3000.0, 1200.0),
                (50_000.0, -50_000.0),
            ] {
                let g = f.to_geodetic(x, y);
                let [bx, by, bu] = f.to_plane(g);
                assert!(
                    (bx - x).abs() < 1e-6 && (by - y).abs() < 1e-6,
                    "{lat} {lon}: {x} {y} -> {bx} {by}"
                );
                assert!(bu.abs() < 1e-6, "{bu}");
                // The plane rises d^2 / 2R above the ellipsoid.
                let d2 = x * x + y * y;
                assert!((g.alt - d2 / (2.0 * 6_371_000.0)).abs() < 0.01 * d2 / 6_371_000.0 + 1e-6);
            }
        }
    }

    #[test]
    fn east_is_east_and_north_is_north_at_the_right_scale() {
        // At the equator a degree of longitude is 111 319.49 m (a pi / 180),
        // a degree of latitude 110 574.3 m; over 1 km the plane and the
        // ground agree to micrometres.
        let f = EnuFrame::new(0.0, 0.0);
        let g = f.to_geodetic(1000.0, 0.0);
        assert!((g.lon - 1000.0 / 111_319.490_793).abs() < 1e-9, "{}", g.lon);
        assert!(g.lat.abs() < 1e-12);
        let g = f.to_geodetic(0.0, 1000.0);
        assert!((g.lat - 1000.0 / 110_574.272).abs() < 1e-7, "{}", g.lat);
        assert!(g.lon.abs() < 1e-12);
        // In the southern hemisphere north is still towards the pole.
        let s = EnuFrame::new(-45.0, 170.0).to_geodetic(0.0, 500.0);
        assert!(s.lat > -45.0);
    }
}
