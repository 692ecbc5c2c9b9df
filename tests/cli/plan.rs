//! `mavplan plan` and `mavplan sweep` end to end on the paper scenario: the files they
//! write, what plan.json holds (schema, baselines, bound), and what --no-baselines leaves out.

use std::path::Path;

use crate::common::mavplan;
use serde_json::Value;

fn scenario() -> String {
    format!("{}/missions/paper.toml", env!("CARGO_MANIFEST_DIR"))
}

/// `mavplan plan` on the paper scenario into `dir` with `extra` arguments; its plan.json.
fn plan_paper(dir: &Path, extra: &[&str]) -> Value {
    let scenario = scenario();
    let out = dir.to_str().unwrap();
    let mut args = vec!["plan", &scenario, "--out", out];
    args.extend_from_slice(extra);
    let (code, text) = mavplan(&args);
    assert_eq!(code, 0, "{text}");
    read_json(&dir.join("plan.json"))
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn default_plan_job_writes_a_valid_plan_with_baselines_and_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, text) = mavplan(&["plan", &scenario(), "--out", out, "--mission"]);
    assert_eq!(code, 0, "{text}");
    for row in [
        "joint",
        "straight",
        "semicircle",
        "alternating_straight",
        "alternating_semicircle",
        "certified lower bound",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(row)),
            "no row {row}: {text}"
        );
    }
    for f in [
        "plan.json",
        "trajectories.svg",
        "convergence.svg",
        "mission.waypoints",
        "mission.plan",
        "mission.geojson",
        "mission.json",
    ] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let plan = read_json(&dir.path().join("plan.json"));
    let schema: Value =
        serde_json::from_str(include_str!("../../schema/plan.schema.json")).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&plan)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:?}");

    let objective = plan["energy_j"]["objective"].as_f64().unwrap();
    let bound = plan["lower_bound_j"].as_f64().unwrap();
    assert!(plan["max_violation"].as_f64().unwrap() <= 1e-6);
    assert!(
        bound <= objective,
        "bound {bound} above objective {objective}"
    );
    assert!((plan["gap"].as_f64().unwrap() - (objective - bound) / objective).abs() < 1e-15);
    for name in [
        "straight",
        "semicircle",
        "alternating_straight",
        "alternating_semicircle",
    ] {
        let b = &plan["baselines"][name];
        let e = b["energy_j"]["objective"].as_f64().unwrap();
        assert!(
            objective <= e + 1e-9,
            "joint {objective} worse than {name} {e}"
        );
        assert!(bound <= e, "{name} {e} below the certified bound {bound}");
        assert!(b["max_violation"].as_f64().unwrap() <= 1e-6);
    }
    // The trace is the joint run's own: it starts at Scheme 1 and falls monotonically.
    let trace: Vec<f64> = plan["iterations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["objective_j"].as_f64().unwrap())
        .collect();
    let straight = plan["baselines"]["straight"]["energy_j"]["objective"]
        .as_f64()
        .unwrap();
    assert!((trace[0] - straight).abs() < 1e-6 * straight);
    assert!(trace.windows(2).all(|w| w[1] <= w[0]), "{trace:?}");
    assert_eq!(*trace.last().unwrap(), objective);
    // plan.json reads back through the checker.
    let (code, text) = mavplan(&["check", dir.path().join("plan.json").to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
}

#[test]
fn no_baselines_runs_the_chosen_algorithm_alone() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_paper(
        dir.path(),
        &[
            "--no-baselines",
            "--algorithm",
            "alternating",
            "--init",
            "semicircle",
        ],
    );
    assert_eq!(plan["algorithm"], "alternating");
    for key in ["baselines", "lower_bound_j", "gap"] {
        assert!(plan.get(key).is_none(), "{key} present");
    }
    // Algorithm 1 from the half circle stalls far above the optimum (about 510 J).
    let e = plan["energy_j"]["objective"].as_f64().unwrap();
    assert!(e > 400.0 && e < 596.0, "{e}");
}

/// Algorithm 1 chosen from the half circle is the baseline of that name, reported as both.
#[test]
fn a_chosen_baseline_is_the_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_paper(
        dir.path(),
        &["--algorithm", "alternating", "--init", "semicircle"],
    );
    let baseline = &plan["baselines"]["alternating_semicircle"];
    assert_eq!(plan["trajectory"], baseline["trajectory"]);
    assert_eq!(plan["energy_j"], baseline["energy_j"]);
}

#[test]
fn bad_arguments_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, text) = mavplan(&["plan", "/no/such.toml", "--out", out]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("/no/such.toml"), "{text}");
    let (code, text) = mavplan(&["plan", &scenario(), "--out", out, "--init", "/no/plan.json"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("/no/plan.json"), "{text}");
    // A file that is not a plan.json, and a plan for another N.
    let (code, text) = mavplan(&["plan", &scenario(), "--out", out, "--init", &scenario()]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("--init") && text.contains("paper.toml"),
        "{text}"
    );
    let coarse = dir.path().join("coarse.toml");
    let toml = std::fs::read_to_string(scenario()).unwrap();
    std::fs::write(&coarse, toml.replace("slots = 50", "slots = 20")).unwrap();
    let coarse_out = dir.path().join("coarse");
    let (code, text) = mavplan(&[
        "plan",
        coarse.to_str().unwrap(),
        "--out",
        coarse_out.to_str().unwrap(),
        "--no-baselines",
    ]);
    assert_eq!(code, 0, "{text}");
    let coarse_plan = coarse_out.join("plan.json");
    let init = coarse_plan.to_str().unwrap();
    let (code, text) = mavplan(&["plan", &scenario(), "--out", out, "--init", init]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains(init) && text.contains("21 points where the scenario needs N + 1 = 51"),
        "{text}"
    );
    let (code, text) = mavplan(&["sweep", &scenario(), "--duration", "2,0.5", "--out", out]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("--duration 0.5") && text.contains("at least 1.000000 s"),
        "{text}"
    );
}

#[test]
fn sweep_writes_fig3_as_csv_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, text) = mavplan(&["sweep", &scenario(), "--duration", "2,3", "--out", out]);
    assert_eq!(code, 0, "{text}");
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert_eq!(rows[0][0], "duration_s");
    let joint = |r: &Vec<&str>| r[1].parse::<f64>().unwrap();
    // Energy falls as T grows (the paper's claim, true of this model).
    assert!(joint(&rows[2]) < joint(&rows[1]), "{csv}");
    assert!(std::fs::read_to_string(dir.path().join("sweep.svg"))
        .unwrap()
        .starts_with("<svg"));
}
