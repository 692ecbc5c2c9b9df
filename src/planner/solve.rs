//! Runs Clarabel on an assembled program; the only file that imports clarabel.
//!
//! Owns: the translation of [`Assembled`] into Clarabel's types, the settings
//! (`verbose(false)`, the tolerances asked for, refinement per [`Use`]) and the mapping of every `SolverStatus`
//! onto either a [`Solution`] or a [`PlannerError::Solver`].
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
//! treated the same way for a plan ([`Use::Plan`]): its last iterate
//! is only a candidate that the checker judges. Every other status is an error.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::conic::{Assembled, Cone, Csc};
use super::PlannerError;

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
/// relaxations. (1e-7 for SCA steps was tried: C1's residual then reaches the checker's
/// 1e-6 on K = 32.)
pub const STANDARD: f64 = 1e-8;

/// The tolerance for P2. At 1e-8, P2's f_u is fixed only to about 1e-4 on the plateaus
/// where the UAV's backlog is positive (the objective is flat to second order there), too
/// coarse to see Theorem 1's monotone f_u; at 1e-11 it is monotone to 1e-5 and matches the
/// independent reference to 5e-5 (the reference's own tolerance shows there too).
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

/// What a solve's answer is for; it decides how a stall is taken and how hard Clarabel
/// works on each linear system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Use {
    /// A plan, which the independent checker judges afterwards: a stalled solve
    /// (`InsufficientProgress`) is returned as a reduced-accuracy candidate, and iterative
    /// refinement of the KKT solves is off at the [`STANDARD`] tolerance. Refinement was a
    /// fifth of the work there (callgrind: joint steps on K = 10, N = 100, 13.8e9
    /// instructions with Clarabel's default of up to 10 refinement steps, 10.8e9 without)
    /// and made no outcome worse: the same SCA trace to 2e-9 relative, and at K = 32,
    /// N = 200 every step `Solved` where one had stalled. P2 at [`TIGHT`] keeps it: without,
    /// the paper's P2 took 58–65 iterations instead of 36.
    Plan,
    /// A bound read from the dual objective: a stall is an error, and refinement stays
    /// on (without it a round of the paper's bound ended `AlmostSolved`, which certifies
    /// nothing, and the gap rose from 5.1e-8 to 4.9e-7).
    Bound,
}

/// Solves `program` to `tolerance` (gap and feasibility) for `purpose`; `what` names it
/// in errors ("P2", "joint step", …).
pub fn solve(
    program: &Assembled,
    tolerance: f64,
    purpose: Use,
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
        iterative_refinement_enable: purpose == Use::Bound || tolerance < STANDARD,
        ..DefaultSettings::default()
    };
    let p = to_clarabel(&program.p);
    let a = to_clarabel(&program.a);
    let mut solver =
        DefaultSolver::new(&p, &program.c, &a, &program.b, &cones, settings).map_err(|e| {
            PlannerError::Solver {
                program: what,
                status: format!("setup failed: {e}"),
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
        SolverStatus::InsufficientProgress if purpose == Use::Plan => Accuracy::Reduced,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(PlannerError::Infeasible {
                reason: format!("{what}: Clarabel certified the program infeasible"),
            })
        }
        status @ (SolverStatus::Unsolved
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostDualInfeasible
        | SolverStatus::MaxIterations
        | SolverStatus::MaxTime
        | SolverStatus::NumericalError
        | SolverStatus::InsufficientProgress
        | SolverStatus::CallbackTerminated) => {
            return Err(PlannerError::Solver {
                program: what,
                status: format!("{status:?}"),
            })
        }
    };
    Ok(Solution {
        x: sol.x.clone(),
        dual_objective: sol.obj_val_dual + program.c0,
        accuracy,
        solver_time_s: sol.solve_time,
    })
}
