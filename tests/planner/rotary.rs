//! The planner under the rotary-wing model and the acceleration limits (C9, C10): every
//! iterate feasible and the objective monotone on seeded random scenarios, C9/C10 held,
//! the racetrack start beating the line on the field, and the certified bound below
//! every plan.
use crate::random_scenarios::{rotary_scenario, Shape};
use mavplan::planner::job::{self, Algorithm, Init, JobSpec, RunId};
use mavplan::planner::{
    alternating_from, baselines, joint_from, racetrack, PlannedRun, RunOptions, Start,
    FEASIBILITY_TOL,
};
use mavplan::scenario::Scenario;
use mavplan::system;

/// The field-rotary scenario as it was before `autopilot` (1 s slots, the whole of each
/// limit): the rotary job at the size its tests were timed at.
const FIELD_ROTARY: &str = include_str!("../data/field-rotary-1s.toml");

/// The run's plan passes the checker (C1–C10) and its trace never rises.
fn assert_feasible_and_monotone(s: &Scenario, run: &PlannedRun, what: &str) {
    let v = system::check(s, &run.trajectory, &run.allocation).expect("shapes");
    assert!(v.max() <= FEASIBILITY_TOL, "{what}: violations {v:?}");
    assert!(
        v.c9.is_some(),
        "{what}: the checker saw no acceleration limit"
    );
    for w in run.objectives_j.windows(2) {
        assert!(
            w[1] <= w[0],
            "{what}: the objective rose {} -> {}",
            w[0],
            w[1]
        );
    }
    let exact = system::energies(s, &run.trajectory, &run.allocation).objective;
    assert_eq!(
        run.energies.objective, exact,
        "{what}: energies not the checker's"
    );
}

/// The default job of `mavplan plan` on `s`.
fn default_job(s: &Scenario) -> job::JobResult {
    let spec = JobSpec {
        algorithm: Algorithm::Joint,
        init: Init::Straight,
        baselines: true,
        options: RunOptions::default(),
    };
    job::run(s, &spec, &mut ()).expect("the job runs")
}

#[test]
fn joint_and_alternating_are_feasible_and_monotone_on_random_rotary_scenarios() {
    let shape = Shape {
        users: 4,
        slots: 16,
        mass_kg: 2.0,
        duration_s: 6.0,
        load: 2.0,
    };
    let opts = RunOptions { max_iterations: 8 };
    for seed in 0..4 {
        let s = rotary_scenario(&shape, seed);
        let line = Start::new(&s, &baselines::straight(&s).expect("line")).expect("P2 on the line");
        let runs = [
            ("joint from the line", joint_from(&s, &line, &opts, &mut ())),
            (
                "alternating from the line",
                alternating_from(&s, &line, &opts, &mut ()),
            ),
        ];
        for (what, run) in &runs {
            assert_feasible_and_monotone(&s, run, &format!("seed {seed}, {what}"));
            assert!(run.energies.objective <= line.allocated.energies.objective);
        }
        if let Ok(track) = racetrack::racetrack(&s) {
            let start = Start::new(&s, &track).expect("P2 on the racetrack");
            let run = joint_from(&s, &start, &opts, &mut ());
            assert_feasible_and_monotone(&s, &run, &format!("seed {seed}, joint from the loop"));
        }
    }
}

/// The racetrack start meets C6, C9 and C10 and flies its laps faster than the line.
#[test]
fn the_racetrack_is_flyable_and_near_the_minimum_power_speed() {
    let s = Scenario::from_toml(FIELD_ROTARY).expect("field-rotary");
    let track = racetrack::racetrack(&s).expect("a racetrack fits the field");
    let start = Start::new(&s, &track).expect("P2 on the racetrack");
    let v = system::check(&s, &track, &start.allocated.allocation).expect("shapes");
    assert!(v.max() <= FEASIBILITY_TOL, "{v:?}");
    let line = baselines::straight(&s).expect("line");
    assert!(system::propulsion_j(&s, &track) < 0.8 * system::propulsion_j(&s, &line));
    let speeds: Vec<f64> = system::velocities_mps(&s, &track)
        .iter()
        .map(|v| v[0].hypot(v[1]))
        .collect();
    let cruise = speeds[s.slots / 2];
    assert!(
        cruise > 8.0 && cruise < s.max_speed_mps,
        "cruise {cruise} m/s"
    );
}

/// The rotary field as it was (`FIELD_ROTARY`) on 50 slots of 4 s instead of 200 of 1 s:
/// the 200-slot job took about 10 s, this one a third of that, with the same outcome (the
/// racetrack start chosen over the line's, a gap under 2%). `.ci/run` checks the committed
/// field-rotary (ArduCopter's defaults, 380 slots) for its gap and the margin's cost.
fn small_field_rotary() -> Scenario {
    let mut file = Scenario::from_toml(FIELD_ROTARY)
        .expect("field-rotary")
        .file()
        .clone();
    file.slots = 50;
    Scenario::from_file(file).expect("the rotary field on 50 slots")
}

/// The field flown by a 2 kg multicopter (on 50 slots): the default job's three joint
/// runs, the racetrack's beating the line's, C9/C10 held at rest at both ends, and a gap
/// to the certified bound under 2%.
#[test]
fn the_rotary_field_job_keeps_the_best_start_and_certifies_it() {
    let s = small_field_rotary();
    let result = default_job(&s);
    let runs: Vec<RunId> = result.starts.iter().map(|b| b.run).collect();
    assert_eq!(runs, RunId::STARTS);
    let objective = |run: RunId| {
        result
            .starts
            .iter()
            .find(|b| b.run == run)
            .and_then(|b| b.result.as_ref().ok())
    };
    let line = objective(RunId::JointStraight).expect("joint from the line");
    let track = objective(RunId::JointRacetrack).expect("joint from the racetrack");
    assert!(
        track.energies.objective < line.energies.objective,
        "racetrack {} J, line {} J",
        track.energies.objective,
        line.energies.objective
    );
    assert_eq!(result.chosen_run, RunId::JointRacetrack);
    for b in &result.starts {
        if let Ok(run) = &b.result {
            assert_feasible_and_monotone(&s, run, b.run.name());
        }
    }
    let v = system::velocities_mps(&s, &result.chosen.trajectory);
    let a = s.airframe.dynamics.max_acceleration_mps2.expect("a limit");
    let rest = a * s.slot_s() / 2.0;
    assert!(v[0][0].hypot(v[0][1]) <= rest * (1.0 + FEASIBILITY_TOL));
    assert!(v[s.slots - 1][0].hypot(v[s.slots - 1][1]) <= rest * (1.0 + FEASIBILITY_TOL));
    let bound_j = result.lower_bound_j().expect("a bound");
    let plans = result
        .baselines
        .iter()
        .flatten()
        .chain(&result.starts)
        .filter_map(|b| b.result.as_ref().ok());
    for run in plans {
        assert!(bound_j <= run.energies.objective);
    }
    let gap = result.gap().expect("a gap");
    assert!(gap > 0.0 && gap < 0.02, "gap {gap}");
}

/// C9 and C10 under the paper's propulsion model: the default job's plan meets them, at
/// a cost above the unlimited optimum, and the certified bound stays below it.
#[test]
fn the_paper_model_under_acceleration_limits_holds_c9_and_c10() {
    let mut file = Scenario::paper().file().clone();
    file.vehicle = Some(mavplan::airframe::VehicleFile {
        max_acceleration_mps2: Some(15.0),
        start_at_rest: Some(true),
        end_at_rest: Some(true),
        ..Default::default()
    });
    let s = Scenario::from_file(file).expect("10 m from rest to rest in 2 s at 15 m/s²");
    let result = default_job(&s);
    assert!(result.starts.is_empty(), "the paper model runs joint once");
    assert_feasible_and_monotone(&s, &result.chosen, "joint");
    let unlimited = default_job(&Scenario::paper());
    assert!(result.chosen.energies.objective > unlimited.chosen.energies.objective);
    let bound_j = result.lower_bound_j().expect("a bound");
    assert!(bound_j <= result.chosen.energies.objective);
}
