//! C12 (keep-out) and C13 (area) in every program with a free trajectory, the starts
//! around the zones, and the repair of a start that crosses one.
//!
//! Owns: the half-plane rows of C12 and C13, the detour starts (the visibility paths of
//! [`crate::fence::visibility`] on each side of every zone across the straight line,
//! timed like the baselines) and the repair program.
//! Must not: choose which starts the job runs (that is `job.rs`) or judge a plan (the
//! checker, `system.rs`, does).
//!
//! # C12 by supporting half-planes (SCA)
//! For slot n and a convex piece Z (a circle, or a piece of a polygon split into convex
//! ones: the inflated union of the pieces is the inflated zone), take the closest points
//! of the current segment `q̂[n]q̂[n+1]` and Z, the unit normal `a` from Z's to the
//! segment's, and require `aᵀq[n] ≥ h_Z(a) + d_f` and `aᵀq[n+1] ≥ h_Z(a) + d_f` (`h_Z`
//! the support function; `aᵀc + r` for a circle). Z lies in `aᵀz ≤ h_Z(a)`, so a segment
//! with both ends in the half-plane keeps `d_f` from Z all along. The closest points
//! separate: the current segment lies in `aᵀx ≥ h_Z(a) + dist`, so a current iterate that
//! keeps the margin satisfies its own rows. In a plan the target is `d_f (1 + 1e-6)` plus
//! 2 cm ([`ENCODING_M`]), so that neither solver tolerance nor the mission's 1e-7-degree
//! positions ever show, and never above what the current iterate has.
//!
//! # C13
//! Each area edge `oᵀq ≤ b` moved inward by `d_f`, on every point: linear, exact.
use super::baselines;
use super::conic::{Builder, Expr, Var};
use super::program::pinned;
use super::solve::{self, solve, Purpose};
use super::PlannerError;
use crate::fence::visibility::{self, Detour};
use crate::plane::{dist, dot};
use crate::scenario::Scenario;
use crate::system::{self, Trajectory};

/// Relative extra margin of a plan's rows over `fence_margin_m`, for solver tolerance.
pub(super) const TIGHTEN: f64 = 1e-6;

/// Absolute extra margin of a plan's rows, m: mission items store positions in 1e-7
/// degrees (up to 0.8 cm off), and the converter checks the legs as the items say.
pub const ENCODING_M: f64 = 0.02;

/// The clearance a plan's rows ask for: the margin, plus [`TIGHTEN`] and [`ENCODING_M`].
fn target_m(s: &Scenario) -> f64 {
    s.fence.margin_m * (1.0 + TIGHTEN) + ENCODING_M
}

/// Adds C12 and C13 for the free points `d` (points 1..N−1, deviations in units of `dev_m`
/// from the pinned reference `p`, the current iterate).
pub(super) fn rows(b: &mut Builder, s: &Scenario, p: &[[f64; 2]], d: &[[Var; 2]], dev_m: f64) {
    let fence = &s.fence;
    let n_slots = s.slots;
    // aᵀ(p + D d̂) ≥ rhs  ⇔  aᵀd̂ + (aᵀp − rhs)/D ≥ 0; the ends are fixed.
    let mut half_plane = |i: usize, a: [f64; 2], rhs: f64| {
        if i == 0 || i == n_slots {
            return;
        }
        let [dx, dy] = d[i - 1];
        b.nonneg(
            Expr::term(dx, a[0])
                .plus(dy, a[1])
                .plus_const((dot(a, p[i]) - rhs) / dev_m),
        );
    };
    let target_m = target_m(s);
    for n in 0..n_slots {
        for (_, piece) in fence.pieces() {
            let sep = piece.separation(p[n], p[n + 1]);
            let a = sep.normal;
            let current = dot(a, p[n]).min(dot(a, p[n + 1]));
            let rhs = (sep.support_m + target_m).min(current);
            half_plane(n, a, rhs);
            half_plane(n + 1, a, rhs);
        }
    }
    for (o, off) in fence.area_half_planes() {
        let bound = off - (target_m - fence.margin_m);
        for (i, &pi) in p.iter().enumerate().take(n_slots).skip(1) {
            // oᵀq ≤ bound, never tighter than the current point: −oᵀq ≥ −max(bound, oᵀp).
            let limit = bound.max(dot(o, pi));
            half_plane(i, [-o[0], -o[1]], -limit);
        }
    }
}

/// Whether `q` keeps the margin (with the plan's tightening) from every zone, inside
/// the area, by the checker's own clearance.
pub(super) fn clear(s: &Scenario, q: &[[f64; 2]]) -> bool {
    let need = target_m(s);
    system::zone_clearance(s, q).is_none_or(|w| w.clearance_m >= need)
        && system::area_clearance(s, q).is_none_or(|w| w.clearance_m >= need)
}

/// A detour timed on the slot clock as the baselines are: constant speed, or under an
/// acceleration limit the fastest trapezoid that meets C6, C9, C10 (under a jerk limit
/// the S-curve that meets C11 too).
fn timed(s: &Scenario, d: &Detour) -> Result<Trajectory, PlannerError> {
    let length_m = d.length_m();
    let at = |w: f64| visibility::along_polyline(&d.path, w);
    baselines::timed_path(s, &d.label, length_m, at)
}

/// The detour starts: for each zone the straight line enters (with its margin), the
/// shortest path passing it on the left and on the right, timed, each keeping the margin
/// on every slot's chord (the outlines are widened until the chords clear them), and
/// meeting C6, C9, C10, C11; the shortest first. Empty when the line enters no zone.
pub fn detour_starts(s: &Scenario) -> Vec<(String, Result<Trajectory, PlannerError>)> {
    let fence = &s.fence;
    if visibility::blocking(fence, s.start_m, s.end_m).is_empty() {
        return Vec::new();
    }
    // Chords of a slot cut the outline's corners by a little: widen the outline a little.
    let step_m = s.max_speed_mps * s.slot_s();
    let mut extra_m = 0.02 * fence.margin_m + 0.01 * step_m;
    let mut out = Vec::new();
    for _ in 0..6 {
        out = visibility::detours(fence, s.start_m, s.end_m, extra_m)
            .into_iter()
            .map(|d| {
                let q = timed(s, &d).and_then(|q| {
                    if clear(s, &q) {
                        Ok(q)
                    } else {
                        Err(PlannerError::Infeasible {
                            reason: format!("the detour {} cuts a zone's margin", d.label),
                        })
                    }
                });
                (d.label, q)
            })
            .collect::<Vec<_>>();
        let cut = out.iter().any(|(_, q)| {
            matches!(q, Err(PlannerError::Infeasible { reason }) if reason.contains("cuts"))
        });
        if !cut {
            break;
        }
        extra_m *= 2.0;
    }
    out
}

/// The start `q` itself when it keeps the margin; otherwise its repair: the trajectory
/// nearest it (least squares over the points) that meets C6, C9, C10 and the half-planes
/// of C12 and C13 taken at the detour start nearest it (which meets them all, so the
/// program is feasible, and so does its answer). `detours` are [`detour_starts`]' answers.
///
/// Errors: when no detour start exists to repair around, or the program fails.
pub fn repaired(
    s: &Scenario,
    q: Trajectory,
    detours: &[(String, Result<Trajectory, PlannerError>)],
) -> Result<Trajectory, PlannerError> {
    if clear(s, &q) {
        return Ok(q);
    }
    let reference = detours
        .iter()
        .filter_map(|(_, d)| d.as_ref().ok())
        .min_by(|a, b| {
            let far = |r: &Trajectory| r.iter().zip(&q).map(|(x, y)| dist(*x, *y)).sum::<f64>();
            far(a).total_cmp(&far(b))
        })
        .ok_or_else(|| PlannerError::Infeasible {
            reason: "the start crosses a zone and no detour around it exists to repair it on"
                .into(),
        })?;
    let p = pinned(s, reference);
    let dev_m = s.max_speed_mps * s.slot_s();
    let mut b = Builder::new();
    let d: Vec<[Var; 2]> = (1..s.slots).map(|_| [b.var(), b.var()]).collect();
    let steps = super::program::motion_rows(&mut b, s, &p, &d, dev_m, 1e-5, |_, _| {});
    super::propulsion::acceleration_rows(&mut b, s, &s.airframe.dynamics, &steps, dev_m, 1e-5);
    rows(&mut b, s, &p, &d, dev_m);
    for (i, [dx, dy]) in d.iter().enumerate() {
        let (pi, qi) = (p[i + 1], q[i + 1]);
        b.minimize_square(
            1.0,
            &Expr::term(*dx, 1.0).plus_const((pi[0] - qi[0]) / dev_m),
        );
        b.minimize_square(
            1.0,
            &Expr::term(*dy, 1.0).plus_const((pi[1] - qi[1]) / dev_m),
        );
    }
    let sol = solve(&b.assemble(), solve::STANDARD, Purpose::Plan, "repair")?;
    let mut out = p.clone();
    for (i, [dx, dy]) in d.iter().enumerate() {
        out[i + 1] = [
            p[i + 1][0] + dev_m * sol.x[dx.0],
            p[i + 1][1] + dev_m * sol.x[dy.0],
        ];
    }
    Ok(out)
}
