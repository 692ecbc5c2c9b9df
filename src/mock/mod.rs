//! The mock autopilot, the vehicle side of the wire: the mission protocol's server
//! ([`server`], sans-IO), the flying mock's simulated vehicle ([`sim_vehicle`], sans-IO),
//! link faults as data ([`faults`]), and here the loop that runs them on a real UDP
//! socket, with seeded fault injection, startable in-process on port 0. Uses the shared
//! vocabulary of [`crate::wire`] and never the ground station ([`crate::link`]).
//!
//! Behaves like ArduCopter 4.7 by default: seq 0 is home (returned in frame 0, AMSL),
//! frames rewritten on download (6→3, DO_* and RTL → 0), requests with MISSION_REQUEST
//! (id 40), re-requests every second, gives up 8 s after the last item with
//! OPERATION_CANCELLED, answers an item ahead of its expected seq with INVALID_SEQUENCE and
//! goes on, restarts at seq 0 on a repeated MISSION_COUNT, sends no opaque_id, answers a
//! repeated last item after its ACK with MAV_MISSION_ERROR, and overwrites its mission in
//! place. With [`Autopilot::Px4`](crate::mission::Autopilot::Px4) it behaves like PX4
//! instead (see the server module). Faults ([`Faults`], as the protocol tests' simulated
//! link has them): loss, duplication and reordering in each direction, drawn from one
//! seeded RNG; a fixed delay on what it sends. Signing as ArduPilot does it: with a key it
//! signs everything and answers only frames signed with that key (counting the rest by
//! reason); without one it takes SETUP_SIGNING (unless told not to) and from then on
//! requires that key; SETUP_SIGNING with the all-zero key, signed with the key in use,
//! turns signing off. Flying ([`MockConfig::fly`]), it also runs a
//! [`SimVehicle`] on a simulated clock [`Flying::time_scale`] times the wall clock's pace:
//! the server hands it each mission and fence stored, it answers the commands and position targets,
//! and the server's HEARTBEAT and MISSION_CURRENT (once a simulated second) say its mode,
//! state and current item; the mission protocol's own timers stay on the wall clock.
//! Owns: the socket loop, the faults, the link's signing and the simulated clock; reports
//! mission changes and signing drops on watch channels (the CLI's `--dump` writes the
//! missions). Must not: decide protocol answers or how the vehicle flies (the server and
//! the vehicle do), touch files or print.

#[cfg(test)]
mod conformance;
pub mod faults;
pub mod server;
pub mod sim_vehicle;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavMessage, MavMissionType, SETUP_SIGNING_DATA};
use mavlink::MavlinkVersion;
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;

use crate::mission::MissionItem;
use crate::mock::faults::{DelayLine, FaultError, Faults, Injector};
use crate::mock::server::{Config, Out, Server};
use crate::mock::sim_vehicle::{SimConfig, SimVehicle};
use crate::wire::address::Address;
use crate::wire::connection::{ClockLeases, Connection, Signing, TransportError};
use crate::wire::frame::Frame;
use crate::wire::signing::{Drops, SecretKey};

/// Everything the mock needs.
#[derive(Debug, Clone)]
pub struct MockConfig {
    /// Where to listen (`udpin:127.0.0.1:0` for an ephemeral port).
    pub listen: Address,
    /// How the autopilot behaves.
    pub autopilot: Config,
    /// Framing it speaks (and the only one it understands: a MAVLink 1 autopilot drops
    /// MAVLink 2 frames).
    pub version: MavlinkVersion,
    /// Faults injected on the socket.
    pub faults: Faults,
    /// The signing key it starts with (`None`: unsigned until a SETUP_SIGNING).
    pub signing: Option<SecretKey>,
    /// The signing link id of what it sends.
    pub signing_link_id: u8,
    /// Whether it takes SETUP_SIGNING on an unsigned link (ArduPilot does).
    pub setup_signing: bool,
    /// Fly a simulated vehicle (`None`: a parked autopilot that only stores missions).
    pub fly: Option<Flying>,
}

/// The flying mock's vehicle and its clock.
#[derive(Debug, Clone, PartialEq)]
pub struct Flying {
    /// The vehicle (its autopilot, system and home should be the server's).
    pub vehicle: SimConfig,
    /// Simulated seconds per wall-clock second (1: real time).
    pub time_scale: f64,
}

/// The simulated clock: `scale` times the wall clock's pace since `start`.
#[derive(Debug, Clone, Copy)]
struct SimClock {
    start: Instant,
    scale: f64,
}

impl SimClock {
    fn sim(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.start)
            .mul_f64(self.scale)
    }

    /// The wall-clock instant at simulated time `at` (a microsecond late, so the
    /// simulated time read then has surely reached it).
    fn wall(&self, at: Duration) -> Instant {
        self.start + at.div_f64(self.scale) + Duration::from_micros(1)
    }
}

/// The autopilot the loop runs: the server and, flying, the vehicle.
struct State {
    server: Server,
    vehicle: Option<SimVehicle>,
}

/// Why the mock could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum MockError {
    /// A fault probability is not a fraction.
    #[error(transparent)]
    Fault(#[from] FaultError),
    /// The socket failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The address is not one the mock can listen on (it listens on UDP only).
    #[error("the mock listens on UDP only, not on {0}")]
    NotUdp(Address),
    /// The mock's task panicked or was cancelled.
    #[error("the mock's task ended abnormally: {0}")]
    Task(#[from] tokio::task::JoinError),
    /// The time scale is not a positive number.
    #[error("the time scale is {0}, expected a positive number")]
    TimeScale(f64),
}

/// A running mock: its address, its state, and a way to stop it.
pub struct MockHandle {
    addr: SocketAddr,
    state: Arc<Mutex<State>>,
    changes: watch::Receiver<Vec<MissionItem>>,
    drops: watch::Receiver<Drops>,
    stop: Option<oneshot::Sender<()>>,
    task: JoinHandle<Result<(), MockError>>,
}

impl MockHandle {
    /// The UDP address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The stored mission of `mission_type`, as a download would return it.
    pub fn mission(&self, mission_type: MavMissionType) -> Vec<MissionItem> {
        lock(&self.state).server.mission(mission_type)
    }

    /// The simulated vehicle as it is now (`None` unless flying).
    pub fn vehicle(&self) -> Option<SimVehicle> {
        lock(&self.state).vehicle.clone()
    }

    /// The stored mission (as a download returns it) after each completed change: an
    /// upload, a clear, or an upload that failed half-way (ArduPilot keeps the mix).
    pub fn changes(&self) -> watch::Receiver<Vec<MissionItem>> {
        self.changes.clone()
    }

    /// Frames dropped by signing so far (since the key now in use was set), by reason.
    pub fn drops(&self) -> Drops {
        *self.drops.borrow()
    }

    /// The drops of [`MockHandle::drops`] as they change, readable after the mock stops.
    pub fn watch_drops(&self) -> watch::Receiver<Drops> {
        self.drops.clone()
    }

    /// Stops the mock and returns how its loop ended.
    ///
    /// Fails when the loop had failed (its socket) or its task ended abnormally.
    pub async fn stop(mut self) -> Result<(), MockError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task.await?
    }

    /// Runs until the mock's loop ends (an I/O error) or `stop` completes.
    pub async fn run_until(
        mut self,
        stop: impl std::future::Future<Output = ()>,
    ) -> Result<(), MockError> {
        tokio::select! {
            _ = stop => self.stop().await,
            result = &mut self.task => result?,
        }
    }
}

fn lock(state: &Mutex<State>) -> std::sync::MutexGuard<'_, State> {
    // The state is plain data; a panic elsewhere cannot leave it half-updated in a way
    // that matters to a mock, so a poisoned lock is still usable.
    state.lock().unwrap_or_else(|p| p.into_inner())
}

/// Starts the mock on its own tokio task.
///
/// Fails when a fault probability is not a fraction, the time scale is not positive, the
/// address is not UDP, or the socket cannot be bound.
pub async fn start(mut config: MockConfig) -> Result<MockHandle, MockError> {
    config.faults.check()?;
    if let Some(fly) = &config.fly {
        if !(fly.time_scale.is_finite() && fly.time_scale > 0.0) {
            return Err(MockError::TimeScale(fly.time_scale));
        }
        // HEARTBEAT and MISSION_CURRENT once a simulated second, as the vehicle's own.
        config.autopilot.stream_period = config.autopilot.stream_period.div_f64(fly.time_scale);
    }
    let mut link = Connection::open(&config.listen, config.autopilot.me).await?;
    link.set_version(config.version);
    let link_id = config.signing_link_id;
    link.set_signing(config.signing.clone().map(|key| signing(key, link_id, 0)));
    let addr = link
        .local_addr()
        .ok_or_else(|| MockError::NotUdp(config.listen.clone()))?;
    let state = Arc::new(Mutex::new(State {
        server: Server::new(config.autopilot.clone(), Instant::now()),
        vehicle: config
            .fly
            .as_ref()
            .map(|f| SimVehicle::new(f.vehicle.clone())),
    }));
    let (stop_tx, stop_rx) = oneshot::channel();
    let (changes_tx, changes) = watch::channel(Vec::new());
    let (drops_tx, drops) = watch::channel(Drops::default());
    let watches = Watches {
        changes: changes_tx,
        drops: drops_tx,
    };
    let task = tokio::spawn(run(link, state.clone(), config, watches, stop_rx));
    Ok(MockHandle {
        addr,
        state,
        changes,
        drops,
        stop: Some(stop_tx),
        task,
    })
}

/// The autopilot's signing with `key` on `link_id`: timestamps from its clock, none below
/// `floor`.
fn signing(key: SecretKey, link_id: u8, floor: u64) -> Signing {
    Signing::new(key, link_id, Box::new(ClockLeases), floor)
}

/// Takes SETUP_SIGNING as ArduPilot does on a non-USB port: when the link has no key (and
/// `config.setup_signing` allows it), or when it came signed with the key in use (only
/// such frames reach here then). The all-zero key turns signing off.
fn setup_signing(link: &mut Connection, setup: &SETUP_SIGNING_DATA, config: &MockConfig) {
    if link.signing_key().is_none() && !config.setup_signing {
        tracing::info!("SETUP_SIGNING refused (--no-setup-signing)");
        return;
    }
    let key = SecretKey::new(setup.secret_key);
    if key == SecretKey::DISABLED {
        tracing::info!("signing turned off by SETUP_SIGNING");
        link.set_signing(None);
    } else {
        tracing::info!(key = ?key, "signing key set by SETUP_SIGNING");
        link.set_signing(Some(signing(
            key,
            config.signing_link_id,
            setup.initial_timestamp,
        )));
    }
}

/// What the mock reports while it runs.
struct Watches {
    changes: watch::Sender<Vec<MissionItem>>,
    drops: watch::Sender<Drops>,
}

async fn run(
    mut link: Connection,
    state: Arc<Mutex<State>>,
    config: MockConfig,
    watches: Watches,
    mut stop: oneshot::Receiver<()>,
) -> Result<(), MockError> {
    let delay = config.faults.delay;
    let mut faults = Injector::new(config.faults);
    let mut incoming: DelayLine<Frame> = DelayLine::default();
    let mut outgoing: DelayLine<Out> = DelayLine::default();
    let clock = SimClock {
        start: Instant::now(),
        scale: config.fly.as_ref().map_or(1.0, |f| f.time_scale),
    };
    loop {
        // Rejected frames never come out of `recv`: the count is fresh at least once a
        // second (the heartbeat wakes the loop).
        let drops = link.drops().unwrap_or_default();
        watches
            .drops
            .send_if_modified(|d| std::mem::replace(d, drops) != drops);
        let now = Instant::now();
        let (deadline, changed) = {
            let mut guard = lock(&state);
            let State {
                server: ap,
                vehicle,
            } = &mut *guard;
            let sim_now = clock.sim(now);
            let current_before = ap.current_seq();
            while let Some(frame) = incoming.pop_due(now) {
                ap.handle_message(frame.from, &frame.msg, now);
                if let Some(v) = vehicle.as_mut() {
                    v.handle_message(frame.from, &frame.msg, sim_now);
                }
            }
            let changed = !ap.is_receiving() && ap.take_changed();
            let mut vehicle_wake = None;
            if let Some(v) = vehicle.as_mut() {
                if changed {
                    v.set_mission(ap.uploaded(MavMissionType::MAV_MISSION_TYPE_MISSION));
                    v.set_fence(ap.uploaded(MavMissionType::MAV_MISSION_TYPE_FENCE));
                    ap.set_home(v.home());
                } else if ap.current_seq() != current_before {
                    v.set_current(ap.current_seq());
                }
                v.advance_to(sim_now);
                ap.set_current_seq(v.current_seq());
                ap.set_status(v.status());
                while let Some(out) = v.poll_transmit() {
                    faults.inject(&mut outgoing, delay, now, out);
                }
                vehicle_wake = Some(clock.wall(v.deadline()));
            }
            ap.handle_timeout(now);
            while let Some(out) = ap.poll_transmit() {
                faults.inject(&mut outgoing, delay, now, out);
            }
            let dump = changed.then(|| ap.mission(MavMissionType::MAV_MISSION_TYPE_MISSION));
            let deadline = vehicle_wake.map_or(ap.deadline(), |w| w.min(ap.deadline()));
            (deadline, dump)
        };
        if let Some(items) = changed {
            watches.changes.send_replace(items);
        }
        while let Some(out) = outgoing.pop_due(now) {
            link.send(out.to, &out.msg).await?;
        }
        let wake = [Some(deadline), incoming.next_due(), outgoing.next_due()]
            .into_iter()
            .flatten()
            .min()
            .unwrap_or(deadline);
        tokio::select! {
            frame = link.recv() => {
                let frame = frame?;
                if frame.version != config.version {
                    tracing::debug!(version = ?frame.version, "frame in the other MAVLink version, dropped");
                    continue;
                }
                if let MavMessage::SETUP_SIGNING(setup) = &frame.msg {
                    if config.autopilot.me.is_addressed_by(&frame.msg) {
                        setup_signing(&mut link, setup, &config);
                    }
                    continue;
                }
                faults.inject(&mut incoming, Duration::ZERO, Instant::now(), frame);
            }
            _ = tokio::time::sleep_until(tokio::time::Instant::from_std(wake)) => {}
            _ = &mut stop => return Ok(()),
        }
    }
}
