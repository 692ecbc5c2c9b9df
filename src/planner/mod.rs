//! The planner: energy-minimal trajectory and allocation for a [`Scenario`].
//!
//! Owns: the optimisation (P2 allocation, P4 trajectory, Algorithm 1, the joint SCA,
//! the paper's baselines and a certified lower bound), for the paper's propulsion model
//! and the rotary-wing one, with or without C9/C10, all of it through Clarabel.
//! Must not: evaluate the model a second way (energies and feasibility come from
//! [`crate::system`]), read the clock, print, or touch files. Progress leaves through an
//! [`Observer`] that the caller supplies and timestamps.
//!
//! Every plan returned has passed [`crate::system::check`] at [`FEASIBILITY_TOL`].
//!
//! # Layout
//! - `conic`: a small builder over Clarabel's CSC form and cones.
//! - `solve`: the only file that imports clarabel; status → error.
//! - `program`: the P1-shaped conic program with per-slot models, shared by every step.
//! - `profile`: the trapezoid and S-curve speed profiles of the re-timed starts.
//! - [`fence`](mod@fence): C12 and C13's rows, the detour starts and the repair of a
//!   start that crosses a zone.
//! - `propulsion`: its rows for the rotary-wing model (the induced power's restriction)
//!   and for C9/C10, and the rotary bound's per-slot minimum power.
//! - [`allocation`]: P2; [`trajectory`]: P4; [`alternating`](mod@alternating): Algorithm 1;
//!   [`joint`](mod@joint): the default SCA; [`baselines`]: Schemes 1 and 2;
//!   [`racetrack`]: the rotary model's own start; [`bound`]: lower bounds.
//! - [`refine`]: coarse to fine, a run planned on a coarser grid as a fine start.
//! - [`job`]: the default job of `mavplan plan`: the chosen algorithm, the baselines and
//!   the bound, on two threads, and its plan.json.
pub mod allocation;
pub mod alternating;
pub mod baselines;
pub mod bound;
mod conic;
pub mod fence;
pub mod job;
pub mod joint;
mod profile;
mod program;
mod propulsion;
pub mod racetrack;
pub mod refine;
mod solve;
pub mod trajectory;

use crate::plane::dist;
use crate::scenario::Scenario;
use crate::system::{self, Allocation, Energies, Trajectory};

pub use allocation::{allocate, Allocated};
pub use alternating::{alternating, alternating_from};
pub use bound::{certified, Bound};
pub use joint::{joint, joint_continue, joint_from};

/// Largest relative violation (MODEL.md's scales) a returned plan may have.
pub const FEASIBILITY_TOL: f64 = 1e-6;

/// Why planning failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerError {
    /// No plan exists (or none of the asked shape), with the reason.
    #[error("infeasible: {reason}")]
    Infeasible {
        /// What makes it infeasible.
        reason: String,
    },
    /// Clarabel stopped without a usable solution.
    #[error("{program}: Clarabel stopped with status {failure}")]
    Solver {
        /// Which program ("P2", "P4", "joint step", "bound").
        program: &'static str,
        /// How it stopped.
        failure: SolverFailure,
    },
    /// A trajectory or allocation without the scenario's shape (e.g. a given start).
    #[error(transparent)]
    Shape(#[from] system::ShapeError),
    /// The solver's answer fails the independent checker.
    #[error("{program}: the solution violates C{constraint} by {violation:e} (relative), above {FEASIBILITY_TOL:e}")]
    Numerical {
        /// Which program.
        program: &'static str,
        /// The worst constraint's number (C1..C13).
        constraint: usize,
        /// Largest relative violation found.
        violation: f64,
    },
}

/// How Clarabel stopped without a usable solution: its `SolverStatus` (mapped in
/// `solve.rs`, the only file that sees Clarabel's types), or a refused setup.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SolverFailure {
    /// Clarabel refused the problem data or settings before solving.
    #[error("setup failed: {0}")]
    Setup(String),
    /// `Unsolved`: the solver did not run to an answer.
    #[error("Unsolved")]
    Unsolved,
    /// `DualInfeasible`: the program is unbounded below.
    #[error("DualInfeasible")]
    DualInfeasible,
    /// `AlmostDualInfeasible`: unbounded below at the reduced tolerances.
    #[error("AlmostDualInfeasible")]
    AlmostDualInfeasible,
    /// `MaxIterations`: the iteration limit was reached.
    #[error("MaxIterations")]
    MaxIterations,
    /// `MaxTime`: the time limit was reached.
    #[error("MaxTime")]
    MaxTime,
    /// `NumericalError`: a factorisation or step failed.
    #[error("NumericalError")]
    NumericalError,
    /// `InsufficientProgress`: the interior-point method stalled (an error for a bound).
    #[error("InsufficientProgress")]
    InsufficientProgress,
    /// `CallbackTerminated`: a user callback stopped the solve.
    #[error("CallbackTerminated")]
    CallbackTerminated,
}

/// Receives progress; the caller timestamps it.
pub trait Observer {
    /// Iteration `k` (0 = the starting plan) reached `objective_j`.
    fn on_iteration(&mut self, k: usize, objective_j: f64);
}

/// An observer that ignores everything.
impl Observer for () {
    fn on_iteration(&mut self, _k: usize, _objective_j: f64) {}
}

/// A finished run of an algorithm.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// N + 1 points, metres.
    pub trajectory: Trajectory,
    /// The allocation.
    pub allocation: Allocation,
    /// Its energies per [`system::energies`].
    pub energies: Energies,
    /// The trace: the objective (propulsion + UAV computing) of the starting plan, then
    /// of every accepted iterate, J.
    pub objectives_j: Vec<f64>,
    /// Time Clarabel reported for the start's P2 and for the programs of every accepted
    /// iteration (a failed step's and the joint step's retries aside), s.
    pub solver_time_s: f64,
    /// Why the iteration stopped.
    pub stop: Stop,
}

/// Why an iterative run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// The stopping test (ξ, ξ1) was met.
    Converged,
    /// The next step did not lower the objective: solver precision reached.
    NoImprovement,
    /// `RunOptions::max_iterations` reached first.
    IterationLimit,
    /// A step's program failed (its solution is discarded; the run keeps the last
    /// checked iterate).
    StepFailed(PlannerError),
}

impl Stop {
    /// Converged or at solver precision.
    pub fn converged(&self) -> bool {
        matches!(self, Stop::Converged | Stop::NoImprovement)
    }
}

/// A trajectory with its P2 allocation: iteration 0 of every run from it, solved once
/// and shared (Scheme 1 is the start of `joint` and of Algorithm 1 from the line).
#[derive(Debug, Clone)]
pub struct Start {
    /// N + 1 points, metres.
    pub trajectory: Trajectory,
    /// P2's answer on it.
    pub allocated: Allocated,
}

impl Start {
    /// Solves P2 on `trajectory`.
    ///
    /// Errors: as [`allocate`] (no allocation serves every user, or Clarabel fails).
    pub fn new(s: &Scenario, trajectory: &Trajectory) -> Result<Start, PlannerError> {
        Ok(Start {
            allocated: allocate(s, trajectory)?,
            trajectory: trajectory.clone(),
        })
    }

    /// P2 on `trajectory` at the joint steps' tolerance, for a start only a joint run
    /// continues (see [`allocation::allocate_for_joint`]).
    pub(crate) fn for_joint(s: &Scenario, trajectory: &Trajectory) -> Result<Start, PlannerError> {
        Ok(Start {
            allocated: allocation::allocate_for_joint(s, trajectory)?,
            trajectory: trajectory.clone(),
        })
    }
}

impl PlannedRun {
    /// The run that has only its start, reported to `obs` as iteration 0.
    pub fn from_start(start: &Start, obs: &mut dyn Observer) -> PlannedRun {
        let energies = start.allocated.energies;
        obs.on_iteration(0, energies.objective);
        PlannedRun {
            trajectory: start.trajectory.clone(),
            allocation: start.allocated.allocation.clone(),
            energies,
            objectives_j: vec![energies.objective],
            solver_time_s: start.allocated.solver_time_s,
            stop: Stop::IterationLimit,
        }
    }

    /// Makes a checked plan the current iterate, records it and reports it to `obs`.
    pub(crate) fn accept(
        &mut self,
        trajectory: Trajectory,
        allocation: Allocation,
        energies: Energies,
        solver_time_s: f64,
        obs: &mut dyn Observer,
    ) {
        self.trajectory = trajectory;
        self.allocation = allocation;
        self.energies = energies;
        self.objectives_j.push(energies.objective);
        self.solver_time_s += solver_time_s;
        obs.on_iteration(self.objectives_j.len() - 1, energies.objective);
    }
}

/// Options of a run of an iterative algorithm; tolerances come from the scenario (ξ, ξ1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunOptions {
    /// Limit on (outer) iterations.
    pub max_iterations: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            max_iterations: 100,
        }
    }
}

/// Rejects a plan that fails the checker at [`FEASIBILITY_TOL`].
///
/// Errors: [`PlannerError::Shape`] for arrays without the scenario's shape,
/// [`PlannerError::Numerical`] for a violation above the tolerance.
pub(crate) fn verified(
    s: &Scenario,
    trajectory: &Trajectory,
    allocation: &Allocation,
    program: &'static str,
) -> Result<Energies, PlannerError> {
    let violations = system::check(s, trajectory, allocation)?.numbered();
    let (constraint, violation) =
        violations.iter().fold(
            (0, 0.0),
            |(i, v), &(j, w)| if w > v { (j, w) } else { (i, v) },
        );
    if violation > FEASIBILITY_TOL {
        return Err(PlannerError::Numerical {
            program,
            constraint,
            violation,
        });
    }
    Ok(system::energies(s, trajectory, allocation))
}

/// Σ_n ‖a[n] − b[n]‖, metres (Algorithm 1's movement test).
pub(crate) fn movement_m(a: &Trajectory, b: &Trajectory) -> f64 {
    a.iter().zip(b).map(|(&p, &q)| dist(p, q)).sum()
}
