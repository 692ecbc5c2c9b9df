//! The mock autopilot: [`proto::server::Server`](super::proto::server::Server) on a
//! real UDP socket, with seeded fault injection, startable in-process on port 0.
//!
//! Behaves like ArduCopter 4.7 by default: seq 0 is home (returned in frame 0, AMSL),
//! frames rewritten on download (6→3, DO_* and RTL → 0), requests with MISSION_REQUEST
//! (id 40), re-requests every second, gives up 8 s after the last item with
//! OPERATION_CANCELLED, answers an item ahead of its expected seq with INVALID_SEQUENCE and
//! goes on, restarts at seq 0 on a repeated MISSION_COUNT, sends no opaque_id, answers a
//! repeated last item after its ACK with MAV_MISSION_ERROR, and overwrites its mission in
//! place. With `px4` it behaves like PX4 instead (see the server module). Faults: loss,
//! duplication and reordering in each direction, drawn from one seeded RNG; a fixed delay
//! on what it sends. Owns: the socket loop and the faults; reports mission changes on a
//! watch channel (the CLI's `--dump` writes them). Must not: decide protocol answers (the
//! server does), touch files or print.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::common::MavMissionType;
use mavlink::MavlinkVersion;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;

use super::address::Address;
use super::proto::server::{Config, Out, Server};
use super::proto::wire::Frame;
use super::transport::{Link, TransportError};
use crate::mission::MissionItem;

/// How long a reordered message is held back, so later ones overtake it.
const REORDER_HOLD: Duration = Duration::from_millis(15);

/// Faults injected on the mock's socket.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faults {
    /// Probability each message is lost, in each direction.
    pub loss: f64,
    /// Probability each message is delivered twice, in each direction.
    pub duplicate: f64,
    /// Probability each message is held back and overtaken, in each direction.
    pub reorder: f64,
    /// Fixed delay added to everything the mock sends.
    pub delay: Duration,
    /// RNG seed: the same seed gives the same fault draws.
    pub seed: u64,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            loss: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            delay: Duration::ZERO,
            seed: 1,
        }
    }
}

/// A fault probability outside 0..=1.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} is {value}, expected a fraction between 0 and 1")]
pub struct FaultError {
    pub name: &'static str,
    pub value: f64,
}

impl Faults {
    /// Checks every probability is a fraction.
    pub fn check(&self) -> Result<(), FaultError> {
        for (name, value) in [
            ("--loss", self.loss),
            ("--duplicate", self.duplicate),
            ("--reorder", self.reorder),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(FaultError { name, value });
            }
        }
        Ok(())
    }
}

/// Everything the mock needs.
#[derive(Debug, Clone)]
pub struct MockConfig {
    /// Where to listen (`udpin:127.0.0.1:0` for an ephemeral port).
    pub listen: Address,
    pub autopilot: Config,
    /// Framing it speaks (and the only one it understands: a MAVLink 1 autopilot drops
    /// MAVLink 2 frames).
    pub version: MavlinkVersion,
    pub faults: Faults,
}

/// Why the mock could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum MockError {
    #[error(transparent)]
    Fault(#[from] FaultError),
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// A running mock: its address, its state, and a way to stop it.
pub struct MockHandle {
    addr: SocketAddr,
    state: Arc<Mutex<Server>>,
    changes: watch::Receiver<Vec<MissionItem>>,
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
        lock(&self.state).mission(mission_type)
    }

    /// The stored mission (as a download returns it) after each completed change: an
    /// upload, a clear, or an upload that failed half-way (ArduPilot keeps the mix).
    pub fn changes(&self) -> watch::Receiver<Vec<MissionItem>> {
        self.changes.clone()
    }

    /// Stops the mock and returns how its loop ended.
    pub async fn stop(mut self) -> Result<(), MockError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        match self.task.await {
            Ok(result) => result,
            Err(join) => Err(MockError::Transport(TransportError::Io(
                std::io::Error::other(join.to_string()),
            ))),
        }
    }

    /// Runs until the mock's loop ends (an I/O error) or `stop` completes.
    pub async fn run_until(
        mut self,
        stop: impl std::future::Future<Output = ()>,
    ) -> Result<(), MockError> {
        tokio::select! {
            _ = stop => self.stop().await,
            result = &mut self.task => match result {
                Ok(r) => r,
                Err(join) => Err(MockError::Transport(TransportError::Io(std::io::Error::other(join.to_string())))),
            },
        }
    }
}

fn lock(state: &Mutex<Server>) -> std::sync::MutexGuard<'_, Server> {
    // The state is plain data; a panic elsewhere cannot leave it half-updated in a way
    // that matters to a mock, so a poisoned lock is still usable.
    state.lock().unwrap_or_else(|p| p.into_inner())
}

/// Starts the mock on its own tokio task.
pub async fn start(config: MockConfig) -> Result<MockHandle, MockError> {
    config.faults.check()?;
    let mut link = Link::open(&config.listen, config.autopilot.me).await?;
    link.set_version(config.version);
    let addr = link
        .local_addr()
        .ok_or_else(|| TransportError::Io(std::io::Error::other("the mock listens on UDP only")))?;
    let state = Arc::new(Mutex::new(Server::new(
        config.autopilot.clone(),
        Instant::now(),
    )));
    let (stop_tx, stop_rx) = oneshot::channel();
    let (changes_tx, changes) = watch::channel(Vec::new());
    let task = tokio::spawn(run(link, state.clone(), config, changes_tx, stop_rx));
    Ok(MockHandle {
        addr,
        state,
        changes,
        stop: Some(stop_tx),
        task,
    })
}

/// Messages waiting for their time, in due order (ties by arrival).
struct DelayLine<T> {
    queue: BTreeMap<(Instant, u64), T>,
    counter: u64,
}

impl<T> DelayLine<T> {
    fn new() -> Self {
        Self {
            queue: BTreeMap::new(),
            counter: 0,
        }
    }

    fn push(&mut self, due: Instant, item: T) {
        self.counter += 1;
        self.queue.insert((due, self.counter), item);
    }

    fn next_due(&self) -> Option<Instant> {
        self.queue.keys().next().map(|(t, _)| *t)
    }

    fn pop_due(&mut self, now: Instant) -> Option<T> {
        let key = *self.queue.keys().next()?;
        if key.0 > now {
            return None;
        }
        self.queue.remove(&key)
    }
}

/// Draws the faults for one message and queues its copies.
fn inject<T: Clone>(
    line: &mut DelayLine<T>,
    rng: &mut SmallRng,
    faults: &Faults,
    delay: Duration,
    now: Instant,
    item: T,
) {
    if faults.loss > 0.0 && rng.random_bool(faults.loss) {
        return;
    }
    let copies = if faults.duplicate > 0.0 && rng.random_bool(faults.duplicate) {
        2
    } else {
        1
    };
    for _ in 0..copies {
        let hold = if faults.reorder > 0.0 && rng.random_bool(faults.reorder) {
            REORDER_HOLD
        } else {
            Duration::ZERO
        };
        line.push(now + delay + hold, item.clone());
    }
}

async fn run(
    mut link: Link,
    state: Arc<Mutex<Server>>,
    config: MockConfig,
    changes: watch::Sender<Vec<MissionItem>>,
    mut stop: oneshot::Receiver<()>,
) -> Result<(), MockError> {
    let faults = config.faults;
    let mut rng = SmallRng::seed_from_u64(faults.seed);
    let mut incoming: DelayLine<Frame> = DelayLine::new();
    let mut outgoing: DelayLine<Out> = DelayLine::new();
    loop {
        let now = Instant::now();
        let (deadline, changed) = {
            let mut ap = lock(&state);
            while let Some(frame) = incoming.pop_due(now) {
                ap.handle_message(frame.from, &frame.msg, now);
            }
            ap.handle_timeout(now);
            while let Some(out) = ap.poll_transmit() {
                inject(&mut outgoing, &mut rng, &faults, faults.delay, now, out);
            }
            let changed = !ap.is_receiving() && ap.take_changed();
            let dump = changed.then(|| ap.mission(MavMissionType::MAV_MISSION_TYPE_MISSION));
            (ap.deadline(), dump)
        };
        if let Some(items) = changed {
            changes.send_replace(items);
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
                inject(&mut incoming, &mut rng, &faults, Duration::ZERO, Instant::now(), frame);
            }
            _ = tokio::time::sleep_until(tokio::time::Instant::from_std(wake)) => {}
            _ = &mut stop => return Ok(()),
        }
    }
}
