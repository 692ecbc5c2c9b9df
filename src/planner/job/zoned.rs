//! The default job for a scenario with keep-out zones or an area (C12, C13).
//!
//! Owns: which starts a fenced job runs and how the zones' price is measured.
//! Must not: build rows (`planner/fence.rs`) or judge plans (the checker).
//!
//! # Starts and runs
//! Fixed half-planes never switch a zone's side, so joint runs from each detour start
//! ([`fence::detour_starts`]: the shortest path on either side of every zone the
//! straight line enters), and the best is the plan (joint from the line itself when the
//! line enters no zone). The chosen algorithm, when it is not the default joint from the
//! line, runs from its start repaired ([`fence::repaired`]). Algorithm 1 starts from the
//! line and the half circle repaired; Schemes 1 and 2 keep their fixed paths and are
//! reported infeasible when they enter a zone's margin or leave the area
//! ([`baselines::crossing`]). Under the rotary model joint also runs from the racetrack,
//! repaired.
//!
//! Each detour start is planned coarse to fine ([`refine`]: joint on N/4 slots to
//! convergence, carried to the N slots, P2 there), and the carried start with the least
//! objective continues to convergence; the others are reported as carried. Without a
//! coarse grid (fewer than 100 slots) the detours run [`DETOUR_TRIAL_ITERATIONS`] joint
//! iterations each instead, shared between the two threads, and only the best continues
//! (a worse side rarely overtakes: from the far side of a zone the SCA creeps, each
//! step's half-plane turning a little, and the field's far side took 100 iterations to
//! stay 33% worse). The zone-free run and, under the rotary model, the racetrack are
//! planned coarse to fine too. Algorithm 1's baselines are capped at
//! [`ZONED_ALTERNATING_ITERATIONS`].
//!
//! # Two threads
//! Phase 1 solves the starts (the even detours, the repaired line and the zone-free line
//! here; the odd detours, the repaired half circle and the racetrack on the other
//! thread); phase 2 runs the detours' trials when there is no coarse grid, even ones here
//! and odd ones there; phase 3 continues the best
//! detour and then Algorithm 1 from the line here, and the zone-free joint, the bound
//! (certified once, from the zone-free plan) and Algorithm 1 from the half circle there.
//!
//! # The certificate and the price
//! The bound is the zone-free certificate on the zone-free problem (every zoned plan is
//! feasible for it, so it is a valid lower bound with zones too, only looser by the
//! zones' price), certified from the zone-free plan (the best incumbent it can have;
//! again from a better plan of the job only if one turns up, which none did on the field). The price is measured against joint from the line on the zone-free
//! problem: `price = zoned objective − zone-free objective`, beside the bound.
use super::Task;
use super::{
    alternating_options, higher, initial, join, listed, redo_bound, Algorithm, Baseline, Begun,
    Init, JobError, JobObserver, JobResult, JobSpec, RunId, Shared, StartId,
};
use crate::planner::{
    alternating_from, baselines, joint_continue, joint_from, propulsion, racetrack, PlannedRun,
    PlannerError, RunOptions, Stop,
};
use crate::planner::{fence, refine};

/// Joint iterations each detour start gets before only the best continues.
pub const DETOUR_TRIAL_ITERATIONS: usize = 6;

/// Outer iterations of Algorithm 1's baselines with zones (each a P2 at 1e-11 and up to
/// as many P4 steps): they were over a third of the field-zones job at
/// [`super::ROTARY_ALTERNATING_ITERATIONS`], and from the repaired line they only show it stall.
pub const ZONED_ALTERNATING_ITERATIONS: usize = 2;
use crate::scenario::Scenario;
use crate::system::Trajectory;

/// A run's objective (infinite when it failed).
fn objective_of(b: &Baseline) -> f64 {
    b.result
        .as_ref()
        .map_or(f64::INFINITY, |r| r.energies.objective)
}

/// Runs the default job's policy on a fenced scenario (see the module's notes).
pub(super) fn run<O: JobObserver>(
    s: &Scenario,
    spec: &JobSpec,
    shared: &Shared<'_, O>,
) -> Result<JobResult, JobError> {
    let free = s.without_fence();
    let opts = &spec.options;
    let algorithm = spec.algorithm;
    let detours = fence::detour_starts(s);
    let default = algorithm == Algorithm::Joint && spec.init == Init::Straight;
    let rotary = propulsion::rotor(s).is_some();
    let raw_line = baselines::straight(s);
    let raw_semi = baselines::semicircle(s);
    let repair = |q: &Result<Trajectory, PlannerError>| {
        q.clone().and_then(|q| fence::repaired(s, q, &detours))
    };
    // The joint runs' starts: planned on the coarse grid and carried here when there is
    // one (refine.rs), else the detours themselves.
    let coarse = refine::job_grid(s);
    let coarse_detours = coarse.as_ref().map(fence::detour_starts);
    let planned = |scenario: &Scenario, id, path: &dyn Fn(&Scenario) -> Result<_, _>| match &coarse
    {
        Some(c) if id == StartId::ZoneFree => shared.begin_coarse(
            scenario,
            &c.without_fence(),
            id,
            path(&c.without_fence()),
            opts,
        ),
        Some(c) => shared.begin_coarse(scenario, c, id, path(c), opts),
        None => shared.begin(scenario, id, path(scenario)),
    };
    let detour = |i: usize| {
        planned(
            s,
            StartId::Detour(i),
            &|on: &Scenario| match &coarse_detours {
                Some(d) if on.slots != s.slots => d[i].1.clone(),
                _ => detours[i].1.clone(),
            },
        )
    };
    // Phase 1: the starts, the even detours, the line and the zone-free line on this
    // thread, the rest on the other.
    let (starts, line, semi, track, free_line) = std::thread::scope(|scope| {
        let side = scope.spawn(|| {
            let odd: Vec<(usize, Begun)> = (1..detours.len())
                .step_by(2)
                .map(|i| (i, detour(i)))
                .collect();
            let semi = shared.begin(s, StartId::Semicircle, repair(&raw_semi));
            let track = rotary.then(|| {
                planned(s, StartId::Racetrack, &|on: &Scenario| {
                    let d = fence::detour_starts(on);
                    racetrack::racetrack(on).and_then(|q| fence::repaired(on, q, &d))
                })
            });
            (odd, semi, track)
        });
        let mut starts: Vec<(usize, Begun)> = (0..detours.len())
            .step_by(2)
            .map(|i| (i, detour(i)))
            .collect();
        let line = shared.begin(s, StartId::Straight, repair(&raw_line));
        let free_line = planned(&free, StartId::ZoneFree, &baselines::straight);
        let (odd, semi, track) = join(side);
        starts.extend(odd);
        starts.sort_by_key(|(i, _)| *i);
        let starts: Vec<Begun> = starts.into_iter().map(|(_, b)| b).collect();
        (starts, line, semi, track, free_line)
    });
    let objective = |b: &Begun| {
        b.start
            .as_ref()
            .map_or(f64::INFINITY, |st| st.allocated.energies.objective)
    };
    let incumbent_j = starts
        .iter()
        .chain([&line, &semi])
        .map(objective)
        .fold(f64::INFINITY, f64::min);
    let alt_opts = match algorithm {
        Algorithm::Alternating => alternating_options(s, algorithm, opts),
        Algorithm::Joint => RunOptions {
            max_iterations: opts.max_iterations.min(ZONED_ALTERNATING_ITERATIONS),
        },
    };
    // A start planned on the coarse grid has had its trial there.
    let trial_iterations = match coarse {
        Some(_) => 0,
        None => DETOUR_TRIAL_ITERATIONS,
    };
    let trial = RunOptions {
        max_iterations: opts.max_iterations.min(trial_iterations),
    };
    let joint_run = |run, begun: &Begun| {
        shared.run_from(run, begun, |start, obs| joint_from(s, start, opts, obs))
    };
    let trial_run = |i: usize, b: &Begun| Baseline {
        run: RunId::JointDetour(i),
        result: shared.run_from(RunId::JointDetour(i), b, |start, obs| {
            joint_from(s, start, &trial, obs)
        }),
    };
    // Phase 2: the detours' trials, shared between the two threads (even ones here).
    let mut runs: Vec<Baseline> = if default && !starts.is_empty() {
        let (mut even, mut odd) = std::thread::scope(|scope| {
            let side = scope.spawn(|| {
                let odd = starts.iter().enumerate().skip(1).step_by(2);
                odd.map(|(i, b)| trial_run(i, b)).collect::<Vec<_>>()
            });
            let even = starts.iter().enumerate().step_by(2);
            let even: Vec<_> = even.map(|(i, b)| trial_run(i, b)).collect();
            (even.into_iter(), join(side).into_iter())
        });
        (0..starts.len())
            .filter_map(|i| if i % 2 == 0 { even.next() } else { odd.next() })
            .collect()
    } else {
        Vec::new()
    };
    let alternate = |run, begun: &Begun| {
        shared.run_from(run, begun, |start, obs| {
            alternating_from(s, start, &alt_opts, obs)
        })
    };
    // Phase 3: the best detour continues where its trial stopped (or the chosen algorithm
    // runs) here; the zone-free joint, the zone-free bound from its plan, Algorithm 1 and
    // the racetrack on the other thread.
    let (chosen, bound, zone_free, alternated, looped) = std::thread::scope(|scope| {
        let side = scope.spawn(|| {
            let zone_free = shared.run_from(RunId::ZoneFree, &free_line, |start, obs| {
                joint_from(&free, start, opts, obs)
            });
            // Its own plan is the best incumbent for the zone-free certificate.
            let free_j = zone_free
                .as_ref()
                .map_or(f64::INFINITY, |r| r.energies.objective);
            let bound_from_j = free_j.min(incumbent_j);
            let bound = bound_from_j
                .is_finite()
                .then(|| (bound_from_j, shared.certify(&free, bound_from_j)));
            let alt_semi = alternate(RunId::AlternatingSemicircle, &semi);
            let looped = track.as_ref().map(|t| joint_run(RunId::JointRacetrack, t));
            (bound, zone_free, alt_semi, looped)
        });
        let best = runs
            .iter_mut()
            .filter(|b| {
                b.result
                    .as_ref()
                    .is_ok_and(|r| r.stop == Stop::IterationLimit)
            })
            .min_by(|a, b| objective_of(a).total_cmp(&objective_of(b)));
        if let (Some(b), Some(more)) = (best, opts.max_iterations.checked_sub(trial.max_iterations))
        {
            if let Ok(r) = b.result.clone() {
                let task = Task::Run {
                    run: b.run,
                    from: None,
                };
                let more = RunOptions {
                    max_iterations: more,
                };
                b.result = Ok(shared.task(task, |obs| joint_continue(s, r, &more, obs)));
            }
        }
        let chosen = (!default || starts.is_empty()).then(|| {
            let given;
            let begun = match &spec.init {
                Init::Straight => &line,
                Init::Semicircle => &semi,
                Init::Given(_) => {
                    given = shared.begin(
                        s,
                        StartId::Given,
                        initial(s, &spec.init).map_err(|e| PlannerError::Infeasible {
                            reason: e.to_string(),
                        }),
                    );
                    &given
                }
            };
            shared.run_from(RunId::Chosen, begun, |start, obs| match algorithm {
                Algorithm::Joint => joint_from(s, start, opts, obs),
                Algorithm::Alternating => alternating_from(s, start, opts, obs),
            })
        });
        let alt_line = alternate(RunId::AlternatingStraight, &line);
        let (bound, zone_free, alt_semi, looped) = join(side);
        (chosen, bound, zone_free, [alt_line, alt_semi], looped)
    });
    let mut starts_out = runs;
    if let Some(looped) = looped {
        starts_out.push(Baseline {
            run: RunId::JointRacetrack,
            result: looped,
        });
    }
    // The plan: the chosen run, or the best of the runs from the detours and the loop.
    let best = |runs: &[Baseline]| {
        runs.iter()
            .filter_map(|b| Some((b.run, b.result.as_ref().ok()?)))
            .min_by(|a, b| a.1.energies.objective.total_cmp(&b.1.energies.objective))
            .map(|(run, r)| (run, r.clone()))
    };
    let (chosen_run, chosen) = match chosen {
        Some(c) => {
            let c = c.map_err(JobError::Run)?;
            match best(&starts_out) {
                Some((run, r)) if r.energies.objective < c.energies.objective => (run, r),
                _ => (RunId::Chosen, c),
            }
        }
        None => best(&starts_out).ok_or_else(|| {
            JobError::Run(
                starts_out
                    .iter()
                    .find_map(|b| b.result.clone().err())
                    .unwrap_or(PlannerError::Infeasible {
                        reason: "no start around the zones".into(),
                    }),
            )
        })?,
    };
    let fixed = |run, raw: &Result<Trajectory, PlannerError>, begun: &Begun| match raw
        .as_ref()
        .ok()
        .and_then(|q| baselines::crossing(s, q))
    {
        Some(e) => Err(e),
        None => shared.run_from(run, begun, PlannedRun::from_start),
    };
    let [alt_line, alt_semi] = alternated;
    let baselines = [
        (RunId::Straight, fixed(RunId::Straight, &raw_line, &line)),
        (
            RunId::Semicircle,
            fixed(RunId::Semicircle, &raw_semi, &semi),
        ),
        (RunId::AlternatingStraight, alt_line),
        (RunId::AlternatingSemicircle, alt_semi),
    ];
    // Every plan here is feasible for the zone-free problem; its own plan is the best
    // incumbent for its certificate.
    let floor_j = zone_free
        .as_ref()
        .map_or(f64::INFINITY, |r| r.energies.objective)
        .min(chosen.energies.objective);
    let (baselines, best_j) = listed(baselines, floor_j);
    let bound = match bound {
        Some((from_j, first)) if rotary || !redo_bound(&first, from_j, best_j) => first,
        first => higher(shared.certify(&free, best_j), first.map(|(_, b)| b)),
    };
    let margin_one = super::margin::unmargined(s, &chosen, None, opts, shared);
    Ok(JobResult {
        algorithm,
        chosen_run,
        chosen,
        baselines: Some(baselines),
        starts: starts_out,
        bound: Some(bound),
        margin_one,
        detour_labels: detours.into_iter().map(|(label, _)| label).collect(),
        zone_free: Some(zone_free),
    })
}
