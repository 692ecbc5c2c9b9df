//! mavplan: energy-minimal UAV edge-computing missions, planned and handed to autopilots.
//!
//! # Layout
//! - [`mission`]: mission items (MISSION_ITEM_INT fields) and the mission invariants.
//! - [`cli`]: the command line; the only module that touches files and the terminal.
pub mod cli;
pub mod mission;
