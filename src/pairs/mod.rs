//! Test-only: the ground station ([`crate::link`]) paired with the mock autopilot
//! ([`crate::mock`]) on simulated time, in memory. Neither side imports the other; only
//! these tests (and the real-socket ones in `tests/link/`) put them together.
//!
//! [`sim`] joins a protocol client and the server by a faulty in-memory link;
//! `protocol` and `download` are the property tests of the mission transfer over it;
//! `flying` flies plans against the simulated vehicle (`follow` streaming them; `breach`
//! recording its fence's breaches), `battery` meters its battery
//! through each way it can be reported, `limits` checks plans against its parameters,
//! `clock` times departures from rest, `band` and `px4_records` hold the mock against
//! the SITL records; `sim_vehicle` drives the simulated vehicle with the flight's commands.

mod ad8b782;
mod band;
mod battery;
mod breach;
mod clock;
mod download;
mod failures;
mod flying;
mod follow;
mod limits;
mod protocol;
mod px4_records;
pub mod sim;
mod sim_vehicle;
mod zones;
