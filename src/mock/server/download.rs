//! The autopilot's download answers: MISSION_COUNT for MISSION_REQUEST_LIST, and an item
//! for each MISSION_REQUEST(_INT): ArduPilot answers any request on its own; PX4 keeps one
//! transfer sequence per download and aborts it on a request out of turn.
//!
//! PX4 (PX4-Autopilot `src/modules/mavlink/mavlink_mission.cpp`, commit 002f10c,
//! `MavlinkMissionManager::handle_mission_request_list` and `handle_mission_request_both`):
//! MISSION_REQUEST_LIST enters the SENDLIST state with `_transfer_seq = 0` and remembers
//! the partner; a request is answered only when its seq is `_transfer_seq` (which then
//! moves on by one) or `_transfer_seq - 1` (a repeat); any other seq switches to idle,
//! answers MISSION_ACK ERROR and says "WPM: REJ. CMD: Req. WP was unexpected". Requests
//! while idle, or from another partner, get no item. Any MISSION_ACK from the partner ends
//! the transfer (`handle_mission_ack`). So a download from PX4 can have one request
//! outstanding at a time: a lost request followed by the next one aborts it. PX4's
//! protocol timeout of an idle download is not modelled (a new MISSION_REQUEST_LIST
//! restarts it here, as it does on PX4 once every item went out or from the same partner).

use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MavSeverity, MISSION_COUNT_DATA, STATUSTEXT_DATA,
};

use super::Server;
use crate::mission::Autopilot;
use crate::wire::protocol::Peer;

/// A PX4 download in progress: its partner, type and the next seq it accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sending {
    to: Peer,
    mission_type: MavMissionType,
    transfer_seq: u16,
}

impl Server {
    pub(super) fn on_request_list(&mut self, from: Peer, mission_type: MavMissionType) {
        if self.config.autopilot == Autopilot::Px4 {
            self.sending = Some(Sending {
                to: from,
                mission_type,
                transfer_seq: 0,
            });
        }
        let count = self.mission_count_for_download(mission_type);
        self.send(
            Some(from),
            MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count,
                target_system: from.system,
                target_component: from.component,
                mission_type,
                opaque_id: self.plan_id_of(mission_type),
            }),
        );
    }

    pub(super) fn on_download_request(
        &mut self,
        from: Peer,
        seq: u16,
        mission_type: MavMissionType,
    ) {
        if self.config.autopilot == Autopilot::Px4
            && !self.px4_takes_request(from, seq, mission_type)
        {
            return;
        }
        let items = self.mission(mission_type);
        match items.get(usize::from(seq)) {
            Some(item) => {
                let msg = item.to_mavlink(from.system, from.component);
                self.send(Some(from), MavMessage::MISSION_ITEM_INT(msg));
            }
            None => self.ack(
                from,
                mission_type,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            ),
        }
    }

    /// PX4's check of a download request against its transfer: true when the item is to
    /// be sent; a request out of turn aborts the transfer with ERROR.
    fn px4_takes_request(&mut self, from: Peer, seq: u16, mission_type: MavMissionType) -> bool {
        let ours = self
            .sending
            .is_some_and(|s| s.to == from && s.mission_type == mission_type);
        if !ours {
            return false;
        }
        let count = self.mission_count_for_download(mission_type);
        let Some(s) = self.sending.as_mut() else {
            return false;
        };
        if seq == s.transfer_seq && seq < count {
            s.transfer_seq += 1;
            return true;
        }
        if s.transfer_seq.checked_sub(1) == Some(seq) {
            return true;
        }
        self.sending = None;
        self.ack(from, mission_type, MavMissionResult::MAV_MISSION_ERROR);
        self.send(
            Some(from),
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_CRITICAL,
                text: "WPM: REJ. CMD: Req. WP was unexpected".into(),
                id: 0,
                chunk_seq: 0,
            }),
        );
        false
    }

    /// A MISSION_ACK of the download's type from its partner ends PX4's transfer.
    pub(super) fn on_download_ack(&mut self, from: Peer, mission_type: MavMissionType) {
        if self
            .sending
            .is_some_and(|s| s.to == from && s.mission_type == mission_type)
        {
            self.sending = None;
        }
    }
}
