//! The ground station's side of a connection: our HEARTBEAT, finding the target by its
//! HEARTBEAT, and the short `select!` loop that drives a protocol [`Client`] over a
//! [`Connection`]. Must not: decide anything about the mission protocol (that is
//! [`crate::link::client`]) or touch files and the terminal.

use std::future::Future;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};
use mavlink::MavlinkVersion;

use crate::link::client::{Client, Operation};
use crate::mission::Autopilot;
use crate::wire::connection::{Connection, TransportError};
use crate::wire::protocol::{Event, Peer, ProtoError};

/// Our HEARTBEAT: a ground station, no autopilot.
pub fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// The vehicle found by its HEARTBEAT.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Found {
    /// Its system and component.
    pub target: Peer,
    /// The framing it heartbeats in, which we answer in.
    pub version: MavlinkVersion,
    /// Its family; `None` for an autopilot that is neither ArduPilot nor PX4.
    pub autopilot: Option<Autopilot>,
    /// Armed, as the HEARTBEAT that found it said (MAV_MODE_FLAG_SAFETY_ARMED).
    pub armed: bool,
}

/// Waits up to `wait` for a HEARTBEAT from `wanted` (or from any autopilot, if `None`),
/// heartbeating once a second meanwhile, and switches the link to the vehicle's framing.
///
/// Fails with [`TransportError::NoHeartbeat`] when none comes within `wait`, or when the
/// connection fails.
pub async fn find_target(
    connection: &mut Connection,
    wanted: Option<Peer>,
    wait: Duration,
) -> Result<Found, TransportError> {
    let start = tokio::time::Instant::now();
    let deadline = start + wait;
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    loop {
        tokio::select! {
            frame = connection.recv() => {
                let frame = frame?;
                let MavMessage::HEARTBEAT(hb) = &frame.msg else { continue };
                let is_vehicle = hb.mavtype != MavType::MAV_TYPE_GCS
                    && hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID;
                let matches = match wanted {
                    Some(peer) => peer == frame.from,
                    None => is_vehicle,
                };
                if matches {
                    connection.set_version(frame.version);
                    return Ok(Found {
                        target: frame.from,
                        version: frame.version,
                        autopilot: crate::wire::spelling::family(hb.autopilot),
                        armed: hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                    });
                }
            }
            _ = beat.tick() => connection.send(None, &gcs_heartbeat()).await?,
            _ = tokio::time::sleep_until(deadline) => {
                let waited_ms = u64::try_from(wait.as_millis()).unwrap_or(u64::MAX);
                if let Some(drops) = connection.drops().filter(|d| d.total() > 0) {
                    return Err(TransportError::NoSignedReply {
                        address: connection.address().to_string(),
                        waited_ms,
                        drops,
                    });
                }
                return Err(TransportError::NoHeartbeat {
                    address: connection.address().to_string(),
                    wanted: wanted.map_or_else(|| "any autopilot".to_string(), |p| format!("system {p}")),
                    waited_ms,
                });
            }
        }
    }
}

/// Runs `client` over `connection` to its end: sends what it says, feeds it what `target`
/// sends and its deadlines, heartbeats once a second, hands events to `observer`, and
/// cancels it (telling the vehicle) when `cancel` completes.
///
/// Fails when the connection does; the operation's own result is the inner one.
pub async fn drive<Op: Operation>(
    connection: &mut Connection,
    target: Peer,
    client: &mut Client<Op>,
    observer: &mut dyn FnMut(&Event),
    cancel: impl Future<Output = ()>,
) -> Result<Result<Op::Output, ProtoError>, TransportError> {
    tokio::pin!(cancel);
    let mut cancelled = false;
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    loop {
        while let Some(msg) = client.poll_transmit() {
            connection.send(Some(target), &msg).await?;
        }
        while let Some(event) = client.poll_event() {
            observer(&event);
        }
        if let Some(outcome) = client.outcome() {
            return Ok(outcome.clone());
        }
        // A client without an outcome always has a deadline; a second is a safe fallback.
        let deadline = client
            .deadline()
            .unwrap_or_else(|| Instant::now() + Duration::from_secs(1));
        let wake = tokio::time::Instant::from_std(deadline);
        tokio::select! {
            frame = connection.recv() => {
                let frame = frame?;
                client.handle_message(frame.from, &frame.msg, Instant::now());
            }
            _ = tokio::time::sleep_until(wake) => client.handle_timeout(Instant::now()),
            _ = beat.tick() => connection.send(Some(target), &gcs_heartbeat()).await?,
            _ = &mut cancel, if !cancelled => {
                cancelled = true;
                client.cancel();
            }
        }
    }
}
