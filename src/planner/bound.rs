//! Lower bounds on P1: MODEL.md's simple bound and a certificate that tightens it.
//!
//! Owns: the relaxations, the trust-region argument that confines better paths to disks
//! around the straight line, and reading bounds from Clarabel's dual objective.
//! Must not: return plans, or read a bound from a primal value.
//!
//! # Simple bound
//! `E_line + P2(h_k = β0/H² in every slot)`: propulsion of the straight line at constant
//! speed is propulsion's minimum over all paths, and hovering above every user at once
//! maximises every harvest and minimises every offloading cost, so P2's optimum there
//! is at most the UAV computing of any plan. For the rotary model the propulsion part is
//! `Σ_n δ min P(V)` over the speeds slot n can reach (Vmax, and C9/C10 from a rest end),
//! and the certificate below does not apply (its disks rest on the paper's quadratic
//! propulsion): the rotary bound is the simple one.
//!
//! # Certificate
//! Let `E_inc` be any number (an incumbent's objective). With `q = p + d` (p the line,
//! `d[0] = d[N] = 0`) propulsion is `E_line + (κ/δ²) Σ ‖d[n+1] − d[n]‖²`. If a plan beats
//! `E_inc` and its UAV computing is at least `c_lb`, then
//! `Σ ‖Δd‖² ≤ S = (E_inc − c_lb − E_line) δ²/κ`, and, maximising `‖d[n]‖` over that ball
//! with both ends pinned (Cauchy–Schwarz, steps `a` before n and `−b` after),
//! `‖d[n]‖ ≤ r_n = √(S n (N−n)/N)`. Inside the disk `‖q[n] − p[n]‖ ≤ r_n`,
//! `z = ‖q[n] − q_k‖² ∈ [z_min, z_max] = [(‖p[n]−q_k‖ − r_n)₊², (‖p[n]−q_k‖ + r_n)²]`, and
//! - harvest `A/(H² + z)` is convex in z, so below its secant on the interval:
//!   `≤ A/(H²+z_min) − A/((H²+z_min)(H²+z_max)) (z − z_min)`;
//! - `log(H² + z)` is concave in z, so above its secant
//!   `log(H²+z_min) + s (z − z_min)`, `s = ln(1 + (z_max−z_min)/(H²+z_min))/(z_max−z_min)`,
//!   hence `C(e^u − 1)(H² + z) ≥ C[(H²+z_min) e^(u + s(z − z_min)) − (H² + z)]`.
//!
//! Both are concave/convex in q through `ζ ≥ ‖q − q_k‖²` exactly as in the joint step
//! (`program.rs`), but on the relaxing side: every plan better than `E_inc` is feasible
//! for the relaxation (take ζ = z). Two relaxations: (A) minimises UAV computing alone in
//! the disks, a new `c_lb`, hence smaller disks, repeated while the disks shrink fast;
//! (B) minimises propulsion + UAV computing in the final disks, the bound
//! `min(E_inc, B)`. Each value is Clarabel's dual objective (a dual-feasible point's value) less
//! the solve's tolerance, relative, and a reduced-accuracy solve is never used. (B) is
//! solved to Clarabel's default 1e-8; the simple bound and the rounds of (A) to
//! [`SIZING_TOL`], because their values only size the disks.
use super::program::{solve_program, straight_line, Alloc, Disks, Linearisation, Path, Spec};
use super::propulsion;
use super::solve::{self, Accuracy, Purpose};
use super::{Observer, PlannerError};
use crate::plane::dist;
use crate::scenario::Scenario;
use crate::system;

/// Tolerance (gap and feasibility) of the simple bound and of the shrinking rounds (A),
/// and the relative margin taken off their values. Those values only size the disks: the
/// radii scale with √(E_inc − c_lb − E_line), so 1e-6 of c_lb moves a radius by about
/// 1e-4 relative, and (B), solved to 1e-8, gives the bound in the final disks.
pub const SIZING_TOL: f64 = 1e-6;

/// Upper limit on tightening rounds.
const MAX_ROUNDS: usize = 12;

/// Disk shrinking continues while a round brings the largest radius below this fraction
/// of the previous one.
pub const SHRINK: f64 = 0.6;

/// A certified lower bound and how it was reached.
#[derive(Debug, Clone)]
pub struct Bound {
    /// The best certified lower bound on P1's optimum, J (without T·Pu).
    pub lower_bound_j: f64,
    /// MODEL.md's simple bound, J.
    pub simple_j: f64,
    /// The shrinking rounds (relaxation A).
    pub rounds: Vec<BoundRound>,
    /// Largest disk radius of the final relaxation (B), m.
    pub final_radius_m: f64,
    /// Time Clarabel reported over all programs, s.
    pub solver_time_s: f64,
}

/// One disk-shrinking round.
#[derive(Debug, Clone, Copy)]
pub struct BoundRound {
    /// Largest disk radius of the round, m.
    pub max_radius_m: f64,
    /// Certified lower bound on UAV computing of any plan better than the incumbent, J.
    pub computing_lb_j: f64,
}

/// A dual objective less `tolerance` relative (the solve's own tolerance), or `None` when
/// the solve was of reduced accuracy.
fn certified_value(sol: &super::solve::Solution, tolerance: f64) -> Option<f64> {
    match sol.accuracy {
        Accuracy::Full => Some(sol.dual_objective - tolerance * (1.0 + sol.dual_objective.abs())),
        Accuracy::Reduced => None,
    }
}

/// A point at horizontal distance `√z` from user k, where `Scenario::channel_gain` gives
/// `β0/(H² + z)`.
fn at_distance(s: &Scenario, k: usize, z_m2: f64) -> [f64; 2] {
    let p = s.users[k].position_m;
    [p[0] + z_m2.sqrt(), p[1]]
}

/// Secant linearisations of every channel over disks of `radii_m` (points 0..N) around the straight line.
fn secant_channels(s: &Scenario, radii_m: &[f64]) -> Vec<Vec<Linearisation>> {
    let line = straight_line(s);
    let h2 = s.altitude_m * s.altitude_m;
    (0..s.users.len())
        .map(|k| {
            let p = s.users[k].position_m;
            (0..s.slots)
                .map(|n| {
                    let c = dist(line[n], p);
                    let z_min = (c - radii_m[n]).max(0.0).powi(2);
                    let z_max = (c + radii_m[n]).powi(2);
                    let g = h2 + z_min;
                    let harvest_j = s.harvested_j(s.channel_gain(at_distance(s, k, z_min), p));
                    let width = z_max - z_min;
                    Linearisation {
                        z_ref_m2: z_min,
                        harvest_j,
                        harvest_slope_j_per_m2: harvest_j / (h2 + z_max),
                        log_slope_per_m2: if width > 0.0 {
                            (width / g).ln_1p() / width
                        } else {
                            1.0 / g
                        },
                    }
                })
                .collect()
        })
        .collect()
}

/// Propulsion of the straight line at constant speed, J.
fn line_propulsion_j(s: &Scenario) -> f64 {
    system::propulsion_j(s, &straight_line(s))
}

/// The least propulsion any plan can have, J: the line's for the paper model; for the
/// rotary model `Σ_n δ min P(V)` over the speeds slot n can reach (Vmax, and C9/C10 from
/// a rest end), each minimum certified by [`propulsion::min_power_w`].
fn propulsion_lb_j(s: &Scenario) -> f64 {
    match propulsion::rotor(s) {
        None => line_propulsion_j(s),
        Some(rotor) => (0..s.slots)
            .map(|n| {
                s.slot_s() * propulsion::min_power_w(rotor, propulsion::reachable_speed_mps(s, n))
            })
            .sum(),
    }
}

/// MODEL.md's simple bound in parts: `(least propulsion, UAV computing part)`, both
/// certified, J, and Clarabel's time, s.
///
/// Errors: when P2 above the users fails (infeasible or a solver failure).
fn simple_parts(s: &Scenario) -> Result<(f64, f64, f64), PlannerError> {
    let above: Vec<Vec<Linearisation>> = (0..s.users.len())
        .map(|k| vec![Linearisation::tangent(s, s.users[k].position_m, k); s.slots])
        .collect();
    let out = solve_program(
        s,
        &Spec {
            channels: &above,
            path: Path::Fixed,
            alloc: Alloc::Free,
            purpose: Purpose::Relaxation,
            tolerance: SIZING_TOL,
            with_propulsion: false,
        },
        "simple bound",
    )?;
    // UAV computing is never negative: 0 is the fallback when the solve is not certified.
    let computing_j = certified_value(&out.solution, SIZING_TOL)
        .unwrap_or(0.0)
        .max(0.0);
    Ok((propulsion_lb_j(s), computing_j, out.solution.solver_time_s))
}

/// MODEL.md's simple bound, J.
///
/// Errors: when P2 with every user's best channel fails (no allocation serves every user
/// even there, or Clarabel fails).
pub fn simple(s: &Scenario) -> Result<f64, PlannerError> {
    let (line_j, computing_j, _) = simple_parts(s)?;
    Ok(line_j + computing_j)
}

/// The relaxation over disks of `radius_m` around the `line` with secant `channels`;
/// `with_propulsion`: (B), else (A), each with its tolerance.
fn spec<'a>(
    channels: &'a [Vec<Linearisation>],
    line: &'a [[f64; 2]],
    radius_m: &'a [f64],
    with_propulsion: bool,
) -> Spec<'a> {
    Spec {
        channels,
        path: Path::Free {
            reference: line,
            disks: Some(Disks {
                centre: line,
                radius_m,
            }),
        },
        alloc: Alloc::Free,
        purpose: Purpose::Relaxation,
        tolerance: tolerance(with_propulsion),
        with_propulsion,
    }
}

/// The tolerance of (B) (`with_propulsion`) or of a round of (A).
fn tolerance(with_propulsion: bool) -> f64 {
    if with_propulsion {
        solve::STANDARD
    } else {
        SIZING_TOL
    }
}

fn radii_m(s: &Scenario, excess_j: f64) -> Vec<f64> {
    let n = s.slots as f64;
    let budget = excess_j.max(0.0) * s.slot_s() * s.slot_s() / s.kappa();
    (0..=s.slots)
        .map(|i| {
            let i = i as f64;
            (budget * i * (n - i) / n).sqrt()
        })
        .collect()
}

/// Certifies a lower bound, tightening the simple one with disks derived from
/// `incumbent_j` (any value is sound; a good plan's objective makes the bound tight).
/// Relaxation (A) shrinks the disks while each round shrinks the largest radius below
/// [`SHRINK`] of the previous one (at most a dozen rounds), then relaxation (B) in the
/// final disks gives the bound. Reports the simple bound (0) and the final one to `obs`.
///
/// Errors: when the simple bound's program or a relaxation fails to solve (a round of
/// reduced accuracy is not an error: it ends the shrinking, or the bound falls back to
/// the simple one).
pub fn certified(
    s: &Scenario,
    incumbent_j: f64,
    obs: &mut dyn Observer,
) -> Result<Bound, PlannerError> {
    let (line_j, mut computing_lb_j, mut solver_time_s) = simple_parts(s)?;
    let line = straight_line(s);
    let simple_j = (line_j + computing_lb_j).min(incumbent_j);
    obs.on_iteration(0, simple_j);
    if propulsion::rotor(s).is_some() {
        // The disks rest on the paper's propulsion, a quadratic in the deviation from
        // the line; the rotary bound is the simple one.
        obs.on_iteration(1, simple_j);
        return Ok(Bound {
            lower_bound_j: simple_j,
            simple_j,
            rounds: Vec::new(),
            final_radius_m: 0.0,
            solver_time_s,
        });
    }
    let mut rounds = Vec::new();
    let mut radii = radii_m(s, incumbent_j - computing_lb_j - line_j);
    let max_of = |r: &[f64]| r.iter().cloned().fold(0.0, f64::max);
    for _ in 0..MAX_ROUNDS {
        let max_radius_m = max_of(&radii);
        if max_radius_m == 0.0 {
            break;
        }
        // (A) UAV computing alone in the disks: a new c_lb, hence smaller disks.
        let channels = secant_channels(s, &radii);
        let a = solve_program(
            s,
            &spec(&channels, &line, &radii, false),
            "bound (computing)",
        )?;
        solver_time_s += a.solution.solver_time_s;
        let Some(c_lb) = certified_value(&a.solution, tolerance(false)) else {
            break;
        };
        computing_lb_j = computing_lb_j.max(c_lb);
        rounds.push(BoundRound {
            max_radius_m,
            computing_lb_j,
        });
        let next = radii_m(s, incumbent_j - computing_lb_j - line_j);
        radii = next.iter().zip(&radii).map(|(a, b)| a.min(*b)).collect();
        if max_of(&radii) > SHRINK * max_radius_m {
            break;
        }
    }
    let lower_bound_j = if max_of(&radii) == 0.0 {
        // No plan beats the incumbent: it is optimal.
        incumbent_j
    } else {
        // (B) the full objective in the final disks.
        let channels = secant_channels(s, &radii);
        let b = solve_program(s, &spec(&channels, &line, &radii, true), "bound (total)")?;
        solver_time_s += b.solution.solver_time_s;
        certified_value(&b.solution, tolerance(true))
            .map_or(simple_j, |total_j| total_j.min(incumbent_j).max(simple_j))
    };
    obs.on_iteration(rounds.len() + 1, lower_bound_j);
    Ok(Bound {
        lower_bound_j,
        simple_j,
        final_radius_m: max_of(&radii),
        rounds,
        solver_time_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The radius is attained: a deviation that steps `a` for n slots and `−b` after, with
    /// `n a = (N − n) b`, uses exactly the propulsion budget and reaches `r_n`.
    #[test]
    fn disk_radius_is_the_largest_deviation_the_budget_allows() {
        let s = Scenario::paper();
        let excess_j = 1e-3;
        let radii = radii_m(&s, excess_j);
        let big_n = s.slots;
        for n in [1, 10, 25, 49] {
            let a = radii[n] / n as f64;
            let b = radii[n] / (big_n - n) as f64;
            let budget: f64 = (0..big_n).map(|i| if i < n { a * a } else { b * b }).sum();
            let propulsion_j = s.kappa() * budget / (s.slot_s() * s.slot_s());
            assert!(
                (propulsion_j - excess_j).abs() < 1e-12 * excess_j.max(1.0),
                "n = {n}"
            );
        }
        assert_eq!(radii[0], 0.0);
        assert_eq!(radii[big_n], 0.0);
    }
}
