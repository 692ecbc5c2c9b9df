//! P4: one SCA step of the paper's Theorem 2 for a fixed allocation, one SOCP.
//!
//! Owns: the step `q^j → q^{j+1}` that minimises propulsion subject to C2, C6, C7 with
//! the harvest replaced by its tangent in `ζ = ‖q[n] − q_k‖²` at `q^j` (a lower bound,
//! since `1/(H²+ζ)` is convex) and the offloading energy `C(2^(l/Bλ) − 1)(H² + ζ)` kept
//! exactly (linear in ζ, convex in q); see `program.rs` for the rows.
//! Must not: decide when to stop or whether to keep the step (that is `alternating.rs`).
use super::program::{solve_program, Alloc, Linearisation, Path, Spec};
use super::solve::{self, Purpose};
use super::PlannerError;
use crate::scenario::Scenario;
use crate::system::{Allocation, Trajectory};

/// The result of one P4 step.
#[derive(Debug, Clone)]
pub struct Step {
    /// The new trajectory, feasible for C2 with `allocation` up to solver tolerance.
    pub trajectory: Trajectory,
    /// Time Clarabel reported, s.
    pub solver_time_s: f64,
}

/// Solves P4 around `current` with `allocation` fixed.
///
/// Errors: when Clarabel finds P4 infeasible (the allocation cannot be served near
/// `current`) or fails to solve it.
pub fn step(
    s: &Scenario,
    current: &Trajectory,
    allocation: &Allocation,
) -> Result<Step, PlannerError> {
    let channels = Linearisation::along(s, current);
    let out = solve_program(
        s,
        &Spec {
            channels: &channels,
            path: Path::Free {
                reference: current,
                disks: None,
            },
            alloc: Alloc::Fixed(allocation),
            purpose: Purpose::Plan,
            tolerance: solve::STANDARD,
            with_propulsion: true,
        },
        "P4",
    )?;
    // The trajectory was free in the spec, so solve_program read it back.
    let trajectory = out.trajectory.expect("a free trajectory is read back");
    Ok(Step {
        trajectory,
        solver_time_s: out.solution.solver_time_s,
    })
}
