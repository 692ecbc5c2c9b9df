//! Handing missions to autopilots over MAVLink: the mission protocol as sans-IO state
//! machines ([`proto`]), MAVLink framing ([`frame`]), the connections that carry it
//! ([`transport`]), link faults as data ([`faults`]), a mock autopilot ([`mock`]),
//! connection strings ([`address`]), what autopilots do to a mission's spelling
//! ([`autopilot`]), whole operations with one vehicle ([`session`]) and the flying mock's
//! simulated vehicle ([`sim_vehicle`]).
//!
//! Dependencies point one way: `proto`, `frame`, `faults` and `autopilot` use the mission
//! vocabulary only (`sim_vehicle` adds the converter's vehicle model); `transport`, `mock` and `session` add tokio and sockets. Nothing here
//! touches files or the terminal.

pub mod address;
pub mod autopilot;
pub mod faults;
pub mod frame;
pub mod mock;
pub mod proto;
pub mod session;
pub mod signing;
pub mod sim_vehicle;
pub mod transport;
