//! The fence check before a zoned flight, over a session: the vehicle's fence downloaded
//! and judged against the plan's ([`crate::fly::fence::judge`]), its parameters read by
//! name (never written), SYS_STATUS's MAV_SYS_STATUS_GEOFENCE watched, and on ArduPilot the
//! fence enabled with MAV_CMD_DO_FENCE_ENABLE (207) when it is configured but off.
//! ArduPilot streams SYS_STATUS only when asked (SRn_EXT_STAT or a message interval), so
//! the check asks for it with MAV_CMD_SET_MESSAGE_INTERVAL until the first one comes.
//!
//! Must not: decide (the judgement is [`crate::fly::fence`]'s) or touch files.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavMessage, MavResult, MavSysStatusSensor};

use crate::fly::fence::{judge, params, FenceRefusal, Verdict};
use crate::fly::params::{Progress, Reads};
use crate::fly::{Command, Stream, Telemetry};
use crate::geofence::Geofence;
use crate::link::command;
use crate::link::session::{Cancel, Session, SessionError};
use crate::mission::Autopilot;

/// How long the check waits for SYS_STATUS and for the fence to come on.
const WAIT: Duration = Duration::from_secs(3);

/// The SYS_STATUS rate asked for on ArduPilot (Hz of vehicle time), and how often the
/// ask is repeated until a SYS_STATUS comes.
const STATUS_HZ: f64 = 2.0;
const STATUS_ASK_EVERY: Duration = Duration::from_secs(1);

/// Why the fence check did not pass.
#[derive(Debug, thiserror::Error)]
pub enum FenceCheckError {
    /// The fence download or the link failed.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The vehicle's fence or its settings do not let the plan fly fenced.
    #[error(transparent)]
    Refused(#[from] FenceRefusal),
}

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceCheck {
    /// The fence was off and MAV_CMD_DO_FENCE_ENABLE turned it on.
    pub enabled_by_us: bool,
}

/// Downloads the vehicle's fence, reads its fence parameters and SYS_STATUS, and judges
/// them against `plan`; enables an ArduPilot fence that is configured but off.
///
/// Fails when the link does, or with the refusal that names what differs or is off.
pub async fn check_fence(
    session: &mut Session,
    plan: &Geofence,
    cancel: &Cancel,
) -> Result<FenceCheck, FenceCheckError> {
    let held = session.download_zones(&mut |_| {}, cancel).await?.fence;
    let autopilot = session.found.autopilot;
    let (values, geofence_on) = read(session, params(autopilot)).await?;
    let values = match values {
        Progress::Read(v) => v,
        Progress::Unanswered { missing, .. } => {
            return Err(FenceRefusal::Unanswered(missing).into())
        }
        Progress::Reading => unreachable!("read() returns a finished read"),
    };
    match judge(autopilot, plan, &held, &values, geofence_on == Some(true))? {
        Verdict::Enabled => Ok(FenceCheck {
            enabled_by_us: false,
        }),
        Verdict::EnableFirst => {
            enable(session).await?;
            Ok(FenceCheck {
                enabled_by_us: true,
            })
        }
    }
}

/// Whether a SYS_STATUS says the geofence is enabled.
fn geofence_enabled(msg: &MavMessage) -> Option<bool> {
    match msg {
        MavMessage::SYS_STATUS(s) => Some(
            s.onboard_control_sensors_enabled
                .contains(MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE),
        ),
        _ => None,
    }
}

/// Reads `names` (asked again as [`Reads`] says) and watches SYS_STATUS meanwhile (for at
/// least [`WAIT`] on ArduPilot, whose check needs it; asked for there with
/// SET_MESSAGE_INTERVAL every [`STATUS_ASK_EVERY`] until one comes).
async fn read(
    session: &mut Session,
    names: &'static [&'static str],
) -> Result<(Progress, Option<bool>), SessionError> {
    let target = session.found.target;
    let autopilot = session.found.autopilot;
    let mut reads = Reads::new(names);
    let mut geofence_on = None;
    let start = Instant::now();
    let mut next_status_ask = start;
    let status = Command::Stream {
        message: Stream::System,
        hz: STATUS_HZ,
    };
    loop {
        let now = Instant::now();
        if autopilot == Some(Autopilot::ArduPilot)
            && geofence_on.is_none()
            && now >= next_status_ask
        {
            if let Some(msg) = command::message(&status, autopilot, target) {
                session
                    .connection
                    .send(Some(target), &msg)
                    .await
                    .map_err(SessionError::from)?;
            }
            next_status_ask = now + STATUS_ASK_EVERY;
        }
        for name in reads.due(now) {
            if let Some(msg) = command::message(&Command::ReadParam { name }, autopilot, target) {
                session
                    .connection
                    .send(Some(target), &msg)
                    .await
                    .map_err(SessionError::from)?;
            }
        }
        let progress = reads.progress(now);
        let need_status =
            autopilot == Some(Autopilot::ArduPilot) && geofence_on.is_none() && now < start + WAIT;
        if progress != Progress::Reading && !need_status {
            return Ok((progress, geofence_on));
        }
        let tick = tokio::time::sleep(Duration::from_millis(100));
        tokio::select! {
            frame = session.connection.recv() => {
                let frame = frame.map_err(SessionError::from)?;
                if frame.from != target {
                    continue;
                }
                geofence_on = geofence_enabled(&frame.msg).or(geofence_on);
                if let Some(Telemetry::Param { name, value }) = command::telemetry(&frame.msg, autopilot) {
                    reads.answer(&name, value);
                }
            }
            _ = tick => {}
        }
    }
}

/// Sends MAV_CMD_DO_FENCE_ENABLE (param1 1) until ACKed, then waits for SYS_STATUS to
/// say the geofence is on.
async fn enable(session: &mut Session) -> Result<(), FenceCheckError> {
    let target = session.found.target;
    let msg = command::command_long(
        target,
        MavCmd::MAV_CMD_DO_FENCE_ENABLE,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let deadline = Instant::now() + WAIT;
    let mut acked = None;
    let mut next_send = Instant::now();
    while Instant::now() < deadline {
        if acked.is_none() && Instant::now() >= next_send {
            session
                .connection
                .send(Some(target), &msg)
                .await
                .map_err(SessionError::from)?;
            next_send = Instant::now() + Duration::from_millis(500);
        }
        let tick = tokio::time::sleep(Duration::from_millis(100));
        tokio::select! {
            frame = session.connection.recv() => {
                let frame = frame.map_err(SessionError::from)?;
                if frame.from != target {
                    continue;
                }
                match &frame.msg {
                    MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_DO_FENCE_ENABLE => {
                        if a.result != MavResult::MAV_RESULT_ACCEPTED {
                            return Err(FenceRefusal::NotEnabled(format!("it answered {:?}", a.result)).into());
                        }
                        acked = Some(a.result);
                    }
                    other if acked.is_some() && geofence_enabled(other) == Some(true) => return Ok(()),
                    _ => {}
                }
            }
            _ = tick => {}
        }
    }
    Err(FenceRefusal::NotEnabled(match acked {
        None => "no COMMAND_ACK".into(),
        Some(_) => "SYS_STATUS still says the geofence is off".into(),
    })
    .into())
}
