//! Plans within the autopilot's limits: the `[vehicle]` keys `autopilot`, `max_jerk_mps3`
//! and `tracking_margin` with their defaults and errors, C11 in the checker, the margin
//! applied to C6, C9, C10 and C11 (each tight at m·limit where the plan presses on it),
//! and on small random rotary scenarios under ArduPilot's defaults the bound below every
//! plan, the gap and what the margin costs.
use mavplan::airframe::Autopilot;
use mavplan::plan::{parse_plan_json, write_plan_json, PlanFile};
use mavplan::plane::norm;
use mavplan::planner::job::{self, Algorithm, Init, JobSpec};
use mavplan::planner::{baselines, joint_from, refine, RunOptions, Start, FEASIBILITY_TOL};
use mavplan::scenario::{Scenario, ScenarioError};
use mavplan::system;

use super::random_scenarios::{rotary_scenario, survey_scenario, Shape};
use super::vehicle_support::{vehicle_scenario, with_vehicle, zero_allocation};

fn err(lines: &[&str]) -> String {
    let text = with_vehicle("2.0", None, lines);
    Scenario::from_toml(&text)
        .expect_err("the scenario must be rejected")
        .to_string()
}

#[test]
fn an_autopilot_fills_its_defaults_and_the_margin() {
    let d = |lines: &[&str]| vehicle_scenario("4.0", None, lines).airframe;
    let ardupilot = d(&["autopilot = \"ardupilot\""]);
    assert_eq!(ardupilot.autopilot, Some(Autopilot::ArduPilot));
    let dy = ardupilot.dynamics;
    assert_eq!(
        (dy.max_acceleration_mps2, dy.max_jerk_mps3),
        (Some(2.5), Some(5.0))
    );
    assert_eq!(dy.tracking_margin, 0.85);
    let px4 = d(&["autopilot = \"px4\""]).dynamics;
    assert_eq!(
        (px4.max_acceleration_mps2, px4.max_jerk_mps3),
        (Some(3.0), Some(4.0))
    );
    // A key given wins over the firmware's default, and so does a margin.
    let given = d(&[
        "autopilot = \"px4\"",
        "max_acceleration_mps2 = 1.5",
        "tracking_margin = 0.9",
    ])
    .dynamics;
    assert_eq!(
        (given.max_acceleration_mps2, given.max_jerk_mps3),
        (Some(1.5), Some(4.0))
    );
    assert_eq!(given.tracking_margin, 0.9);
    // A jerk limit alone also defaults the margin to 0.85; without either it is 1.
    assert_eq!(d(&["max_jerk_mps3 = 5.0"]).dynamics.tracking_margin, 0.85);
    assert_eq!(
        d(&["max_acceleration_mps2 = 2.5"]).dynamics.tracking_margin,
        1.0
    );
    // Rest needs a limit, which the autopilot gives.
    assert!(
        d(&["autopilot = \"ardupilot\"", "start_at_rest = true"])
            .dynamics
            .start_at_rest
    );
}

#[test]
fn every_bad_new_key_is_named() {
    let m = err(&["autopilot = \"betaflight\""]);
    assert!(
        m.contains("`vehicle.autopilot` = \"betaflight\"") && m.contains("\"px4\""),
        "{m}"
    );
    let m = err(&["autopilot = 3"]);
    assert!(m.contains("autopilot"), "{m}");
    for bad in ["0.0", "-1.0", "nan", "inf"] {
        let m = err(&[&format!("max_jerk_mps3 = {bad}")]);
        assert!(
            m.contains("`vehicle.max_jerk_mps3`") && m.contains("positive"),
            "{bad}: {m}"
        );
    }
    for bad in ["0.0", "-0.5", "1.5", "nan"] {
        let m = err(&[&format!("tracking_margin = {bad}")]);
        assert!(
            m.contains("`vehicle.tracking_margin`") && m.contains("(0, 1]"),
            "{bad}: {m}"
        );
    }
    let m = err(&["max_jerk = 5.0"]);
    assert!(m.contains("max_jerk"), "{m}");
}

#[test]
fn the_reach_check_uses_the_margined_limits_and_says_c11_is_a_relaxation() {
    // 10 m in 2 s needs 5 m/s; at 0.4 of 10 m/s the shortest horizon is 2.5 s.
    let e = Scenario::from_toml(&with_vehicle("2.0", None, &["tracking_margin = 0.4"]))
        .expect_err("unreachable");
    let ScenarioError::UnreachableEnd { shortest_s, .. } = &e else {
        panic!("UnreachableEnd expected, got {e:?}");
    };
    assert!((shortest_s - 2.5).abs() < 1e-9, "{e}");
    assert!(
        e.to_string().contains("× `vehicle.tracking_margin` = 0.4"),
        "{e}"
    );
    let m = err(&[
        "autopilot = \"ardupilot\"",
        "start_at_rest = true",
        "end_at_rest = true",
    ]);
    assert!(
        m.contains("relaxation") && m.contains("from rest to rest"),
        "{m}"
    );
}

/// A plan along x whose slot speeds are 5 m/s but for one slot 5 + ε and the next 5 − ε:
/// second differences ε, −3ε, 3ε, −ε.
fn bumped(s: &Scenario, eps: f64) -> Vec<[f64; 2]> {
    let delta = s.slot_s();
    let mut q = vec![[0.0, 0.0]];
    for n in 0..s.slots {
        let v = 5.0
            + if n == 20 {
                eps
            } else if n == 21 {
                -eps
            } else {
                0.0
            };
        q.push([q[n][0] + v * delta, 0.0]);
    }
    q
}

#[test]
fn the_checker_refuses_a_plan_over_c11_by_1e_3() {
    // m j δ² = 0.8 · 5 · 0.04² = 0.0064 m/s.
    let s = vehicle_scenario(
        "2.0",
        None,
        &["max_jerk_mps3 = 5.0", "tracking_margin = 0.8"],
    );
    let limit = 0.8 * 5.0 * s.slot_s().powi(2);
    let a = zero_allocation(&s);
    let over = bumped(&s, (1.0 + 1e-3) * limit / 3.0);
    let v = system::check(&s, &over, &a).expect("shapes");
    let c11 = v.c11.expect("C11 is reported under a jerk limit");
    assert!((c11 - 1e-3).abs() < 1e-9, "{c11}");
    assert_eq!(v.c9, None);
    assert!(v.numbered().contains(&(11, c11)));
    // Written and read back, the plan is refused at the planner's tolerance.
    let file = PlanFile::new(&s, "joint", &over, &a).expect("shapes");
    let loaded = parse_plan_json(&write_plan_json(&file)).expect("reads back");
    let again = system::check(&loaded.scenario, &loaded.trajectory(), &a).expect("shapes");
    assert!(
        again.max() > FEASIBILITY_TOL && again.c11 == Some(c11),
        "{again:?}"
    );
    assert_eq!(file.violations.c11, Some(c11));
    // At the limit exactly it passes.
    let at = system::check(&s, &bumped(&s, limit / 3.0), &a).expect("shapes");
    assert!(at.c11.expect("C11") < 1e-9, "{at:?}");
}

#[test]
fn c11_pads_a_rest_end_with_a_zero_velocity() {
    // From rest with v[−1] = 0: v[1] − 2 v[0] is bounded too (n = 0), and v[N−2] − 2v[N−1]
    // at the end; a plan that creeps at a constant speed from the first slot breaks it.
    let lines = ["max_acceleration_mps2 = 100.0", "max_jerk_mps3 = 5.0"];
    let free = vehicle_scenario("2.0", None, &lines);
    let at_rest = vehicle_scenario(
        "2.0",
        None,
        &[
            lines[0],
            lines[1],
            "start_at_rest = true",
            "end_at_rest = true",
        ],
    );
    let line = baselines::straight(&free).expect("the line");
    let jump = 5.0; // ‖v[1] − 2v[0] + v[−1]‖ with v[0] = v[1] = 5 m/s, v[−1] = 0
    let expected = jump / (0.85 * 5.0 * free.slot_s().powi(2)) - 1.0;
    assert_eq!(
        system::check(&free, &line, &zero_allocation(&free))
            .unwrap()
            .c11,
        Some(0.0)
    );
    let c11 = system::check(&at_rest, &line, &zero_allocation(&at_rest))
        .unwrap()
        .c11
        .unwrap();
    assert!(
        (c11 - expected).abs() < 1e-9 * expected,
        "{c11} vs {expected}"
    );
}

/// Paper users with Table I's quadrotor from rest to rest, a 2.5 m/s² and 5 m/s³ vehicle
/// at margin 0.8, 55 m in 12 s of 0.25 s slots: the S-curve ramps to 8 m/s take 4.5 s
/// each, so the flight needs nearly all of every limit (and P falls up to 10.2 m/s).
fn pressed() -> Scenario {
    let s = super::vehicle_support::rotary(
        "12.0",
        &[
            "max_acceleration_mps2 = 2.5",
            "max_jerk_mps3 = 5.0",
            "tracking_margin = 0.8",
            "start_at_rest = true",
            "end_at_rest = true",
        ],
    );
    let mut f = s.file().clone();
    f.slots = 48;
    f.end_m = [55.0, 0.0];
    Scenario::from_file(f).expect("valid at 48 slots")
}

#[test]
fn the_margin_scales_c6_c9_c10_and_c11_and_each_is_tight() {
    let s = pressed();
    let line = baselines::straight(&s).expect("the re-timed line");
    let start = Start::new(&s, &line).expect("P2 on the line");
    let run = joint_from(&s, &start, &RunOptions { max_iterations: 30 }, &mut ());
    let q = &run.trajectory;
    let v = system::check(&s, q, &run.allocation).expect("shapes");
    assert!(v.max() <= FEASIBILITY_TOL, "{v:?}");
    let m = 0.8;
    let delta = s.slot_s();
    let speeds: Vec<f64> = system::velocities_mps(&s, q)
        .into_iter()
        .map(norm)
        .collect();
    let peaks = [
        (
            "C6 speed",
            speeds.iter().cloned().fold(0.0, f64::max),
            m * 10.0,
        ),
        (
            "C9 acceleration",
            system::max_acceleration_mps2(&s, q),
            m * 2.5,
        ),
        ("C10 first slot", speeds[0], m * 2.5 * delta / 2.0),
        ("C10 last slot", speeds[s.slots - 1], m * 2.5 * delta / 2.0),
        ("C11 jerk", system::max_jerk_mps3(&s, q), m * 5.0),
    ];
    for (what, peak, limit) in peaks {
        assert!(
            peak <= limit * (1.0 + 1e-6) && peak >= limit * (1.0 - 1e-3),
            "{what}: {peak} against m·limit = {limit}"
        );
    }
}

/// Small random rotary scenarios (one user, 28 slots) flown under ArduPilot's defaults
/// (margin 0.85) from rest to rest, with 0.9 s slots, where C11 binds (δ < 2a/j = 1 s).
fn ardupilot_scenario(seed: u64) -> Scenario {
    let shape = Shape {
        users: 1,
        slots: 28,
        mass_kg: 2.0,
        duration_s: 25.2,
        load: 2.0,
    };
    let base = rotary_scenario(&shape, seed);
    let mut f = base.file().clone();
    let vehicle = f.vehicle.as_mut().expect("rotary");
    vehicle.max_acceleration_mps2 = None;
    vehicle.autopilot = Some("ardupilot".into());
    vehicle.start_at_rest = Some(true);
    vehicle.end_at_rest = Some(true);
    Scenario::from_file(f).expect("the ArduPilot variant is valid")
}

/// The certified bound is below every plan of the margined problem, every plan meets
/// C11, and the margin costs between 0 and 2% of the margin-1 objective. (The gap is not
/// asserted here: in 26 s the vehicle can only ramp up, turn and ramp down, and the rotary
/// bound, which ignores that a path must turn to come back, is loose by the cost of
/// turning; on the field, with room for loops, it is below 2%: `.ci/run`.)
#[test]
fn on_random_ardupilot_scenarios_the_bound_holds_and_the_margin_costs_little() {
    let spec = JobSpec {
        algorithm: Algorithm::Joint,
        init: Init::Straight,
        baselines: true,
        options: RunOptions { max_iterations: 12 },
    };
    // One seed, one user, 28 slots and 12 iterations per run (the test budget): the bound,
    // C11 and a cost ≥ 0 hold for any plan the job returns, converged or not (the margin-1
    // run only descends from the chosen plan); this seed's cost is 1.8%, under the 2%.
    for seed in 0..1 {
        let s = ardupilot_scenario(seed);
        let result = job::run(&s, &spec, &mut ()).expect("the job runs");
        let bound = result.lower_bound_j().expect("a bound");
        let plans = result
            .baselines
            .iter()
            .flatten()
            .chain(&result.starts)
            .filter_map(|b| b.result.as_ref().ok())
            .chain([&result.chosen]);
        for run in plans {
            let v = system::check(&s, &run.trajectory, &run.allocation).expect("shapes");
            assert!(
                v.max() <= FEASIBILITY_TOL && v.c11.is_some(),
                "seed {seed}: {v:?}"
            );
            assert!(
                bound <= run.energies.objective,
                "seed {seed}: bound {bound} above a plan"
            );
        }
        let one = result.margin_one.as_ref().expect("the margin-1 run");
        let cost = result.margin_cost_j().expect("a margin cost");
        assert!(
            cost >= 0.0 && cost <= 0.02 * one.energies.objective,
            "seed {seed}: {cost} J of {} J",
            one.energies.objective
        );
    }
}

/// What `missions/field-rotary.toml` shows, on random surveys of its size (8 users, 150 to
/// 250 m, 200 s, ArduPilot's defaults) planned as it is, on more than
/// [`refine::FINE_ONLY_SLOTS`] slots (the joint starts and the margin-1 run coarse to fine):
/// every plan within every limit, the margin's cost at most 2% of the margin-1 objective
/// and the gap to the certified bound under 2%.
#[test]
#[ignore = "whole-size run: .ci/run runs it with --ignored"]
fn on_random_surveys_the_margin_and_the_gap_stay_under_two_percent() {
    let spec = JobSpec {
        algorithm: Algorithm::Joint,
        init: Init::Straight,
        baselines: true,
        options: RunOptions::default(),
    };
    for seed in 0..2 {
        let s = survey_scenario(seed, 300);
        assert!(
            refine::job_grid(&s).is_some(),
            "seed {seed}: no coarse grid"
        );
        let result = job::run(&s, &spec, &mut ()).expect("the job runs");
        let chosen = &result.chosen;
        let v = system::check(&s, &chosen.trajectory, &chosen.allocation).expect("shapes");
        assert!(v.max() <= FEASIBILITY_TOL, "seed {seed}: {v:?}");
        let one = result.margin_one.as_ref().expect("the margin-1 run");
        let cost = result.margin_cost_j().expect("a margin cost");
        let gap = result.gap().expect("a gap");
        eprintln!(
            "seed {seed}: {} J, gap {gap:.4}, margin cost {cost:.1} J of {} J",
            chosen.energies.objective, one.energies.objective
        );
        assert!(
            cost >= 0.0 && cost <= 0.02 * one.energies.objective,
            "seed {seed}: {cost} J of {} J",
            one.energies.objective
        );
        assert!(gap > 0.0 && gap < 0.02, "seed {seed}: gap {gap}");
    }
}
