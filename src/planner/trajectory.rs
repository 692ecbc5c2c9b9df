//! P4: one SCA step of the paper's Theorem 2 for a fixed allocation, one SOCP.
//!
//! Owns: the step `q^j → q^{j+1}` that minimises propulsion subject to C2, C6, C7 with
//! the harvest replaced by its tangent in `ζ = ‖q[n] − q_k‖²` at `q^j` (a lower bound,
//! since `1/(H²+ζ)` is convex) and the offloading energy `C(2^(l/Bλ) − 1)(H² + ζ)` kept
//! exactly (linear in ζ, convex in q); see `program.rs` for the rows.
//! Must not: decide when to stop or whether to keep the step (that is `alternating.rs`).
use super::program::{solve_program, Alloc, Link, Path, Purpose, Spec};
use super::solve;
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
pub fn step(
    s: &Scenario,
    current: &Trajectory,
    allocation: &Allocation,
) -> Result<Step, PlannerError> {
    let links = Link::along(s, current);
    let out = solve_program(
        s,
        &Spec {
            links: &links,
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
    let trajectory = out.trajectory.ok_or(PlannerError::Solver {
        program: "P4",
        status: "no trajectory in the solution".into(),
    })?;
    Ok(Step {
        trajectory,
        solver_time_s: out.solution.solver_time_s,
    })
}
