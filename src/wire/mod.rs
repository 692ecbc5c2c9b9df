//! The vocabulary both sides of MAVLink share: connection strings ([`address`]), framing
//! over the crate's raw frames ([`frame`]) and signing ([`signing`]), flight modes as
//! autopilots number them ([`mode`]), what ArduPilot and PX4 do to a mission's spelling
//! ([`spelling`]), the mission protocol's core (peers, errors, settings: [`protocol`]),
//! what they do to fence and rally items ([`zones`]), ArduCopter 4.7's renamed parameters
//! ([`renamed`]), and a socket connection with no
//! operation of its own ([`connection`]).
//!
//! The ground station ([`crate::link`]) and the mock autopilot ([`crate::mock`]) each use
//! this and never each other. Dependencies point one way: everything here but
//! `connection` is pure and uses the mission vocabulary only; `connection` adds tokio and
//! sockets. Nothing here touches files or the terminal.

pub mod address;
pub mod connection;
pub mod frame;
pub mod mode;
pub mod protocol;
pub mod renamed;
pub mod signing;
pub mod spelling;
pub mod zones;
