//! The local tangent plane held against geographiclib's geodesics.
//!
//! A point `s` metres from the origin along azimuth `α` on the ellipsoid (geographiclib's
//! direct problem) must come out of [`LocalFrame::to_enu`] at that horizontal bearing, at a
//! straight-line distance short of `s` only by the chord's curvature term s³/(24 R²), and
//! below the plane by about s²/(2 R).

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use mavplan::geo::{Geodetic, LocalFrame};

const R_M: f64 = 6_371_000.0;

#[test]
fn tangent_plane_agrees_with_geographiclib() {
    let g = Geodesic::wgs84();
    for (lat, lon) in [
        (-35.363261, 149.165230),
        (47.397742, 8.545594),
        (64.1, -21.9),
    ] {
        let frame = LocalFrame::new(Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: 0.0,
        });
        for azi_deg in [0.0, 37.0, 90.0, 181.0, 300.0] {
            for s in [10.0, 500.0, 2_000.0, 5_000.0] {
                let (lat2, lon2, _azi2): (f64, f64, f64) = g.direct(lat, lon, azi_deg, s);
                let enu = frame.to_enu(&Geodetic {
                    lat_deg: lat2,
                    lon_deg: lon2,
                    alt_m: 0.0,
                });
                let chord = (enu[0].powi(2) + enu[1].powi(2) + enu[2].powi(2)).sqrt();
                let curvature = s.powi(3) / (24.0 * R_M * R_M);
                assert!(
                    (s - chord - curvature).abs() < 2e-5 + 0.1 * curvature,
                    "({lat}, {lon}) azimuth {azi_deg} s {s}: chord {chord}"
                );
                let bearing = enu[0].atan2(enu[1]).to_degrees().rem_euclid(360.0);
                let diff = (bearing - azi_deg.rem_euclid(360.0) + 180.0).rem_euclid(360.0) - 180.0;
                assert!(diff.abs() < 1e-6, "bearing {bearing} vs azimuth {azi_deg}");
                let drop = s * s / (2.0 * R_M);
                assert!((enu[2] + drop).abs() < 0.01 * drop + 1e-6, "up {}", enu[2]);
            }
        }
    }
}

#[test]
fn local_points_map_back_to_the_geodesic_distance() {
    // The reverse direction: a point 3 km east-north-east on the ground is as far from the
    // origin, along the ellipsoid, as geographiclib's inverse problem says (origin on the
    // ellipsoid: 584 m up, distances would grow by (R + h) / R, 0.28 m here).
    let g = Geodesic::wgs84();
    let origin = Geodetic {
        lat_deg: -35.363261,
        lon_deg: 149.165230,
        alt_m: 0.0,
    };
    let frame = LocalFrame::new(origin);
    let (e, n): (f64, f64) = (2_771.6, 1_148.1);
    let d = (e * e + n * n).sqrt();
    // On the ellipsoid below the plane point: drop by the curvature term.
    let p = frame.to_geodetic([e, n, -d * d / (2.0 * R_M)]);
    let s: f64 = g.inverse(origin.lat_deg, origin.lon_deg, p.lat_deg, p.lon_deg);
    assert!((s - d).abs() < 0.002, "geodesic {s} vs plane {d}");
}
