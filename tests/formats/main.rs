//! Mission files as text: golden files, round trips, and what other ground stations write.

#[path = "../common/mod.rs"]
mod common;

mod geojson;
mod plan;
mod wpl;
mod zones;
