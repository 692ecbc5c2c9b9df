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
//! same one for the same input (Clarabel is deterministic, single-threaded here), without
//! an explicit tie-break term that would worsen the program's conditioning. The harvest
//! in C2 is tightened by a relative 1e-9 so that solver tolerance never shows as a
//! violation (`solve::Purpose::Plan`).
use super::program::{solve_program, Alloc, Linearisation, Path, Spec};
use super::solve::{self, Purpose};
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
    allocate_to(s, trajectory, solve::TIGHT)
}

/// P2 at the joint steps' [`solve::STANDARD`] tolerance, for a start that only a joint
/// run continues: its allocation is replaced by the first step, and the tolerance
/// [`solve::TIGHT`] serves (f_u to 1e-5) is the reported baselines' need, not the run's.
/// Where Clarabel stops short of it with an answer the checker refuses (seen on a looping
/// path carried from a coarse grid: C1 off by 2e-4), P2 is solved at [`solve::TIGHT`].
pub(super) fn allocate_for_joint(
    s: &Scenario,
    trajectory: &Trajectory,
) -> Result<Allocated, PlannerError> {
    match allocate_to(s, trajectory, solve::STANDARD) {
        Err(PlannerError::Numerical { .. }) => allocate(s, trajectory),
        other => other,
    }
}

fn allocate_to(
    s: &Scenario,
    trajectory: &Trajectory,
    tolerance: f64,
) -> Result<Allocated, PlannerError> {
    if trajectory.len() != s.slots + 1 {
        return Err(PlannerError::Infeasible {
            reason: format!(
                "the trajectory has {} points, the scenario needs N + 1 = {}",
                trajectory.len(),
                s.slots + 1
            ),
        });
    }
    let channels = Linearisation::along(s, trajectory);
    let out = solve_program(
        s,
        &Spec {
            channels: &channels,
            path: Path::Fixed,
            alloc: Alloc::Free,
            purpose: Purpose::Plan,
            tolerance,
            with_propulsion: false,
        },
        "P2",
    )?;
    // The allocation was free in the spec, so solve_program read it back.
    let allocation = out.allocation.expect("a free allocation is read back");
    let energies = verified(s, trajectory, &allocation, "P2")?;
    Ok(Allocated {
        allocation,
        energies,
        solver_time_s: out.solution.solver_time_s,
    })
}
