//! The binary end to end: `plan`, `sweep`, `check`, `mission`, `convert`, `fly`, and its
//! exit codes.

#[path = "../common/mod.rs"]
mod common;

mod battery;
mod check;
mod exit;
mod fly;
mod mission;
mod plan;
