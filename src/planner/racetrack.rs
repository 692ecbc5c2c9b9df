//! The rotary model's own start: laps of a racetrack from q0 to qF, flown near the
//! minimum-power speed.
//!
//! Owns: the racetrack's geometry, its speed profile and the choice among candidates.
//! Must not: allocate or iterate (the job pairs it with P2 and runs joint from it).
//!
//! From the straight line, symmetry can hold the SCA on the line, while a rotary vehicle
//! with time to spare spends least flying near its minimum-power speed on a longer path.
//! The racetrack is a stadium whose two half-circle turns of radius r pass through q0 and
//! qF (centres `q0 + r u` and `qF − r u`, u along q0 → qF), its straights parallel to
//! q0–qF on either side, so q0 and qF are opposite points: the path is `m + ½` laps, first
//! out on the side of the users with more bits. The speed profile is a trapezoid in arc
//! length (from and to rest when C10 asks for it) at tangential acceleration `a/2`, an
//! S-curve at jerk `j/2` under a jerk limit (`profile.rs`); the turn's centripetal
//! `V²/r` is kept below `0.8 a` (and `0.8 j δ` under a jerk limit). a, j and Vmax are the
//! tracking margin's share of each limit. Among the laps and radii for which the discrete
//! plan meets C6, C9, C10 and C11 with a further margin, the one of least propulsion is
//! chosen.
use super::baselines::within_limits;
use super::profile::Profile;
use super::PlannerError;
use crate::plane::{dist, sub};
use crate::scenario::Scenario;
use crate::system::{self, Trajectory};

/// Share of the acceleration limit used along the path and across it in the turns.
const TANGENTIAL: f64 = 0.5;
const CENTRIPETAL: f64 = 0.8;
/// Share of each limit (speed, acceleration) that the discrete plan may use.
const MARGIN: f64 = 0.95;
/// Turn radii tried, evenly spaced up to half the distance q0–qF.
const RADII: usize = 48;

/// A stadium through q0 (arc length 0) and qF (half a lap).
struct Stadium {
    start: [f64; 2],
    along: [f64; 2],
    across: [f64; 2],
    radius_m: f64,
    straight_m: f64,
}

impl Stadium {
    fn lap_m(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.radius_m + 2.0 * self.straight_m
    }

    /// The point at arc length `sigma` (laps repeat).
    fn at(&self, sigma: f64) -> [f64; 2] {
        let r = self.radius_m;
        let quarter = std::f64::consts::FRAC_PI_2 * r;
        let mut d = sigma.rem_euclid(self.lap_m());
        let frame = |x: f64, y: f64| {
            [
                self.start[0] + x * self.along[0] + y * self.across[0],
                self.start[1] + x * self.along[1] + y * self.across[1],
            ]
        };
        let arc = |centre_x: f64, theta: f64| frame(centre_x + r * theta.cos(), r * theta.sin());
        let far_x = r + self.straight_m;
        // Out: a quarter turn about (r, 0), the far straight, a half turn about (far_x, 0)
        // through qF; back: the near straight, a quarter turn into q0.
        if d < quarter {
            return arc(r, std::f64::consts::PI - d / r);
        }
        d -= quarter;
        if d < self.straight_m {
            return frame(r + d, r);
        }
        d -= self.straight_m;
        if d < 2.0 * quarter {
            return arc(far_x, std::f64::consts::FRAC_PI_2 - d / r);
        }
        d -= 2.0 * quarter;
        if d < self.straight_m {
            return frame(far_x - d, -r);
        }
        d -= self.straight_m;
        arc(r, -std::f64::consts::FRAC_PI_2 - d / r)
    }
}

/// The racetrack start of least propulsion (see the module's notes).
///
/// Errors: infeasible when q0 = qF, or when no racetrack can be flown in T within the
/// speed and acceleration limits.
pub fn racetrack(s: &Scenario) -> Result<Trajectory, PlannerError> {
    let span_m = dist(s.start_m, s.end_m);
    if span_m == 0.0 {
        return Err(PlannerError::Infeasible {
            reason: "q0 = qF: the racetrack has no turns through both".into(),
        });
    }
    let along = [
        (s.end_m[0] - s.start_m[0]) / span_m,
        (s.end_m[1] - s.start_m[1]) / span_m,
    ];
    // Out on the side where the users' bits lie (the left on a tie).
    let side: f64 = s
        .users
        .iter()
        .map(|u| {
            let d = sub(u.position_m, s.start_m);
            u.bits * (along[0] * d[1] - along[1] * d[0])
        })
        .sum();
    let left = [-along[1], along[0]];
    let across = if side >= 0.0 {
        left
    } else {
        [-left[0], -left[1]]
    };
    let dynamics = &s.airframe.dynamics;
    let accel = dynamics.acceleration_limit_mps2();
    let jerk = dynamics.jerk_limit_mps3();
    // Entering a turn steps the centripetal acceleration up within about a slot, so under
    // a jerk limit it is also kept below j δ.
    let turn_cap = match (accel, jerk) {
        (Some(a), Some(j)) => Some(a.min(j * s.slot_s())),
        (a, j) => a.or(j.map(|j| j * s.slot_s())),
    };
    let reach_m = s.speed_limit_mps() * s.duration_s;
    let mut best: Option<(f64, Trajectory)> = None;
    for i in 1..=RADII {
        let radius_m = 0.5 * span_m * i as f64 / RADII as f64;
        let stadium = Stadium {
            start: s.start_m,
            along,
            across,
            radius_m,
            straight_m: span_m - 2.0 * radius_m,
        };
        // Whole laps beyond the first half, as many as Vmax·T allows.
        let laps = (reach_m / stadium.lap_m() - 0.5).max(0.0) as usize;
        for laps in 0..=laps {
            let length_m = (laps as f64 + 0.5) * stadium.lap_m();
            let profile = Profile::new(
                length_m,
                s.duration_s,
                accel.map_or(1.0, |a| TANGENTIAL * a),
                jerk.map(|j| TANGENTIAL * j),
                dynamics.start_at_rest,
                dynamics.end_at_rest,
            );
            let Some(profile) = profile else { continue };
            let cruise_mps = profile.cruise_mps();
            let turn_ok = turn_cap.is_none_or(|a| cruise_mps.powi(2) / radius_m <= CENTRIPETAL * a);
            if !turn_ok || cruise_mps > MARGIN * s.speed_limit_mps() {
                continue;
            }
            let mut q: Trajectory = (0..=s.slots)
                .map(|n| stadium.at(profile.distance_m(s.slot_s() * n as f64)))
                .collect();
            q[0] = s.start_m;
            q[s.slots] = s.end_m;
            if !within_limits(s, &q, MARGIN) {
                continue;
            }
            let propulsion_j = system::propulsion_j(s, &q);
            if best.as_ref().is_none_or(|(b, _)| propulsion_j < *b) {
                best = Some((propulsion_j, q));
            }
        }
    }
    best.map(|(_, q)| q).ok_or_else(|| PlannerError::Infeasible {
        reason: format!(
            "no racetrack through q0 and qF can be flown in T = {} s within the speed and acceleration limits",
            s.duration_s
        ),
    })
}
