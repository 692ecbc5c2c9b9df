//! Handing missions to autopilots over MAVLink: the mission protocol as sans-IO state
//! machines ([`proto`]), the links that carry it ([`transport`]), a mock autopilot
//! ([`mock`]), connection strings ([`address`]), what autopilots do to a mission's
//! spelling ([`autopilot`]) and whole operations with one vehicle ([`session`]).
//!
//! Dependencies point one way: `proto` and `autopilot` use the mission vocabulary only;
//! `transport`, `mock` and `session` add tokio and sockets. Nothing here touches files or the
//! terminal.

pub mod address;
pub mod autopilot;
pub mod mock;
pub mod proto;
pub mod session;
pub mod transport;
