//! `mavplan check` end to end: a reference plan written as plan.json passes; a perturbed
//! one fails with the constraint named; a wrong file is an input error (exit 2).

use crate::common::mavplan;
use mavplan::plan::{self, PlanFile};
use mavplan::scenario::Scenario;
use mavplan::system::Allocation;
use serde_json::Value;

fn reference_plan() -> (Scenario, PlanFile) {
    let s = Scenario::paper();
    let path = format!(
        "{}/tests/data/reference/paper_T2.0.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let p = &v["plans"]["joint_sca_from_line"];
    let m = |key: &str| -> Vec<Vec<f64>> { serde_json::from_value(p[key].clone()).unwrap() };
    let q: Vec<[f64; 2]> = m("q").into_iter().map(|r| [r[0], r[1]]).collect();
    let alloc = Allocation {
        offload_bits: m("l_bits"),
        user_cpu_hz: m("fk_Hz"),
        uav_cpu_hz: serde_json::from_value(p["fu_Hz"].clone()).unwrap(),
    };
    let file = PlanFile::new(&s, "joint", &q, &alloc).unwrap();
    (s, file)
}

fn check(text: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    std::fs::write(&path, text).unwrap();
    mavplan(&["check", path.to_str().unwrap()])
}

#[test]
fn reference_plan_passes_and_round_trips() {
    let (_, file) = reference_plan();
    let text = plan::write_plan_json(&file);
    let back = plan::parse_plan_json(&text).unwrap();
    assert_eq!(back.file, file);
    let (code, out) = check(&text);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("objective 242.847656"), "{out}");
}

#[test]
fn perturbed_plan_fails_naming_the_constraint() {
    let (s, mut file) = reference_plan();
    file.trajectory[25].y_m += 3.0; // a jump longer than Vmax·δ = 0.4 m
    let (code, out) = check(&plan::write_plan_json(&file));
    assert_eq!(code, 1, "{out}");
    let c6 = out
        .lines()
        .find(|l| l.starts_with("C6"))
        .unwrap()
        .to_string();
    let value: f64 = c6.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(value > 1.0, "{c6}");
    assert!(out.contains("exceeds tolerance"), "{out}");
    assert_eq!(s.slots, 50);
}

#[test]
fn wrong_files_are_input_errors_naming_the_key() {
    let (s, file) = reference_plan();
    let mut v: Value = serde_json::to_value(&file).unwrap();
    v["kind"] = "mission".into();
    let (code, out) = check(&v.to_string());
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("`kind`"), "{out}");

    let mut v: Value = serde_json::to_value(&file).unwrap();
    v["uav_cpu_hz"].as_array_mut().unwrap().pop();
    let (code, out) = check(&v.to_string());
    assert_eq!(code, 2, "{out}");
    assert!(
        out.contains("`uav_cpu_hz` has 49 entries, expected 50"),
        "{out}"
    );

    let mut v: Value = serde_json::to_value(&file).unwrap();
    v["trajectory"][3]["t_s"] = 7.0.into();
    let (code, out) = check(&v.to_string());
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("trajectory[3].t_s"), "{out}");

    let mut v: Value = serde_json::to_value(&file).unwrap();
    v["scenario"]["slots"] = 1.into();
    let (code, out) = check(&v.to_string());
    assert_eq!(code, 2, "{out}");
    assert!(
        out.contains("`scenario`") && out.contains("`slots`"),
        "{out}"
    );

    let mut v: Value = serde_json::to_value(&file).unwrap();
    v.as_object_mut().unwrap().remove("energy_j");
    let (code, out) = check(&v.to_string());
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("energy_j"), "{out}");
    assert_eq!(s.user_count(), 4);
}

#[test]
fn plan_json_follows_its_schema() {
    let schema: Value =
        serde_json::from_str(include_str!("../../schema/plan.schema.json")).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let (_, file) = reference_plan();
    let good = serde_json::to_value(&file).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&good)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    // The schema is strict enough to catch what the parser rejects.
    let mut bad = good.clone();
    bad["violations"]["C20"] = 0.0.into();
    assert!(!validator.is_valid(&bad));
    let mut bad = good;
    bad["scenario"]["harvest_efficiency"] = 1.5.into();
    assert!(!validator.is_valid(&bad));
}
