//! The default algorithm: SCA over trajectory and allocation together.
//!
//! Owns: the joint iteration and its stopping test.
//! Must not: build rows itself (the program is `program.rs`) or evaluate energies
//! (`system.rs`).
//!
//! # The convex step at the current trajectory `q^j`
//! With `z_j = ‖q^j[n] − q_k‖²`, `g = H² + z_j`, `ζ ≥ ‖q[n] − q_k‖²`, `u = l ln2/(Bλ)`:
//! - harvest `δηPu β0/(H² + ζ) ≥ δηPu β0/g − δηPu β0/g² (ζ − z_j)` (Theorem 2: tangent of a
//!   convex function of ζ, a lower bound, tight at `z_j`);
//! - offloading `C(e^u − 1)(H² + ζ)`, `C = λσ²/β0`, the product of a convex increasing
//!   function of l and of ζ, is bounded above by
//!   `C[g·exp(u + (ζ − z_j)/g) − (H² + ζ)]`:
//!   split it as `C e^u (H² + ζ) − C (H² + ζ)`; the second part is linear (exact); in the
//!   first, `H² + ζ = g (1 + (ζ − z_j)/g) ≤ g exp((ζ − z_j)/g)` because `1 + x ≤ eˣ`. The
//!   bound is jointly convex (exp of an affine function, minus an affine one), equal to
//!   the true energy at `ζ = z_j` for every l, and has the same gradient there, so SCA
//!   limits are KKT points of P1. It is one exponential cone per (k, n):
//!   `(u + (ζ − z_j)/g, 1, ŵ) ∈ K_exp`.
//!
//! Both surrogates stay valid when `ζ` exceeds the true squared distance (true use grows
//! and true harvest falls with distance), so the epigraph `ζ ≥ ‖q − q_k‖²` loses nothing.
//! Hence every iterate is feasible for P1, the previous iterate is feasible for the next
//! step, and the objective (propulsion + UAV computing) cannot rise: the trace is
//! monotone. The step is one conic program with O(N K) non-zeros.
use super::program::{solve_program, Alloc, Disks, Linearisation, Path, Spec};
use super::solve::{self, Purpose};
use super::{verified, Observer, PlannedRun, PlannerError, RunOptions, Start, Stop};
use crate::scenario::Scenario;
use crate::system::{Allocation, Energies, Trajectory};

/// Runs the joint SCA from `init` (N + 1 points; P2 gives its starting allocation).
///
/// Stops when an iteration lowers the objective by at most ξ1 (Algorithm 1's outer test;
/// the joint step moves trajectory and allocation at once, so there is no inner loop for
/// ξ), or when a step would not lower the objective (solver precision reached), or after
/// `opts.max_iterations` iterations; see [`PlannedRun::stop`]. A step whose program fails
/// ends the run at the last checked iterate ([`Stop::StepFailed`]); only the start (P2 on
/// `init`) can make it an error.
///
/// The first step needs only the trajectory, not P2's allocation, so the two are solved
/// on two threads; [`joint_from`] takes a start that is already solved.
///
/// Errors: when P2 on `init` fails (see [`Start::new`]).
pub fn joint(
    s: &Scenario,
    init: &Trajectory,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> Result<PlannedRun, PlannerError> {
    let (start, first) = std::thread::scope(|scope| {
        let first = (opts.max_iterations > 0).then(|| scope.spawn(|| step_with_retries(s, init)));
        let start = Start::new(s, init);
        // A panic on the other thread is a bug: pass it on as one.
        let first = first.map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        (start, first)
    });
    let run = PlannedRun::from_start(&start?, obs);
    Ok(iterate(s, run, first, opts, obs))
}

/// Runs the joint SCA from a solved start, as [`joint`] does.
pub fn joint_from(
    s: &Scenario,
    start: &Start,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> PlannedRun {
    let run = PlannedRun::from_start(start, obs);
    iterate(s, run, None, opts, obs)
}

/// Continues a joint run (its last iterate the current one) for up to
/// `opts.max_iterations` more iterations, numbering them on from its trace.
pub fn joint_continue(
    s: &Scenario,
    run: PlannedRun,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> PlannedRun {
    iterate(s, run, None, opts, obs)
}

/// The iteration from `run`'s start; `first` is the first step when already solved.
fn iterate(
    s: &Scenario,
    mut run: PlannedRun,
    mut first: Option<Result<Step, PlannerError>>,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> PlannedRun {
    for _ in 0..opts.max_iterations {
        let (next_q, next_a, next_e, solver_time_s) = match first
            .take()
            .unwrap_or_else(|| step_with_retries(s, &run.trajectory))
        {
            Ok(next) => next,
            Err(e) => {
                run.stop = Stop::StepFailed(e);
                return run;
            }
        };
        if next_e.objective >= run.energies.objective {
            // The step cannot improve at solver precision: the current plan is the limit.
            run.stop = Stop::NoImprovement;
            return run;
        }
        let gain_j = run.energies.objective - next_e.objective;
        run.accept(next_q, next_a, next_e, solver_time_s, obs);
        if gain_j <= s.tolerance_j {
            run.stop = Stop::Converged;
            return run;
        }
    }
    run
}

type Step = (Trajectory, Allocation, Energies, f64);

/// A joint step from `current`; when its program fails (a long step can push the
/// exponential cones far from their tangent point and stall the interior-point method),
/// the same step again inside trust regions `‖q[n] − q^j[n]‖ ≤ ρ`, ρ = Vmax δ, then Vmax δ/8.
/// A trust region keeps every property of the step (the current point stays feasible, so
/// the objective cannot rise) and is inactive at a limit point, which stays a KKT point.
///
/// When all three fail and the last answer was one the checker refuses (C1's residual at
/// [`solve::STANDARD`] can exceed its 1e-6 where the users' backlogs are large), the step
/// is solved once more at [`solve::TIGHT`]. Last, so that a run any of the first three
/// serves is the run it was.
fn step_with_retries(s: &Scenario, current: &Trajectory) -> Result<Step, PlannerError> {
    let reach_m = s.max_speed_mps * s.slot_s();
    let trusted = |trust_m| step(s, current, Some(trust_m), solve::STANDARD);
    match step(s, current, None, solve::STANDARD)
        .or_else(|_| trusted(reach_m))
        .or_else(|_| trusted(reach_m / 8.0))
    {
        Err(PlannerError::Numerical { .. }) => step(s, current, None, solve::TIGHT),
        other => other,
    }
}

/// One joint step from `current`, optionally in a trust region of radius `trust_m`: the
/// checked plan, its energies and Clarabel's time.
fn step(
    s: &Scenario,
    current: &Trajectory,
    trust_m: Option<f64>,
    tolerance: f64,
) -> Result<Step, PlannerError> {
    let channels = Linearisation::along(s, current);
    let radius_m = trust_m.map(|r| vec![r; current.len()]);
    let disks = radius_m.as_deref().map(|radius_m| Disks {
        centre: current,
        radius_m,
    });
    let out = solve_program(
        s,
        &Spec {
            channels: &channels,
            path: Path::Free {
                reference: current,
                disks,
            },
            alloc: Alloc::Free,
            purpose: Purpose::Plan,
            tolerance,
            with_propulsion: true,
        },
        "joint step",
    )?;
    // Both were free in the spec, so solve_program read both back.
    let q = out.trajectory.expect("a free trajectory is read back");
    let a = out.allocation.expect("a free allocation is read back");
    let e = verified(s, &q, &a, "joint step")?;
    Ok((q, a, e, out.solution.solver_time_s))
}
