//! Coarse to fine: a run planned on a grid [`COARSE_FACTOR`] times coarser, its path
//! carried to the fine slots as the fine run's start.
//!
//! Owns: the coarse scenario, the carried start and when a job plans coarse first.
//! Must not: decide which starts a job runs (`job.rs`, `job/zoned.rs`).
//!
//! # Why
//! The joint SCA converges linearly (on field-zones about 0.75 per step, 29 steps from a
//! detour), and its slow modes move the whole path: long-wavelength changes that a grid
//! of a quarter of the slots resolves as well, at about a sixth of the cost per step. From
//! the coarse plan carried over, the fine run has only the fine detail left: on
//! field-zones 4 fine steps instead of 29, to a lower objective; on field-rotary (380
//! slots) 12 after a 95-slot plan itself planned from the line. The coarse run stops at
//! the scenario's own ξ1: stopped at 10 ξ1, it left the rotary surveys' slow modes to
//! the fine grid (26 fine steps instead of 3, 48 s instead of 27).
//!
//! # Why it is sound
//! The coarse plan is only a start. The carried path is the coarse one sampled at the fine
//! slot times (linear interpolation), so every fine segment lies on the coarse polyline:
//! it keeps C6 (a chord is never faster than the pieces it spans), C7, and the margin of
//! C12 and C13 (the coarse segments keep it all along). Acceleration and jerk limits
//! (C9–C11) are per slot, so under them the carried path is replaced by the nearest one
//! that meets them (the repair's least-squares program, its zone rows taken at the carried
//! path).
//! P2 on the carried path is then the fine run's iteration 0, and the fine SCA is
//! monotone from there: every property of a run from any other start holds.
use super::fence;
use super::{joint_from, PlannerError, RunOptions, Start};
use crate::scenario::Scenario;
use crate::system::Trajectory;

/// The coarse grid has `N / COARSE_FACTOR` slots.
pub const COARSE_FACTOR: usize = 4;

/// The fewest slots a coarse grid may have: below, a job plans on the fine grid alone.
pub const MIN_COARSE_SLOTS: usize = 25;

/// The coarse scenario for `s` (the same mission on `N / COARSE_FACTOR` slots), or `None`
/// when that grid would have fewer than [`MIN_COARSE_SLOTS`].
pub fn coarse(s: &Scenario) -> Option<Scenario> {
    let slots = s.slots / COARSE_FACTOR;
    (slots >= MIN_COARSE_SLOTS).then(|| s.with_slots(slots))
}

/// Up to this many slots a job without zones plans on the fine grid alone: the paper's and
/// field's plans (and field-rotary's before `autopilot`, N = 200) stay as they were.
pub const FINE_ONLY_SLOTS: usize = 200;

/// The coarse grid a job plans its joint starts on, if any: [`coarse`] with zones, and
/// without them above [`FINE_ONLY_SLOTS`].
pub fn job_grid(s: &Scenario) -> Option<Scenario> {
    coarse(s).filter(|_| !s.fence.is_empty() || s.slots > FINE_ONLY_SLOTS)
}

/// Joint on `s` from `path` to convergence (its iterations unreported), itself planned
/// coarse to fine from [`coarse`]'s grid while there is one: the plan.
///
/// Errors: when P2 on the start fails, or carrying a plan does.
pub fn planned(
    s: &Scenario,
    path: Trajectory,
    opts: &RunOptions,
) -> Result<Trajectory, PlannerError> {
    let start = match coarse(s) {
        Some(c) => carried(s, &planned(&c, carried(&c, &path)?, opts)?)?,
        None => path,
    };
    converged(s, &start, opts)
}

/// Joint on `s` from `path` to convergence, its iterations unreported, P2 on the start at
/// the joint steps' tolerance (1e-8): the plan.
///
/// Errors: when P2 on the start fails.
pub fn converged(
    s: &Scenario,
    path: &Trajectory,
    opts: &RunOptions,
) -> Result<Trajectory, PlannerError> {
    Ok(joint_from(s, &Start::for_joint(s, path)?, opts, &mut ()).trajectory)
}

/// The coarse path `q` (any number of slots over the same T) at `s`'s slot times, made to
/// meet `s`'s acceleration and jerk limits when it has any (see the module's notes).
///
/// Errors: when the program that meets the limits fails.
pub fn carried(s: &Scenario, q: &Trajectory) -> Result<Trajectory, PlannerError> {
    let coarse_slots = q.len() - 1;
    let fine: Trajectory = (0..=s.slots)
        .map(|n| {
            let t = (n * coarse_slots) as f64 / s.slots as f64;
            let i = (t as usize).min(coarse_slots - 1);
            let a = t - i as f64;
            let [p, r] = [q[i], q[i + 1]];
            [p[0] + a * (r[0] - p[0]), p[1] + a * (r[1] - p[1])]
        })
        .collect();
    let dynamics = &s.airframe.dynamics;
    if dynamics.max_acceleration_mps2.is_none() && dynamics.max_jerk_mps3.is_none() {
        return Ok(fine);
    }
    fence::nearest(s, &fine, &fine)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::PAPER_TOML;
    use crate::system;

    #[test]
    fn the_carried_path_runs_along_the_coarse_one_at_the_fine_times() {
        let s = Scenario::from_toml(PAPER_TOML).unwrap().with_slots(120);
        let c = coarse(&s).expect("120 slots make a coarse grid of 30");
        assert_eq!(c.slots, 30);
        // A coarse path that turns at every point, at the speed limit.
        let step = c.max_speed_mps * c.slot_s() * 0.999;
        let mut q = vec![c.start_m];
        for n in 0..c.slots {
            let last = q[n];
            let angle = if n % 2 == 0 { 0.6 } else { -0.6 };
            q.push([
                last[0] + step * f64::cos(angle),
                last[1] + step * f64::sin(angle),
            ]);
        }
        let fine = carried(&s, &q).unwrap();
        assert_eq!(fine.len(), s.slots + 1);
        for (i, p) in q.iter().enumerate() {
            let f = fine[i * COARSE_FACTOR];
            assert!((f[0] - p[0]).abs() < 1e-9 && (f[1] - p[1]).abs() < 1e-9);
        }
        let v_max = system::velocities_mps(&s, &fine)
            .iter()
            .map(|v| v[0].hypot(v[1]))
            .fold(0.0, f64::max);
        assert!(v_max <= s.max_speed_mps, "{v_max}");
        assert!(coarse(&Scenario::from_toml(PAPER_TOML).unwrap()).is_none());
    }
}
