//! What the tracking margin costs: the chosen plan re-planned with the margin at 1.
//!
//! Owns: the margin-1 run of the default job and `margin_cost_j`.
//! Must not: change the chosen plan.
//!
//! A plan within m of every limit is within all of it, so the chosen plan is a feasible
//! start for the same scenario at margin 1 (C11 kept): joint SCA from it, with its
//! allocation as iteration 0, only lowers the objective. On a job with a coarse grid
//! ([`refine::job_grid`]) the margin-1 scenario is instead planned coarse to fine from
//! the coarse plan of joint from the line (feasible at margin 1 too), on the second
//! thread beside the chosen run, and that run is kept when it ends below the chosen plan
//! (else the descent from the chosen plan runs after it). `margin_cost_j` is the chosen plan's
//! objective less that run's, so it is never negative; being a local optimum, the
//! margin-1 run can stop above the margin-1 optimum, which makes the figure a lower
//! estimate of the cost against that optimum.
use super::{Begun, JobObserver, JobResult, RunId, Shared, Task};
use crate::planner::{joint_from, refine, Allocated, PlannedRun, RunOptions, Start};
use crate::scenario::Scenario;

/// The margin-1 run's task: it solves its start itself (or continues the chosen plan).
const MARGIN_ONE: Task = Task::Run {
    run: RunId::MarginOne,
    from: None,
};

/// The margin-1 scenario planned coarse to fine from the coarse plan `from` was carried
/// from, when the margin is below 1: a run the job's second thread makes beside the
/// chosen one (see the module's notes). `None` when `from` was not planned coarse, or
/// when a program of that run fails (the job then descends from the chosen plan).
pub(super) fn planned_unmargined<O: JobObserver>(
    s: &Scenario,
    from: &Begun,
    opts: &RunOptions,
    shared: &Shared<'_, O>,
) -> Option<PlannedRun> {
    if s.airframe.dynamics.tracking_margin >= 1.0 {
        return None;
    }
    let coarse = from.coarse.as_ref()?;
    let one = s.without_margin();
    let c = refine::job_grid(&one)?;
    shared.task(MARGIN_ONE, |obs| {
        // A plan within the margin is within margin 1: the coarse plan is a start there.
        let coarse_one = refine::converged(&c, coarse, opts).ok()?;
        let q = refine::carried(&one, &coarse_one).ok()?;
        Some(joint_from(
            &one,
            &Start::for_joint(&one, &q).ok()?,
            opts,
            obs,
        ))
    })
}

/// The margin-1 run, when the margin is below 1: `planned` when it ends below the chosen
/// plan, else joint on `s` at margin 1 from `chosen`.
pub(super) fn unmargined<O: JobObserver>(
    s: &Scenario,
    chosen: &PlannedRun,
    planned: Option<PlannedRun>,
    opts: &RunOptions,
    shared: &Shared<'_, O>,
) -> Option<PlannedRun> {
    if s.airframe.dynamics.tracking_margin >= 1.0 {
        return None;
    }
    if let Some(run) = planned.filter(|r| r.energies.objective < chosen.energies.objective) {
        return Some(run);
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
    Some(shared.task(MARGIN_ONE, |obs| joint_from(&one, &start, opts, obs)))
}

impl JobResult {
    /// The chosen plan's objective less the margin-1 run's, J (see the module's notes).
    pub fn margin_cost_j(&self) -> Option<f64> {
        self.margin_one
            .as_ref()
            .map(|one| self.chosen.energies.objective - one.energies.objective)
    }
}
