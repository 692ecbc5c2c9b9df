//! The job's policy: when a bound is redone, and which of two bounds is kept.
use super::*;
use crate::planner::SolverFailure;

fn bound_at(lower_bound_j: f64) -> Result<Bound, PlannerError> {
    Ok(Bound {
        lower_bound_j,
        simple_j: 0.0,
        rounds: Vec::new(),
        final_radius_m: 0.0,
        solver_time_s: 0.0,
    })
}

fn failed() -> Result<Bound, PlannerError> {
    Err(PlannerError::Solver {
        program: "bound (total)",
        failure: SolverFailure::NumericalError,
    })
}

#[test]
fn a_bound_is_redone_only_for_a_better_plan_it_leaves_loose() {
    // The incumbent is already the best plan: nothing to gain.
    assert!(!redo_bound(&bound_at(90.0), 100.0, 100.0));
    // A better plan, but the certificate is tight on it (gap 1e-7).
    assert!(!redo_bound(
        &bound_at(99.99999),
        100.0,
        99.99999 / (1.0 - 1e-7)
    ));
    // A better plan with a loose certificate, or a failed one.
    assert!(redo_bound(&bound_at(90.0), 100.0, 95.0));
    assert!(redo_bound(&failed(), 100.0, 95.0));
}

#[test]
fn of_two_bounds_the_higher_or_the_successful_one_is_kept() {
    let lb = |b: Result<Bound, PlannerError>| b.map(|b| b.lower_bound_j).ok();
    assert_eq!(lb(higher(bound_at(90.0), Some(bound_at(91.0)))), Some(91.0));
    assert_eq!(lb(higher(bound_at(92.0), Some(bound_at(91.0)))), Some(92.0));
    assert_eq!(lb(higher(failed(), Some(bound_at(91.0)))), Some(91.0));
    assert_eq!(lb(higher(bound_at(92.0), Some(failed()))), Some(92.0));
    assert_eq!(lb(higher(bound_at(92.0), None)), Some(92.0));
    assert_eq!(lb(higher(failed(), None)), None);
}
