//! What the tracking margin costs: the chosen plan re-planned with the margin at 1.
//!
//! Owns: the margin-1 run of the default job and `margin_cost_j`.
//! Must not: change the chosen plan.
//!
//! A plan within m of every limit is within all of it, so the chosen plan is a feasible
//! start for the same scenario at margin 1 (C11 kept): joint SCA from it, with its
//! allocation as iteration 0, only lowers the objective. `margin_cost_j` is the chosen
//! plan's objective less that run's, so it is never negative; being a local descent from
//! the margined plan, the margin-1 run can stop above the margin-1 optimum, which makes
//! the figure a lower estimate of the cost against that optimum.
use super::{JobObserver, JobResult, RunId, Shared, Task};
use crate::planner::{joint_from, Allocated, PlannedRun, RunOptions, Start};
use crate::scenario::Scenario;

/// Joint from `chosen` on `s` with the tracking margin at 1, when it is below 1.
pub(super) fn unmargined<O: JobObserver>(
    s: &Scenario,
    chosen: &PlannedRun,
    opts: &RunOptions,
    shared: &Shared<'_, O>,
) -> Option<PlannedRun> {
    if s.airframe.dynamics.tracking_margin >= 1.0 {
        return None;
    }
    let one = s.without_margin();
    let start = Start {
        trajectory: chosen.trajectory.clone(),
        allocated: Allocated {
            allocation: chosen.allocation.clone(),
            energies: chosen.energies,
            solver_time_s: 0.0,
        },
    };
    let task = Task::Run {
        run: RunId::MarginOne,
        from: None,
    };
    Some(shared.task(task, |obs| joint_from(&one, &start, opts, obs)))
}

impl JobResult {
    /// The chosen plan's objective less the margin-1 run's, J (see the module's notes).
    pub fn margin_cost_j(&self) -> Option<f64> {
        self.margin_one
            .as_ref()
            .map(|one| self.chosen.energies.objective - one.energies.objective)
    }
}
