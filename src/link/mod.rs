//! Handing missions to autopilots over MAVLink: the mission protocol as sans-IO state
//! machines ([`proto`]), MAVLink framing ([`frame`]), the connections that carry it
//! ([`transport`]), link faults as data ([`faults`]), a mock autopilot ([`mock`]),
//! connection strings ([`address`]), what autopilots do to a mission's spelling
//! ([`autopilot`]), flight modes as autopilots number them ([`mode`]), whole operations with one vehicle ([`session`]), the flying mock's
//! simulated vehicle ([`sim_vehicle`]), and flying a plan: the flight's commands and
//! telemetry as MAVLink ([`command`]) and the loop that drives [`crate::fly`] over a
//! session ([`flying`]).
//!
//! Dependencies point one way: `proto`, `frame`, `faults`, `autopilot` and `mode` use the
//! mission vocabulary only (`sim_vehicle` adds the converter's vehicle model, `command` the
//! flight's vocabulary); `transport`, `mock`, `session` and `flying` add tokio and
//! sockets. Nothing here
//! touches files or the terminal.

pub mod address;
pub mod autopilot;
pub mod command;
pub mod faults;
pub mod flying;
pub mod frame;
pub mod mock;
pub mod mode;
pub mod proto;
pub mod session;
pub mod signing;
pub mod sim_vehicle;
pub mod transport;
