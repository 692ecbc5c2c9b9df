//! Timestamps for `mavplan plan`: the job's events timed at the edge (the library never
//! reads the clock), per shared start, run and bound, with a spinner's message.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use mavplan::planner::job::{Algorithm, Event, JobObserver, RunId, StartId, Task};

/// A run's wall times, as the [`Stopwatch`] measured them.
#[derive(Debug, Clone, Default)]
pub(super) struct RunTimes {
    /// Wall time since the run began (its shared start's P2 included) at each iteration, ms.
    pub(super) iteration_ms: Vec<f64>,
    /// The whole run, its shared start's P2 included.
    pub(super) wall: Duration,
}

/// Timestamps the job's events (the library never reads the clock) and ticks a spinner.
pub(super) struct Stopwatch<'a> {
    bar: &'a ProgressBar,
    algorithm: Algorithm,
    began: HashMap<Task, Instant>,
    /// P2 time of each shared start.
    starts: HashMap<StartId, Duration>,
    runs: HashMap<RunId, RunTimes>,
    /// A resumed run's wall time before it resumed.
    resumed: HashMap<RunId, Duration>,
    /// Time spent certifying the bound, over both certifications when it is redone.
    pub(super) bound: Duration,
}

impl<'a> Stopwatch<'a> {
    pub(super) fn new(bar: &'a ProgressBar, algorithm: Algorithm) -> Self {
        Stopwatch {
            bar,
            algorithm,
            began: HashMap::new(),
            starts: HashMap::new(),
            runs: HashMap::new(),
            resumed: HashMap::new(),
            bound: Duration::ZERO,
        }
    }

    /// Time since `task` began.
    fn since(&self, task: Task, now: Instant) -> Duration {
        self.began
            .get(&task)
            .map_or(Duration::ZERO, |&t| now.duration_since(t))
    }

    /// The P2 time of the shared start a run continues, which counts as the run's own.
    fn offset(&self, from: Option<StartId>) -> Duration {
        from.and_then(|id| self.starts.get(&id).copied())
            .unwrap_or(Duration::ZERO)
    }

    /// The wall time a resumed run had before it resumed.
    fn resumed(&self, run: RunId) -> Duration {
        self.resumed.get(&run).copied().unwrap_or(Duration::ZERO)
    }

    pub(super) fn run(&self, run: RunId) -> RunTimes {
        self.runs.get(&run).cloned().unwrap_or_default()
    }

    /// The spinner's name for what a task is doing.
    fn label(&self, task: Task) -> &'static str {
        match task {
            Task::Run { run, .. } => match run {
                RunId::Chosen => self.algorithm.name(),
                RunId::Straight => "scheme 1",
                RunId::Semicircle => "scheme 2",
                RunId::AlternatingStraight => "alternating (straight)",
                RunId::AlternatingSemicircle => "alternating (semicircle)",
                RunId::JointStraight => "joint (straight)",
                RunId::JointSemicircle => "joint (semicircle)",
                RunId::JointRacetrack => "joint (loop)",
                RunId::JointDetour(_) => "joint (detour)",
                RunId::ZoneFree => "joint (zone-free)",
                RunId::MarginOne => "joint (margin 1)",
            },
            Task::Start(_) => "start",
            Task::Bound => "bound",
        }
    }
}

impl JobObserver for Stopwatch<'_> {
    fn on_event(&mut self, event: Event) {
        self.record(event, Instant::now());
    }
}

impl Stopwatch<'_> {
    /// Takes in `event`, which happened at `now`.
    fn record(&mut self, event: Event, now: Instant) {
        match event {
            Event::Began(task) => {
                // A run resumed (the best detour after its trial) counts on from its wall.
                if let Task::Run { run, .. } = task {
                    let so_far = self.runs.get(&run).map_or(Duration::ZERO, |r| r.wall);
                    self.resumed.insert(run, so_far);
                }
                self.began.insert(task, now);
            }
            Event::Iteration {
                task,
                k,
                objective_j,
            } => {
                if let Task::Run { run, from } = task {
                    let ms = (self.offset(from) + self.resumed(run) + self.since(task, now))
                        .as_secs_f64()
                        * 1e3;
                    self.runs.entry(run).or_default().iteration_ms.push(ms);
                }
                self.bar.set_message(format!(
                    "{}: iteration {k}, {objective_j:.9} J",
                    self.label(task)
                ));
                self.bar.tick();
            }
            Event::Ended(task) => {
                let spent = self.since(task, now);
                match task {
                    Task::Start(id) => {
                        self.starts.insert(id, spent);
                    }
                    Task::Run { run, from } => {
                        let wall = self.offset(from) + self.resumed(run) + spent;
                        self.runs.entry(run).or_default().wall = wall;
                    }
                    Task::Bound => self.bound += spent,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run from a shared start counts the start's P2 in its wall time and in every
    /// iteration's; the bound's time sums both certifications.
    #[test]
    fn runs_from_a_shared_start_count_its_time() {
        let bar = ProgressBar::hidden();
        let mut watch = Stopwatch::new(&bar, Algorithm::Joint);
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let start = Task::Start(StartId::Straight);
        let run = Task::Run {
            run: RunId::Chosen,
            from: Some(StartId::Straight),
        };
        let iteration = |k| Event::Iteration {
            task: run,
            k,
            objective_j: 1.0,
        };
        for (event, ms) in [
            (Event::Began(start), 0),
            (Event::Ended(start), 40),
            (Event::Began(Task::Bound), 40),
            (Event::Began(run), 50),
            (iteration(0), 50),
            (iteration(1), 80),
            (Event::Ended(run), 90),
            (Event::Ended(Task::Bound), 100),
            (Event::Began(Task::Bound), 100),
            (Event::Ended(Task::Bound), 110),
        ] {
            watch.record(event, at(ms));
        }
        let times = watch.run(RunId::Chosen);
        assert_eq!(times.iteration_ms, [40.0, 70.0]);
        assert_eq!(times.wall, Duration::from_millis(80));
        assert_eq!(watch.bound, Duration::from_millis(70));
    }

    /// A run resumed in a second task (the best detour after its trial) counts on from
    /// the wall time it had.
    #[test]
    fn a_resumed_run_counts_on() {
        let bar = ProgressBar::hidden();
        let mut watch = Stopwatch::new(&bar, Algorithm::Joint);
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let id = RunId::JointDetour(0);
        let trial = Task::Run {
            run: id,
            from: None,
        };
        let iteration = |k| Event::Iteration {
            task: trial,
            k,
            objective_j: 1.0,
        };
        for (event, ms) in [
            (Event::Began(trial), 0),
            (iteration(0), 0),
            (iteration(1), 30),
            (Event::Ended(trial), 30),
            (Event::Began(trial), 100),
            (iteration(2), 120),
            (Event::Ended(trial), 120),
        ] {
            watch.record(event, at(ms));
        }
        let times = watch.run(id);
        assert_eq!(times.iteration_ms, [0.0, 30.0, 50.0]);
        assert_eq!(times.wall, Duration::from_millis(50));
    }
}
