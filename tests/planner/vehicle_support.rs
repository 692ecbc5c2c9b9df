//! Scenarios with a `[vehicle]` table over the paper's users, for the vehicle tests.

use mavplan::scenario::{Scenario, PAPER_TOML as PAPER};
use mavplan::system::Allocation;

/// Table I's weight of 20 N as a mass, kg.
pub const TABLE_I_MASS_KG: &str = "2.0394324";

/// 2.5 m/s², at rest at both ends.
pub const REST_TO_REST: [&str; 3] = [
    "max_acceleration_mps2 = 2.5",
    "start_at_rest = true",
    "end_at_rest = true",
];

/// The paper scenario's text with horizon `duration` s, mass `mass_kg` (the paper's when
/// `None`) and a `[vehicle]` table of these lines.
pub fn with_vehicle(duration: &str, mass_kg: Option<&str>, lines: &[&str]) -> String {
    let text = format!("{PAPER}\n[vehicle]\n{}\n", lines.join("\n")).replacen(
        "duration_s = 2.0",
        &format!("duration_s = {duration}"),
        1,
    );
    match mass_kg {
        Some(m) => text.replacen("mass_kg = 9.65", &format!("mass_kg = {m}"), 1),
        None => text,
    }
}

/// The scenario of [`with_vehicle`], which must be valid.
pub fn vehicle_scenario(duration: &str, mass_kg: Option<&str>, lines: &[&str]) -> Scenario {
    let text = with_vehicle(duration, mass_kg, lines);
    Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{e}"))
}

/// Table I's 20 N quadrotor over the paper's users: `model = "rotary"` and these lines.
pub fn rotary(duration: &str, lines: &[&str]) -> Scenario {
    let all: Vec<&str> = std::iter::once("model = \"rotary\"")
        .chain(lines.iter().copied())
        .collect();
    vehicle_scenario(duration, Some(TABLE_I_MASS_KG), &all)
}

/// An all-zero allocation of the scenario's shape (energies of the trajectory, C6, C7,
/// C9 and C10 do not depend on it).
pub fn zero_allocation(s: &Scenario) -> Allocation {
    let (k, n) = (s.user_count(), s.slots);
    Allocation {
        offload_bits: vec![vec![0.0; n]; k],
        user_cpu_hz: vec![vec![0.0; n]; k],
        uav_cpu_hz: vec![0.0; n],
    }
}
