//! The plan.json of a job's result: the chosen plan, its bound and gap, its trace, and
//! every baseline and start run as an entry.
//!
//! Owns: the assembly of a [`PlanFile`] from a [`JobResult`].
//! Must not: run anything, or evaluate a plan other than through the checker.
use super::{relative_gap, Baseline, JobResult, RunId};
use crate::plan::{self, BaselineEntry, Baselines, IterationRecord, PlanFile};
use crate::planner::PlannedRun;
use crate::scenario::Scenario;
use crate::system;

impl JobResult {
    /// The certified lower bound, if it was computed and succeeded, J.
    pub fn lower_bound_j(&self) -> Option<f64> {
        self.bound
            .as_ref()
            .and_then(|b| b.as_ref().ok())
            .map(|b| b.lower_bound_j)
    }

    /// The chosen plan's relative gap to the certified bound.
    pub fn gap(&self) -> Option<f64> {
        self.lower_bound_j()
            .map(|lb| relative_gap(self.chosen.energies.objective, lb))
    }

    /// plan.json for the job on `s`. `wall_ms[i]` is the wall time at which the chosen
    /// run reached iteration i, ms, as the caller measured it (one per entry of its trace).
    pub fn plan_file(&self, s: &Scenario, wall_ms: &[f64]) -> PlanFile {
        let run = &self.chosen;
        // Planner output always has the scenario's shapes (PlannedRun is checked on return).
        let mut file = PlanFile::new(s, self.algorithm.name(), &run.trajectory, &run.allocation)
            .expect("planner output has the scenario's shapes");
        let entry = |b: &Baseline| match &b.result {
            Ok(r) => BaselineEntry::Planned {
                trajectory: plan::timed(s, &r.trajectory),
                energy_j: r.energies,
                max_violation: max_violation(s, r),
            },
            Err(e) => BaselineEntry::Infeasible {
                infeasible: e.to_string(),
            },
        };
        file.lower_bound_j = self.lower_bound_j();
        file.gap = self.gap();
        file.margin_cost_j = self.margin_cost_j();
        file.iterations = run
            .objectives_j
            .iter()
            .zip(wall_ms)
            .map(|(&objective_j, &wall_ms)| IterationRecord {
                objective_j,
                wall_ms,
            })
            .collect();
        file.baselines = self
            .baselines
            .as_ref()
            .map(|[straight, semi, alt_line, alt_semi]| {
                let start = |run| self.starts.iter().find(|b| b.run == run).map(entry);
                Baselines {
                    straight: entry(straight),
                    semicircle: entry(semi),
                    alternating_straight: entry(alt_line),
                    alternating_semicircle: entry(alt_semi),
                    joint_straight: start(RunId::JointStraight),
                    joint_semicircle: start(RunId::JointSemicircle),
                    joint_loop: start(RunId::JointRacetrack),
                    joint_detours: (!self.detour_labels.is_empty()).then(|| {
                        self.starts
                            .iter()
                            .filter_map(|b| match b.run {
                                RunId::JointDetour(i) => Some(plan::DetourEntry {
                                    start: self.detour_labels[i].clone(),
                                    run: entry(b),
                                }),
                                _ => None,
                            })
                            .collect()
                    }),
                    zone_free: self.zone_free.as_ref().map(|r| {
                        entry(&Baseline {
                            run: RunId::ZoneFree,
                            result: r.clone(),
                        })
                    }),
                }
            });
        if let (Some(fence), Some(Ok(free))) = (file.fence.as_mut(), &self.zone_free) {
            fence.zone_free_objective_j = Some(free.energies.objective);
            fence.price_j = Some(run.energies.objective - free.energies.objective);
        }
        file
    }
}

fn max_violation(s: &Scenario, run: &PlannedRun) -> f64 {
    // Planner output always has the scenario's shapes.
    system::check(s, &run.trajectory, &run.allocation)
        .map(|v| v.max())
        .unwrap_or(f64::INFINITY)
}
