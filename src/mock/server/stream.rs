//! What the autopilot streams about itself: HEARTBEAT (mode, armed, state) and
//! MISSION_CURRENT (the current item and the mission's state), once a period and on a
//! change of item, and the [`Status`] the flying mock's vehicle sets them from.
//!
//! Owns those two messages' contents. Must not: decide the vehicle's state (the parked
//! default, or the simulated vehicle's).

use mavlink::dialects::common::{
    MavAutopilot, MavMessage, MavMissionType, MavModeFlag, MavState, MavType, MissionState,
    HEARTBEAT_DATA, MISSION_CURRENT_DATA,
};

use crate::mission::Autopilot;
use crate::mock::server::Server;

/// What HEARTBEAT and MISSION_CURRENT say about the vehicle: a parked one by default,
/// the simulated vehicle's state when the mock flies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// HEARTBEAT's base_mode.
    pub base_mode: MavModeFlag,
    /// HEARTBEAT's custom_mode.
    pub custom_mode: u32,
    /// HEARTBEAT's system_status.
    pub system_status: MavState,
    /// MISSION_CURRENT's mission_state; `None`: NO_MISSION or NOT_STARTED from the store.
    pub mission_state: Option<MissionState>,
}

impl Default for Status {
    fn default() -> Self {
        Self {
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED,
            custom_mode: 0,
            system_status: MavState::MAV_STATE_STANDBY,
            mission_state: None,
        }
    }
}

impl Server {
    /// What HEARTBEAT and MISSION_CURRENT say from now on.
    pub fn set_status(&mut self, status: Status) {
        self.status = status;
    }

    /// The mission item now current.
    pub fn current_seq(&self) -> u16 {
        self.current_seq
    }

    /// Makes `seq` current, as the vehicle flying the mission moves on, and says so at once
    /// with MISSION_CURRENT when it changed.
    pub fn set_current_seq(&mut self, seq: u16) {
        if seq != self.current_seq {
            self.current_seq = seq;
            if !self.config.silent {
                self.mission_current();
            }
        }
    }

    pub(super) fn stream(&mut self) {
        let autopilot = match self.config.autopilot {
            Autopilot::ArduPilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            Autopilot::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
        };
        self.send(
            None,
            MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: self.status.custom_mode,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot,
                base_mode: self.status.base_mode,
                system_status: self.status.system_status,
                mavlink_version: 3,
            }),
        );
        if self.config.silent {
            return;
        }
        self.mission_current();
    }

    fn mission_current(&mut self) {
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let total = self.mission_count_for_download(mission);
        self.send(
            None,
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq: self.current_seq,
                total,
                mission_state: match self.status.mission_state {
                    _ if self.stored(mission).is_empty() => MissionState::MISSION_STATE_NO_MISSION,
                    Some(state) => state,
                    None => MissionState::MISSION_STATE_NOT_STARTED,
                },
                mission_mode: 0,
                mission_id: self.plan_id_of(mission),
                fence_id: 0,
                rally_points_id: 0,
            }),
        );
    }
}
