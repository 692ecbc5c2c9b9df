//! The planner and the model: the paper scenario against independent reference plans, seeded random scenarios, the default job, bad scenarios, the field scenario and the rotary-wing model.

mod random_scenarios;

mod baselines_vehicle;
mod field_scenario;
mod job;
mod limits;
mod paper;
mod plan_vehicle;
mod random;
mod reference;
mod rotary;
mod scenario_errors;
mod scenario_vehicle;
mod system_vehicle;
mod vehicle_support;
mod zones;
