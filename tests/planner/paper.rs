//! The planner on the paper scenario, T = 2.0..3.0 s, against the independent reference
//! plans in `tests/data/reference/` (see its README).
use mavplan::planner::{
    allocate, alternating::alternating, alternating_from, baselines, bound, joint::joint,
    joint_from, PlannedRun, RunOptions, Start, FEASIBILITY_TOL,
};
use mavplan::scenario::Scenario;
use mavplan::system::{self, Trajectory};
use serde_json::Value;

/// The horizons `cargo test` runs: the two ends of the reference's range.
const ENDS: [&str; 2] = ["2.0", "3.0"];
/// The horizons between them, left out of `cargo test`'s time budget and run by `.ci/run`
/// (`cargo test --test planner -- --ignored`).
const INSIDE: [&str; 4] = ["2.2", "2.4", "2.6", "2.8"];

fn paper(duration: &str) -> Scenario {
    Scenario::paper()
        .with_duration(duration.parse().expect("a number"))
        .expect("the paper scenario is feasible for T in 2..3")
}

fn reference(duration: &str) -> Value {
    let path = format!("tests/data/reference/paper_T{duration}.json");
    let text = std::fs::read_to_string(&path).expect("reference file");
    serde_json::from_str(&text).expect("reference JSON")
}

fn points(v: &Value) -> Trajectory {
    v.as_array()
        .expect("q is an array")
        .iter()
        .map(|p| [p[0].as_f64().expect("x"), p[1].as_f64().expect("y")])
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn assert_feasible(s: &Scenario, run: &PlannedRun, what: &str) {
    let v = system::check(s, &run.trajectory, &run.allocation)
        .expect("shapes")
        .max();
    assert!(v <= FEASIBILITY_TOL, "{what}: violation {v:e}");
}

/// At the ends of the range, P2 on each reference trajectory reproduces the reference's UAV computing to 1e-6 and
/// its f_u to 5e-5 of the largest f_u (on the plateaus where the UAV's backlog is positive
/// the objective is flat to second order, so f_u is fixed only to about the square root of
/// the solvers' tolerances, the reference's included), and f_u is non-decreasing over
/// slots (Theorem 1) to 1e-5 of the largest.
#[test]
fn p2_reproduces_the_reference_allocations() {
    ENDS.into_iter().for_each(p2_case);
}

/// [`p2_reproduces_the_reference_allocations`] at the horizons between the ends.
#[test]
#[ignore = "the reference's inner horizons: .ci/run runs them with --ignored"]
fn p2_reproduces_the_reference_allocations_inside() {
    INSIDE.into_iter().for_each(p2_case);
}

fn p2_case(duration: &str) {
    let s = paper(duration);
    let r = reference(duration);
    for (name, plan) in r["plans"].as_object().expect("plans") {
        let q = points(&plan["q"]);
        let got = allocate(&s, &q).expect("P2 solves");
        let want_j = plan["uav_computing"].as_f64().expect("uav_computing");
        let rel = (got.energies.uav_computing - want_j).abs() / want_j;
        assert!(
            rel < 1e-6,
            "T={duration} {name}: UAV computing {} vs {want_j}",
            got.energies.uav_computing
        );
        let want_fu = floats(&plan["fu_Hz"]);
        let fu = &got.allocation.uav_cpu_hz;
        let scale = want_fu.iter().cloned().fold(0.0, f64::max);
        for (n, (a, b)) in fu.iter().zip(&want_fu).enumerate() {
            assert!(
                (a - b).abs() <= 5e-5 * scale,
                "T={duration} {name}: f_u[{n}] {a} vs {b}"
            );
        }
        // Theorem 1: non-decreasing, up to solver accuracy (f_u is fixed only to about
        // the square root of the objective's tolerance).
        for n in 2..s.slots {
            assert!(
                fu[n] >= fu[n - 1] - 1e-5 * scale,
                "T={duration} {name}: f_u falls at slot {n}: {} -> {}",
                fu[n - 1],
                fu[n]
            );
        }
    }
}

/// The whole default job at the ends of the range: every plan feasible; joint never worse than
/// Scheme 1, Scheme 2 or either alternating run, monotone and converged; matching the
/// reference optimum; every plan above the certified bound, whose gap is below 1e-6.
#[test]
fn joint_beats_every_baseline_and_is_certified() {
    ENDS.into_iter().for_each(joint_case);
}

/// [`joint_beats_every_baseline_and_is_certified`] at the horizons between the ends.
#[test]
#[ignore = "the reference's inner horizons: .ci/run runs them with --ignored"]
fn joint_beats_every_baseline_and_is_certified_inside() {
    INSIDE.into_iter().for_each(joint_case);
}

fn joint_case(duration: &str) {
    let opts = RunOptions::default();
    let s = paper(duration);
    let r = reference(duration);
    let line = baselines::straight(&s).expect("line");
    let semi = baselines::semicircle(&s).expect("half circle fits");
    let scheme1 = allocate(&s, &line).expect("scheme 1");
    let scheme1_j = system::energies(&s, &line, &scheme1.allocation).objective;
    let scheme2 = allocate(&s, &semi).expect("scheme 2");
    let scheme2_j = system::energies(&s, &semi, &scheme2.allocation).objective;
    let best = joint(&s, &line, &opts, &mut ()).expect("joint");
    let alt_line = alternating(&s, &line, &opts, &mut ()).expect("alternating, line");
    let alt_semi = alternating(&s, &semi, &opts, &mut ()).expect("alternating, half circle");
    for (run, what) in [
        (&best, "joint"),
        (&alt_line, "alt line"),
        (&alt_semi, "alt semi"),
    ] {
        assert_feasible(&s, run, what);
    }
    let joint_j = best.energies.objective;
    assert!(
        best.stop.converged(),
        "T={duration}: joint did not converge"
    );
    for w in best.objectives_j.windows(2) {
        assert!(w[1] <= w[0], "T={duration}: trace rises");
    }
    assert_eq!(best.objectives_j[0], scheme1_j, "joint starts at Scheme 1");
    for (other, what) in [
        (scheme1_j, "Scheme 1"),
        (scheme2_j, "Scheme 2"),
        (alt_line.energies.objective, "alternating from the line"),
        (
            alt_semi.energies.objective,
            "alternating from the half circle",
        ),
    ] {
        assert!(
            joint_j <= other,
            "T={duration}: joint {joint_j} > {what} {other}"
        );
    }
    // From the line, Algorithm 1's P4 returns the line: it stays at Scheme 1.
    assert!((alt_line.energies.objective - scheme1_j).abs() <= 1e-9 * scheme1_j);
    assert_eq!(alt_line.trajectory, line);
    let want_j = r["plans"]["joint_sca_from_line"]["total"]
        .as_f64()
        .expect("total");
    assert!(
        (joint_j - want_j).abs() <= 1e-7 * want_j,
        "T={duration}: joint {joint_j} vs reference {want_j}"
    );
    let b = bound::certified(&s, joint_j, &mut ()).expect("bound");
    assert!(b.simple_j <= b.lower_bound_j);
    for other in [joint_j, scheme1_j, scheme2_j, alt_semi.energies.objective] {
        assert!(b.lower_bound_j <= other);
    }
    let gap = (joint_j - b.lower_bound_j) / joint_j;
    assert!(gap < 1e-6, "T={duration}: certified gap {gap:e}");
    eprintln!(
        "T={duration}: joint {joint_j:.7} (ref {want_j:.7}, diff {:+.1e}) scheme1 {scheme1_j:.7} scheme2 {scheme2_j:.7} alt-line {:.7} alt-semi {:.7} bound {:.7} simple {:.7} gap {gap:.1e} iters {} alt-semi iters {}",
        joint_j - want_j,
        alt_line.energies.objective,
        alt_semi.energies.objective,
        b.lower_bound_j,
        b.simple_j,
        best.objectives_j.len() - 1,
        alt_semi.objectives_j.len() - 1,
    );
}

/// Scheme 2 bulges toward the users' bit-weighted centroid (north here), and is refused
/// when the half circle is longer than Vmax·T.
#[test]
fn semicircle_bulges_toward_the_users_and_can_be_infeasible() {
    let s = paper("2.0");
    let semi = baselines::semicircle(&s).expect("fits");
    assert!(semi[s.slots / 2][1] > 4.9);
    // π·10/2 ≈ 15.7 m > 10 m/s · 1.2 s.
    let short = paper("2.0").with_duration(1.2).expect("line still fits");
    assert!(baselines::semicircle(&short).is_err());
    assert!(baselines::straight(&short).is_ok());
}

/// A run from a shared, already solved start is the run that solves its own start: the
/// same plan and the same trace, bit for bit (joint solves its start beside its first
/// step on a second thread; Clarabel is deterministic).
#[test]
fn runs_from_a_shared_start_equal_runs_that_solve_it() {
    let s = paper("2.0");
    let opts = RunOptions::default();
    for init in [baselines::straight(&s), baselines::semicircle(&s)] {
        let init = init.expect("both paths exist at T = 2 s");
        let start = Start::new(&s, &init).expect("P2 on the start");
        let trace = |r: &PlannedRun| -> Vec<f64> { r.objectives_j.clone() };
        let pairs = [
            (
                joint(&s, &init, &opts, &mut ()).expect("joint"),
                joint_from(&s, &start, &opts, &mut ()),
            ),
            (
                alternating(&s, &init, &opts, &mut ()).expect("alternating"),
                alternating_from(&s, &start, &opts, &mut ()),
            ),
        ];
        for (own, shared) in pairs {
            assert_eq!(own.trajectory, shared.trajectory);
            assert_eq!(own.allocation, shared.allocation);
            assert_eq!(trace(&own), trace(&shared));
            assert_eq!(own.stop, shared.stop);
        }
    }
}
