//! Handing missions to autopilots over MAVLink: the mission protocol as sans-IO state
//! machines ([`proto`]), the links that carry it ([`transport`]), a mock autopilot
//! ([`mock`]), connection strings ([`address`]) and what autopilots do to a mission's
//! spelling ([`autopilot`]).
//!
//! Dependencies point one way: `proto` and `autopilot` use the mission vocabulary only;
//! `transport` and `mock` add tokio and sockets. Nothing here touches files or the
//! terminal.

pub mod address;
pub mod autopilot;
pub mod mock;
pub mod proto;
pub mod transport;
