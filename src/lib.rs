//! mavplan: energy-minimal UAV edge-computing missions, planned and handed to autopilots.
//!
//! # Layout
//! - [`mission`]: mission items (MISSION_ITEM_INT fields) and the mission invariants.
//! - [`geo`]: WGS-84 latitude/longitude ↔ ECEF ↔ the plan's local east/north metres.
//! - [`formats`]: mission files (mission.json, .waypoints, .plan, GeoJSON) as text.
//! - [`cli`]: the command line; the only module that touches files and the terminal.
pub mod cli;
pub mod formats;
pub mod geo;
pub mod mission;
