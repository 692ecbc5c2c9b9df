//! Clear: MISSION_CLEAR_ALL, resent until the vehicle answers with a MISSION_ACK.

use std::time::Instant;

use mavlink::dialects::common::{MavMessage, MavMissionType, MISSION_CLEAR_ALL_DATA};

use super::{failed, Client, Core, Operation};
use crate::wire::protocol::{Peer, ProtoError, Settings};

/// Clearing the vehicle's mission of one type. Its one state is waiting for the ACK.
#[derive(Debug, Clone)]
pub struct Clear {
    mission_type: MavMissionType,
}

impl Clear {
    /// Clearing the vehicle's `mission_type` items.
    pub fn new(mission_type: MavMissionType) -> Self {
        Self { mission_type }
    }

    fn send(&self, core: &mut Core) {
        core.send(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: core.target.system,
            target_component: core.target.component,
            mission_type: self.mission_type,
        }));
    }
}

impl Operation for Clear {
    type Output = ();

    fn start(&mut self, core: &mut Core, _now: Instant) {
        self.send(core);
    }

    fn on_message(
        &mut self,
        _core: &mut Core,
        msg: &MavMessage,
        _now: Instant,
    ) -> Option<Result<(), ProtoError>> {
        match msg {
            MavMessage::MISSION_ACK(ack) if ack.mission_type == self.mission_type => {
                Some(failed(ack.mavtype, None).unwrap_or(Ok(())))
            }
            _ => None,
        }
    }

    fn on_resend(&mut self, core: &mut Core, _now: Instant) -> Option<Result<(), ProtoError>> {
        core.resent("MISSION_CLEAR_ALL");
        self.send(core);
        None
    }

    fn on_give_up(&mut self, core: &mut Core, now: Instant) -> Option<Result<(), ProtoError>> {
        Some(Err(core.timeout("MISSION_ACK after MISSION_CLEAR_ALL", now)))
    }

    fn cancels(&self) -> Option<MavMissionType> {
        None
    }
}

impl Client<Clear> {
    /// Starts clearing the vehicle's `mission_type` items.
    pub fn clear(
        me: Peer,
        target: Peer,
        mission_type: MavMissionType,
        settings: Settings,
        now: Instant,
    ) -> Self {
        Self::new(me, target, settings, Clear::new(mission_type), now)
    }
}
