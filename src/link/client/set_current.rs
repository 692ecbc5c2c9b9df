//! Set-current: MAV_CMD_DO_SET_MISSION_CURRENT, answered by a COMMAND_ACK; when the
//! command is unsupported or goes unanswered, the older MISSION_SET_CURRENT, confirmed by
//! a MISSION_CURRENT naming the item.

// MISSION_SET_CURRENT is deprecated in the dialect but still what autopilots understand.
#![allow(deprecated)]

use std::time::Instant;

use mavlink::dialects::common::{
    MavCmd, MavMessage, MavMissionType, MavResult, COMMAND_LONG_DATA, MISSION_SET_CURRENT_DATA,
};

use super::{Client, Core, Operation};
use crate::wire::protocol::{Peer, ProtoError, Settings};

/// The set-current states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Sending the command; `confirmation` counts its resends, as MAVLink asks.
    Command { confirmation: u8 },
    /// Sending MISSION_SET_CURRENT, after the command went unanswered or unsupported.
    Fallback,
}

/// Making one item the vehicle's current one; ends with that item's seq.
#[derive(Debug, Clone)]
pub struct SetCurrent {
    seq: u16,
    state: State,
}

impl SetCurrent {
    /// Making item `seq` current.
    pub fn new(seq: u16) -> Self {
        Self {
            seq,
            state: State::Command { confirmation: 0 },
        }
    }

    fn send(&self, core: &mut Core) {
        let target = core.target;
        core.send(match self.state {
            State::Fallback => MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
                seq: self.seq,
                target_system: target.system,
                target_component: target.component,
            }),
            State::Command { confirmation } => MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: f32::from(self.seq),
                command: MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                target_system: target.system,
                target_component: target.component,
                confirmation,
                ..COMMAND_LONG_DATA::DEFAULT
            }),
        });
    }

    fn fall_back(&mut self, core: &mut Core, now: Instant) {
        self.state = State::Fallback;
        core.progress(now);
        self.send(core);
    }
}

impl Operation for SetCurrent {
    type Output = u16;

    fn start(&mut self, core: &mut Core, _now: Instant) {
        self.send(core);
    }

    fn on_message(
        &mut self,
        core: &mut Core,
        msg: &MavMessage,
        now: Instant,
    ) -> Option<Result<u16, ProtoError>> {
        match (msg, self.state) {
            (MavMessage::COMMAND_ACK(ack), State::Command { .. })
                if ack.command == MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT =>
            {
                match ack.result {
                    MavResult::MAV_RESULT_ACCEPTED => return Some(Ok(self.seq)),
                    MavResult::MAV_RESULT_IN_PROGRESS => core.progress(now),
                    MavResult::MAV_RESULT_UNSUPPORTED => self.fall_back(core, now),
                    result => {
                        return Some(Err(ProtoError::CommandRejected {
                            command: ack.command,
                            result,
                        }))
                    }
                }
                None
            }
            (MavMessage::MISSION_CURRENT(current), State::Fallback) if current.seq == self.seq => {
                Some(Ok(self.seq))
            }
            _ => None,
        }
    }

    fn on_resend(&mut self, core: &mut Core, _now: Instant) -> Option<Result<u16, ProtoError>> {
        if let State::Command { confirmation } = &mut self.state {
            *confirmation = confirmation.saturating_add(1);
        }
        core.resent("set current");
        self.send(core);
        None
    }

    fn on_give_up(&mut self, core: &mut Core, now: Instant) -> Option<Result<u16, ProtoError>> {
        match self.state {
            State::Command { .. } => {
                // The command went unanswered: try the older message before giving up.
                self.fall_back(core, now);
                None
            }
            State::Fallback => Some(Err(
                core.timeout("MISSION_CURRENT after MISSION_SET_CURRENT", now)
            )),
        }
    }

    fn cancels(&self) -> Option<MavMissionType> {
        None
    }
}

impl Client<SetCurrent> {
    /// Starts making `seq` the vehicle's current item (MAV_CMD_DO_SET_MISSION_CURRENT,
    /// falling back to MISSION_SET_CURRENT).
    pub fn set_current(me: Peer, target: Peer, seq: u16, settings: Settings, now: Instant) -> Self {
        Self::new(me, target, settings, SetCurrent::new(seq), now)
    }
}
