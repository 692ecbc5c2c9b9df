//! The default plan job (`planner::job`) on the paper scenario: what it reports to its
//! observer, which run the chosen plan is, and the starts it refuses.
use std::collections::HashMap;

use mavplan::planner::job::{
    self, Algorithm, Event, Init, JobError, JobObserver, JobSpec, RunId, StartError, StartId, Task,
};
use mavplan::planner::RunOptions;
use mavplan::scenario::Scenario;

fn spec(algorithm: Algorithm, init: Init) -> JobSpec {
    JobSpec {
        algorithm,
        init,
        baselines: true,
        options: RunOptions::default(),
    }
}

/// Every event, in order.
#[derive(Default)]
struct Recorder(Vec<Event>);

impl JobObserver for Recorder {
    fn on_event(&mut self, event: Event) {
        self.0.push(event);
    }
}

impl Recorder {
    /// The iterations reported for `run`, as (k, objective).
    fn iterations(&self, run: RunId) -> Vec<(usize, f64)> {
        self.0
            .iter()
            .filter_map(|e| match *e {
                Event::Iteration {
                    task: Task::Run { run: r, .. },
                    k,
                    objective_j,
                } if r == run => Some((k, objective_j)),
                _ => None,
            })
            .collect()
    }
}

/// Every task begins before it reports and ends once per beginning; each run from a shared
/// start begins after that start ended; the chosen run's iterations are its trace.
#[test]
fn the_job_reports_every_task_between_its_beginning_and_end() {
    let s = Scenario::paper();
    let mut rec = Recorder::default();
    let result = job::run(&s, &spec(Algorithm::Joint, Init::Straight), &mut rec).expect("job");
    let mut open: HashMap<Task, usize> = HashMap::new();
    let mut ended_starts = Vec::new();
    for e in &rec.0 {
        match *e {
            Event::Began(task) => {
                if let Task::Run {
                    from: Some(start), ..
                } = task
                {
                    assert!(ended_starts.contains(&start), "{task:?} before its start");
                }
                *open.entry(task).or_default() += 1;
            }
            Event::Iteration { task, .. } => {
                assert!(open.get(&task).is_some_and(|&n| n > 0), "{task:?} not open");
            }
            Event::Ended(task) => {
                let n = open.get_mut(&task).expect("began");
                assert!(*n > 0, "{task:?} ended twice");
                *n -= 1;
                if let Task::Start(id) = task {
                    ended_starts.push(id);
                }
            }
        }
    }
    assert!(open.values().all(|&n| n == 0), "{open:?}");
    assert!(ended_starts.contains(&StartId::Straight));
    assert!(ended_starts.contains(&StartId::Semicircle));
    assert_eq!(result.chosen_run, RunId::Chosen);
    let trace: Vec<f64> = rec
        .iterations(RunId::Chosen)
        .iter()
        .map(|&(_, j)| j)
        .collect();
    assert_eq!(trace, result.chosen.objectives_j);
    let ks: Vec<usize> = rec
        .iterations(RunId::Chosen)
        .iter()
        .map(|&(k, _)| k)
        .collect();
    assert_eq!(ks, (0..trace.len()).collect::<Vec<_>>());
    // plan.json's trace pairs the chosen run's objectives with the caller's times.
    let wall_ms: Vec<f64> = (0..trace.len()).map(|i| i as f64).collect();
    let file = result.plan_file(&s, &wall_ms);
    assert_eq!(file.iterations.len(), trace.len());
    assert_eq!(file.lower_bound_j, result.lower_bound_j());
    let baselines = result.baselines.as_ref().expect("baselines");
    let runs: Vec<RunId> = baselines.iter().map(|b| b.run).collect();
    assert_eq!(runs, RunId::BASELINES);
}

/// Algorithm 1 chosen from the line or the half circle is that baseline's run, not a
/// second one.
#[test]
fn a_chosen_baseline_is_run_once() {
    let s = Scenario::paper();
    for (init, run, index) in [
        (Init::Straight, RunId::AlternatingStraight, 2),
        (Init::Semicircle, RunId::AlternatingSemicircle, 3),
    ] {
        let mut rec = Recorder::default();
        let result = job::run(&s, &spec(Algorithm::Alternating, init), &mut rec).expect("job");
        assert_eq!(result.chosen_run, run);
        assert!(rec.iterations(RunId::Chosen).is_empty());
        let baseline = &result.baselines.as_ref().expect("baselines")[index];
        let planned = baseline.result.as_ref().expect("feasible");
        assert_eq!(planned.trajectory, result.chosen.trajectory);
        assert_eq!(planned.objectives_j, result.chosen.objectives_j);
    }
}

/// A start that does not exist is a [`StartError`]; without baselines the job runs the
/// chosen algorithm alone.
#[test]
fn starts_that_do_not_exist_are_refused() {
    let s = Scenario::paper();
    let short = s.with_duration(1.2).expect("the line still fits");
    let err = job::run(&short, &spec(Algorithm::Joint, Init::Semicircle), &mut ()).unwrap_err();
    assert!(
        matches!(err, JobError::Start(StartError::Infeasible(_))),
        "{err:?}"
    );
    let given = Init::Given(vec![s.start_m, s.end_m]);
    let err = job::run(&s, &spec(Algorithm::Joint, given), &mut ()).unwrap_err();
    assert_eq!(
        err,
        JobError::Start(StartError::Points {
            found: 2,
            expected: s.slots + 1
        })
    );
    let alone = JobSpec {
        baselines: false,
        ..spec(Algorithm::Joint, Init::Straight)
    };
    let result = job::run(&s, &alone, &mut ()).expect("job");
    assert!(result.baselines.is_none() && result.bound.is_none());
}
