//! One vehicle, end to end: connect and find it, then upload (prepared for its autopilot,
//! verified by download), download, clear or set-current, with typed results.
//!
//! Owns the sequencing of protocol operations over one [`Connection`] and what their results
//! mean together (an unknown upload outcome settled by a download; a failed ArduPilot
//! upload that may have left a mix). Must not: touch files or the terminal (progress
//! leaves as events to the caller's observer) or decide protocol steps (that is
//! [`crate::wire::protocol`]).

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavMessage, MavMissionType, SETUP_SIGNING_DATA};
use tokio::sync::watch;

use crate::geofence::{ZonesError, ZonesMismatch};
use crate::link::client::{Client, Downloaded, Operation, Unconfirmed, Uploaded};
use crate::link::transport::{self, Found};
use crate::mission::{Autopilot, Home, Mission, MissionError};
use crate::wire::address::Address;
use crate::wire::connection::{Connection, Signing, TransportError};
use crate::wire::protocol::{Event, Peer, ProtoError, Settings};
use crate::wire::signing::SecretKey;
use crate::wire::spelling::{self, Mismatch};

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

/// Why a vehicle operation failed.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The link itself failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The mission cannot be prepared for this autopilot (e.g. PX4 without a home row).
    #[error("cannot prepare the mission for {autopilot:?}: {source}")]
    Prepare {
        autopilot: Option<Autopilot>,
        #[source]
        source: MissionError,
    },
    /// The protocol failed; `may_be_mixed` when the vehicle (ArduPilot) overwrites in place.
    #[error("{operation} failed{}: {source}", if *.may_be_mixed {
        " (ArduPilot overwrites its mission in place: the vehicle may now hold a mix of old and new items)"
    } else { "" })]
    Protocol {
        operation: &'static str,
        may_be_mixed: bool,
        #[source]
        source: ProtoError,
    },
    /// Every item went out but the final answer did not come, and no download was asked for.
    #[error("upload outcome unknown: {reason}; a download settles it")]
    Unknown { reason: Unconfirmed },
    /// The download after the upload does not mean what was sent.
    #[error("{}: {source}", if *.ack_lost {
        "the final ACK was lost and the vehicle does not hold the mission"
    } else {
        "the vehicle acknowledged the upload but holds something else"
    })]
    Mismatch {
        ack_lost: bool,
        #[source]
        source: Mismatch,
    },
    /// A fence upload to an armed vehicle, which mavplan never sends.
    #[error(
        "the vehicle is armed: mavplan never uploads a fence to an armed vehicle (disarm it first)"
    )]
    Armed,
    /// The vehicle's fence or rally items spell no fence or rally points.
    #[error("the vehicle's {what} items: {source}")]
    Zones {
        what: &'static str,
        #[source]
        source: ZonesError,
    },
    /// The fence or rally points downloaded after an upload differ in meaning.
    #[error("the vehicle holds other fence or rally points than were sent: {0}")]
    ZonesMismatch(#[source] ZonesMismatch),
}

/// How an upload was confirmed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verified {
    /// ACKed; not downloaded back (no verification was asked for).
    AckOnly,
    /// ACKed, downloaded back and equal in meaning.
    Downloaded,
    /// The final ACK was lost; the download shows the vehicle holds the mission.
    AckLostButDownloaded,
}

/// What an upload achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadReport {
    /// Items sent (after preparing for the autopilot).
    pub items: usize,
    /// From the first byte of MISSION_COUNT to the final ACK (not the verification).
    pub elapsed: Duration,
    /// Messages sent more than once.
    pub resends: u32,
    /// The vehicle's plan id, where it sends one.
    pub opaque_id: Option<u32>,
    /// How the upload was confirmed.
    pub verified: Verified,
    /// The mission as sent.
    pub sent: Mission,
}

/// A cancel signal: operations stop (telling the vehicle) once it turns `true`.
pub type Cancel = watch::Receiver<bool>;

/// A cancel signal that never fires (tests, benches): its sender is gone, which
/// operations read as "no cancel will come".
pub fn never_cancel() -> Cancel {
    watch::channel(false).1
}

/// A session with one found vehicle over an open connection.
pub struct Session {
    /// The connection the vehicle was found on.
    pub connection: Connection,
    /// The vehicle: its ids, framing and autopilot family.
    pub found: Found,
    /// Who we are on the link.
    pub me: Peer,
    /// Timing and pipelining of every transfer.
    pub settings: Settings,
}

impl Session {
    /// Opens `address` as `me`, signing with `signing` if given, and waits up to `wait`
    /// for `target`'s (or any autopilot's) HEARTBEAT.
    ///
    /// Fails when the connection cannot be opened or no such HEARTBEAT comes in time (with
    /// signing: none that verifies, which says so when frames did come).
    pub async fn connect(
        address: &Address,
        me: Peer,
        target: Option<Peer>,
        wait: Duration,
        settings: Settings,
        signing: Option<Signing>,
    ) -> Result<Self, SessionError> {
        let mut connection = Connection::open(address, me).await?;
        connection.set_signing(signing);
        let found = transport::find_target(&mut connection, target, wait).await?;
        tracing::info!(target = %found.target, autopilot = ?found.autopilot, version = ?found.version, "vehicle found");
        Ok(Self {
            connection,
            found,
            me,
            settings,
        })
    }

    /// Runs `client` to its end; a protocol failure is `operation`'s.
    pub(crate) async fn run<Op: Operation>(
        &mut self,
        operation: &'static str,
        client: &mut Client<Op>,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Op::Output, SessionError> {
        let mut cancel = cancel.clone();
        let cancelled = async move {
            if cancel.wait_for(|c| *c).await.is_err() {
                std::future::pending::<()>().await;
            }
        };
        let target = self.found.target;
        transport::drive(&mut self.connection, target, client, observer, cancelled)
            .await?
            .map_err(|source| SessionError::Protocol {
                operation,
                may_be_mixed: false,
                source,
            })
    }

    /// Uploads `mission`, written the ArduPilot way (home row at seq 0), as
    /// [`Session::upload_written_for`] does.
    ///
    /// Fails as [`Session::upload_written_for`] does.
    pub async fn upload(
        &mut self,
        mission: &Mission,
        verify: bool,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<UploadReport, SessionError> {
        self.upload_written_for(
            mission,
            Autopilot::ArduPilot,
            None,
            verify,
            observer,
            cancel,
        )
        .await
    }

    /// Uploads `mission`, written for `convention` (with the file's `home`, if any) and
    /// prepared for the autopilot found, then, if `verify`, downloads it back and compares
    /// by meaning. A lost final ACK is settled by the download.
    ///
    /// Fails when the mission cannot be prepared or does not fit the link, on a link or
    /// protocol failure (flagging a possible mix on ArduPilot), when the result stays
    /// unknown without a download, or when the download differs from what was sent.
    pub async fn upload_written_for(
        &mut self,
        mission: &Mission,
        convention: Autopilot,
        home: Option<Home>,
        verify: bool,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<UploadReport, SessionError> {
        let autopilot = self.found.autopilot;
        let sent = spelling::prepare(mission, convention, home, autopilot)
            .map_err(|source| SessionError::Prepare { autopilot, source })?;
        let start = Instant::now();
        let mut client = Client::upload(
            self.me,
            self.found.target,
            &sent,
            self.settings,
            self.found.version,
            start,
        )
        .map_err(|source| SessionError::Protocol {
            operation: "upload",
            may_be_mixed: false,
            source,
        })?;
        let result = self.run("upload", &mut client, observer, cancel).await;
        let elapsed = start.elapsed();
        let (opaque_id, ack_lost) = match result {
            Ok(Uploaded::Accepted { opaque_id }) => (opaque_id, false),
            Ok(Uploaded::Unknown(reason)) if !verify => {
                return Err(SessionError::Unknown { reason })
            }
            Ok(Uploaded::Unknown(reason)) => {
                tracing::warn!("upload outcome unknown ({reason}); downloading to settle it");
                (None, true)
            }
            Err(SessionError::Protocol {
                operation, source, ..
            }) => {
                return Err(SessionError::Protocol {
                    operation,
                    may_be_mixed: autopilot == Some(Autopilot::ArduPilot),
                    source,
                })
            }
            Err(other) => return Err(other),
        };
        let mut report = UploadReport {
            items: sent.len(),
            elapsed,
            resends: client.resends(),
            opaque_id,
            verified: Verified::AckOnly,
            sent,
        };
        if !verify {
            return Ok(report);
        }
        let Downloaded {
            items,
            opaque_id: download_id,
        } = self.download(observer, cancel).await?;
        spelling::compare(&report.sent, &items, autopilot)
            .map_err(|source| SessionError::Mismatch { ack_lost, source })?;
        report.opaque_id = report.opaque_id.or(download_id);
        report.verified = if ack_lost {
            Verified::AckLostButDownloaded
        } else {
            Verified::Downloaded
        };
        Ok(report)
    }

    /// Sends SETUP_SIGNING: the vehicle signs with `key` from `initial_timestamp` on and
    /// from then on requires it ([`SecretKey::DISABLED`] and 0 turn signing off). The
    /// vehicle does not answer; an exchange after it tells whether it was taken.
    ///
    /// Fails when the link does.
    pub async fn send_setup_signing(
        &mut self,
        key: &SecretKey,
        initial_timestamp: u64,
    ) -> Result<(), SessionError> {
        let target = self.found.target;
        let msg = MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
            initial_timestamp,
            target_system: target.system,
            target_component: target.component,
            secret_key: key.bytes(),
        });
        self.connection.send(Some(target), &msg).await?;
        Ok(())
    }

    /// Downloads the vehicle's mission: its items and plan id (where it sends one).
    ///
    /// Fails on a link or protocol failure.
    pub async fn download(
        &mut self,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Downloaded, SessionError> {
        self.download_type(MISSION, observer, cancel).await
    }

    /// Downloads the vehicle's items of `mission_type` (mission, fence or rally) and their
    /// plan id (PX4 keys each type by its own).
    ///
    /// Fails on a link or protocol failure.
    pub async fn download_type(
        &mut self,
        mission_type: MavMissionType,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<Downloaded, SessionError> {
        let mut client = Client::download(
            self.me,
            self.found.target,
            mission_type,
            self.found.autopilot,
            self.settings,
            Instant::now(),
        );
        self.run("download", &mut client, observer, cancel).await
    }

    /// Clears the vehicle's mission.
    ///
    /// Fails on a link or protocol failure.
    pub async fn clear(
        &mut self,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<(), SessionError> {
        self.clear_type(MISSION, observer, cancel).await
    }

    /// Clears the vehicle's items of `mission_type` with one MISSION_CLEAR_ALL (ALL too:
    /// [`Session::clear_lists`] knows who takes it).
    ///
    /// Fails on a link or protocol failure.
    pub async fn clear_type(
        &mut self,
        mission_type: MavMissionType,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<(), SessionError> {
        let mut client = Client::clear(
            self.me,
            self.found.target,
            mission_type,
            self.settings,
            Instant::now(),
        );
        self.run("clear", &mut client, observer, cancel).await
    }

    /// Makes item `seq` current.
    ///
    /// Fails on a link or protocol failure (the vehicle refusing the item included).
    pub async fn set_current(
        &mut self,
        seq: u16,
        observer: &mut dyn FnMut(&Event),
        cancel: &Cancel,
    ) -> Result<(), SessionError> {
        let mut client = Client::set_current(
            self.me,
            self.found.target,
            seq,
            self.settings,
            Instant::now(),
        );
        self.run("set-current", &mut client, observer, cancel)
            .await
            .map(|_| ())
    }
}
