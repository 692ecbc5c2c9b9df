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

/// Which of C12's (slot, piece) pairs and C13's (point, edge) pairs a program states.
///
/// A pair far from the current iterate rarely binds, so a program states only the pairs
/// within [`NEAR_STEPS`] slot lengths of it ([`Active::near`]); its answer is then
/// checked on every pair left out ([`Active::admit`]) and solved again with those it
/// violates. Each program is a relaxation of the one with every pair, the current
/// iterate is feasible for it, and its answer is accepted only when it keeps the margin
/// on every pair: every property of the full program's step holds.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Active {
    /// `zones[n * pieces + j]`: slot n against piece j.
    zones: Vec<bool>,
    /// `area[i * edges + e]`: point i against area edge e.
    area: Vec<bool>,
}

/// Pairs whose current clearance is within this many slot lengths (`Vmax δ`) of the
/// target are stated from the start.
const NEAR_STEPS: f64 = 2.0;

impl Active {
    /// Every pair: the repair program states them all.
    fn all(s: &Scenario) -> Active {
        let fence = &s.fence;
        Active {
            zones: vec![true; s.slots * fence.pieces().count()],
            area: vec![true; (s.slots + 1) * fence.area_half_planes().len()],
        }
    }

    /// The pairs within [`NEAR_STEPS`] slot lengths of the margin at `p`.
    pub(super) fn near(s: &Scenario, p: &[[f64; 2]]) -> Active {
        let near_m = target_m(s) + NEAR_STEPS * s.max_speed_mps * s.slot_s();
        Active::where_clearance(s, p, |c| c <= near_m)
    }

    /// The pairs of `p` whose clearance meets `keep`.
    fn where_clearance(s: &Scenario, p: &[[f64; 2]], keep: impl Fn(f64) -> bool) -> Active {
        let fence = &s.fence;
        let zones = p
            .windows(2)
            .flat_map(|w| {
                fence
                    .pieces()
                    .map(|(_, piece)| piece.separation(w[0], w[1]))
            })
            .map(|sep| keep(sep.distance_m))
            .collect();
        let edges = fence.area_half_planes();
        let area = p
            .iter()
            .flat_map(|&q| {
                edges
                    .iter()
                    .map(move |&(o, b)| b + fence.margin_m - dot(o, q))
            })
            .map(&keep)
            .collect();
        Active { zones, area }
    }

    /// States the pairs that `q` (a program's answer) violates and this set left out;
    /// whether there were any.
    pub(super) fn admit(&mut self, s: &Scenario, q: &[[f64; 2]]) -> bool {
        let need = target_m(s);
        let cut = Active::where_clearance(s, q, |c| c < need);
        let mut more = false;
        for (on, cut) in self
            .zones
            .iter_mut()
            .chain(&mut self.area)
            .zip(cut.zones.iter().chain(&cut.area))
        {
            if *cut && !*on {
                *on = true;
                more = true;
            }
        }
        more
    }
}

/// Adds C12 and C13's `active` pairs for the free points `d` (points 1..N−1, deviations
/// in units of `dev_m` from the pinned reference `p`, the current iterate).
pub(super) fn rows(
    b: &mut Builder,
    s: &Scenario,
    p: &[[f64; 2]],
    d: &[[Var; 2]],
    dev_m: f64,
    active: &Active,
) {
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
    let pieces = fence.pieces().count();
    for n in 0..n_slots {
        for (j, (_, piece)) in fence.pieces().enumerate() {
            if !active.zones[n * pieces + j] {
                continue;
            }
            let sep = piece.separation(p[n], p[n + 1]);
            let a = sep.normal;
            let current = dot(a, p[n]).min(dot(a, p[n + 1]));
            let rhs = (sep.support_m + target_m).min(current);
            half_plane(n, a, rhs);
            half_plane(n + 1, a, rhs);
        }
    }
    let edges = fence.area_half_planes();
    for (e, &(o, off)) in edges.iter().enumerate() {
        let bound = off - (target_m - fence.margin_m);
        for (i, &pi) in p.iter().enumerate().take(n_slots).skip(1) {
            if !active.area[i * edges.len() + e] {
                continue;
            }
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
    nearest(s, &q, reference)
}

/// The trajectory nearest `q` (least squares over the points) that meets C6, C9, C10,
/// C11 and the half-planes of C12 and C13 taken at `reference`, with its ends at q0 and
/// qF. `reference` must keep the margin (then the half-planes hold it, and so does the
/// answer); `q` need not.
///
/// Errors: when the program fails (or is infeasible: a reference that keeps the margin
/// but leaves no room for the limits).
pub(super) fn nearest(
    s: &Scenario,
    q: &[[f64; 2]],
    reference: &[[f64; 2]],
) -> Result<Trajectory, PlannerError> {
    let p = pinned(s, reference);
    let dev_m = s.max_speed_mps * s.slot_s();
    let mut b = Builder::new();
    let d: Vec<[Var; 2]> = (1..s.slots).map(|_| [b.var(), b.var()]).collect();
    let steps = super::program::motion_rows(&mut b, s, &p, &d, dev_m, 1e-5, |_, _| {});
    super::propulsion::acceleration_rows(&mut b, s, &s.airframe.dynamics, &steps, dev_m, 1e-5);
    rows(&mut b, s, &p, &d, dev_m, &Active::all(s));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::PAPER_TOML;

    /// The paper scenario (δ = 0.04 s, Vmax δ = 0.4 m) with a pole of radius 1 m 4 m
    /// north of the line's middle, a margin of 1 m.
    fn with_pole() -> Scenario {
        let (head, users) = PAPER_TOML.split_once("[[users]]").expect("users");
        let pole = "[[keep_out]]\nname = \"pole\"\ncenter_m = [5.0, 5.0]\nradius_m = 1.0\n";
        Scenario::from_toml(&format!(
            "fence_margin_m = 1.0\n{head}{pole}[[users]]{users}"
        ))
        .expect("the pole is off the line")
    }

    /// Pairs far from the reference are left out, an answer that cuts a left-out pair
    /// states it (once), and one that keeps the margin states nothing more.
    #[test]
    fn far_pairs_are_left_out_until_an_answer_cuts_them() {
        let s = with_pole();
        let line = super::super::program::straight_line(&s);
        let mut active = Active::near(&s, &line);
        assert!(
            active.zones.iter().all(|on| !on),
            "the pole is 4 m off the line"
        );
        assert!(
            !active.clone().admit(&s, &line),
            "the line keeps the margin"
        );
        // Bent up to y = 4.5 around the middle: inside the pole's margin.
        let bent: Trajectory = line
            .iter()
            .map(|p| [p[0], 4.5 * (1.0 - ((p[0] - 5.0) / 5.0).powi(2)).max(0.0)])
            .collect();
        assert!(
            active.admit(&s, &bent),
            "the bent path cuts the pole's margin"
        );
        let stated = active.zones.iter().filter(|on| **on).count();
        assert!(stated > 0 && stated < s.slots, "{stated} pairs stated");
        assert!(!active.admit(&s, &bent), "each pair is stated once");
        assert_eq!(Active::near(&s, &bent).zones.len(), s.slots);
    }
}
