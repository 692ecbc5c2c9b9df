//! The default job of `mavplan plan`: the chosen algorithm, the paper's four baselines and
//! the certified lower bound on one scenario, and the plan.json that reports them.
//!
//! Owns: the job's policy (which starts are solved once and shared, which runs go on
//! which of two threads, which plan is the bound's incumbent and when the bound is
//! certified again) and the assembly of a [`PlanFile`](crate::plan::PlanFile) from its result.
//! Must not: read the clock, print or touch files. Progress, and the points where the
//! edge takes its timings, leave as [`Event`]s to a [`JobObserver`] that the edge supplies
//! and timestamps.
//!
//! # Two threads, two phases
//! First P2 on the line and on the half circle, each solved once: they are Schemes 1
//! and 2 and the starts of Algorithm 1 (and of the chosen algorithm from
//! [`Init::Straight`] or [`Init::Semicircle`]). Then the chosen algorithm and Algorithm 1
//! from both starts on one thread, and the bound on the other, from the better scheme as
//! incumbent (any incumbent is sound; a better one only shrinks the bound's disks). When
//! a better plan is then known and the certificate's gap on it exceeds [`TIGHT_GAP`], the
//! bound is certified again from that plan and the higher bound kept.
//!
//! # The rotary model's multistart
//! Under the rotary-wing model, joint from the line (the default) becomes three runs: from
//! the line, from the half circle and from the racetrack ([`super::racetrack`], solved
//! beside the half circle in the first phase); the second thread runs the bound, then
//! joint from the half circle and from the racetrack. The plan is the best of the three
//! ([`JobResult::starts`] keeps each); Algorithm 1 then runs on the second thread too,
//! leaving joint from the line, the longest run, alone on the first. The rotary bound does not depend on the
//! incumbent, so it is never redone, and Algorithm 1's baselines are capped at
//! [`ROTARY_ALTERNATING_ITERATIONS`].

use std::sync::Mutex;

use super::bound::Bound;
use super::{alternating, alternating_from, joint, joint_from};
use super::{baselines, fence, propulsion, racetrack, refine};
use super::{PlannedRun, PlannerError, RunOptions};
use crate::scenario::Scenario;
use crate::system::Trajectory;
use shared::{Begun, Shared};

mod margin;
mod plan_file;
mod shared;
mod zoned;

/// Which algorithm plans the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// SCA over trajectory and allocation together (monotone, to a KKT point).
    Joint,
    /// The paper's Algorithm 1: P2 and P4 in turn.
    Alternating,
}

impl Algorithm {
    /// The name plan.json's `algorithm` and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Joint => "joint",
            Algorithm::Alternating => "alternating",
        }
    }
}

/// The trajectory the chosen algorithm starts from.
#[derive(Debug, Clone, PartialEq)]
pub enum Init {
    /// Scheme 1's straight line.
    Straight,
    /// Scheme 2's half circle.
    Semicircle,
    /// A given trajectory (N + 1 points), e.g. an earlier plan's.
    Given(Trajectory),
}

/// What the job runs.
#[derive(Debug, Clone, PartialEq)]
pub struct JobSpec {
    /// The chosen algorithm.
    pub algorithm: Algorithm,
    /// Its start.
    pub init: Init,
    /// Whether to run the four baselines and the bound beside it.
    pub baselines: bool,
    /// Options of every iterative run.
    pub options: RunOptions,
}

/// A start trajectory whose P2 is solved once and shared by the runs from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StartId {
    /// The straight line.
    Straight,
    /// The half circle.
    Semicircle,
    /// The given trajectory of [`Init::Given`].
    Given,
    /// The rotary model's racetrack ([`super::racetrack`]).
    Racetrack,
    /// A detour around the zones (index into [`JobResult::detour_labels`]).
    Detour(usize),
    /// The straight line of the zone-free problem (the zones' price).
    ZoneFree,
    /// The start of a joint run planned coarse to fine ([`super::refine`]): from the
    /// line, the half circle or the racetrack, as the run names.
    Coarse(RunId),
}

/// One run of the job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RunId {
    /// The chosen algorithm, when it is none of the baselines.
    Chosen,
    /// Scheme 1: the line with its P2 allocation.
    Straight,
    /// Scheme 2: the half circle with its P2 allocation.
    Semicircle,
    /// Algorithm 1 from the line.
    AlternatingStraight,
    /// Algorithm 1 from the half circle.
    AlternatingSemicircle,
    /// Joint from the line, one of the rotary model's starts.
    JointStraight,
    /// Joint from the half circle, one of the rotary model's starts.
    JointSemicircle,
    /// Joint from the racetrack, one of the rotary model's starts.
    JointRacetrack,
    /// Joint from the chosen plan with the tracking margin at 1: what the margin costs.
    MarginOne,
    /// Joint from a detour around the zones (index into [`JobResult::detour_labels`]).
    JointDetour(usize),
    /// Joint from the line on the zone-free problem, for the zones' price.
    ZoneFree,
}

impl RunId {
    /// The baselines, in the order of [`JobResult::baselines`].
    pub const BASELINES: [RunId; 4] = [
        RunId::Straight,
        RunId::Semicircle,
        RunId::AlternatingStraight,
        RunId::AlternatingSemicircle,
    ];

    /// The run's name: a baseline's key in plan.json, or "chosen".
    pub fn name(self) -> &'static str {
        match self {
            RunId::Chosen => "chosen",
            RunId::Straight => "straight",
            RunId::Semicircle => "semicircle",
            RunId::AlternatingStraight => "alternating_straight",
            RunId::AlternatingSemicircle => "alternating_semicircle",
            RunId::JointStraight => "joint_straight",
            RunId::JointSemicircle => "joint_semicircle",
            RunId::JointRacetrack => "joint_loop",
            RunId::MarginOne => "margin_1",
            RunId::JointDetour(_) => "joint_detour",
            RunId::ZoneFree => "zone_free",
        }
    }

    /// The joint runs of the rotary model's default job, in the order of
    /// [`JobResult::starts`].
    pub const STARTS: [RunId; 3] = [
        RunId::JointStraight,
        RunId::JointSemicircle,
        RunId::JointRacetrack,
    ];
}

/// What the job is working on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// P2 on a start trajectory, solved once for the runs from it.
    Start(StartId),
    /// A run; `from` is the shared start it continues, whose time counts as the run's
    /// own, or `None` when the run solves its start itself.
    Run {
        /// Which run.
        run: RunId,
        /// The shared start it continues.
        from: Option<StartId>,
    },
    /// Certifying the lower bound (once, or a second time from a better incumbent).
    Bound,
}

/// Progress of the job, for the edge to timestamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// Work on the task began.
    Began(Task),
    /// The task reached iteration `k` (0 = a run's starting plan, or the bound's simple
    /// bound) with this objective (or bound), J.
    Iteration {
        /// Which task.
        task: Task,
        /// The iteration.
        k: usize,
        /// Its objective, J.
        objective_j: f64,
    },
    /// Work on the task ended (successfully or not).
    Ended(Task),
}

/// Receives the job's events, from either of its two threads, one event at a time.
pub trait JobObserver: Send {
    /// One event, as it happens.
    fn on_event(&mut self, event: Event);
}

/// An observer that ignores everything.
impl JobObserver for () {
    fn on_event(&mut self, _event: Event) {}
}

/// A baseline's run, or why it does not exist for the scenario.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// Which baseline.
    pub run: RunId,
    /// Its plan, or why there is none.
    pub result: Result<PlannedRun, PlannerError>,
}

/// Everything the job computed.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// The chosen algorithm.
    pub algorithm: Algorithm,
    /// Which run the chosen plan is: [`RunId::Chosen`], or the baseline it is (Algorithm 1
    /// from the line or the half circle is not run twice).
    pub chosen_run: RunId,
    /// The chosen algorithm's plan.
    pub chosen: PlannedRun,
    /// The baselines in [`RunId::BASELINES`] order, unless the spec left them out.
    pub baselines: Option<[Baseline; 4]>,
    /// The joint runs from each start in [`RunId::STARTS`] order, of which the chosen plan
    /// is the best: the rotary model's default job (joint from the line, with baselines);
    /// empty otherwise.
    pub starts: Vec<Baseline>,
    /// The certified lower bound, unless the spec left it out (with zones, the
    /// zone-free problem's).
    pub bound: Option<Result<Bound, PlannerError>>,
    /// The chosen plan re-planned with tracking margin 1 (C11 kept), when the margin is
    /// below 1 and the spec runs the baselines (see `job/margin.rs`).
    pub margin_one: Option<PlannedRun>,
    /// With zones: the detour starts' labels, for [`RunId::JointDetour`]'s index.
    pub detour_labels: Vec<String>,
    /// With zones and baselines: joint from the line on the zone-free problem.
    pub zone_free: Option<Result<PlannedRun, PlannerError>>,
}

/// The initial trajectory asked for does not exist for the scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StartError {
    /// Scheme 1 or 2 cannot be flown in the scenario.
    #[error("{0}")]
    Infeasible(PlannerError),
    /// A given trajectory without the scenario's N + 1 points.
    #[error("{found} points where the scenario needs N + 1 = {expected}")]
    Points {
        /// Points given.
        found: usize,
        /// N + 1.
        expected: usize,
    },
}

/// Why the job failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The initial trajectory asked for does not exist.
    #[error("the initial trajectory")]
    Start(#[from] StartError),
    /// The chosen algorithm failed: P2 on its start did.
    #[error(transparent)]
    Run(PlannerError),
}

/// A certificate at least this tight (relative gap) is not redone from a better incumbent.
pub const TIGHT_GAP: f64 = 1e-6;

/// Runs the job that `spec` describes on `s`, reporting to `obs` (see the module's notes
/// for what runs where).
///
/// Errors: [`JobError::Start`] when the initial trajectory does not exist for `s`,
/// [`JobError::Run`] when the chosen algorithm fails. A baseline or a bound that fails is
/// part of the result, not an error.
pub fn run(
    s: &Scenario,
    spec: &JobSpec,
    obs: &mut impl JobObserver,
) -> Result<JobResult, JobError> {
    let shared = Shared(Mutex::new(obs));
    let init = initial(s, &spec.init)?;
    let opts = &spec.options;
    let algorithm = spec.algorithm;
    if !spec.baselines {
        let task = Task::Run {
            run: RunId::Chosen,
            from: None,
        };
        let chosen = shared
            .task(task, |obs| match algorithm {
                Algorithm::Joint => joint(s, &init, opts, obs),
                Algorithm::Alternating => alternating(s, &init, opts, obs),
            })
            .map_err(JobError::Run)?;
        return Ok(JobResult {
            algorithm,
            chosen_run: RunId::Chosen,
            chosen,
            baselines: None,
            starts: Vec::new(),
            bound: None,
            margin_one: None,
            detour_labels: Vec::new(),
            zone_free: None,
        });
    }
    if !s.fence.is_empty() {
        return zoned::run(s, spec, &shared);
    }
    let shared = &shared;
    // The rotary model's default job runs joint from the line, the half circle and the
    // racetrack, and keeps the best.
    let multistart = algorithm == Algorithm::Joint
        && spec.init == Init::Straight
        && propulsion::rotor(s).is_some();
    // The joint runs from the line, the half circle and the racetrack start on the coarse
    // grid when the job has one (refine.rs); Schemes 1 and 2 and Algorithm 1 keep the
    // fine starts.
    let grid = refine::job_grid(s).filter(|_| algorithm == Algorithm::Joint);
    let coarse = |run, wanted: bool, path: fn(&Scenario) -> Result<Trajectory, PlannerError>| {
        let c = grid.as_ref().filter(|_| wanted)?;
        Some(shared.begin_coarse(s, c, StartId::Coarse(run), path(c), opts))
    };
    // Phase 1: the shared starts, the line on this thread, the others on the second.
    let (line, semi, track, coarse_line, coarse_semi) = std::thread::scope(|scope| {
        let side = scope.spawn(|| {
            let semi = shared.begin(s, StartId::Semicircle, baselines::semicircle(s));
            let wanted = multistart || spec.init == Init::Semicircle;
            let coarse_semi = coarse(RunId::JointSemicircle, wanted, baselines::semicircle);
            let track = multistart.then(|| {
                coarse(RunId::JointRacetrack, true, racetrack::racetrack)
                    .unwrap_or_else(|| shared.begin(s, StartId::Racetrack, racetrack::racetrack(s)))
            });
            (semi, track, coarse_semi)
        });
        let line = shared.begin(s, StartId::Straight, baselines::straight(s));
        let wanted = multistart || spec.init == Init::Straight;
        let coarse_line = coarse(RunId::JointStraight, wanted, baselines::straight);
        let (semi, track, coarse_semi) = join(side);
        (line, semi, track, coarse_line, coarse_semi)
    });
    // The start of joint from the line and from the half circle.
    let joint_line = coarse_line.as_ref().unwrap_or(&line);
    let joint_semi = coarse_semi.as_ref().unwrap_or(&semi);
    let objective = |b: &Begun| {
        b.start
            .as_ref()
            .map_or(f64::INFINITY, |st| st.allocated.energies.objective)
    };
    let incumbent_j = objective(&line).min(objective(&semi));
    let joint_run = |run, begun: &Begun| {
        shared.run_from(run, begun, |start, obs| joint_from(s, start, opts, obs))
    };
    // Phase 2: on a second thread the bound (when a scheme exists to be its incumbent);
    // on this one Algorithm 1 from both starts and the chosen algorithm. Under the
    // multistart joint from the line is alone on this thread, and the second runs joint
    // from the half circle and the racetrack, then Algorithm 1.
    let alt_opts = alternating_options(s, algorithm, opts);
    let alternate = |run, begun: &Begun| {
        shared.run_from(run, begun, |start, obs| {
            alternating_from(s, start, &alt_opts, obs)
        })
    };
    let alternate_both = || {
        [
            alternate(RunId::AlternatingStraight, &line),
            alternate(RunId::AlternatingSemicircle, &semi),
        ]
    };
    let (chosen_run, chosen, alternated, certified, side_runs, one) = std::thread::scope(|scope| {
        let side = scope.spawn(|| {
            let bound = incumbent_j
                .is_finite()
                .then(|| shared.certify(s, incumbent_j));
            let runs = track.as_ref().map(|track| {
                [
                    (
                        RunId::JointSemicircle,
                        joint_run(RunId::JointSemicircle, joint_semi),
                    ),
                    (
                        RunId::JointRacetrack,
                        joint_run(RunId::JointRacetrack, track),
                    ),
                ]
            });
            // Before Algorithm 1, which is the longer of the two.
            let one = margin::planned_unmargined(s, joint_line, opts, shared);
            (bound, runs.map(|runs| (runs, alternate_both())), one)
        });
        let here = track.is_none().then(alternate_both);
        // Algorithm 1 from the line or the half circle is one of those runs already. A
        // given start is solved here, declared outside the match so that it outlives it.
        let given;
        let (chosen_run, chosen) = match (algorithm, &spec.init, &here) {
            (Algorithm::Alternating, Init::Straight, Some(alternated)) => {
                (RunId::AlternatingStraight, alternated[0].clone())
            }
            (Algorithm::Alternating, Init::Semicircle, Some(alternated)) => {
                (RunId::AlternatingSemicircle, alternated[1].clone())
            }
            _ if multistart => (
                RunId::JointStraight,
                joint_run(RunId::JointStraight, joint_line),
            ),
            (algorithm, init_kind, _) => {
                let begun = match init_kind {
                    Init::Straight => joint_line,
                    Init::Semicircle => joint_semi,
                    Init::Given(_) => {
                        given = shared.begin(s, StartId::Given, Ok(init.clone()));
                        &given
                    }
                };
                let chosen = shared.run_from(RunId::Chosen, begun, |start, obs| match algorithm {
                    Algorithm::Joint => joint_from(s, start, opts, obs),
                    Algorithm::Alternating => alternating_from(s, start, opts, obs),
                });
                (RunId::Chosen, chosen)
            }
        };
        let (certified, multi, one) = join(side);
        let (side_runs, alternated) = match (multi, here) {
            (Some((runs, alternated)), _) => (Some(runs), alternated),
            (None, Some(alternated)) => (None, alternated),
            // `here` is solved exactly when there is no racetrack, `multi` when there is.
            (None, None) => unreachable!("Algorithm 1 runs on one of the two threads"),
        };
        (chosen_run, chosen, alternated, certified, side_runs, one)
    });
    let first = chosen.map_err(JobError::Run)?;
    // The multistart's runs (the line's is the first), and the best of them as the plan
    // (the earlier on a tie).
    let mut starts = Vec::new();
    if let Some(runs) = side_runs {
        starts.push(Baseline {
            run: RunId::JointStraight,
            result: Ok(first.clone()),
        });
        starts.extend(runs.map(|(run, result)| Baseline { run, result }));
    }
    let (chosen_run, chosen) = starts
        .iter()
        .filter_map(|b| Some((b.run, b.result.as_ref().ok()?)))
        .fold((chosen_run, &first), |best, next| {
            if next.1.energies.objective < best.1.energies.objective {
                next
            } else {
                best
            }
        });
    let chosen = chosen.clone();
    // Schemes 1 and 2 are their starts; then the bound again if a better plan needs it
    // (the rotary bound does not depend on the incumbent).
    let fixed = |run, begun: &Begun| shared.run_from(run, begun, PlannedRun::from_start);
    let [alt_line, alt_semi] = alternated;
    let baselines = [
        (RunId::Straight, fixed(RunId::Straight, &line)),
        (RunId::Semicircle, fixed(RunId::Semicircle, &semi)),
        (RunId::AlternatingStraight, alt_line),
        (RunId::AlternatingSemicircle, alt_semi),
    ];
    let (baselines, best_j) = listed(baselines, chosen.energies.objective);
    let bound = match certified {
        Some(first)
            if propulsion::rotor(s).is_some() || !redo_bound(&first, incumbent_j, best_j) =>
        {
            first
        }
        first => higher(shared.certify(s, best_j), first),
    };
    let margin_one = margin::unmargined(s, &chosen, one, opts, shared);
    Ok(JobResult {
        algorithm,
        chosen_run,
        chosen,
        baselines: Some(baselines),
        starts,
        bound: Some(bound),
        margin_one,
        detour_labels: Vec::new(),
        zone_free: None,
    })
}
/// Outer iterations, and P4 steps in each inner loop, of Algorithm 1's baselines under
/// the rotary model. Its P4 loop moves a long path a little per step (each step a
/// restriction of the induced power), so a full run costs several times the joint runs;
/// the baselines are capped here, and their stop says so.
pub const ROTARY_ALTERNATING_ITERATIONS: usize = 5;

/// The options of Algorithm 1's baseline runs: the job's, capped under the rotary model
/// unless Algorithm 1 is the chosen algorithm.
fn alternating_options(s: &Scenario, algorithm: Algorithm, opts: &RunOptions) -> RunOptions {
    match (propulsion::rotor(s), algorithm) {
        (None, _) | (_, Algorithm::Alternating) => *opts,
        (Some(_), Algorithm::Joint) => RunOptions {
            max_iterations: opts.max_iterations.min(ROTARY_ALTERNATING_ITERATIONS),
        },
    }
}

/// The trajectory `init` names, checked against the scenario, and repaired when it
/// crosses a zone ([`fence::repaired`]).
fn initial(s: &Scenario, init: &Init) -> Result<Trajectory, StartError> {
    let q = named(s, init)?;
    if s.fence.is_empty() {
        return Ok(q);
    }
    fence::repaired(s, q, &fence::detour_starts(s)).map_err(StartError::Infeasible)
}

fn named(s: &Scenario, init: &Init) -> Result<Trajectory, StartError> {
    match init {
        Init::Straight => baselines::straight(s).map_err(StartError::Infeasible),
        Init::Semicircle => baselines::semicircle(s).map_err(StartError::Infeasible),
        Init::Given(q) if q.len() != s.slots + 1 => Err(StartError::Points {
            found: q.len(),
            expected: s.slots + 1,
        }),
        Init::Given(q) => Ok(q.clone()),
    }
}

/// The four baselines as [`Baseline`]s, and the least objective among those planned and
/// `floor_j` (the best plan the job has, the bound's incumbent when it is redone).
fn listed(
    runs: [(RunId, Result<PlannedRun, PlannerError>); 4],
    floor_j: f64,
) -> ([Baseline; 4], f64) {
    let baselines = runs.map(|(run, result)| Baseline { run, result });
    let best_j = baselines
        .iter()
        .filter_map(|b| b.result.as_ref().ok())
        .map(|r| r.energies.objective)
        .fold(floor_j, f64::min);
    (baselines, best_j)
}

/// A panic on a helper thread is a bug: pass it on as one.
fn join<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}

/// Whether a bound certified from `incumbent_j` is worth certifying again from the best
/// plan, `best_j`: only when that plan is better and the bound failed or leaves a gap
/// above [`TIGHT_GAP`] on it.
fn redo_bound(first: &Result<Bound, PlannerError>, incumbent_j: f64, best_j: f64) -> bool {
    best_j < incumbent_j
        && first
            .as_ref()
            .map_or(true, |b| relative_gap(best_j, b.lower_bound_j) > TIGHT_GAP)
}

/// Of two certified bounds (both sound), the higher, or the one that succeeded.
fn higher(
    again: Result<Bound, PlannerError>,
    first: Option<Result<Bound, PlannerError>>,
) -> Result<Bound, PlannerError> {
    match (again, first) {
        (Ok(a), Some(Ok(f))) if f.lower_bound_j > a.lower_bound_j => Ok(f),
        (Err(_), Some(Ok(f))) => Ok(f),
        (again, _) => again,
    }
}

/// The relative gap (objective − bound) / objective.
pub fn relative_gap(objective_j: f64, lower_bound_j: f64) -> f64 {
    (objective_j - lower_bound_j) / objective_j
}

#[cfg(test)]
mod tests;
