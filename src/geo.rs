//! WGS-84 geodetic coordinates, ECEF and a local east/north/up tangent plane.
//!
//! Owns the mapping between the plan's local metres (x east, y north, MODEL.md) and
//! latitude/longitude, through Earth-centred Earth-fixed coordinates, not a flat-earth
//! shortcut, and the degE7 integers MISSION_ITEM_INT carries. Must not: read files, know
//! about missions or plans, or guess an origin.
//!
//! Altitudes here are heights above the WGS-84 ellipsoid. mavplan hands the scenario's
//! AMSL origin altitude in as that height: the geoid offset (tens of metres) shifts the
//! computed latitude and longitude of points a few hundred metres away by far less than a
//! millimetre, and autopilots fly the waypoints at an altitude relative to home anyway.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// WGS-84 semi-major axis.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// First eccentricity squared of WGS-84.
const E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A point on or above the WGS-84 ellipsoid, the one geodetic point type: a scenario's
/// `[origin]` and mission.json's converter origin spell it with these keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geodetic {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Height above the ellipsoid (mavplan passes AMSL altitudes here, see the module doc).
    pub alt_m: f64,
}

/// Earth-centred Earth-fixed coordinates of `g`, in metres.
pub fn geodetic_to_ecef(g: &Geodetic) -> Vector3<f64> {
    let (lat, lon) = (g.lat_deg.to_radians(), g.lon_deg.to_radians());
    let n = WGS84_A_M / (1.0 - E2 * lat.sin().powi(2)).sqrt();
    Vector3::new(
        (n + g.alt_m) * lat.cos() * lon.cos(),
        (n + g.alt_m) * lat.cos() * lon.sin(),
        (n * (1.0 - E2) + g.alt_m) * lat.sin(),
    )
}

/// Geodetic coordinates of an ECEF point (Bowring's iteration, converged to well under a
/// micrometre for any point near the Earth's surface).
pub fn ecef_to_geodetic(p: &Vector3<f64>) -> Geodetic {
    let lon = p.y.atan2(p.x);
    let r = p.x.hypot(p.y);
    let mut lat = p.z.atan2(r * (1.0 - E2));
    let mut alt = 0.0;
    for _ in 0..8 {
        let n = WGS84_A_M / (1.0 - E2 * lat.sin().powi(2)).sqrt();
        alt = if lat.cos().abs() > 1e-9 {
            r / lat.cos() - n
        } else {
            p.z.abs() - n * (1.0 - E2)
        };
        let next = p.z.atan2(r * (1.0 - E2 * n / (n + alt)));
        let done = (next - lat).abs() < 1e-15;
        lat = next;
        if done {
            break;
        }
    }
    Geodetic {
        lat_deg: lat.to_degrees(),
        lon_deg: lon.to_degrees(),
        alt_m: alt,
    }
}

/// A local east/north/up tangent plane at an origin: the plan's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalFrame {
    origin: Geodetic,
    origin_ecef: Vector3<f64>,
    /// Rotation from ECEF offsets to (east, north, up).
    ecef_to_enu: Matrix3<f64>,
}

impl LocalFrame {
    /// The tangent plane whose (0, 0, 0) is `origin`.
    pub fn new(origin: Geodetic) -> Self {
        let (lat, lon) = (origin.lat_deg.to_radians(), origin.lon_deg.to_radians());
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        let ecef_to_enu = Matrix3::new(-so, co, 0.0, -sl * co, -sl * so, cl, cl * co, cl * so, sl);
        Self {
            origin,
            origin_ecef: geodetic_to_ecef(&origin),
            ecef_to_enu,
        }
    }

    /// The origin this plane is tangent at.
    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// Geodetic coordinates of the local point `enu_m` = (east, north, up) in metres.
    pub fn to_geodetic(&self, enu_m: [f64; 3]) -> Geodetic {
        let offset = self.ecef_to_enu.transpose() * Vector3::from(enu_m);
        ecef_to_geodetic(&(self.origin_ecef + offset))
    }

    /// Local (east, north, up) metres of the geodetic point `g`.
    pub fn to_enu(&self, g: &Geodetic) -> [f64; 3] {
        let v = self.ecef_to_enu * (geodetic_to_ecef(g) - self.origin_ecef);
        [v.x, v.y, v.z]
    }
}

/// ArduPilot's Earth radius (`RADIUS_OF_EARTH`), metres: its local frame is a sphere's.
const ARDUPILOT_RADIUS_M: f64 = 6_378_100.0;

/// North, east, down metres of `g` from `origin` as ArduPilot measures its local frame
/// (`Location::get_distance_NE`): a sphere of radius 6 378 100 m, longitude scaled by
/// the cosine of the mean latitude. Not the tangent plane: at 52° its east metres are
/// 0.21% short (200 m east is 199.58 m), so a LOCAL_NED target in tangent-plane metres
/// would land 0.4 m beyond the plan 200 m from the origin (measured on ArduCopter SITL).
pub fn ardupilot_ned_m(origin: &Geodetic, g: &Geodetic) -> [f64; 3] {
    let per_deg = ARDUPILOT_RADIUS_M.to_radians();
    let mean_lat = (0.5 * (origin.lat_deg + g.lat_deg)).to_radians();
    [
        (g.lat_deg - origin.lat_deg) * per_deg,
        (g.lon_deg - origin.lon_deg) * per_deg * mean_lat.cos().max(0.01),
        origin.alt_m - g.alt_m,
    ]
}

/// The point `ned_m` north, east, down metres from `origin` in ArduPilot's local frame
/// (`Location::offset`), the inverse of [`ardupilot_ned_m`].
pub fn ardupilot_offset(origin: &Geodetic, ned_m: [f64; 3]) -> Geodetic {
    let per_deg = ARDUPILOT_RADIUS_M.to_radians();
    let lat_deg = origin.lat_deg + ned_m[0] / per_deg;
    let mean_lat = (0.5 * (origin.lat_deg + lat_deg)).to_radians();
    Geodetic {
        lat_deg,
        lon_deg: origin.lon_deg + ned_m[1] / (per_deg * mean_lat.cos().max(0.01)),
        alt_m: origin.alt_m - ned_m[2],
    }
}

/// Degrees as the degE7 integer MISSION_ITEM_INT carries (nearest, like MAVSDK and QGC).
/// Latitudes and longitudes always fit: |180e7| < i32::MAX.
pub fn deg_to_e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

/// A degE7 integer as degrees.
pub fn e7_to_deg(e7: i32) -> f64 {
    f64::from(e7) / 1e7
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ardupilots_local_frame_is_its_sphere_and_round_trips() {
        let origin = Geodetic {
            lat_deg: 51.80934,
            lon_deg: -0.37259,
            alt_m: 128.0,
        };
        // 200 m east on the ellipsoid is 199.58 m in ArduPilot's frame: its sphere's
        // radius against the prime vertical's there, a / √(1 − e² sin² φ).
        let g = LocalFrame::new(origin).to_geodetic([200.0, 0.0, 0.0]);
        let ned = ardupilot_ned_m(&origin, &g);
        let n = WGS84_A_M / (1.0 - E2 * 51.80934_f64.to_radians().sin().powi(2)).sqrt();
        let east = 200.0 * ARDUPILOT_RADIUS_M / n;
        assert!(
            (ned[1] - east).abs() < 0.005 && ned[0].abs() < 0.01,
            "{ned:?} {east}"
        );
        assert!((east - 199.58).abs() < 0.01, "{east}");
        let back = ardupilot_offset(&origin, [12.5, -300.0, -20.0]);
        let again = ardupilot_ned_m(&origin, &back);
        assert!((again[0] - 12.5).abs() < 1e-6 && (again[1] + 300.0).abs() < 1e-6);
        assert!((again[2] + 20.0).abs() < 1e-9, "{again:?}");
    }

    const SITL: Geodetic = Geodetic {
        lat_deg: -35.363261,
        lon_deg: 149.165230,
        alt_m: 584.0,
    };

    #[test]
    fn ecef_of_a_known_point() {
        // On the equator at the prime meridian, ECEF x is the semi-major axis plus height.
        let p = geodetic_to_ecef(&Geodetic {
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 100.0,
        });
        assert!((p.x - (WGS84_A_M + 100.0)).abs() < 1e-9 && p.y.abs() < 1e-9);
        // At the pole, z is the semi-minor axis.
        let p = geodetic_to_ecef(&Geodetic {
            lat_deg: 90.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        });
        assert!((p.z - WGS84_A_M * (1.0 - WGS84_F)).abs() < 1e-6);
    }

    #[test]
    fn round_trip_within_50_km_loses_under_a_millimetre() {
        for origin in [
            SITL,
            Geodetic {
                lat_deg: 78.2,
                lon_deg: 15.6,
                alt_m: 10.0,
            },
            Geodetic {
                lat_deg: 0.5,
                lon_deg: -179.9,
                alt_m: -20.0,
            },
        ] {
            let frame = LocalFrame::new(origin);
            for &(e, n, u) in &[
                (0.0, 0.0, 0.0),
                (50_000.0, 0.0, 30.0),
                (-35_355.0, 35_355.0, 120.0),
                (1.5, -49_999.0, -5.0),
                (123.456, 789.012, 25.0),
            ] {
                let g = frame.to_geodetic([e, n, u]);
                let back = frame.to_enu(&g);
                let err =
                    ((back[0] - e).powi(2) + (back[1] - n).powi(2) + (back[2] - u).powi(2)).sqrt();
                assert!(err < 1e-3, "{origin:?} ({e}, {n}, {u}): {err} m");
            }
        }
    }

    #[test]
    fn origin_maps_to_zero_and_north_is_north() {
        let frame = LocalFrame::new(SITL);
        let g = frame.to_geodetic([0.0, 0.0, 0.0]);
        assert!((g.lat_deg - SITL.lat_deg).abs() < 1e-12);
        let north = frame.to_geodetic([0.0, 100.0, 0.0]);
        assert!(north.lat_deg > SITL.lat_deg && (north.lon_deg - SITL.lon_deg).abs() < 1e-9);
        let east = frame.to_geodetic([100.0, 0.0, 0.0]);
        assert!(east.lon_deg > SITL.lon_deg);
    }

    #[test]
    fn degree_e7_is_nearest() {
        assert_eq!(deg_to_e7(-35.363_261_04), -353_632_610);
        assert_eq!(deg_to_e7(149.165_230_06), 1_491_652_301);
        assert_eq!(e7_to_deg(1_491_652_301), 149.165_230_1);
    }
}
