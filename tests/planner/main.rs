//! The planner and the model: the paper scenario against independent reference plans, seeded random scenarios, the default job, bad scenarios and the field scenario.

mod random_scenarios;

mod baselines_vehicle;
mod field_scenario;
mod job;
mod paper;
mod plan_vehicle;
mod random;
mod reference;
mod scenario_errors;
mod scenario_vehicle;
mod system_vehicle;
mod vehicle_support;
