//! mavplan: energy-minimal UAV edge-computing missions, planned and handed to autopilots.
//!
//! # Layout
//! - [`mission`]: mission items (MISSION_ITEM_INT fields) and the mission invariants.
//! - [`formats`]: mission files (mission.json, .waypoints, .plan, GeoJSON) as text.
//! - [`link`]: the MAVLink mission protocol (sans-IO core), UDP/TCP/serial transport, mock autopilot.
//! - [`cli`]: the command line; the only module that touches files and the terminal.
pub mod cli;
pub mod formats;
pub mod link;
pub mod mission;
