//! The fence and rally points on the vehicle: upload (never a fence to an armed vehicle),
//! verification by meaning, download of all three types, and clearing them all.
//!
//! Owns what the three mission types mean together: `download --type all` is three
//! downloads on every autopilot; MAV_MISSION_TYPE_ALL exists only in MISSION_CLEAR_ALL,
//! where PX4 clears all three and ArduPilot answers MAV_MISSION_UNSUPPORTED, so there it
//! is three clears (as for an autopilot of neither family after that answer). Must not:
//! touch files or the terminal, or decide protocol steps.

use std::time::Instant;

use mavlink::dialects::common::MavMissionType;

use crate::geofence::{self, Geofence, Zones};
use crate::link::client::{Client, Downloaded, Uploaded};
use crate::link::session::{Cancel, Session, SessionError};
use crate::mission::{Autopilot, Mission};
use crate::wire::protocol::{Event, ProtoError};
use crate::wire::zones::check_fence_fits;

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

/// Which of the vehicle's lists a command acts on (`--type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ListType {
    /// The mission.
    Mission,
    /// The geofence.
    Fence,
    /// The rally points.
    Rally,
    /// All three.
    All,
}

impl ListType {
    /// The mission types it stands for, in order.
    pub fn types(self) -> Vec<MavMissionType> {
        match self {
            ListType::Mission => vec![MavMissionType::MAV_MISSION_TYPE_MISSION],
            ListType::Fence => vec![FENCE],
            ListType::Rally => vec![RALLY],
            ListType::All => vec![MavMissionType::MAV_MISSION_TYPE_MISSION, FENCE, RALLY],
        }
    }
}

impl std::str::FromStr for ListType {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "mission" => Ok(ListType::Mission),
            "fence" => Ok(ListType::Fence),
            "rally" => Ok(ListType::Rally),
            "all" => Ok(ListType::All),
            other => Err(format!(
                "unknown type {other:?}: expected mission, fence, rally or all"
            )),
        }
    }
}

/// What uploading the fence and rally points achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct ZonesReport {
    /// FENCE items sent (0: no fence in the file, none sent).
    pub fence_items: usize,
    /// RALLY items sent.
    pub rally_items: usize,
    /// The vehicle's plan id of each type sent, where it sends one (PX4).
    pub opaque_ids: Vec<(MavMissionType, u32)>,
    /// Downloaded back and equal in meaning.
    pub verified: bool,
}

impl Session {
    /// Uploads the fence and the rally points of `zones` (each only when there is one: an
    /// empty part leaves the vehicle's as it is), then, if `verify`, downloads both back
    /// and compares by meaning ([`geofence::compare`]).
    ///
    /// Fails before anything is sent when the vehicle is armed and there is a fence, or the
    /// fence does not fit it (ArduPilot: 255 vertices a polygon; MAVLink 1 carries neither
    /// type); on a link or protocol failure; when the outcome stays unknown; or when the
    /// download differs.
    pub async fn upload_zones(
        &mut self,
        zones: &Zones,
        verify: bool,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<ZonesReport, SessionError> {
        let protocol = |source| SessionError::Protocol {
            operation: "fence upload",
            may_be_mixed: false,
            source,
        };
        let zones_error = |source| SessionError::Zones {
            what: "fence and rally",
            source,
        };
        let fence = zones.fence.to_mission().map_err(zones_error)?;
        let rally = geofence::rally_mission(&zones.rally).map_err(zones_error)?;
        if !fence.is_empty() {
            if self.found.armed {
                return Err(SessionError::Armed);
            }
            check_fence_fits(&zones.fence, self.found.autopilot).map_err(protocol)?;
        }
        let mut report = ZonesReport {
            fence_items: fence.len(),
            rally_items: rally.len(),
            opaque_ids: Vec::new(),
            verified: false,
        };
        let mut ack_lost = false;
        for list in [&fence, &rally].into_iter().filter(|m| !m.is_empty()) {
            match self.upload_list(list, observer, cancel).await? {
                Uploaded::Accepted { opaque_id } => {
                    report
                        .opaque_ids
                        .extend(opaque_id.map(|id| (list.mission_type(), id)));
                }
                Uploaded::Unknown(reason) if !verify => {
                    return Err(SessionError::Unknown { reason })
                }
                Uploaded::Unknown(reason) => {
                    tracing::warn!(
                        "{:?} upload outcome unknown ({reason}); the download settles it",
                        list.mission_type()
                    );
                    ack_lost = true;
                }
            }
        }
        if !verify {
            return Ok(report);
        }
        let held = self.download_zones(observer, cancel).await?;
        let mut sent = zones.clone();
        // An empty part was not sent: compare what the vehicle holds of the others.
        if fence.is_empty() {
            sent.fence = held.fence.clone();
        }
        if rally.is_empty() {
            sent.rally = held.rally.clone();
        }
        geofence::compare(&sent, &held).map_err(SessionError::ZonesMismatch)?;
        if ack_lost {
            tracing::info!("the final ACK was lost; the download shows the vehicle holds the fence and rally points");
        }
        report.verified = true;
        Ok(report)
    }

    async fn upload_list(
        &mut self,
        list: &Mission,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Uploaded, SessionError> {
        let operation = match list.mission_type() {
            FENCE => "fence upload",
            _ => "rally upload",
        };
        let mut client = Client::upload(
            self.me,
            self.found.target,
            list,
            self.settings,
            self.found.version,
            Instant::now(),
        )
        .map_err(|source| SessionError::Protocol {
            operation,
            may_be_mixed: false,
            source,
        })?;
        self.run(operation, &mut client, observer, cancel).await
    }

    /// Downloads the vehicle's fence and rally points and reads them.
    ///
    /// Fails on a link or protocol failure, or items that spell no fence or rally points.
    pub async fn download_zones(
        &mut self,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Zones, SessionError> {
        let fence = self.download_type(FENCE, observer, cancel).await?;
        let rally = self.download_type(RALLY, observer, cancel).await?;
        Ok(Zones {
            fence: Geofence::from_items(&fence.items).map_err(|source| SessionError::Zones {
                what: "fence",
                source,
            })?,
            rally: geofence::rally_from_items(&rally.items).map_err(|source| {
                SessionError::Zones {
                    what: "rally",
                    source,
                }
            })?,
        })
    }

    /// Downloads each list `which` names: three downloads for `all`, on every autopilot.
    ///
    /// Fails on the first link or protocol failure.
    pub async fn download_lists(
        &mut self,
        which: ListType,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Vec<(MavMissionType, Downloaded)>, SessionError> {
        let mut out = Vec::new();
        for t in which.types() {
            out.push((t, self.download_type(t, observer, cancel).await?));
        }
        Ok(out)
    }

    /// Clears the lists `which` names. For `all`: PX4 takes MAV_MISSION_TYPE_ALL in one
    /// MISSION_CLEAR_ALL; ArduPilot answers it UNSUPPORTED, so it gets three clears (and
    /// so does an autopilot of neither family that answers so). Returns the number of
    /// MISSION_CLEAR_ALL operations it took.
    ///
    /// Fails on a link or protocol failure.
    pub async fn clear_lists(
        &mut self,
        which: ListType,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<usize, SessionError> {
        if which == ListType::All && self.found.autopilot != Some(Autopilot::ArduPilot) {
            match self
                .clear_type(MavMissionType::MAV_MISSION_TYPE_ALL, observer, cancel)
                .await
            {
                Ok(()) => return Ok(1),
                Err(SessionError::Protocol {
                    source: ProtoError::Unsupported { .. },
                    ..
                }) => {
                    tracing::info!("MAV_MISSION_TYPE_ALL unsupported: clearing one type at a time")
                }
                Err(other) => return Err(other),
            }
        }
        let types = which.types();
        for t in &types {
            self.clear_type(*t, observer, cancel).await?;
        }
        Ok(types.len())
    }
}
