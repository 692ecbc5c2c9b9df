//! The simulated vehicle's fence: ArduCopter's FENCE_ENABLE switch, turned on by
//! MAV_CMD_DO_FENCE_ENABLE and said in SYS_STATUS (MAV_SYS_STATUS_GEOFENCE present, and
//! enabled while on; PX4 has no such command, UNSUPPORTED, and no such bit here), and the
//! breaches of the stored fence by where the vehicle truly is.
//!
//! Breaches are judged each step against the uploaded polygons and circles (not
//! ArduPilot's FENCE_RADIUS home circle or altitude limits), with the crate's zone
//! geometry ([`crate::fence`]): ArduPilot, with FENCE_ENABLE on and FENCE_TYPE's polygon
//! bit, must be inside every inclusion zone and outside every exclusion zone, and reports
//! in FENCE_STATUS (only while enabled, at the interval a ground station asks); PX4, with
//! GF_ACTION ≠ 0, must be inside one inclusion zone (if any) and outside every exclusion
//! zone, and says a breach in the STATUSTEXT its health checks send. Must not: act on a
//! breach (no RTL: the vehicle flies on, so a test sees the breach and the flight both).

use mavlink::dialects::common::{
    FenceBreach, FenceMitigate, MavMessage, MavResult, MavSeverity, MavSysStatusSensor,
    FENCE_STATUS_DATA,
};

use super::params::value;
use super::SimVehicle;
use crate::fence::polygon::{convex_pieces, simple};
use crate::fence::Piece;
use crate::geo::{e7_to_deg, Geodetic, LocalFrame};
use crate::geofence::{Geofence, LatLon};
use crate::mission::{Autopilot, MissionItem};
use crate::plane::Point;
use crate::wire::zones::PX4_BREACH_TEXTS;

/// FENCE_TYPE's polygon bit: the uploaded polygons and circles are enforced.
const POLYGON_BIT: u32 = 4;

/// One fence zone in the vehicle's frame, as convex pieces.
#[derive(Debug, Clone)]
struct Region {
    inclusion: bool,
    pieces: Vec<Piece>,
}

impl Region {
    fn contains(&self, p: Point) -> bool {
        // A point meets a piece (distance 0) inside it or on its edge.
        self.pieces
            .iter()
            .any(|q| q.separation(p, p).distance_m <= 0.0)
    }
}

/// The stored fence and what the vehicle has made of it.
#[derive(Debug, Clone, Default)]
pub(super) struct FenceWatch {
    fence: Geofence,
    regions: Vec<Region>,
    /// FENCE_STATUS's interval and next time, ticks (`None`: not asked for).
    pub(super) stream: (Option<u64>, u64),
    breached: bool,
    count: u16,
    breach_ms: u32,
}

/// `fence`'s zones in `frame` (a polygon that is not simple is left out: no autopilot
/// would take it).
fn regions(fence: &Geofence, frame: &LocalFrame) -> Vec<Region> {
    let at = |p: &LatLon| {
        let enu = frame.to_enu(&Geodetic {
            lat_deg: e7_to_deg(p.lat_e7),
            lon_deg: e7_to_deg(p.lon_e7),
            alt_m: frame.origin().alt_m,
        });
        [enu[0], enu[1]]
    };
    let polygons = fence.polygons.iter().filter_map(|p| {
        let ccw = simple(&p.vertices.iter().map(at).collect::<Vec<_>>()).ok()?;
        Some(Region {
            inclusion: p.inclusion,
            pieces: convex_pieces(&ccw).into_iter().map(Piece::Convex).collect(),
        })
    });
    let circles = fence.circles.iter().map(|c| Region {
        inclusion: c.inclusion,
        pieces: vec![Piece::Circle {
            center_m: at(&c.center),
            radius_m: f64::from(c.radius_m),
        }],
    });
    polygons.chain(circles).collect()
}

impl SimVehicle {
    fn fence_on(&self) -> bool {
        value(&self.config.params, "FENCE_ENABLE").is_some_and(|v| v != 0.0)
    }

    /// MAV_CMD_DO_FENCE_ENABLE: param1 1 on, 0 off (ArduPilot; the mock keeps the switch
    /// in FENCE_ENABLE).
    pub(super) fn fence_enable(&mut self, p1: f32) -> MavResult {
        if self.config.autopilot != Autopilot::ArduPilot || !(p1 == 0.0 || p1 == 1.0) {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        for p in &mut self.config.params {
            if p.name == "FENCE_ENABLE" {
                p.value = f64::from(p1);
            }
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// `msg` (a SYS_STATUS) with ArduPilot's geofence bits.
    pub(super) fn with_fence_bits(&self, mut msg: MavMessage) -> MavMessage {
        if let MavMessage::SYS_STATUS(s) = &mut msg {
            if self.config.autopilot == Autopilot::ArduPilot {
                let g = MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
                s.onboard_control_sensors_present |= g;
                s.onboard_control_sensors_health |= g;
                if self.fence_on() {
                    s.onboard_control_sensors_enabled |= g;
                }
            }
        }
        msg
    }

    /// The stored fence changed: `items` as uploaded (items that spell no fence leave
    /// none).
    pub fn set_fence(&mut self, items: &[MissionItem]) {
        self.fence.fence = Geofence::from_items(items).unwrap_or_default();
        self.place_fence();
    }

    /// Places the fence in the vehicle's frame (again, after home moved).
    pub(super) fn place_fence(&mut self) {
        self.fence.regions = regions(&self.fence.fence, &self.frame);
    }

    /// Whether the fence is enforced, and with PX4's rule (one inclusion zone is enough).
    fn enforced(&self) -> Option<bool> {
        let param = |name| value(&self.config.params, name).unwrap_or(0.0);
        match self.config.autopilot {
            // A bitmask parameter: its value is a small whole number.
            Autopilot::ArduPilot => (self.fence_on()
                && (param("FENCE_TYPE") as u32) & POLYGON_BIT != 0)
                .then_some(false),
            Autopilot::Px4 => (param("GF_ACTION") != 0.0).then_some(true),
        }
    }

    /// One step of the fence: a breach begins when the vehicle leaves what the fence
    /// allows (counted, timed, and on PX4 said); FENCE_STATUS goes out when due.
    pub(super) fn watch_fence(&mut self) {
        let p = [self.kin.p[0], self.kin.p[1]];
        let outside = self.enforced().is_some_and(|union| {
            let regions = &self.fence.regions;
            let excluded = regions.iter().any(|r| !r.inclusion && r.contains(p));
            let mut inclusions = regions.iter().filter(|r| r.inclusion).peekable();
            let included = match union {
                true => inclusions.peek().is_none() || inclusions.any(|r| r.contains(p)),
                false => inclusions.all(|r| r.contains(p)),
            };
            excluded || !included
        });
        if outside && !self.fence.breached {
            self.fence.count = self.fence.count.saturating_add(1);
            self.fence.breach_ms = u32::try_from(self.time().as_millis()).unwrap_or(u32::MAX);
            if self.config.autopilot == Autopilot::Px4 {
                self.text(MavSeverity::MAV_SEVERITY_CRITICAL, PX4_BREACH_TEXTS[0].0);
            }
        }
        self.fence.breached = outside;
        let (interval, at) = self.fence.stream;
        if let Some(interval) = interval.filter(|_| self.ticks >= at) {
            self.fence.stream.1 = self.ticks + interval;
            // ArduPilot sends FENCE_STATUS only while its fence is enabled.
            if self.config.autopilot == Autopilot::ArduPilot && self.fence_on() {
                let w = &self.fence;
                let msg = MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
                    breach_time: w.breach_ms,
                    breach_count: w.count,
                    breach_status: u8::from(w.breached),
                    breach_type: if w.breached {
                        FenceBreach::FENCE_BREACH_BOUNDARY
                    } else {
                        FenceBreach::FENCE_BREACH_NONE
                    },
                    breach_mitigation: FenceMitigate::FENCE_MITIGATE_NONE,
                });
                self.send(None, msg);
            }
        }
    }
}
