//! ad8b782's follow stream, which the `--follow` records of `../shared/flights/` were
//! flown with, in place of today's (`fly/flight/stream.rs`): the plan's polyline position
//! and velocity (no acceleration), each target computed and stamped a setpoint period
//! ahead of the position report it answers, and a run-up at a uniform acceleration from
//! the take-off point that reaches the plan's speed at q0 (from rest: an accelerate-brake
//! move at 0.5 m/s²), as ad8b782's `fly/follow.rs` had it. The stream's clock is today's
//! flight's (its plan time 0); the targets are ad8b782's at that clock.

use crate::fly::path::PlannedPath;
use crate::fly::{Place, Setpoint};
use crate::geo::{ardupilot_ned_m, Geodetic, LocalFrame};
use crate::plane::{dist, sub, unit};

/// ad8b782 computed each target for a setpoint period after its position report.
const PERIOD_S: f64 = 0.1;
/// A run-up shorter than this was none.
const NO_RUN_UP_M: f64 = 0.5;
/// Plans starting slower than this started at rest.
const AT_REST_MPS: f64 = 0.3;
/// The acceleration of ad8b782's move to a plan starting at rest, m/s².
const MOVE_ACCEL_MPS2: f64 = 0.5;

/// The stream as ad8b782 sent it.
pub(super) struct Ad8b782Stream {
    pub(super) path: PlannedPath,
    /// Where the run-up starts (the take-off point), in the plan's frame.
    pub(super) start_m: [f64; 2],
    /// The plan's frame, and the vehicle's EKF origin (LOCAL_NED targets).
    pub(super) frame: LocalFrame,
    pub(super) origin: Geodetic,
    /// How far ahead of its position report today's flight stamps a target.
    pub(super) today_lead_s: f64,
}

impl Ad8b782Stream {
    /// ad8b782's target at plan time `t_s`: position and velocity (east, north).
    fn at(&self, t_s: f64) -> ([f64; 2], [f64; 2]) {
        let q0 = self.path.start_m();
        let length = dist(self.start_m, q0);
        let v0 = self.path.speed_at(0.0);
        let moving = v0 >= AT_REST_MPS;
        let run_up_s = if length < NO_RUN_UP_M {
            0.0
        } else if moving {
            2.0 * length / v0
        } else {
            2.0 * (length / MOVE_ACCEL_MPS2).sqrt()
        };
        if t_s >= 0.0 || run_up_s == 0.0 {
            return (self.path.position_at(t_s), self.path.velocity_at(t_s));
        }
        let u = (t_s + run_up_s).max(0.0);
        let (s, v) = if moving {
            let a = 2.0 * length / (run_up_s * run_up_s);
            (0.5 * a * u * u, a * u)
        } else {
            let a = MOVE_ACCEL_MPS2;
            if u <= 0.5 * run_up_s {
                (0.5 * a * u * u, a * u)
            } else {
                let r = run_up_s - u;
                (length - 0.5 * a * r * r, a * r)
            }
        };
        let d = unit(sub(q0, self.start_m));
        (
            [self.start_m[0] + s * d[0], self.start_m[1] + s * d[1]],
            [v * d[0], v * d[1]],
        )
    }

    /// Today's setpoint `s`, on the stream whose plan time 0 is vehicle time `t0_s`, as
    /// ad8b782 would have sent it (in the same frame, at the same altitude).
    pub(super) fn rewrite(&self, s: &Setpoint, t0_s: f64) -> Setpoint {
        let time_s = s.time_s - self.today_lead_s + PERIOD_S;
        let (p, v) = self.at(time_s - t0_s);
        let g = self.frame.to_geodetic([p[0], p[1], 0.0]);
        let place = match s.place {
            Place::Global { alt_amsl_m, .. } => Place::Global {
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt_amsl_m,
            },
            Place::Local { ned_m } => {
                let ne = ardupilot_ned_m(&self.origin, &g);
                Place::Local {
                    ned_m: [ne[0], ne[1], ned_m[2]],
                }
            }
        };
        Setpoint {
            time_s,
            place,
            velocity_ne_mps: [v[1], v[0]],
            acceleration_ne_mps2: [0.0; 2],
        }
    }
}
