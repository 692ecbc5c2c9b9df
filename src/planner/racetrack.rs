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
//! length (from and to rest when C10 asks for it) at tangential acceleration `a/2`; the
//! turn's centripetal `V²/r` is kept below `0.8 a`. Among the laps and radii for which the
//! discrete plan meets C6, C9 and C10 with margin, the one of least propulsion is chosen.
use super::baselines::within_limits;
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

/// A trapezoidal speed profile covering `length_m` in `duration_s`, from and to rest as
/// asked, at acceleration `accel`: the distance flown at each time.
struct Profile {
    accel: f64,
    cruise_mps: f64,
    duration_s: f64,
    length_m: f64,
    from_rest: bool,
    to_rest: bool,
}

impl Profile {
    /// `None` when the length cannot be flown in the time with these ramps.
    fn new(
        length_m: f64,
        duration_s: f64,
        accel: f64,
        from_rest: bool,
        to_rest: bool,
    ) -> Option<Self> {
        // length = V T − k V²/(2a), k ramps: the smaller root.
        let ramps = f64::from(u8::from(from_rest) + u8::from(to_rest));
        let cruise_mps = if ramps == 0.0 {
            length_m / duration_s
        } else {
            let disc = duration_s * duration_s - 2.0 * ramps * length_m / accel;
            if disc < 0.0 {
                return None;
            }
            (duration_s - disc.sqrt()) * accel / ramps
        };
        Some(Profile {
            accel,
            cruise_mps,
            duration_s,
            length_m,
            from_rest,
            to_rest,
        })
    }

    fn distance_m(&self, t: f64) -> f64 {
        let ramp_s = self.cruise_mps / self.accel;
        let t1 = if self.from_rest { ramp_s } else { 0.0 };
        let t2 = if self.to_rest {
            self.duration_s - ramp_s
        } else {
            self.duration_s
        };
        if t < t1 {
            0.5 * self.accel * t * t
        } else if t <= t2 {
            0.5 * self.cruise_mps * t1 + self.cruise_mps * (t - t1)
        } else {
            let left = self.duration_s - t;
            self.length_m - 0.5 * self.accel * left * left
        }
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
    let accel = dynamics.max_acceleration_mps2;
    let reach_m = s.max_speed_mps * s.duration_s;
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
                dynamics.start_at_rest,
                dynamics.end_at_rest,
            );
            let Some(profile) = profile else { continue };
            let turn_ok =
                accel.is_none_or(|a| profile.cruise_mps.powi(2) / radius_m <= CENTRIPETAL * a);
            if !turn_ok || profile.cruise_mps > MARGIN * s.max_speed_mps {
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
