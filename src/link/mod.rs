//! The ground station: handing missions to autopilots and flying plans over MAVLink. The
//! mission protocol's client state machines, one per operation, sans-IO ([`client`]); the
//! `select!` loop that drives them over a connection, our HEARTBEAT and finding the
//! target ([`transport`]); whole operations with one vehicle ([`session`]), the fence and
//! rally points among them ([`zones`]); and flying a
//! plan: the flight's commands and telemetry as MAVLink ([`command`], its setpoints in
//! [`setpoint`]), the fence check before a zoned flight ([`fence_check`]) and the loop
//! that drives [`crate::fly`] over a session ([`flying`]).
//!
//! Uses the shared vocabulary of [`crate::wire`] and never the mock autopilot
//! ([`crate::mock`]); tests that pair the two live apart (`src/pairs/`, `tests/link/`).
//! Dependencies point one way: `client`, `command` and `setpoint` are pure (`command` adds the
//! flight's vocabulary); `transport`, `session` and `flying` add tokio and sockets.
//! Nothing here touches files or the terminal.

pub mod client;
pub mod command;
pub mod fence_check;
pub mod flying;
pub mod session;
pub mod setpoint;
pub mod transport;
pub mod zones;
