//! The planner on seeded random scenarios (K ≤ 10, N ≤ 200), feasible by construction:
//! every plan passes the checker, joint is never worse than Scheme 1 or Scheme 2, and no
//! plan is below the certified bound. Joint and Algorithm 1 share Scheme 1's P2 as their
//! start (`Start`), as the default job does; that sharing changes no plan
//! (`paper::runs_from_a_shared_start_equal_runs_that_solve_it`).
use crate::random_scenarios::{scenario, Shape};
use mavplan::planner::{
    allocate, alternating_from, baselines, bound, joint_from, PlannedRun, RunOptions, Start,
    FEASIBILITY_TOL,
};
use mavplan::scenario::Scenario;
use mavplan::system;

fn feasible(s: &Scenario, run: &PlannedRun) -> bool {
    system::check(s, &run.trajectory, &run.allocation)
        .map(|v| v.max() <= FEASIBILITY_TOL)
        .unwrap_or(false)
}

fn run_case(shape: Shape, seed: u64) -> f64 {
    let s = scenario(&shape, seed);
    let opts = RunOptions::default();
    let line = baselines::straight(&s).expect("the generator keeps the line feasible");
    let scheme1 = Start::new(&s, &line).expect("scheme 1");
    let scheme1_j = system::energies(&s, &line, &scheme1.allocated.allocation).objective;
    let best = joint_from(&s, &scheme1, &opts, &mut ());
    assert!(feasible(&s, &best), "seed {seed}: joint infeasible");
    assert!(
        best.stop.converged(),
        "seed {seed}: joint stopped: {:?}",
        best.stop
    );
    let joint_j = best.energies.objective;
    assert!(
        joint_j <= scheme1_j,
        "seed {seed}: joint {joint_j} > Scheme 1 {scheme1_j}"
    );
    let mut others = vec![scheme1_j];
    if let Ok(semi) = baselines::semicircle(&s) {
        // Scheme 2 may leave a user unserved; then it simply does not exist.
        if let Ok(scheme2) = allocate(&s, &semi) {
            let scheme2_j = system::energies(&s, &semi, &scheme2.allocation).objective;
            assert!(
                joint_j <= scheme2_j,
                "seed {seed}: joint {joint_j} > Scheme 2 {scheme2_j}"
            );
            others.push(scheme2_j);
        }
    }
    let alt = alternating_from(&s, &scheme1, &opts, &mut ());
    assert!(feasible(&s, &alt), "seed {seed}: alternating infeasible");
    others.push(alt.energies.objective);
    let b = bound::certified(&s, joint_j, &mut ()).expect("bound");
    for e in others.iter().chain([joint_j].iter()) {
        assert!(
            b.lower_bound_j <= *e,
            "seed {seed}: bound {} above a plan {e}",
            b.lower_bound_j
        );
    }
    let bend_m = best
        .trajectory
        .iter()
        .zip(&line)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    eprintln!(
        "seed {seed} K={} N={} W={} T={}: joint {joint_j:.6} scheme1 {scheme1_j:.6} computing share {:.3} bound gap {:.1e} bend {bend_m:.3} m iters {}",
        shape.users,
        shape.slots,
        shape.mass_kg,
        shape.duration_s,
        best.energies.uav_computing / joint_j,
        (joint_j - b.lower_bound_j) / joint_j,
        best.objectives_j.len() - 1
    );
    bend_m
}

#[test]
fn paper_like_random_scenarios() {
    [0, 3].into_iter().for_each(paper_like_case);
}

/// [`paper_like_random_scenarios`] at the seeds between: left out of `cargo test`'s time
/// budget and run by `.ci/run` (`cargo test --test planner -- --ignored`).
#[test]
#[ignore = "more seeds of a property cargo test holds: .ci/run runs them with --ignored"]
fn paper_like_random_scenarios_more_seeds() {
    [1, 2].into_iter().for_each(paper_like_case);
}

fn paper_like_case(seed: u64) {
    let shape = Shape {
        users: 2 + seed as usize * 2,
        slots: 40,
        mass_kg: 9.65,
        duration_s: 2.0,
        load: 1.3,
    };
    run_case(shape, seed);
}

/// A light UAV, heavy loads and a longer horizon: UAV computing matters and the optimal
/// path bends by metres (seed 10, K = 7).
#[test]
fn light_uav_heavy_load_bends_the_path() {
    let bend_m = light_uav_case(10);
    assert!(
        bend_m > 1.0,
        "the optimal path stayed within {bend_m} m of the line"
    );
}

/// [`light_uav_heavy_load_bends_the_path`] at seed 12 (K = 4), left out of `cargo test`'s
/// time budget and run by `.ci/run`.
#[test]
#[ignore = "more seeds of a property cargo test holds: .ci/run runs them with --ignored"]
fn light_uav_heavy_load_bends_the_path_more_seeds() {
    let bend_m = light_uav_case(12);
    assert!(
        bend_m > 1.0,
        "the optimal path stayed within {bend_m} m of the line"
    );
}

/// Ten users are `large_random_scenario`'s, at N = 200.
fn light_uav_case(seed: u64) -> f64 {
    let shape = Shape {
        users: 4 + (seed as usize % 3) * 3,
        slots: 60,
        mass_kg: 0.05,
        duration_s: 6.0,
        load: 3.0,
    };
    run_case(shape, seed)
}

/// The largest size the generator makes (K = 10, N = 200): a whole-field-sized run, so it
/// is left out of `cargo test`'s budget and run by `.ci/run` (`cargo test --test planner --
/// --ignored`).
#[test]
#[ignore = "whole-size run: .ci/run runs it with --ignored"]
fn large_random_scenario() {
    run_case(
        Shape {
            users: 10,
            slots: 200,
            mass_kg: 1.0,
            duration_s: 4.0,
            load: 2.0,
        },
        99,
    );
}
