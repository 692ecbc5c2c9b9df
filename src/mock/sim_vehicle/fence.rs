//! The simulated vehicle's fence switch: ArduCopter's FENCE_ENABLE, turned on by
//! MAV_CMD_DO_FENCE_ENABLE and said in SYS_STATUS (MAV_SYS_STATUS_GEOFENCE present, and
//! enabled while on). PX4 has no such command (UNSUPPORTED) and reports no such bit here.
//!
//! Must not: enforce the fence (breaches are not simulated).

use mavlink::dialects::common::{MavMessage, MavResult, MavSysStatusSensor};

use super::SimVehicle;
use crate::mission::Autopilot;

impl SimVehicle {
    fn fence_on(&self) -> bool {
        self.config
            .params
            .iter()
            .any(|p| p.name == "FENCE_ENABLE" && p.value != 0.0)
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
}
