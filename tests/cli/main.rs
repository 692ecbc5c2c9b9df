//! The binary end to end: `plan`, `sweep`, `check`, `mission`, `convert`, and its exit codes.

#[path = "../common/mod.rs"]
mod common;

mod check;
mod exit;
mod mission;
mod plan;
