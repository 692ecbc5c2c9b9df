//! Following: the reference streamed as one target per position report, each stamped for
//! when the autopilot flies it, in the frame whose acceleration it reads (ArduCopter:
//! LOCAL_NED from the EKF origin, for the time it is sent, since GUIDED moves a target on
//! by its own velocity and acceleration between messages; PX4: GLOBAL_INT, half a period
//! ahead, since OFFBOARD holds a target as sent), and the mode watched until qF.

use std::time::Instant;

use super::{family, follow_mode, Flight, FlyError, Phase, Sample, TELEMETRY_HZ};
use crate::fly::follow::Target;
use crate::fly::{Command, Fix, Place, Setpoint};
use crate::geo::{ardupilot_ned_m, Geodetic};
use crate::mission::Autopilot;
use crate::plane::{along, sub};

/// How far ahead of the position report a target is stamped and computed for, seconds.
fn lead_s(family: Autopilot) -> f64 {
    match family {
        Autopilot::ArduPilot => 0.0,
        Autopilot::Px4 => 0.5 / TELEMETRY_HZ,
    }
}

impl Flight {
    /// A position report while following: the stream's clock starts at the first, and a
    /// target goes out for each.
    pub(super) fn follow_fix(&mut self, fix: Fix, start_s: Option<f64>, sample: &mut Sample) {
        // The stream's plan time at vehicle time t is t − t0.
        let t0 = match (start_s, self.time_zero_s) {
            (Some(_), Some(t0)) => t0,
            _ => {
                let t0 = fix.time_s - self.follow.starts_at_s();
                self.phase = Phase::Following {
                    start_s: Some(fix.time_s),
                };
                self.time_zero_s = Some(t0);
                self.events.push_back(super::Event::TimeZero(t0));
                t0
            }
        };
        self.measure(sample);
        let t = fix.time_s + lead_s(family(&self.config));
        let target = self.follow.at(t - t0);
        let mut target = match &self.lag {
            Some(lag) => lag.corrected(t - t0, target),
            None => target,
        };
        let there = self.follow.at(fix.time_s - t0).position_m;
        let nudge = self.config.pull.nudge(sub(there, sample.position_m));
        target.position_m = along(target.position_m, nudge, 1.0);
        self.stream(t, &target);
        sample.commanded_mps = Some(crate::plane::norm(target.velocity_mps));
    }

    /// PX4 leaves for OFFBOARD only while setpoints flow: the take-off point at altitude,
    /// until the stream begins.
    pub(super) fn hold_before_offboard(&mut self, fix: Fix) {
        let at = self.config.mission.takeoff_m;
        let target = Target {
            position_m: at,
            velocity_mps: [0.0; 2],
            acceleration_mps2: [0.0; 2],
        };
        self.stream(fix.time_s + lead_s(Autopilot::Px4), &target);
    }

    /// Queues `target` (the plan's local frame) for vehicle time `t_s`, at the take-off
    /// altitude above home (home's AMSL altitude being the report's `alt` less its
    /// `relative_alt`): from the EKF origin on ArduPilot (none without one:
    /// [`Self::begin`] waits for it), on the Earth in AMSL on PX4. On PX4 the acceleration
    /// sent is the target's plus the airframe's drag at its velocity (`--drag-per-s`).
    fn stream(&mut self, t_s: f64, target: &Target) {
        let Some((fix, _)) = self.last_fix else {
            return;
        };
        let alt = self.config.mission.takeoff_alt_m;
        let p = target.position_m;
        let g = self.config.frame.to_geodetic([p[0], p[1], alt]);
        let alt_amsl_m = fix.alt_amsl_m - fix.alt_rel_m + alt;
        let place = match family(&self.config) {
            Autopilot::Px4 => Place::Global {
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt_amsl_m,
            },
            Autopilot::ArduPilot => {
                let Some(origin) = &self.origin else {
                    return;
                };
                let at = Geodetic {
                    alt_m: alt_amsl_m,
                    ..g
                };
                Place::Local {
                    ned_m: ardupilot_ned_m(origin, &at),
                }
            }
        };
        let ne = |v: [f64; 2]| [v[1], v[0]];
        let c = match family(&self.config) {
            Autopilot::Px4 => self.config.drag_per_s,
            Autopilot::ArduPilot => 0.0,
        };
        let (v, a) = (target.velocity_mps, target.acceleration_mps2);
        self.outbox.push_back(Command::Setpoint(Setpoint {
            time_s: t_s,
            place,
            velocity_ne_mps: ne(v),
            acceleration_ne_mps2: ne([a[0] + c * v[0], a[1] + c * v[1]]),
        }));
    }

    /// While following: leaving the mode ends the flight; at qF it ends in LOITER/HOLD.
    pub(super) fn following(&mut self, now: Instant) {
        if let Some((armed, mode)) = self.status {
            let wanted = follow_mode(family(&self.config));
            if !armed || mode != wanted {
                let at_s = self.plan_time();
                self.finish(Err(FlyError::LeftMode {
                    wanted,
                    now: mode,
                    at_s,
                }));
                return;
            }
        }
        if let Some(result) = self.arrival() {
            self.end(result, now);
        }
    }

    /// True when the stream needs the EKF origin and has none yet.
    pub(super) fn needs_origin(&self) -> bool {
        family(&self.config) == Autopilot::ArduPilot && self.origin.is_none()
    }
}
