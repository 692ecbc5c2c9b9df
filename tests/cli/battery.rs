//! `[vehicle] battery_wh`: a rotary plan refused (exit 2, nothing written) when it does
//! not fit the battery less its reserve, and plan.json's `battery` when it does.

use std::path::Path;

use crate::common::mavplan;
use serde_json::Value;

/// The paper's users under Table I's 20 N quadrotor for 120 s in 20 slots, with these
/// `[vehicle]` lines: about 5.6 Wh, mostly hovering, 1.4 Wh above the least-power floor
/// T·P(10 m/s) that the load-time check refuses under, so a battery 1 Wh short of the plan
/// passes that check and is refused by the plan's own energy.
fn scenario(vehicle: &[&str]) -> String {
    let paper = std::fs::read_to_string(format!(
        "{}/missions/paper.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let text = paper
        .replacen("duration_s = 2.0", "duration_s = 120.0", 1)
        .replacen("slots = 50", "slots = 20", 1)
        .replacen("mass_kg = 9.65", "mass_kg = 2.0394324", 1)
        .replacen("tolerance_j = 1e-4", "tolerance_j = 1e-2", 1);
    format!(
        "{text}\n[vehicle]\nmodel = \"rotary\"\n{}\n",
        vehicle.join("\n")
    )
}

/// `mavplan plan` on `scenario(vehicle)` in `dir`: exit code and output.
fn plan(dir: &Path, vehicle: &[&str]) -> (i32, String) {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, scenario(vehicle)).unwrap();
    let out = dir.join("out");
    mavplan(&[
        "plan",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-baselines",
    ])
}

fn plan_json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/plan.json")).unwrap()).unwrap()
}

#[test]
fn a_plan_1_wh_over_the_usable_battery_is_refused_and_1_wh_under_fits() {
    let free = tempfile::tempdir().unwrap();
    let (code, text) = plan(free.path(), &[]);
    assert_eq!(code, 0, "{text}");
    let objective_j = plan_json(free.path())["energy_j"]["objective"]
        .as_f64()
        .unwrap();
    let plan_wh = objective_j / 3600.0;
    assert!(
        plan_wh > 2.0,
        "the plan must exceed 1 Wh by a margin: {plan_wh} Wh"
    );

    // Usable = plan + 1 Wh at the default reserve 0.2: fits, and plan.json says how.
    let fits = tempfile::tempdir().unwrap();
    let capacity_wh = (plan_wh + 1.0) / 0.8;
    let key = format!("battery_wh = {capacity_wh}");
    let (code, text) = plan(fits.path(), &[&key]);
    assert_eq!(code, 0, "{text}");
    let file = plan_json(fits.path());
    assert_eq!(file["schema_version"], 3);
    let b = &file["battery"];
    assert_eq!(b["capacity_wh"].as_f64(), Some(capacity_wh));
    assert_eq!(b["reserve_fraction"].as_f64(), Some(0.2));
    let recorded_wh = b["plan_wh"].as_f64().unwrap();
    assert!(
        (recorded_wh - plan_wh).abs() < 1e-9,
        "{recorded_wh} vs {plan_wh}"
    );
    let share = b["share"].as_f64().unwrap();
    assert!((share - plan_wh / capacity_wh).abs() < 1e-12, "{share}");
    assert!(share <= 0.8);

    // Usable = plan − 1 Wh: refused as bad input, both sides in Wh, nothing written.
    let over = tempfile::tempdir().unwrap();
    let small_wh = (plan_wh - 1.0) / 0.8;
    let key = format!("battery_wh = {small_wh}");
    let (code, text) = plan(over.path(), &[&key]);
    assert_eq!(code, 2, "{text}");
    for part in [
        format!("the plan needs {plan_wh:.3} Wh"),
        format!("`vehicle.battery_wh` = {small_wh}"),
        format!("gives {:.3} Wh", plan_wh - 1.0),
        format!("a battery of at least {:.3} Wh", plan_wh / 0.8),
        "radiated T·Pu".to_string(),
    ] {
        assert!(text.contains(&part), "no {part:?} in: {text}");
    }
    assert!(!over.path().join("out/plan.json").exists());

    // `mavplan check` reports the share, and refuses the same plan with the smaller battery.
    let plan_path = fits.path().join("out/plan.json");
    let (code, text) = mavplan(&["check", plan_path.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let line = format!("battery: the plan uses {plan_wh:.3} Wh of {capacity_wh} Wh");
    assert!(text.contains(&line), "no {line:?} in: {text}");
    let mut smaller = file.clone();
    smaller["scenario"]["vehicle"]["battery_wh"] = small_wh.into();
    let smaller_path = fits.path().join("smaller.json");
    std::fs::write(&smaller_path, smaller.to_string()).unwrap();
    let (code, text) = mavplan(&["check", smaller_path.to_str().unwrap()]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("does not fit its battery"), "{text}");
}

#[test]
fn a_horizon_no_plan_can_fit_is_refused_at_load_with_the_longest_that_can() {
    let dir = tempfile::tempdir().unwrap();
    // 120 s at the least power (126.02 W) is 4.2 Wh; 1 Wh less 20% cannot hold it.
    let (code, text) = plan(dir.path(), &["battery_wh = 1.0"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("`duration_s` = 120"), "{text}");
    assert!(text.contains("no plan longer than"), "{text}");
    assert!(!dir.path().join("out").exists());
}
