//! The job's shared starts and the caller's observer, shared by its two threads.
//!
//! Owns: the [`Begun`] starts and the [`Shared`] observer that wraps every task in its
//! events. Must not: decide which tasks run (that is `job.rs`).
use std::sync::{Mutex, PoisonError};

use super::{Event, JobObserver, RunId, StartId, Task};
use crate::planner::bound::{self, Bound};
use crate::planner::{refine, Observer, PlannedRun, PlannerError, RunOptions, Start};
use crate::scenario::Scenario;
use crate::system::Trajectory;

/// A start solved once for several runs.
pub(super) struct Begun {
    pub(super) id: StartId,
    pub(super) start: Result<Start, PlannerError>,
    /// The coarse plan a start planned coarse to fine was carried from.
    pub(super) coarse: Option<Trajectory>,
}

/// The caller's observer, shared by the job's two threads.
pub(super) struct Shared<'o, O>(pub(super) Mutex<&'o mut O>);

impl<O: JobObserver> Shared<'_, O> {
    fn send(&self, event: Event) {
        // A poisoned lock means the other thread panicked; that panic is resumed when it
        // is joined, and the observer's state is only progress.
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .on_event(event);
    }

    /// Runs `f` as `task`: between its `Began` and `Ended`, with its iterations reported
    /// as the task's.
    pub(super) fn task<T>(&self, task: Task, f: impl FnOnce(&mut dyn Observer) -> T) -> T {
        self.send(Event::Began(task));
        let out = f(&mut Reporter { shared: self, task });
        self.send(Event::Ended(task));
        out
    }

    /// Solves P2 on `path` as the shared start `id`.
    pub(super) fn begin(
        &self,
        s: &Scenario,
        id: StartId,
        path: Result<Trajectory, PlannerError>,
    ) -> Begun {
        let start = self.task(Task::Start(id), |_| path.and_then(|q| Start::new(s, &q)));
        Begun {
            id,
            start,
            coarse: None,
        }
    }

    /// The start `id` planned coarse to fine: `coarse`'s plan from `path`
    /// ([`refine::planned`], itself coarse to fine while a coarser grid exists), carried to
    /// `s`'s slots and P2 solved there at the joint steps' tolerance
    /// ([`Start::for_joint`]); the whole is the start's task.
    pub(super) fn begin_coarse(
        &self,
        s: &Scenario,
        coarse: &Scenario,
        id: StartId,
        path: Result<Trajectory, PlannerError>,
        opts: &RunOptions,
    ) -> Begun {
        let mut planned = None;
        let start = self.task(Task::Start(id), |_| {
            let q = planned.insert(refine::planned(coarse, path?, opts)?);
            Start::for_joint(s, &refine::carried(s, q)?)
        });
        Begun {
            id,
            start,
            coarse: planned,
        }
    }

    /// The run `run` from a shared start (an error when that start failed).
    pub(super) fn run_from(
        &self,
        run: RunId,
        begun: &Begun,
        f: impl FnOnce(&Start, &mut dyn Observer) -> PlannedRun,
    ) -> Result<PlannedRun, PlannerError> {
        let task = Task::Run {
            run,
            from: Some(begun.id),
        };
        self.task(task, |obs| {
            Ok(f(begun.start.as_ref().map_err(Clone::clone)?, obs))
        })
    }

    /// The certified lower bound for `incumbent_j`.
    pub(super) fn certify(&self, s: &Scenario, incumbent_j: f64) -> Result<Bound, PlannerError> {
        self.task(Task::Bound, |obs| bound::certified(s, incumbent_j, obs))
    }
}

/// Passes a run's iterations on as its task's events.
struct Reporter<'a, 'o, O> {
    shared: &'a Shared<'o, O>,
    task: Task,
}

impl<O: JobObserver> Observer for Reporter<'_, '_, O> {
    fn on_iteration(&mut self, k: usize, objective_j: f64) {
        self.shared.send(Event::Iteration {
            task: self.task,
            k,
            objective_j,
        });
    }
}
