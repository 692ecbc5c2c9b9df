//! mavplan: energy-minimal UAV edge-computing missions, planned and handed to autopilots.
//!
//! # Layout
//! The vocabulary, pure, used by everything else:
//! - [`plane`]: plane geometry on the local frame's east/north metres.
//! - [`airframe`]: the vehicle: propulsion models (the paper's, rotary-wing) and the
//!   acceleration, jerk and rest limits and the tracking margin, with the scenario's
//!   `[vehicle]` table and the autopilots' defaults.
//! - [`geo`]: WGS-84 latitude/longitude ↔ ECEF ↔ the plan's local east/north metres.
//! - [`fence`]: the operating area and keep-out zones, their convex pieces, clearances
//!   and the shortest path around them.
//! - [`scenario`]: scenario TOML files, validated into typed SI values, with the model's
//!   one-line formulas (slot lengths, gains, harvest, computing and offloading energies).
//! - [`system`]: a plan's energies and the independent checker of C1–C11 (MODEL.md, docs/model.md).
//! - [`plan`]: plans and their plan.json form, the contract with the converter.
//! - [`mission`]: mission items (MISSION_ITEM_INT fields) and the mission invariants.
//! - [`geofence`]: fences and rally points on the Earth, as FENCE and RALLY items.
//! - [`reference`](mod@reference): the smooth reference of a plan (a cubic B-spline) for streaming.
//!
//! The work, each part using only the vocabulary:
//! - [`planner`]: P2, P4, Algorithm 1, the joint SCA, the baselines, a certified lower
//!   bound (Clarabel), and [`planner::job`], the default job that runs them together.
//! - [`convert`]: a timed trajectory → waypoints and speed commands, shaped by a kinematic
//!   replay, and [`convert::export()`], every mission file for a plan.
//! - [`formats`]: mission files (mission.json, .waypoints, .plan, GeoJSON) as text.
//! - [`wire`]: the MAVLink vocabulary both sides share: framing, signing, addresses,
//!   modes, the ArduPilot/PX4 spelling of items, the mission protocol's core, and a
//!   UDP/TCP/serial connection with no operation of its own (tokio).
//! - [`link`]: the ground station: the mission protocol's client state machines (sans-IO),
//!   the loop that drives them over a connection, whole operations, and flying a plan.
//! - [`mock`]: the mock autopilot: the protocol's server side and the flying mock's
//!   simulated vehicle (sans-IO), faults, and the loop that runs them on a socket.
//! - [`fly`]: flying a plan on its clock, sans-IO; [`link::flying`] drives it.
//!
//! [`link`] and [`mock`] each use [`wire`] and never each other; tests that pair them
//! live in `src/pairs/` (test-only) and `tests/link/`. `.ci/imports.py` checks that, and
//! that the module graph has no cycle.
//!
//! The command line (`src/main.rs` and `src/cli/`) is the binary's, not the library's: it
//! is the only code that touches files and the terminal.
pub mod airframe;
pub mod convert;
pub mod fence;
pub mod fly;
pub mod formats;
pub mod geo;
pub mod geofence;
pub mod link;
pub mod mission;
pub mod mock;
#[cfg(test)]
mod pairs;
pub mod plan;
pub mod plane;
pub mod planner;
pub mod reference;
pub mod scenario;
pub mod system;
pub mod wire;
