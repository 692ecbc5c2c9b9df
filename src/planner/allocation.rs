//! P2: the optimal allocation for a fixed trajectory, as one conic program.
//!
//! Owns: the call of the shared program with the trajectory fixed and the allocation
//! free, and the acceptance of the result.
//! Must not: move the trajectory or evaluate energies itself (that is `system.rs`).
//!
//! P2 is convex (2^x through exponential cones, f³ through power cones, see
//! `program.rs`), so Clarabel's answer is its global optimum. Its optimum is unique in
//! `f_u` and in the objective but not in `(l, f_k)`. The tie-break is the interior-point
//! method's own: its iterates follow the central path, whose limit is the analytic centre
//! of the optimal set, so among optimal `(l, f_k)` it returns the most central one, the
//! same one for the same input (Clarabel is deterministic, single-threaded here). An
//! explicit lexicographic term `ε Σ (user energy)` was tried and dropped: it made the
//! program worse conditioned (2.6× the solve time, and f_u 100× less accurate at the
//! same tolerances). The harvest in C2 is tightened by a relative 1e-9 so that solver
//! tolerance never shows as a violation (`program::Purpose`).
use super::program::{solve_program, Alloc, Link, Path, Purpose, Spec};
use super::solve;
use super::{verified, PlannerError};
use crate::scenario::Scenario;
use crate::system::{Allocation, Energies, Trajectory};

/// P2's answer for one trajectory.
#[derive(Debug, Clone)]
pub struct Allocated {
    /// The optimal allocation (checked).
    pub allocation: Allocation,
    /// Its energies on the trajectory (per `system::energies`).
    pub energies: Energies,
    /// Time Clarabel reported, s.
    pub solver_time_s: f64,
}

/// Solves P2 on `trajectory` (N + 1 points).
///
/// Errors: [`PlannerError::Infeasible`] when no allocation serves every user on it,
/// [`PlannerError::Solver`] or [`PlannerError::Numerical`] when Clarabel fails.
pub fn allocate(s: &Scenario, trajectory: &Trajectory) -> Result<Allocated, PlannerError> {
    if trajectory.len() != s.slots + 1 {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the trajectory has {} points, the scenario needs N + 1 = {}",
                trajectory.len(),
                s.slots + 1
            ),
        });
    }
    let links = Link::along(s, trajectory);
    let out = solve_program(
        s,
        &Spec {
            links: &links,
            path: Path::Fixed,
            alloc: Alloc::Free,
            purpose: Purpose::Plan,
            tolerance: solve::TIGHT,
            with_propulsion: false,
        },
        "P2",
    )?;
    // The allocation is present because it was free (see solve_program).
    let allocation = out.allocation.ok_or(PlannerError::Solver {
        program: "P2",
        status: "no allocation in the solution".into(),
    })?;
    let energies = verified(s, trajectory, &allocation, "P2")?;
    Ok(Allocated {
        allocation,
        energies,
        solver_time_s: out.solution.solver_time_s,
    })
}
