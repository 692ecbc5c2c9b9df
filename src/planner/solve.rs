//! Runs Clarabel on an assembled program; the only file that imports clarabel.
//!
//! Owns: the translation of [`Assembled`] into Clarabel's types, the settings
//! (`verbose(false)`, the tolerances asked for, refinement per [`Purpose`]) and the
//! mapping of every `SolverStatus` onto either a [`Solution`] or a [`PlannerError`]
//! ([`PlannerError::Solver`] with a [`SolverFailure`], or [`PlannerError::Infeasible`]).
//! Must not: interpret the variables (the callers do), or read the clock — the solve
//! time reported is Clarabel's own measurement, passed on as data.
//!
//! What `AlmostSolved` means here: Clarabel stopped at its reduced tolerances. The
//! solution is returned flagged [`Accuracy::Reduced`]; callers that turn it into a plan
//! accept it only if the independent checker passes it at 1e-6 (after the same
//! conservative polish as a full solve) and, in an iteration, only if it lowers the
//! objective; the lower bound refuses it outright, because a reduced-accuracy dual
//! objective certifies nothing. `InsufficientProgress` (the interior-point method stalled,
//! which happens in late SCA steps whose optimum sits on many cone boundaries at once) is
//! treated the same way for a plan ([`Purpose::Plan`]): its last iterate
//! is only a candidate that the checker judges. Every other status is an error.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::conic::{Assembled, Cone, Csc};
use super::{PlannerError, SolverFailure};

/// How accurately Clarabel solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// `Solved`: full tolerances met.
    Full,
    /// `AlmostSolved` (only the reduced tolerances met), or an accepted
    /// `InsufficientProgress` (a plan's, see [`Use`]).
    Reduced,
}

/// A primal–dual solution.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Primal variables.
    pub x: Vec<f64>,
    /// Dual objective including the builder's constant (a lower bound when the dual
    /// iterate is feasible).
    pub dual_objective: f64,
    /// Solved or AlmostSolved.
    pub accuracy: Accuracy,
    /// Time Clarabel reports for setup and solve, seconds.
    pub solver_time_s: f64,
}

/// Clarabel's default gap and feasibility tolerance, for SCA steps and the bound's
/// relaxations; looser, C1's residual in an SCA step can reach the checker's 1e-6.
pub const STANDARD: f64 = 1e-8;

/// The tolerance for P2. P2's objective is flat to second order in f_u on the plateaus
/// where the UAV's backlog is positive, so f_u is fixed only to about the square root of
/// the tolerance: at 1e-11, to the 1e-5 that shows Theorem 1's monotone f_u and matches
/// the independent reference.
pub const TIGHT: f64 = 1e-11;

fn to_clarabel(m: &Csc) -> CscMatrix<f64> {
    CscMatrix::new(
        m.m,
        m.n,
        m.colptr.clone(),
        m.rowval.clone(),
        m.nzval.clone(),
    )
}

/// What a program is for. It decides the safety margins the program's rows take
/// (`program.rs`) and how Clarabel is run: how a stall is taken and whether iterative
/// refinement polishes each linear system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// A plan, which the independent checker judges afterwards: its constraints are
    /// tightened so that solver tolerance never shows as a violation; a stalled solve
    /// (`InsufficientProgress`) is returned as a reduced-accuracy candidate; iterative
    /// refinement is off at the [`STANDARD`] tolerance (it costs about a fifth of a joint
    /// step and changes no outcome there) and on at [`TIGHT`] (P2 needs it to converge
    /// in few iterations).
    Plan,
    /// A relaxation for a bound, read from the dual objective: never tightened; a stall is
    /// an error, and refinement stays on, so that a round ends `Solved` (a reduced-accuracy
    /// solve certifies nothing).
    Relaxation,
}

/// Solves `program` to `tolerance` (gap and feasibility) for `purpose`; `what` names it
/// in errors ("P2", "joint step", …).
///
/// Errors: [`PlannerError::Infeasible`] when Clarabel certifies the program infeasible,
/// [`PlannerError::Solver`] for a refused setup or any other status without a usable
/// solution (see the module's notes on `AlmostSolved` and `InsufficientProgress`).
pub fn solve(
    program: &Assembled,
    tolerance: f64,
    purpose: Purpose,
    what: &'static str,
) -> Result<Solution, PlannerError> {
    let cones: Vec<SupportedConeT<f64>> = program
        .cones
        .iter()
        .map(|&(cone, dim)| match cone {
            Cone::Zero => SupportedConeT::ZeroConeT(dim),
            Cone::Nonnegative => SupportedConeT::NonnegativeConeT(dim),
            Cone::SecondOrder => SupportedConeT::SecondOrderConeT(dim),
            Cone::Exponential => SupportedConeT::ExponentialConeT(),
            Cone::Power(alpha) => SupportedConeT::PowerConeT(alpha),
        })
        .collect();
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: tolerance,
        tol_gap_rel: tolerance,
        tol_feas: tolerance,
        iterative_refinement_enable: purpose == Purpose::Relaxation || tolerance < STANDARD,
        ..DefaultSettings::default()
    };
    let p = to_clarabel(&program.p);
    let a = to_clarabel(&program.a);
    let mut solver =
        DefaultSolver::new(&p, &program.c, &a, &program.b, &cones, settings).map_err(|e| {
            PlannerError::Solver {
                program: what,
                failure: SolverFailure::Setup(e.to_string()),
            }
        })?;
    solver.solve();
    let sol = &solver.solution;
    tracing::debug!(
        program = what,
        status = ?sol.status,
        iterations = sol.iterations,
        variables = program.c.len(),
        rows = program.b.len(),
        nonzeros = program.a.nzval.len(),
        solve_ms = 1e3 * sol.solve_time,
        "clarabel"
    );
    let accuracy = match sol.status {
        SolverStatus::Solved => Accuracy::Full,
        SolverStatus::AlmostSolved => Accuracy::Reduced,
        SolverStatus::InsufficientProgress if purpose == Purpose::Plan => Accuracy::Reduced,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(PlannerError::Infeasible {
                reason: format!("{what}: Clarabel certified the program infeasible"),
            })
        }
        SolverStatus::Unsolved => return Err(failed(what, SolverFailure::Unsolved)),
        SolverStatus::DualInfeasible => return Err(failed(what, SolverFailure::DualInfeasible)),
        SolverStatus::AlmostDualInfeasible => {
            return Err(failed(what, SolverFailure::AlmostDualInfeasible))
        }
        SolverStatus::MaxIterations => return Err(failed(what, SolverFailure::MaxIterations)),
        SolverStatus::MaxTime => return Err(failed(what, SolverFailure::MaxTime)),
        SolverStatus::NumericalError => return Err(failed(what, SolverFailure::NumericalError)),
        SolverStatus::InsufficientProgress => {
            return Err(failed(what, SolverFailure::InsufficientProgress))
        }
        SolverStatus::CallbackTerminated => {
            return Err(failed(what, SolverFailure::CallbackTerminated))
        }
    };
    Ok(Solution {
        x: sol.x.clone(),
        dual_objective: sol.obj_val_dual + program.c0,
        accuracy,
        solver_time_s: sol.solve_time,
    })
}

fn failed(program: &'static str, failure: SolverFailure) -> PlannerError {
    PlannerError::Solver { program, failure }
}
