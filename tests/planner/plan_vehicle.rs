//! plan.json version 2 (and 3, which adds optional keys): the `vehicle` and `dynamics` objects for a scenario with a
//! `[vehicle]` table, nothing new without one, version 1 still read, and the schema.

use mavplan::plan::{self, PlanFile, SCHEMA_VERSION};
use mavplan::scenario::Scenario;
use mavplan::system;

use super::vehicle_support::{rotary, vehicle_scenario, zero_allocation, REST_TO_REST};
use serde_json::Value;

/// The paper's users with Table I's 20 N quadrotor, from rest to rest at 2.5 m/s² in 4 s.
fn rotary_4s() -> Scenario {
    rotary("4.0", &REST_TO_REST)
}

/// The straight line at constant speed and an allocation of the right shape.
fn line_plan(s: &Scenario) -> PlanFile {
    let n = s.slots;
    let q: Vec<[f64; 2]> = (0..=n).map(|i| [10.0 * i as f64 / n as f64, 0.0]).collect();
    PlanFile::new(s, "joint", &q, &zero_allocation(s)).unwrap()
}

fn schema_errors(plan: &Value) -> Vec<String> {
    let schema: Value =
        serde_json::from_str(include_str!("../../schema/plan.schema.json")).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    validator.iter_errors(plan).map(|e| e.to_string()).collect()
}

#[test]
fn a_paper_plan_has_only_the_keys_of_version_1() {
    let file = line_plan(&Scenario::paper());
    let v = serde_json::to_value(&file).unwrap();
    assert_eq!(v["schema_version"], 3);
    assert_eq!(SCHEMA_VERSION, 3);
    for key in ["vehicle", "dynamics", "battery", "fence"] {
        assert!(v.get(key).is_none(), "{key} in {v}");
    }
    assert!(v["scenario"].get("vehicle").is_none());
    assert_eq!(v["violations"].as_object().unwrap().len(), 8);
    assert!(schema_errors(&v).is_empty(), "{:?}", schema_errors(&v));
}

#[test]
fn versions_1_and_2_are_still_read_and_others_are_named() {
    let text = plan::write_plan_json(&line_plan(&Scenario::paper()));
    for old in [1, 2] {
        let older = text.replacen(
            "\"schema_version\": 3",
            &format!("\"schema_version\": {old}"),
            1,
        );
        assert_ne!(older, text);
        let loaded = plan::parse_plan_json(&older).unwrap();
        assert_eq!(loaded.scenario, Scenario::paper());
    }
    let v4 = text.replacen("\"schema_version\": 3", "\"schema_version\": 4", 1);
    let e = plan::parse_plan_json(&v4).unwrap_err().to_string();
    assert!(e.contains("schema_version") && e.contains("found 4"), "{e}");
}

#[test]
fn a_rotary_plan_records_its_vehicle_and_how_it_flies() {
    let s = rotary_4s();
    let file = line_plan(&s);
    let v = serde_json::to_value(&file).unwrap();
    assert!(schema_errors(&v).is_empty(), "{:?}", schema_errors(&v));
    // The scenario echo is the table as written; `vehicle` is resolved.
    assert_eq!(v["scenario"]["vehicle"].as_object().unwrap().len(), 4);
    let vehicle = &v["vehicle"];
    assert_eq!(vehicle["model"], "rotary");
    assert_eq!(vehicle["rotary_wing"]["rotor_radius_m"], 0.4);
    assert_eq!(vehicle["rotary_wing"]["induced_power_correction"], 0.1);
    assert!((vehicle["rotary_wing"]["weight_n"].as_f64().unwrap() - 20.0).abs() < 1e-6);
    let derived = &vehicle["derived"];
    for (key, expected) in [
        ("blade_profile_power_w", 79.856),
        ("induced_power_w", 88.628),
        ("tip_speed_mps", 120.0),
        ("mean_induced_velocity_mps", 4.029),
        // Vmax = 10 m/s is below the unconstrained 10.21 m/s: the least power is P(10).
        ("min_power_speed_mps", 10.0),
        ("min_power_w", 126.02),
    ] {
        let found = derived[key].as_f64().unwrap();
        assert!((found - expected).abs() < 5e-3, "{key}: {found}");
    }
    assert_eq!(vehicle["max_acceleration_mps2"], 2.5);
    assert_eq!(vehicle["start_at_rest"], true);
    // The line at a constant 2.5 m/s: no acceleration, a mean power of P(2.5).
    let dynamics = &v["dynamics"];
    assert!((dynamics["max_speed_mps"].as_f64().unwrap() - 2.5).abs() < 1e-12);
    assert!(dynamics["max_acceleration_mps2"].as_f64().unwrap() < 1e-9);
    let propulsion = file.energy_j.propulsion;
    let mean = dynamics["mean_power_w"].as_f64().unwrap();
    assert!((mean - propulsion / 4.0).abs() < 1e-12);
    let mavplan::airframe::Propulsion::Rotary(r) = s.airframe.propulsion else {
        panic!("rotary expected");
    };
    assert!((mean - r.power_w(2.5)).abs() < 1e-9, "{mean}");
    assert!((dynamics["propulsion_wh"].as_f64().unwrap() - propulsion / 3600.0).abs() < 1e-15);
    // C9 and C10 are reported: the line starts and ends at 2.5 m/s, not at rest.
    assert_eq!(v["violations"].as_object().unwrap().len(), 10);
    assert!(file.violations.c10.unwrap() > 1.0);
    assert_eq!(file.max_violation, file.violations.max());
    let loaded = plan::parse_plan_json(&plan::write_plan_json(&file)).unwrap();
    let checked = system::check(&s, &loaded.trajectory(), &loaded.allocation()).unwrap();
    assert_eq!(file.violations, checked);
}

#[test]
fn a_rotary_plan_round_trips() {
    let file = line_plan(&rotary_4s());
    let loaded = plan::parse_plan_json(&plan::write_plan_json(&file)).unwrap();
    assert_eq!(loaded.file, file);
    assert_eq!(loaded.scenario, rotary_4s());
    // The paper model with a limit records just the model and the limits.
    let s = vehicle_scenario("2.0", None, &["max_acceleration_mps2 = 2.5"]);
    let v = serde_json::to_value(line_plan(&s)).unwrap();
    assert_eq!(
        v["vehicle"],
        serde_json::json!({
            "model": "paper",
            "max_acceleration_mps2": 2.5,
            "start_at_rest": false,
            "end_at_rest": false
        })
    );
    assert!(schema_errors(&v).is_empty(), "{:?}", schema_errors(&v));
}

#[test]
fn a_plan_at_rest_exports_without_a_run_up() {
    // The re-timed line from rest to rest: its end slots are flown at a δ/2.
    let s = vehicle_scenario("20.0", None, &REST_TO_REST);
    let q = mavplan::planner::baselines::straight(&s).unwrap();
    let file = PlanFile::new(&s, "joint", &q, &zero_allocation(&s)).unwrap();
    let loaded = plan::parse_plan_json(&plan::write_plan_json(&file)).unwrap();
    let options = mavplan::convert::Options::default();
    let exported = mavplan::convert::export(&loaded, None, &options).unwrap();
    let mission: Value = serde_json::from_str(&exported.mission_json).unwrap();
    assert_eq!(
        mission["fidelity"]["run_up_m"], 0.0,
        "{}",
        mission["fidelity"]
    );
    let warnings = mission["fidelity"]["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().contains("stops dead")),
        "{warnings:?}"
    );
}

#[test]
fn an_autopilot_plan_records_its_limits_margin_and_peak_jerk() {
    let s = rotary(
        "4.0",
        &["autopilot = \"ardupilot\"", "max_acceleration_mps2 = 2.0"],
    );
    let file = line_plan(&s);
    let v = serde_json::to_value(&file).unwrap();
    assert!(schema_errors(&v).is_empty(), "{:?}", schema_errors(&v));
    let vehicle = &v["vehicle"];
    assert_eq!(vehicle["autopilot"], "ardupilot");
    // The acceleration was given; only the jerk came from the firmware, named.
    assert_eq!(vehicle["max_acceleration_mps2"], 2.0);
    assert_eq!(vehicle["max_jerk_mps3"], 5.0);
    let defaults = vehicle["autopilot_defaults"].as_object().unwrap();
    assert_eq!(defaults.len(), 1, "{defaults:?}");
    assert_eq!(defaults["max_jerk_mps3"], "PSC_JERK_XY = 5 m/s³");
    assert_eq!(vehicle["tracking_margin"], 0.85);
    // The line at a constant speed has no jerk but where it starts: none here, not at rest.
    assert!(v["dynamics"]["max_jerk_mps3"].as_f64().unwrap() < 1e-9);
    assert_eq!(v["violations"]["C11"], 0.0);
    // It reads back as the same scenario, and without a jerk limit none of it appears.
    let loaded = plan::parse_plan_json(&plan::write_plan_json(&file)).unwrap();
    assert_eq!(loaded.scenario.airframe, s.airframe);
    let old = serde_json::to_value(line_plan(&rotary_4s())).unwrap();
    for key in [
        "autopilot",
        "autopilot_defaults",
        "max_jerk_mps3",
        "tracking_margin",
    ] {
        assert!(old["vehicle"].get(key).is_none(), "{key}");
    }
    assert!(
        old["dynamics"].get("max_jerk_mps3").is_none() && old["violations"].get("C11").is_none()
    );
    assert!(old.get("margin_cost_j").is_none());
}
