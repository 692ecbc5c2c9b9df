//! The converter: a timed trajectory becomes a mission autopilots fly on time.
pub mod fidelity;
