//! mavplan: energy-minimal UAV edge-computing missions, planned and handed to autopilots.
//!
//! # Layout
//! - [`mission`]: mission items (MISSION_ITEM_INT fields) and the mission invariants.
//! - [`plane`]: plane geometry on the local frame's east/north metres.
//! - [`geo`]: WGS-84 latitude/longitude ↔ ECEF ↔ the plan's local east/north metres.
//! - [`convert`]: timed trajectory → waypoints and speed commands, shaped by a kinematic replay.
//! - [`formats`]: mission files (mission.json, .waypoints, .plan, GeoJSON) as text.
//! - [`link`]: the MAVLink mission protocol (sans-IO core), UDP/TCP/serial transport, mock autopilot.
//! - [`scenario`]: scenario TOML files, validated into typed SI values.
//! - [`system`]: the paper's system model and the independent checker of C1–C8.
//! - [`planner`]: P2, P4, Algorithm 1, the joint SCA, the baselines and a certified
//!   lower bound, solved with Clarabel; uses only the vocabulary above.
//! - [`plan`]: plans and their plan.json form, the contract with the converter.
//!
//! The command line (`src/main.rs` and `src/cli/`) is the binary's, not the library's: it
//! is the only code that touches files and the terminal.
pub mod convert;
pub mod formats;
pub mod geo;
pub mod link;
pub mod mission;
pub mod plan;
pub mod plane;
pub mod planner;
pub mod scenario;
pub mod system;
