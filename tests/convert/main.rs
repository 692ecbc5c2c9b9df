//! The converter: missions from hand-made and planned trajectories, their replayed fidelity, and the geodetic frame.

#[path = "../common/mod.rs"]
mod common;

mod at_rest;
mod fence;
mod fidelity;
mod field;
mod flight;
mod geo;
mod mission;
mod open_loop;
