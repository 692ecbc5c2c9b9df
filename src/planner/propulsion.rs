//! Propulsion, acceleration and jerk rows of a program whose trajectory is free: the
//! rotary-wing model's convex parts and its induced-power restriction, and C9/C10/C11 for
//! either model.
//!
//! Owns: the cones that state `Σ δ P(V[n])` (rotary), `‖v[n+1] − v[n]‖ ≤ m a δ`,
//! `‖v[0]‖, ‖v[N−1]‖ ≤ m a δ/2` and `‖v[n+1] − 2v[n] + v[n−1]‖ ≤ m j δ²` over the step
//! expressions `program.rs` builds, and the sound per-slot minimum of `P(V)` the rotary
//! bound reads.
//! Must not: build the rest of the program, evaluate a plan's energy (`system.rs`), or
//! call Clarabel.
//!
//! # Rotary propulsion (Zeng, Xu and Zhang 2019), steps `ŝ[n] = Δq[n]/D` in units of `D`
//! `δ P(V) = δ P0 + δ (3P0/U²) V² + δ Pi y(V) + δ c V³`, `V = (D/δ)‖ŝ‖`, `c = ½ d0 ρ s A`,
//! `y(V) = (√(1 + V⁴/4v0⁴) − V²/2v0²)^{1/2}`:
//! - `δ P0` per slot is a constant (to c₀); the profile term `(3P0 D²/(U² δ)) ‖ŝ‖²` joins
//!   the quadratic objective at the place of the paper's `κ‖Δq‖²/δ²`;
//! - parasite: `ŵ ≥ ‖ŝ‖` (SOC₃) and `(t̂, 1, ŵ) ∈ Pow(1/3)`, so `t̂ ≥ ŵ³`, objective
//!   `δ c (D/δ)³ t̂`;
//! - induced: `y(V)` is the least `y > 0` with `y⁻² ≤ y² + V²/v0²`. The right side is
//!   convex in `(y, Δq)`; its tangent at the reference `(y_j, Δq_j)`,
//!   `L = 2 y_j y − y_j² + (2 Δq_j·Δq − ‖Δq_j‖²)/(v0² δ²)`, lies below it everywhere, so
//!   `y⁻² ≤ L` (the cone `(y, L, 1) ∈ Pow(2/3)`, i.e. `y² L ≥ 1`) forces `y ≥ y(V)`:
//!   the program's induced power `δ Pi y` is never below the true one, and equals it at
//!   the reference (`y = y_j`). Every SCA iterate is therefore feasible and its true
//!   objective is at most the program's, which at the previous iterate is the true one.
//!
//! # C9, C10 and C11 (both models, when the limits are given)
//! `v[n] = (D/δ) ŝ[n]`, so with `a = m a_max`, `j = m j_max` (m the tracking margin):
//! `(a δ²/D, ŝ[n+1] − ŝ[n]) ∈ SOC₃` and, at rest, `(a δ²/(2D), ŝ[0]) ∈ SOC₃`,
//! `(a δ²/(2D), ŝ[N−1]) ∈ SOC₃`; `(j δ³/D, ŝ[n+1] − 2ŝ[n] + ŝ[n−1]) ∈ SOC₃` for
//! n = 1..N−2, and at a rest end the same with `ŝ[−1] = 0` (`ŝ[N] = 0`). Each is
//! tightened by the plan's speed margin.
use super::conic::{Builder, Cone, Expr};
use crate::airframe::{Dynamics, Propulsion, RotaryWing};
use crate::scenario::Scenario;

/// The rotary-wing model of the scenario, if it has one.
pub(crate) fn rotor(s: &Scenario) -> Option<&RotaryWing> {
    match &s.airframe.propulsion {
        Propulsion::Paper => None,
        Propulsion::Rotary(r) => Some(r),
    }
}

/// The weight of `‖ŝ‖²` per slot (steps in units of `dev_m`): the paper's `κ D²/δ²`, or
/// the rotary profile term's `3 P0 D²/(U² δ)`.
pub(super) fn quadratic_weight(s: &Scenario, rotor: Option<&RotaryWing>, dev_m: f64) -> f64 {
    let delta = s.slot_s();
    match rotor {
        None => s.kappa() * dev_m * dev_m / (delta * delta),
        Some(r) => {
            let u = r.tip_speed_mps();
            3.0 * r.blade_profile_w() * dev_m * dev_m / (u * u * delta)
        }
    }
}

/// Adds the rotary model's constant, parasite and induced terms for `steps` (units of
/// `dev_m`), the induced restriction linearised at `reference_steps` (the same units).
pub(super) fn rotary_terms(
    b: &mut Builder,
    s: &Scenario,
    rotor: &RotaryWing,
    steps: &[[Expr; 2]],
    reference_steps: &[[f64; 2]],
    dev_m: f64,
) {
    let delta = s.slot_s();
    let scale_mps = dev_m / delta;
    let v0 = rotor.mean_induced_velocity_mps();
    // (D/(v0 δ))²: V²/v0² per unit of ‖ŝ‖².
    let speed2 = (scale_mps / v0).powi(2);
    b.minimize_linear(&Expr::constant(
        steps.len() as f64 * delta * rotor.blade_profile_w(),
    ));
    let parasite_j = delta * rotor.parasite_coefficient() * scale_mps.powi(3);
    let induced_j = delta * rotor.induced_w();
    for ([sx, sy], r) in steps.iter().zip(reference_steps) {
        let w = b.var();
        b.constrain(
            Cone::SecondOrder,
            &[Expr::term(w, 1.0), sx.clone(), sy.clone()],
        );
        let t = b.var();
        b.constrain(
            Cone::Power(1.0 / 3.0),
            &[Expr::term(t, 1.0), Expr::constant(1.0), Expr::term(w, 1.0)],
        );
        b.minimize_linear(&Expr::term(t, parasite_j));
        let y_j = rotor.induced_factor(scale_mps * r[0].hypot(r[1]));
        let y = b.var();
        let tangent = Expr::term(y, 2.0 * y_j)
            .plus_const(-y_j * y_j - speed2 * (r[0] * r[0] + r[1] * r[1]))
            .add_scaled(sx, 2.0 * speed2 * r[0])
            .add_scaled(sy, 2.0 * speed2 * r[1]);
        b.constrain(
            Cone::Power(2.0 / 3.0),
            &[Expr::term(y, 1.0), tangent, Expr::constant(1.0)],
        );
        b.minimize_linear(&Expr::term(y, induced_j));
    }
}

/// Adds C9 and C10 (`m a_max`) and C11 (`m j_max`) for `steps` (units of `dev_m`) where
/// the scenario has those limits, tightened by the relative `margin`.
pub(super) fn acceleration_rows(
    b: &mut Builder,
    s: &Scenario,
    dynamics: &Dynamics,
    steps: &[[Expr; 2]],
    dev_m: f64,
    margin: f64,
) {
    let delta = s.slot_s();
    let norm_at_most = |b: &mut Builder, limit: f64, [x, y]: [Expr; 2]| {
        b.constrain(Cone::SecondOrder, &[Expr::constant(limit), x, y]);
    };
    let difference =
        |a: &[Expr; 2], b: &[Expr; 2]| [0, 1].map(|c| a[c].clone().add_scaled(&b[c], -1.0));
    if let Some(a) = dynamics.acceleration_limit_mps2() {
        let limit = (1.0 - margin) * a * delta * delta / dev_m;
        for w in steps.windows(2) {
            norm_at_most(b, limit, difference(&w[1], &w[0]));
        }
        let ends = [
            (dynamics.start_at_rest, steps.first()),
            (dynamics.end_at_rest, steps.last()),
        ];
        for (at_rest, step) in ends {
            if let (true, Some(step)) = (at_rest, step) {
                norm_at_most(b, limit / 2.0, step.clone());
            }
        }
    }
    if let Some(j) = dynamics.jerk_limit_mps3() {
        let limit = (1.0 - margin) * j * delta.powi(3) / dev_m;
        // The steps padded with a rest step (ŝ = 0) before q0 / after qF where at rest.
        let rest = || [Expr::default(), Expr::default()];
        let padded: Vec<[Expr; 2]> = (dynamics.start_at_rest.then(rest).into_iter())
            .chain(steps.iter().cloned())
            .chain(dynamics.end_at_rest.then(rest))
            .collect();
        for w in padded.windows(3) {
            let second = difference(&difference(&w[2], &w[1]), &difference(&w[1], &w[0]));
            norm_at_most(b, limit, second);
        }
    }
}

/// The highest speed slot `n` can reach: m Vmax, and C9/C10 from a rest end (C11 not
/// counted, so with a jerk limit an upper bound: a relaxation, which keeps the bound sound).
pub(crate) fn reachable_speed_mps(s: &Scenario, n: usize) -> f64 {
    s.airframe
        .dynamics
        .speed_cap_mps(n, s.slots, s.slot_s())
        .min(s.speed_limit_mps())
}

/// Intervals of each level of the grid on which [`min_power_w`] bounds `P`.
const POWER_GRID: usize = 1024;

/// A certified lower bound on `min P(V)` over `0 ≤ V ≤ cap_mps`, W. `P = A + B` with
/// `A` (profile and parasite) increasing and `B = Pi y(V)` decreasing in V, so on an
/// interval `[a, b]`, `P ≥ A(a) + B(b)`. The bound is the least of those over a grid of
/// [`POWER_GRID`] intervals, each interval whose bound is below the grid's least sampled
/// `P` (the only ones that can hold the minimum) split again into [`POWER_GRID`], less a
/// relative 1e-12 for rounding. It is within `A'·cap/POWER_GRID²` of the minimum.
pub(crate) fn min_power_w(rotor: &RotaryWing, cap_mps: f64) -> f64 {
    let u = rotor.tip_speed_mps();
    let increasing = |v: f64| {
        rotor.blade_profile_w() * (1.0 + 3.0 * v * v / (u * u))
            + rotor.parasite_coefficient() * v.powi(3)
    };
    let decreasing = |v: f64| rotor.induced_w() * rotor.induced_factor(v);
    let lower = |a: f64, b: f64| increasing(a) + decreasing(b);
    let at = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * i as f64 / POWER_GRID as f64;
    let sampled = (0..=POWER_GRID)
        .map(|i| rotor.power_w(at(0.0, cap_mps, i)))
        .fold(f64::INFINITY, f64::min);
    let least = (0..POWER_GRID)
        .map(|i| {
            let (a, b) = (at(0.0, cap_mps, i), at(0.0, cap_mps, i + 1));
            let coarse = lower(a, b);
            if coarse < sampled {
                (0..POWER_GRID)
                    .map(|j| lower(at(a, b, j), at(a, b, j + 1)))
                    .fold(f64::INFINITY, f64::min)
            } else {
                coarse
            }
        })
        .fold(f64::INFINITY, f64::min);
    least * (1.0 - 1e-12)
}

#[cfg(test)]
mod tests {
    use super::super::solve::{solve, Purpose, STANDARD};
    use super::*;
    use crate::airframe::VehicleFile;
    use proptest::prelude::*;

    fn rotary_paper() -> Scenario {
        let mut file = Scenario::paper().file().clone();
        file.vehicle = Some(VehicleFile {
            model: Some("rotary".into()),
            ..VehicleFile::default()
        });
        Scenario::from_file(file).expect("the paper scenario with Table I's rotor is valid")
    }

    /// The induced factor the restriction gives a slot flying `step_m` (metres in one
    /// slot), linearised at `at_m`: the least `y` of a one-slot program.
    fn restricted_factor(s: &Scenario, step_m: [f64; 2], at_m: [f64; 2]) -> f64 {
        let rotor = rotor(s).expect("rotary");
        let mut b = Builder::new();
        let steps = [[Expr::constant(step_m[0]), Expr::constant(step_m[1])]];
        rotary_terms(&mut b, s, rotor, &steps, &[at_m], 1.0);
        let sol = solve(&b.assemble(), STANDARD, Purpose::Relaxation, "test").expect("solves");
        // Variables in the order rotary_terms makes them: ŵ, t̂, y.
        sol.x[2]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// The program's induced power is never below the true one, for any speed and any
        /// linearisation point, and equals it at that point.
        #[test]
        fn the_induced_restriction_never_undercuts_the_true_power(
            speed in 0.0f64..20.0, heading in 0.0f64..6.3,
            at_speed in 0.0f64..20.0, at_heading in 0.0f64..6.3,
        ) {
            let s = rotary_paper();
            let rotor = rotor(&s).expect("rotary");
            let delta = s.slot_s();
            let step = |v: f64, h: f64| [v * delta * h.cos(), v * delta * h.sin()];
            let at = step(at_speed, at_heading);
            let y = restricted_factor(&s, step(speed, heading), at);
            let truth = rotor.induced_factor(speed);
            prop_assert!(y >= truth * (1.0 - 1e-7), "{y} < {truth} at {speed} m/s");
            let y_at = restricted_factor(&s, at, at);
            let truth_at = rotor.induced_factor(at_speed);
            prop_assert!((y_at - truth_at).abs() <= 1e-6 * truth_at, "{y_at} vs {truth_at}");
        }
    }

    #[test]
    fn the_power_bound_is_below_the_grid_and_close_to_it() {
        let rotor = RotaryWing::table_i(20.0);
        for cap in [0.5, 3.0, 10.0, 10.21, 20.0] {
            let bound = min_power_w(&rotor, cap);
            let sampled = (0..=100_000)
                .map(|i| rotor.power_w(cap * i as f64 / 100_000.0))
                .fold(f64::INFINITY, f64::min);
            assert!(bound <= sampled, "cap {cap}: {bound} > {sampled}");
            assert!(sampled - bound < 1e-4, "cap {cap}: {bound} vs {sampled}");
        }
    }
}
