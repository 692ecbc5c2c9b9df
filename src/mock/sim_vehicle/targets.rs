//! The simulated vehicle's position targets and the EKF origin they may be relative to:
//! SET_POSITION_TARGET_GLOBAL_INT (frames 5 and 6) and SET_POSITION_TARGET_LOCAL_NED
//! (MAV_FRAME_LOCAL_NED, north/east/down from the EKF origin, on ArduPilot's sphere:
//! [`crate::geo::ardupilot_offset`]), each with position,
//! velocity and acceleration as the type mask says, and GPS_GLOBAL_ORIGIN sent on
//! MAV_CMD_REQUEST_MESSAGE.
//!
//! Owns how each persona flies a target between messages (and PX4's frame-6 altitude,
//! off by twice home's height over its EKF origin, as its receiver converts it): ArduCopter's GUIDED moves it on
//! by its velocity and acceleration (for at most [`TARGET_TIMEOUT_S`], then holds its
//! point), PX4's OFFBOARD holds it as sent (and drops to HOLD when the stream stalls);
//! and how each answers a request for the origin it may not have (ArduCopter accepts and
//! sends nothing, PX4 denies). Must not: shape the motion itself ([`super::motion`]).

use mavlink::dialects::common::{
    MavFrame, MavMessage, MavResult, MavSeverity, PositionTargetTypemask, GPS_GLOBAL_ORIGIN_DATA,
    SET_POSITION_TARGET_GLOBAL_INT_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use mavlink::MessageData;

use super::guided::{self, Guided, State};
use super::{frame_at, Mode, SimVehicle, Task, OFFBOARD_LOSS_S};
use crate::geo::{ardupilot_offset, deg_to_e7, e7_to_deg, Geodetic};
use crate::mission::{Autopilot, Home};
use crate::wire::protocol::Peer;

/// A position target's velocity and acceleration are flown for this long after it
/// arrives, then the vehicle holds the target's point (ArduCopter's GUIDED timeout).
const TARGET_TIMEOUT_S: f64 = 3.0;

/// Where the simulated EKF has its origin, which MAV_FRAME_LOCAL_NED targets are relative
/// to. It is set once the EKF uses GPS: when the pre-arm checks pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EkfOrigin {
    /// At home: where the vehicle booted, or where a mission moved it while parked.
    Home,
    /// Here (an origin set before the vehicle was carried to where it is).
    At(Home),
    /// Never set (a fault): GPS_GLOBAL_ORIGIN is not sent and LOCAL_NED targets are
    /// ignored.
    Unset,
    /// At home, set this long after the pre-arm checks pass (ArduCopter takes GUIDED
    /// while disarmed before its EKF has an origin: on SITL in real time the origin came
    /// more than 7.5 s after a ground station could first ask for it).
    Late(std::time::Duration),
}

/// A position target in the home frame: where (absent: velocity only), how fast, how it
/// accelerates, and when it came.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Target {
    xy: Option<[f64; 2]>,
    alt_m: Option<f64>,
    v: [f64; 3],
    a: [f64; 3],
    pub(super) at_s: f64,
}

impl SimVehicle {
    /// The EKF origin, once the EKF uses GPS (when the pre-arm checks pass, as on
    /// ArduCopter) and if it ever gets one.
    pub fn ekf_origin(&self) -> Option<Geodetic> {
        if !self.ready() {
            return None;
        }
        let ready_at = self.config.gps_fix_after + self.config.prearm_delay;
        match self.config.ekf_origin {
            EkfOrigin::Home => Some(self.frame.origin()),
            EkfOrigin::At(home) => Some(frame_at(home).origin()),
            EkfOrigin::Late(after) => {
                (self.time() >= ready_at + after).then(|| self.frame.origin())
            }
            EkfOrigin::Unset => None,
        }
    }

    /// MAV_CMD_REQUEST_MESSAGE for GPS_GLOBAL_ORIGIN: sent to `from` when there is one.
    /// Without one ArduCopter accepts and sends nothing; PX4 denies.
    pub(super) fn request_origin(&mut self, from: Peer) -> MavResult {
        let Some(o) = self.ekf_origin() else {
            return match self.config.autopilot {
                Autopilot::ArduPilot => MavResult::MAV_RESULT_ACCEPTED,
                Autopilot::Px4 => MavResult::MAV_RESULT_DENIED,
            };
        };
        let time_usec = u64::try_from(self.time().as_micros()).unwrap_or(u64::MAX);
        self.send(
            Some(from),
            MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                latitude: deg_to_e7(o.lat_deg),
                longitude: deg_to_e7(o.lon_deg),
                altitude: (o.alt_m * 1000.0).round() as i32,
                time_usec,
            }),
        );
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// A target taken in GUIDED in flight (ArduCopter) and before and in OFFBOARD (PX4).
    fn take_target(&mut self, target: Target) {
        self.target = Some(target);
        let follows = match self.config.autopilot {
            Autopilot::ArduPilot => self.mode == Mode::Guided && self.armed && !self.on_ground(),
            Autopilot::Px4 => self.mode == Mode::Offboard && self.armed,
        };
        if follows {
            if !matches!(self.task, Task::Follow) {
                self.guided = Guided::new(&self.kin);
            }
            self.task = Task::Follow;
        }
    }

    /// SET_POSITION_TARGET_GLOBAL_INT in frame 6 (altitude above home) or 5 (AMSL).
    // The `_INT` frames are deprecated in the dialect, yet they are what this message and
    // the autopilots use.
    #[allow(deprecated)]
    pub(super) fn target_global(&mut self, t: &SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        let relative = match t.coordinate_frame {
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => true,
            MavFrame::MAV_FRAME_GLOBAL_INT => false,
            other => {
                tracing::debug!(frame = ?other, "position target in a frame the mock ignores");
                return;
            }
        };
        let mask = t.type_mask;
        let origin = self.frame.origin();
        let xy = uses(
            mask,
            PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE,
        )
        .then(|| {
            let p = self.frame.to_enu(&Geodetic {
                lat_deg: e7_to_deg(t.lat_int),
                lon_deg: e7_to_deg(t.lon_int),
                alt_m: origin.alt_m,
            });
            [p[0], p[1]]
        });
        let alt_m = uses(
            mask,
            PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE,
        )
        .then(|| {
            let z = f64::from(t.alt);
            if !relative {
                z - origin.alt_m
            } else if self.config.autopilot == Autopilot::Px4 {
                // PX4's mavlink_receiver turns frame 6 into its local down as home's
                // altitude less the target's less the EKF origin's: home's height over
                // the origin counts twice, with the wrong sign.
                let ekf_alt_m = self.ekf_origin().map_or(origin.alt_m, |o| o.alt_m);
                z + 2.0 * (ekf_alt_m - origin.alt_m)
            } else {
                z
            }
        });
        let target = Target {
            xy,
            alt_m,
            v: velocity(mask, [t.vy, t.vx, -t.vz]),
            a: acceleration(mask, [t.afy, t.afx, -t.afz]),
            at_s: self.t_s(),
        };
        self.take_target(target);
    }

    /// SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED: north, east, down from the
    /// EKF origin (ignored while there is none).
    pub(super) fn target_local(&mut self, t: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        if t.coordinate_frame != MavFrame::MAV_FRAME_LOCAL_NED {
            tracing::debug!(frame = ?t.coordinate_frame, "position target in a frame the mock ignores");
            return;
        }
        let Some(origin) = self.ekf_origin() else {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Position target ignored: no EKF origin",
            );
            return;
        };
        let mask = t.type_mask;
        // The target in the home frame, through the Earth (the origin need not be home),
        // from ArduPilot's local frame.
        let ned = [t.x, t.y, t.z].map(f64::from);
        let p = self.frame.to_enu(&ardupilot_offset(&origin, ned));
        let xy = uses(
            mask,
            PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE,
        )
        .then_some([p[0], p[1]]);
        let alt_m = uses(
            mask,
            PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE,
        )
        .then_some(p[2]);
        let target = Target {
            xy,
            alt_m,
            v: velocity(mask, [t.vy, t.vx, -t.vz]),
            a: acceleration(mask, [t.afy, t.afx, -t.afz]),
            at_s: self.t_s(),
        };
        self.take_target(target);
    }

    /// Follows the position target, as the persona flies one between messages (see the
    /// module's notes), the target's velocity as feed-forward. PX4 drops to HOLD when the
    /// stream stalls.
    pub(super) fn follow(&mut self, t: f64, dt: f64) {
        let Some(target) = self.target else {
            self.task = Task::Hold { at: self.kin.p };
            return;
        };
        let age = t - target.at_s;
        if self.mode == Mode::Offboard && age > OFFBOARD_LOSS_S {
            self.mode = Mode::Loiter;
            self.task = Task::Hold { at: self.kin.p };
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Failsafe: offboard signal lost, holding",
            );
            return;
        }
        // How long the target has been moved on for, and its velocity now.
        let (flown, v) = match self.config.autopilot {
            Autopilot::Px4 => (0.0, target.v),
            Autopilot::ArduPilot if age <= TARGET_TIMEOUT_S => {
                (age, [0, 1, 2].map(|k| target.v[k] + target.a[k] * age))
            }
            Autopilot::ArduPilot => (TARGET_TIMEOUT_S, [0.0; 3]),
        };
        let moved = |k: usize| target.v[k] * flown + 0.5 * target.a[k] * flown * flown;
        let xy = target
            .xy
            .map_or(self.kin.xy(), |p| [p[0] + moved(0), p[1] + moved(1)]);
        let a = if age <= TARGET_TIMEOUT_S || self.config.autopilot == Autopilot::Px4 {
            [target.a[0], target.a[1]]
        } else {
            [0.0; 2]
        };
        match target.xy {
            Some(_) => {
                let input = State {
                    p: xy,
                    v: [v[0], v[1]],
                    a,
                };
                let alt_amsl_m = self.frame.origin().alt_m + self.kin.p[2];
                let limits = guided::limits(&self.config.params, self.config.autopilot, alt_amsl_m);
                self.guided.step(&input, &limits, &mut self.kin, dt);
            }
            None => {
                let vehicle = self.config.vehicle;
                self.kin
                    .pursue_xy(xy, [v[0], v[1]], vehicle.max_speed_mps, &vehicle, dt);
            }
        }
        let alt = target.alt_m.map_or(self.kin.p[2], |z| z + moved(2));
        self.kin.pursue_z(alt.max(0.0), &self.vertical, dt);
    }
}

/// True when GPS_GLOBAL_ORIGIN's id is `id` (a command's float param).
pub(super) fn is_origin_message(id: f32) -> bool {
    id == GPS_GLOBAL_ORIGIN_DATA::ID as f32
}

/// True when the mask uses what `ignore` (its ignore bit) names.
fn uses(mask: PositionTargetTypemask, ignore: PositionTargetTypemask) -> bool {
    !mask.contains(ignore)
}

/// The target's velocity east, north, up from `enu`, zero where the mask ignores it or it
/// is not finite.
fn velocity(mask: PositionTargetTypemask, enu: [f32; 3]) -> [f64; 3] {
    let used = uses(
        mask,
        PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE,
    );
    finite_if(used, enu)
}

/// The target's acceleration east, north, up from `enu`, zero where the mask ignores it,
/// takes it as a force (which the autopilots refuse) or it is not finite.
fn acceleration(mask: PositionTargetTypemask, enu: [f32; 3]) -> [f64; 3] {
    let used = uses(
        mask,
        PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AX_IGNORE,
    ) && uses(
        mask,
        PositionTargetTypemask::POSITION_TARGET_TYPEMASK_FORCE_SET,
    );
    finite_if(used, enu)
}

fn finite_if(used: bool, xyz: [f32; 3]) -> [f64; 3] {
    if !used {
        return [0.0; 3];
    }
    xyz.map(|c| if c.is_finite() { f64::from(c) } else { 0.0 })
}
