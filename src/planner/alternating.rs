//! The paper's Algorithm 1: alternate P2 (allocation) and an SCA loop of P4 (trajectory).
//!
//! Owns: the two loops, their stopping tests (MODEL.md: `Σ_n ‖q^{j+1}[n] − q^j[n]‖ ≤ ξ` for
//! the inner loop, |E^i − E^{i−1}| ≤ ξ1 for the outer loop) and the acceptance of a P4 step.
//! Must not: build programs (that is `allocation.rs`, `trajectory.rs`).
//!
//! A P4 step is kept only when the allocation stays feasible on it (the checker at
//! 1e-6) and it lowers propulsion by more than a relative 1e-9; otherwise, or when P4
//! fails to solve at a point that is feasible by construction, the inner loop ends
//! there. This keeps the run from jittering at solver precision; with P2's tie-break
//! (the central one of its optimal allocations, see `allocation.rs`) the run is
//! reproducible.
//!
//! What happens from a straight start: P4 minimises propulsion alone, and the straight
//! line at constant speed is propulsion's unconstrained minimum; P2's allocation on it
//! is feasible there, so P4 returns the line itself (or a step that does not lower
//! propulsion, which is refused) and the first outer iteration changes nothing. Algorithm 1 started on the line stops at Scheme 1 after one
//! iteration, whatever UAV computing could gain from bending. From a half circle it
//! pulls the path toward the line only as far as the fixed allocation's energy
//! causality allows, and stalls far from the optimum (see the tests).
use super::allocation::allocate;
use super::trajectory::step;
use super::{movement_m, Observer, PlannedRun, PlannerError, RunOptions, Start, Stop};
use crate::scenario::Scenario;
use crate::system::{self, Trajectory};

/// Smallest relative decrease of propulsion that counts as a P4 improvement.
const P4_MIN_GAIN: f64 = 1e-9;

/// Runs Algorithm 1 from `init` (N + 1 points).
///
/// `opts.max_iterations` bounds both the outer loop and each inner loop.
///
/// Errors: when P2 on `init` fails (see [`Start::new`]).
pub fn alternating(
    s: &Scenario,
    init: &Trajectory,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> Result<PlannedRun, PlannerError> {
    Ok(alternating_from(s, &Start::new(s, init)?, opts, obs))
}

/// Runs Algorithm 1 from a solved start; a failing P2 later ends the run at the last
/// checked iterate ([`Stop::StepFailed`]).
pub fn alternating_from(
    s: &Scenario,
    start: &Start,
    opts: &RunOptions,
    obs: &mut dyn Observer,
) -> PlannedRun {
    let mut run = PlannedRun::from_start(start, obs);
    for _ in 0..opts.max_iterations {
        let mut solver_time_s = 0.0;
        // Repeat 2: SCA on P4 with the allocation fixed.
        let mut q = run.trajectory.clone();
        let mut propulsion_j = run.energies.propulsion;
        for _ in 0..opts.max_iterations {
            let Ok(next) = step(s, &q, &run.allocation) else {
                break;
            };
            solver_time_s += next.solver_time_s;
            let check = system::check(s, &next.trajectory, &run.allocation)
                .map_or(f64::INFINITY, |v| v.max());
            let next_propulsion_j = system::propulsion_j(s, &next.trajectory);
            if check > super::FEASIBILITY_TOL
                || next_propulsion_j >= propulsion_j * (1.0 - P4_MIN_GAIN)
            {
                break;
            }
            let moved_m = movement_m(&next.trajectory, &q);
            q = next.trajectory;
            propulsion_j = next_propulsion_j;
            if moved_m <= s.tolerance_m {
                break;
            }
        }
        if q == run.trajectory {
            // No P4 step was kept: P2 would see the same trajectory and return the same
            // allocation, so E^i = E^{i−1} and Algorithm 1 stops; that P2 is skipped.
            run.stop = Stop::Converged;
            break;
        }
        // P2 on the new trajectory.
        let next = match allocate(s, &q) {
            Ok(next) => next,
            Err(e) => {
                run.stop = Stop::StepFailed(e);
                return run;
            }
        };
        solver_time_s += next.solver_time_s;
        let change_j = (next.energies.objective - run.energies.objective).abs();
        run.accept(q, next.allocation, next.energies, solver_time_s, obs);
        if change_j <= s.tolerance_j {
            run.stop = Stop::Converged;
            break;
        }
    }
    run
}
