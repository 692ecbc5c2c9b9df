//! The geometry of a route as a multirotor flies it: straight legs between waypoints,
//! rounded at fly-through corners by a circular arc tangent to both legs, with the arc
//! length at which each waypoint is passed and limits the speed.
//!
//! Owns positions and directions by arc length; [`super::fidelity::Flyer`] moves along it.
//! Must not: keep time, read files or print.

use super::route::Route;
use super::vehicle::Vehicle;
use crate::plane::{along, norm, sub, turn, unit};

#[derive(Debug, Clone, Copy)]
enum Piece {
    Line {
        from: [f64; 2],
        dir: [f64; 2],
    },
    Arc {
        center: [f64; 2],
        radius_m: f64,
        start_angle: f64,
        /// +1 turning left (counter-clockwise), -1 right.
        sign: f64,
    },
}

/// The geometry of a route: pieces by arc length, and where each waypoint lies on it.
#[derive(Debug, Clone)]
pub(crate) struct Path {
    /// (start s, length, piece)
    pieces: Vec<(f64, f64, Piece)>,
    pub(crate) waypoints: Vec<WaypointOnPath>,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct WaypointOnPath {
    /// Arc length of the waypoint's passage (the corner arc's midpoint, or the point).
    pub(crate) s_pass: f64,
    /// Speed limit over [s_limit_start, s_limit_end]: the corner speed, or 0 for a stop.
    pub(crate) s_limit_start: f64,
    pub(crate) s_limit_end: f64,
    pub(crate) limit_mps: f64,
    pub(crate) stop: bool,
}

impl Path {
    pub(crate) fn new(route: &Route, vehicle: &Vehicle) -> Self {
        let points: Vec<[f64; 2]> = std::iter::once(route.start_m)
            .chain(route.legs.iter().map(|l| l.to_m))
            .collect();
        let n = route.legs.len();
        let len = |k: usize| norm(sub(points[k], points[k - 1]));
        // Tangent length and turn at each waypoint k = 1..=n (0 for stops).
        let corner: Vec<(f64, f64, f64)> = (1..=n)
            .map(|k| {
                let fly_through = k < n && route.legs[k - 1].hold_s <= 0.0;
                if !fly_through || len(k) < 1e-9 || len(k + 1) < 1e-9 {
                    return (0.0, 0.0, 1.0);
                }
                let u = unit(sub(points[k], points[k - 1]));
                let v = unit(sub(points[k + 1], points[k]));
                let (theta, sign) = turn(u, v);
                if theta < 1e-9 {
                    return (0.0, 0.0, sign);
                }
                let tangent = vehicle.wp_radius_m.min(len(k) / 2.0).min(len(k + 1) / 2.0);
                (tangent, theta, sign)
            })
            .collect();
        let mut pieces = Vec::new();
        let mut waypoints = Vec::new();
        let mut s = 0.0;
        let mut from = points[0];
        for k in 1..=n {
            let (tangent, theta, sign) = corner[k - 1];
            let dir = unit(sub(points[k], points[k - 1]));
            let arc_start = along(points[k], dir, -tangent);
            let line_len = norm(sub(arc_start, from));
            pieces.push((s, line_len, Piece::Line { from, dir }));
            s += line_len;
            let stop = k == n || route.legs[k - 1].hold_s > 0.0;
            if theta > 0.0 {
                let radius_m = tangent / (theta / 2.0).tan();
                let normal = [-sign * dir[1], sign * dir[0]];
                let center = along(arc_start, normal, radius_m);
                let r0 = sub(arc_start, center);
                let arc_len = radius_m * theta;
                pieces.push((
                    s,
                    arc_len,
                    Piece::Arc {
                        center,
                        radius_m,
                        start_angle: r0[1].atan2(r0[0]),
                        sign,
                    },
                ));
                waypoints.push(WaypointOnPath {
                    s_pass: s + arc_len / 2.0,
                    s_limit_start: s,
                    s_limit_end: s + arc_len,
                    limit_mps: vehicle.corner_speed_mps(theta, tangent),
                    stop,
                });
                s += arc_len;
                let v = unit(sub(points[k + 1], points[k]));
                from = along(points[k], v, tangent);
            } else {
                waypoints.push(WaypointOnPath {
                    s_pass: s,
                    s_limit_start: s,
                    s_limit_end: s,
                    limit_mps: if stop { 0.0 } else { f64::INFINITY },
                    stop,
                });
                from = points[k];
            }
        }
        Self { pieces, waypoints }
    }

    /// The piece holding arc length `s`, searched forward from `hint` (the vehicle never
    /// moves back), and the distance into it.
    fn piece(&self, s: f64, hint: &mut usize) -> Option<(f64, Piece)> {
        while *hint + 1 < self.pieces.len() && self.pieces[*hint + 1].0 <= s {
            *hint += 1;
        }
        let &(s0, len, piece) = self.pieces.get(*hint)?;
        Some(((s - s0).clamp(0.0, len), piece))
    }

    /// The point at arc length `s`.
    pub(crate) fn position(&self, s: f64, hint: &mut usize) -> [f64; 2] {
        let Some((ds, piece)) = self.piece(s, hint) else {
            return [0.0, 0.0];
        };
        match piece {
            Piece::Line { from, dir } => along(from, dir, ds),
            Piece::Arc {
                center,
                radius_m,
                start_angle,
                sign,
            } => {
                let a = start_angle + sign * ds / radius_m;
                [
                    center[0] + radius_m * a.cos(),
                    center[1] + radius_m * a.sin(),
                ]
            }
        }
    }

    /// The velocity of a vehicle at arc length `s` moving along at `speed_mps` (the
    /// hint is the caller's, copied: a velocity read does not move it).
    pub(crate) fn velocity(&self, s: f64, speed_mps: f64, mut hint: usize) -> [f64; 2] {
        let d = self.direction(s, &mut hint);
        [d[0] * speed_mps, d[1] * speed_mps]
    }

    /// The unit direction of travel at arc length `s`.
    pub(crate) fn direction(&self, s: f64, hint: &mut usize) -> [f64; 2] {
        let Some((ds, piece)) = self.piece(s, hint) else {
            return [0.0, 0.0];
        };
        match piece {
            Piece::Line { dir, .. } => dir,
            Piece::Arc {
                radius_m,
                start_angle,
                sign,
                ..
            } => {
                let a = start_angle + sign * ds / radius_m;
                [-sign * a.sin(), sign * a.cos()]
            }
        }
    }
}
