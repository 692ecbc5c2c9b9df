//! The committed field example (missions/field/plan.json, made by
//! `mavplan plan missions/field.toml --out missions/field --mission`) against the scenario
//! it claims: the trade-off is real, and a real vehicle can start and end it.

use mavplan::plan::parse_plan_json;
use mavplan::plane::dist;
use mavplan::scenario::Scenario;
use mavplan::system;

fn load() -> (Scenario, mavplan::plan::LoadedPlan) {
    let root = env!("CARGO_MANIFEST_DIR");
    let toml = std::fs::read_to_string(format!("{root}/missions/field.toml")).unwrap();
    let plan = std::fs::read_to_string(format!("{root}/missions/field/plan.json")).unwrap();
    (
        Scenario::from_toml(&toml).unwrap(),
        parse_plan_json(&plan).unwrap(),
    )
}

#[test]
fn example_plan_is_of_the_committed_scenario_and_feasible() {
    let (s, plan) = load();
    assert_eq!(
        &plan.file.scenario,
        s.file(),
        "missions/field/plan.json is stale"
    );
    let v = system::check(&s, &plan.trajectory(), &plan.allocation()).unwrap();
    assert!(v.max() <= 1e-6, "{v:?}");
    let e = system::energies(&s, &plan.trajectory(), &plan.allocation());
    assert!((e.objective - plan.file.energy_j.objective).abs() < 1e-9 * e.objective);
}

#[test]
fn the_trade_off_is_real() {
    let (s, plan) = load();
    assert!((6..=10).contains(&s.user_count()));
    assert!(s.slot_s() <= 1.0 && (20.0..=50.0).contains(&s.altitude_m));
    assert!(s.origin.is_some());
    let e = plan.file.energy_j;
    assert!(e.uav_computing >= 0.2 * e.objective, "{e:?}");
    // The optimum leaves the straight line by metres, and beats it.
    let q = plan.trajectory();
    let off_line_m = q.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    assert!(off_line_m > 10.0, "{off_line_m}");
    let straight = match &plan.file.baselines.as_ref().unwrap().straight {
        mavplan::plan::BaselineEntry::Planned { energy_j, .. } => energy_j.objective,
        other => panic!("{other:?}"),
    };
    assert!(
        e.objective < 0.8 * straight,
        "{} vs {straight}",
        e.objective
    );
}

#[test]
fn a_real_vehicle_can_start_and_end_it() {
    // The planned speed in the first and last slots stays near a hover's (about 2 m/s), so
    // the vehicle's acceleration from rest and its final stop barely disturb the timing.
    let (s, plan) = load();
    let q = plan.trajectory();
    let speed = |i: usize| dist(q[i], q[i + 1]) / s.slot_s();
    let n = s.slots;
    for i in [0, 1, 2, n - 3, n - 2, n - 1] {
        assert!(speed(i) <= 2.0, "slot {i}: {} m/s", speed(i));
    }
}
