//! Drives a [`Flight`] over a vehicle's session: its commands out, the vehicle's telemetry
//! in, its timers, our HEARTBEAT once a second, and Ctrl-C.
//!
//! Owns the short `select!` loop of a flight, as [`crate::link::transport::drive`] is the one of
//! a mission transfer. Must not: decide anything about the flight (that is
//! [`crate::fly::flight`]) or touch files and the terminal (events go to the observer).

use std::time::{Duration, Instant};

use crate::fly::flight::{Event, Flight};
use crate::fly::{Mode, Telemetry};
use crate::link::command;
use crate::link::session::{Cancel, Session, SessionError, UploadReport};
use crate::link::transport::gcs_heartbeat;
use crate::mission::{Autopilot, Home, Mission};
use crate::wire::connection::TransportError;
use crate::wire::protocol::Event as TransferEvent;
use crate::wire::spelling;

/// Why the mission could not be made the vehicle's.
#[derive(Debug, thiserror::Error)]
pub enum HoldError {
    /// The upload or the download failed.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A different mission would have to be uploaded under a vehicle flying one.
    #[error("the vehicle is armed and flying another mission in AUTO: not uploading under it")]
    ArmedInAuto,
}

/// How the vehicle came to hold the mission.
#[derive(Debug, Clone, PartialEq)]
pub enum Held {
    /// It held exactly this mission already (downloaded and compared).
    Already,
    /// It was uploaded and verified.
    Uploaded(UploadReport),
}

/// Waits up to `wait` for the vehicle's HEARTBEAT: armed or not, and its mode (`None`
/// when none came).
///
/// Fails when the link does.
pub async fn status(
    session: &mut Session,
    wait: Duration,
) -> Result<Option<(bool, Mode)>, TransportError> {
    let target = session.found.target;
    let deadline = tokio::time::Instant::now() + wait;
    loop {
        tokio::select! {
            frame = session.connection.recv() => {
                let frame = frame?;
                if frame.from != target {
                    continue;
                }
                if let Some(Telemetry::Heartbeat { armed, mode }) =
                    command::telemetry(&frame.msg, session.found.autopilot)
                {
                    return Ok(Some((armed, mode)));
                }
            }
            _ = tokio::time::sleep_until(deadline) => return Ok(None),
        }
    }
}

/// Makes `mission` (written for `convention`, with the file's `home`) the vehicle's:
/// downloads what it holds and compares by meaning, and uploads and verifies only when it
/// differs, never under a vehicle `status` says is armed in AUTO.
///
/// Fails when the download or upload fails, or an upload would be needed under a flying
/// vehicle.
pub async fn hold(
    session: &mut Session,
    mission: &Mission,
    convention: Autopilot,
    home: Option<Home>,
    status: Option<(bool, Mode)>,
    observer: &mut dyn FnMut(&TransferEvent),
    cancel: &Cancel,
) -> Result<Held, HoldError> {
    let vehicle = session.found.autopilot;
    let prepared = spelling::prepare(mission, convention, home, vehicle).map_err(|source| {
        SessionError::Prepare {
            autopilot: vehicle,
            source,
        }
    })?;
    let held = session.download(observer, cancel).await?;
    if spelling::compare(&prepared, &held.items, vehicle).is_ok() {
        return Ok(Held::Already);
    }
    if status == Some((true, Mode::Auto)) {
        return Err(HoldError::ArmedInAuto);
    }
    let report = session
        .upload_written_for(mission, convention, home, true, observer, cancel)
        .await?;
    Ok(Held::Uploaded(report))
}

/// Runs `flight` over `session` until it ends, handing its events to `observer`; Ctrl-C
/// (`cancel` turning true) is the flight's to act on.
///
/// Fails when the link itself does; the flight's own end is [`Flight::outcome`].
pub async fn fly(
    session: &mut Session,
    flight: &mut Flight,
    observer: &mut dyn FnMut(&Event),
    cancel: &Cancel,
) -> Result<(), TransportError> {
    let target = session.found.target;
    let autopilot = session.found.autopilot;
    let me = session.me;
    let mut cancel = cancel.clone();
    let mut cancelled = false;
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    loop {
        while let Some(c) = flight.poll_transmit() {
            match command::message(&c, autopilot, target) {
                Some(msg) => session.connection.send(Some(target), &msg).await?,
                None => tracing::warn!("{autopilot:?} has no way to say {c:?}"),
            }
        }
        while let Some(event) = flight.poll_event() {
            observer(&event);
        }
        if flight.outcome().is_some() {
            return Ok(());
        }
        let deadline = flight
            .deadline()
            .unwrap_or_else(|| Instant::now() + Duration::from_secs(1));
        tokio::select! {
            frame = session.connection.recv() => {
                let frame = frame?;
                if frame.from == target && me.is_addressed_by(&frame.msg) {
                    if let Some(t) = command::telemetry(&frame.msg, autopilot) {
                        flight.handle(&t, Instant::now());
                    }
                }
            }
            _ = tokio::time::sleep_until(tokio::time::Instant::from_std(deadline)) => {
                flight.handle_timeout(Instant::now());
            }
            _ = beat.tick() => session.connection.send(Some(target), &gcs_heartbeat()).await?,
            changed = cancel.wait_for(|c| *c), if !cancelled => {
                cancelled = true;
                if changed.is_ok() {
                    flight.cancel(Instant::now());
                }
            }
        }
    }
}
