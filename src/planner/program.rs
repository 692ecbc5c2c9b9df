//! The P1-shaped conic program that every planner step solves, with per-slot models.
//!
//! Owns: the variables, scaling and constraint rows shared by P2 (allocation), P4
//! (trajectory), the joint SCA step and the lower-bound relaxations. What differs between
//! them is data: whether the trajectory and the allocation are free, and, for each user k
//! and slot n, a [`Linearisation`] that says how harvest and offloading energy depend on
//! `ζ = ‖q[n] − q_k‖²`. The callers choose conservative models (plans) or relaxing ones
//! (bounds); this file only states them as cones.
//! Must not: choose the models, evaluate the paper's model on a plan (that is
//! `system.rs`), or call Clarabel directly.
//!
//! # Formulation (0-based slots n = 0..N−1, points 0..N)
//! Scaled units, so that Clarabel sees numbers near 1: deviations from a reference
//! trajectory in `D = Vmax δ` (one slot's longest step; the largest disk radius when it is smaller),
//! so speed cones and propulsion weights are O(1) at any N; per user k,
//! bits `U_b = R_k / N` (its bits of one slot), frequency `U_f = M U_b / δ` (computes `U_b`
//! bits in one slot), energy `U_e` (its mean harvest model per slot); for the UAV the same
//! with the mean of R_k. Hats are scaled variables; below, `U_b`, `U_f`, `U_e` are the
//! user's own.
//!
//! Trajectory (when free): `q[n] = p[n] + D d̂[n]`, `p[n]` the reference ([`Path::Free`]:
//! the current iterate in an SCA step, the straight line in a bound), `d̂[0] = d̂[N] = 0`.
//! Propulsion is `Σ κ‖Δq‖²/δ² = (κ D²/δ²) Σ ‖d̂[n+1] − d̂[n] + Δp[n]/D‖²`, the quadratic
//! objective `P` plus a linear term, whose constant (the reference's own propulsion) goes
//! to c₀, which the solver never sees. Centring on the current iterate keeps a late SCA
//! step's deviations near 0 at any N; deviations measured from a distant reference grow
//! to many `D`, with `η̂` in the thousands, and the interior-point method stalls on them.
//! Rows:
//! - speed `((1 − m_v) m V δ / D, d̂[n+1] − d̂[n] + Δp/D) ∈ SOC₃` (D the deviation unit,
//!   m the tracking margin, 1 unless the vehicle sets it);
//! - one squared-norm epigraph per point, `η̂[n] ≥ ‖d̂[n]‖²` as
//!   `(η̂+1, η̂−1, 2d̂) ∈ SOC₄`, which serves every user: since
//!   `‖p + D d̂ − q_k‖² = ‖p − q_k‖² + 2D (p − q_k)·d̂ + D²‖d̂‖²`, the affine
//!   `ζ_kn = ‖p[n] − q_k‖² + 2D (p[n] − q_k)·d̂[n] + D² η̂[n] ≥ ‖q[n] − q_k‖²`;
//! - optional disks `‖q[n] − c[n]‖ ≤ r_n` as `(r_n / D, d̂[n] − (c[n] − p[n])/D) ∈ SOC₃`
//!   (the lower bound's region around the line, a joint step's trust region).
//!
//! Below `Δζ = ζ_kn − z_ref` (m²), affine in (d̂, η̂); it is 0 when the trajectory is fixed
//! (then `ζ_kn` is the constant `z_ref`) and at n = 0.
//!
//! Allocation (when free), per user and slot: `l̂ ≥ 0` (n ≤ N−2; `l[N−1] = 0` is not a
//! variable), `F̂ ≥ 0`, `(t̂, 1, F̂) ∈ Pow(1/3)` so `t̂ ≥ F̂³` and local energy
//! `γc δ U_f³ t̂`; offloading `(u, 1, ŵ) ∈ K_exp`, `u = (U_b ln2 / Bλ) l̂ + s_kn Δζ`, so
//! `ŵ ≥ 2^(l/Bλ) e^(s Δζ)`, and offloading energy
//! `E_off = C g (ŵ − 1) − C Δζ`, `C = λσ²/β0`, `g = H² + z_ref`.
//! UAV: `F̂_u[n] ≥ 0`, n = 1..N−1 (`f_u[0] = 0` is not a variable), `(t̂_u, 1, F̂_u) ∈ Pow(1/3)`.
//!
//! - C1 `Σ_n F̂_k[n] + Σ_{n≤N−2} l̂_k[n] = N` (a slot at `U_f` computes one `U_b`);
//! - C2 battery `b̂_k[n] = b̂_k[n−1] + ((1−m) E_h − E_loc − E_off)/U_e ≥ 0`, `b̂_k[−1] = 0`,
//!   with harvest model `E_h = harvest_j − slope Δζ` and safety margin `m` (see [`margins`]);
//! - C3/C4 backlog `D̂[n] = D̂[n−1] + Σ_k (U_b,k/U_b,u) l̂_k[n−1] − F̂_u[n] ≥ 0`
//!   (n = 1..N−2, `D̂[0] = 0`),
//!   and `= 0` at n = N−1;
//! - objective `γc δ U_f³ Σ t̂_u` (+ propulsion when the trajectory is free).
//!
//! With the allocation fixed (P4), `E_loc` is a constant and `E_off = C (2^(l/Bλ) − 1)(g + Δζ)`,
//! linear in `Δζ` (Theorem 2's convex form). Every block has O(1) non-zeros per (k, n), so
//! the matrix has O(N K) non-zeros.
use super::conic::{Builder, Cone, Expr, Var};
use super::solve::{solve, Purpose, Solution};
use super::PlannerError;
use super::{fence, propulsion};
use crate::scenario::Scenario;
use crate::system::{Allocation, Trajectory};

/// How harvest and offloading depend on `ζ = ‖q[n] − q_k‖²` near `z_ref`, for one (k, n).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Linearisation {
    /// Reference squared horizontal distance, m².
    pub z_ref_m2: f64,
    /// Harvest model at `z_ref`, J.
    pub harvest_j: f64,
    /// Harvest model decreases by this much per m² of `ζ − z_ref`, J/m².
    pub harvest_slope_j_per_m2: f64,
    /// `log(H² + ζ)` modelled as `log(H² + z_ref) + s (ζ − z_ref)`; this is `s`, 1/m².
    pub log_slope_per_m2: f64,
}

/// Whether the trajectory is a variable.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Path<'a> {
    /// Fixed: `ζ_kn = z_ref` (the linearisations carry the geometry).
    Fixed,
    /// Free, as deviations from `reference` (N + 1 points; its ends are taken as q0 and
    /// qF), optionally confined to disks (the bound's region around the line, or a joint
    /// step's trust region around the current point).
    Free {
        /// The trajectory deviations are measured from: the current iterate in an SCA
        /// step, so that late steps solve for deviations near 0; the line for bounds.
        reference: &'a [[f64; 2]],
        /// Optional disks.
        disks: Option<Disks<'a>>,
    },
}

/// Disks `‖q[n] − centre[n]‖ ≤ radius[n]`, points 0..N.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Disks<'a> {
    /// Centres, metres.
    pub centre: &'a [[f64; 2]],
    /// Radii, metres.
    pub radius_m: &'a [f64],
}

/// Whether the allocation is a variable.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Alloc<'a> {
    /// Free.
    Free,
    /// Fixed to this allocation (P4).
    Fixed(&'a Allocation),
}

/// Relative margins on the harvest (C2) and on the speed limit (C6) for `purpose`: a plan's
/// constraints are tightened so that solver tolerance never shows as a violation (harvest
/// by 1e-9; the speed limit by 1e-5, because second-order-cone residuals scale with the
/// norm of the whole right-hand side); a relaxation's never are.
fn margins(purpose: Purpose) -> (f64, f64) {
    match purpose {
        Purpose::Plan => (1e-9, 1e-5),
        Purpose::Relaxation => (0.0, 0.0),
    }
}

/// What to build.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Spec<'a> {
    /// `channels[k][n]`, n = 0..N−1: user k's channel linearised at slot n.
    pub channels: &'a [Vec<Linearisation>],
    /// Trajectory free or fixed.
    pub path: Path<'a>,
    /// Allocation free or fixed.
    pub alloc: Alloc<'a>,
    /// Plan or relaxation.
    pub purpose: Purpose,
    /// Clarabel's gap and feasibility tolerance (`solve::STANDARD` or `solve::TIGHT`).
    pub tolerance: f64,
    /// Whether propulsion is in the objective (a free trajectory only; the lower bound's
    /// trust-region step minimises UAV computing alone).
    pub with_propulsion: bool,
}

struct Units {
    /// The UAV's bit and frequency units.
    bits: f64,
    freq_hz: f64,
    /// Per user: bits `R_k/N`, frequency `M R_k/(N δ)`, energy (mean harvest model per slot).
    user_bits: Vec<f64>,
    user_freq_hz: Vec<f64>,
    user_energy_j: Vec<f64>,
}

/// A solved program read back in SI units.
#[derive(Debug, Clone)]
pub(crate) struct SolvedProgram {
    /// The trajectory (the fixed one's points are not known here: `None` when fixed).
    pub trajectory: Option<Trajectory>,
    /// The allocation when free, polished (tiny negatives clamped to 0).
    pub allocation: Option<Allocation>,
    /// Clarabel's solution (objectives in joules).
    pub solution: Solution,
}

/// Straight line at constant speed, points 0..N.
pub(crate) fn straight_line(s: &Scenario) -> Trajectory {
    let n = s.slots;
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [
                s.start_m[0] + t * (s.end_m[0] - s.start_m[0]),
                s.start_m[1] + t * (s.end_m[1] - s.start_m[1]),
            ]
        })
        .collect()
}

/// `reference` with its ends replaced by q0 and qF exactly (C7).
pub(super) fn pinned(s: &Scenario, reference: &[[f64; 2]]) -> Trajectory {
    let mut p = reference.to_vec();
    p[0] = s.start_m;
    p[s.slots] = s.end_m;
    p
}

fn units(s: &Scenario, channels: &[Vec<Linearisation>]) -> Units {
    let k = s.users.len() as f64;
    let n = s.slots as f64;
    let bits = s.users.iter().map(|u| u.bits).sum::<f64>() / k / n;
    let freq = |bits: f64| s.cycles_per_bit * bits / s.slot_s();
    let user_bits: Vec<f64> = s.users.iter().map(|u| u.bits / n).collect();
    Units {
        bits,
        freq_hz: freq(bits),
        user_freq_hz: user_bits.iter().map(|&b| freq(b)).collect(),
        user_bits,
        user_energy_j: channels
            .iter()
            .map(|row| row.iter().map(|l| l.harvest_j).sum::<f64>() / n)
            .collect(),
    }
}

struct Layout {
    /// Unit of the deviations d̂, metres.
    dev_m: f64,
    d: Vec<[Var; 2]>,
    l: Vec<Vec<Var>>,
    f: Vec<Vec<Var>>,
    fu: Vec<Var>,
}

/// Builds and solves the program `spec` describes; `what` names it in errors.
pub(crate) fn solve_program(
    s: &Scenario,
    spec: &Spec<'_>,
    what: &'static str,
) -> Result<SolvedProgram, PlannerError> {
    // A plan's C12/C13 pairs near the reference, more when the answer violates others.
    let mut active = match spec.path {
        Path::Free { reference, .. } if spec.purpose == Purpose::Plan && !s.fence.is_empty() => {
            Some(fence::Active::near(s, &pinned(s, reference)))
        }
        _ => None,
    };
    let mut solver_time_s = 0.0;
    let (layout, u, mut solution, trajectory) = loop {
        let (builder, layout, u) = build(s, spec, active.as_ref());
        let solution = solve(&builder.assemble(), spec.tolerance, spec.purpose, what)?;
        solver_time_s += solution.solver_time_s;
        let trajectory = match spec.path {
            Path::Fixed => None,
            Path::Free { reference, .. } => {
                let mut q = pinned(s, reference);
                for (qi, [dx, dy]) in q[1..].iter_mut().zip(&layout.d) {
                    qi[0] += layout.dev_m * solution.x[dx.0];
                    qi[1] += layout.dev_m * solution.x[dy.0];
                }
                Some(q)
            }
        };
        if let (Some(active), Some(q)) = (&mut active, &trajectory) {
            if active.admit(s, q) {
                continue;
            }
        }
        break (layout, u, solution, trajectory);
    };
    solution.solver_time_s = solver_time_s;
    let x = &solution.x;
    let allocation = match spec.alloc {
        Alloc::Fixed(_) => None,
        Alloc::Free => {
            let n = s.slots;
            let pos = |v: Var| x[v.0].max(0.0);
            Some(Allocation {
                offload_bits: layout
                    .l
                    .iter()
                    .zip(&u.user_bits)
                    .map(|(row, &unit)| {
                        let mut v: Vec<f64> = row.iter().map(|&v| pos(v) * unit).collect();
                        v.push(0.0);
                        v
                    })
                    .collect(),
                user_cpu_hz: layout
                    .f
                    .iter()
                    .zip(&u.user_freq_hz)
                    .map(|(row, &unit)| row.iter().map(|&v| pos(v) * unit).collect())
                    .collect(),
                uav_cpu_hz: std::iter::once(0.0)
                    .chain(layout.fu.iter().map(|&v| pos(v) * u.freq_hz))
                    .take(n)
                    .collect(),
            })
        }
    };
    Ok(SolvedProgram {
        trajectory,
        allocation,
        solution,
    })
}

fn build(
    s: &Scenario,
    spec: &Spec<'_>,
    active: Option<&fence::Active>,
) -> (Builder, Layout, Units) {
    let u = units(s, spec.channels);
    let n_slots = s.slots;
    let k_users = s.users.len();
    let delta = s.slot_s();
    let lambda = s.subslot_s();
    let h2 = s.altitude_m * s.altitude_m;
    let c_off = lambda * s.noise_w / s.gain_1m;
    // γc δ U³ for the UAV's and each user's frequency unit; ln2/(Bλ) per bit.
    let cube_j = |unit_hz: f64| s.switched_capacitance * delta * unit_hz.powi(3);
    let exp_per_bit = std::f64::consts::LN_2 / (s.bandwidth_hz * lambda);
    let (margin_harvest, margin_speed) = margins(spec.purpose);
    let mut b = Builder::new();

    // Trajectory: deviations d̂[1..N−1] (unit D) from the reference p and their squared
    // norms η̂ ≥ ‖d̂‖².
    // ‖p + D d̂ − q_k‖² = ‖p − q_k‖² + 2D (p − q_k)·d̂ + D²‖d̂‖² ≤ ‖p − q_k‖² + 2D (p − q_k)·d̂ + D² η̂,
    // so Δζ_kn = ζ_kn − z_ref is affine in (d̂, η̂) and one cone per point serves all users.
    let mut d = Vec::new();
    let mut layout_dev_m = s.max_speed_mps * delta;
    let mut dzeta: Vec<Vec<Expr>> = vec![vec![Expr::default(); n_slots]; k_users];
    if let Path::Free { reference, disks } = spec.path {
        let p = pinned(s, reference);
        let dev_m = disks
            .map(|d| d.radius_m.iter().cloned().fold(0.0, f64::max))
            .filter(|&r| r > 0.0)
            .map_or(s.max_speed_mps * delta, |r| r.min(s.max_speed_mps * delta));
        d = (1..n_slots).map(|_| [b.var(), b.var()]).collect();
        // κ‖Δq‖²/δ² = (κD²/δ²) ‖Δd̂ + Δp/D‖²: its constant (the reference's propulsion)
        // goes to c₀, so the solver sees only the change. The rotary profile term takes
        // its place, with its other terms after the loop (`propulsion.rs`).
        let rotor = propulsion::rotor(s);
        let w_prop = propulsion::quadratic_weight(s, rotor, dev_m);
        let steps = motion_rows(&mut b, s, &p, &d, dev_m, margin_speed, |b, st| {
            if spec.with_propulsion {
                b.minimize_square(w_prop, st);
            }
        });
        if let (true, Some(rotor)) = (spec.with_propulsion, rotor) {
            let reference_steps: Vec<[f64; 2]> = p
                .windows(2)
                .map(|w| [(w[1][0] - w[0][0]) / dev_m, (w[1][1] - w[0][1]) / dev_m])
                .collect();
            propulsion::rotary_terms(&mut b, s, rotor, &steps, &reference_steps, dev_m);
        }
        propulsion::acceleration_rows(&mut b, s, &s.airframe.dynamics, &steps, dev_m, margin_speed);
        if let Some(active) = active {
            // C12, C13: a plan's, with zones (a relaxation for the zone-free bound has none).
            fence::rows(&mut b, s, &p, &d, dev_m, active);
        }
        for i in 1..n_slots {
            let [dx, dy] = d[i - 1];
            if let Some(disks) = disks {
                // ‖p + D d̂ − c‖ ≤ r  ⇔  (r/D, d̂ − (c − p)/D) ∈ SOC₃
                let off = |c: usize| (disks.centre[i][c] - p[i][c]) / dev_m;
                b.constrain(
                    Cone::SecondOrder,
                    &[
                        Expr::constant(disks.radius_m[i] / dev_m),
                        Expr::term(dx, 1.0).plus_const(-off(0)),
                        Expr::term(dy, 1.0).plus_const(-off(1)),
                    ],
                );
            }
            let eta = b.var();
            b.constrain(
                Cone::SecondOrder,
                &[
                    Expr::term(eta, 1.0).plus_const(1.0),
                    Expr::term(eta, 1.0).plus_const(-1.0),
                    Expr::term(dx, 2.0),
                    Expr::term(dy, 2.0),
                ],
            );
            for (k, user) in s.users.iter().enumerate() {
                let rx = p[i][0] - user.position_m[0];
                let ry = p[i][1] - user.position_m[1];
                dzeta[k][i] = Expr::term(eta, dev_m * dev_m)
                    .plus(dx, 2.0 * dev_m * rx)
                    .plus(dy, 2.0 * dev_m * ry)
                    .plus_const(rx * rx + ry * ry - spec.channels[k][i].z_ref_m2);
            }
        }
        layout_dev_m = dev_m;
    }

    // Allocation variables.
    let mut layout = Layout {
        dev_m: layout_dev_m,
        d,
        l: Vec::new(),
        f: Vec::new(),
        fu: Vec::new(),
    };
    let cube = |b: &mut Builder, f: Var| -> Var {
        let t = b.var();
        b.nonneg(Expr::term(f, 1.0));
        b.constrain(
            Cone::Power(1.0 / 3.0),
            &[Expr::term(t, 1.0), Expr::constant(1.0), Expr::term(f, 1.0)],
        );
        t
    };
    if let Alloc::Free = spec.alloc {
        layout.l = (0..k_users).map(|_| b.vars(n_slots - 1)).collect();
        layout.f = (0..k_users).map(|_| b.vars(n_slots)).collect();
        layout.fu = b.vars(n_slots - 1);
        let mut uav = Expr::default();
        for &fu in &layout.fu {
            let t = cube(&mut b, fu);
            uav = uav.plus(t, cube_j(u.freq_hz));
        }
        b.minimize_linear(&uav);
        // C3/C4: backlog running totals.
        let mut prev: Option<Var> = None;
        for i in 1..n_slots {
            let mut e = Expr::term(layout.fu[i - 1], -1.0);
            if let Some(p) = prev {
                e = e.plus(p, 1.0);
            }
            for (l_k, unit) in layout.l.iter().zip(&u.user_bits) {
                e = e.plus(l_k[i - 1], unit / u.bits);
            }
            if i == n_slots - 1 {
                b.equal_zero(e);
            } else {
                let dn = b.var();
                b.equal_zero(e.plus(dn, -1.0));
                b.nonneg(Expr::term(dn, 1.0));
                prev = Some(dn);
            }
        }
        // C1.
        for (k, user) in s.users.iter().enumerate() {
            let mut e = Expr::constant(-user.bits / u.user_bits[k]);
            for &v in layout.f[k].iter().chain(&layout.l[k]) {
                e = e.plus(v, 1.0);
            }
            b.equal_zero(e);
        }
    }

    // C2 per user, with the battery as a running total.
    for (k, dz_k) in dzeta.iter().enumerate() {
        let mut prev: Option<Var> = None;
        for (i, dz) in dz_k.iter().enumerate() {
            let channel = spec.channels[k][i];
            let g = h2 + channel.z_ref_m2;
            // use = E_loc + E_off (J), harvest = harvest_j − slope Δζ (J).
            let mut use_j = Expr::default();
            match spec.alloc {
                Alloc::Free => {
                    let t = cube(&mut b, layout.f[k][i]);
                    use_j = use_j.plus(t, cube_j(u.user_freq_hz[k]));
                    if i + 1 < n_slots {
                        let l = layout.l[k][i];
                        b.nonneg(Expr::term(l, 1.0));
                        let w = b.var();
                        let arg = dz
                            .scaled(channel.log_slope_per_m2)
                            .plus(l, exp_per_bit * u.user_bits[k]);
                        b.constrain(
                            Cone::Exponential,
                            &[arg, Expr::constant(1.0), Expr::term(w, 1.0)],
                        );
                        // E_off = C g (ŵ − 1) − C Δζ
                        use_j = use_j
                            .plus(w, c_off * g)
                            .plus_const(-c_off * g)
                            .add_scaled(dz, -c_off);
                    }
                }
                Alloc::Fixed(a) => {
                    // E_off(ζ) = E_off(z_ref)·(H² + ζ)/g, linear in Δζ.
                    let off_j = s.offload_j(a.offload_bits[k][i], s.gain_1m / g);
                    let local_j = s.computing_j(a.user_cpu_hz[k][i]);
                    use_j = dz.scaled(off_j / g).plus_const(local_j + off_j);
                }
            }
            let harvest = dz
                .scaled(-channel.harvest_slope_j_per_m2)
                .plus_const(channel.harvest_j);
            // b̂[n] = b̂[n−1] + ((1−m)E_h − use)/U_e
            let bn = b.var();
            let mut e = harvest
                .scaled((1.0 - margin_harvest) / u.user_energy_j[k])
                .add_scaled(&use_j, -1.0 / u.user_energy_j[k])
                .plus(bn, -1.0);
            if let Some(p) = prev {
                e = e.plus(p, 1.0);
            }
            b.equal_zero(e);
            b.nonneg(Expr::term(bn, 1.0));
            prev = Some(bn);
        }
    }
    (b, layout, u)
}

/// The steps `Δq[n]/D` of a free trajectory (deviations `d` of points 1..N−1 from the
/// pinned reference `p`, unit `dev_m`) with C6 on each, tightened by `margin_speed`;
/// `per_coordinate` sees each step's coordinates as they are made (the propulsion terms).
pub(super) fn motion_rows(
    b: &mut Builder,
    s: &Scenario,
    p: &[[f64; 2]],
    d: &[[Var; 2]],
    dev_m: f64,
    margin_speed: f64,
    mut per_coordinate: impl FnMut(&mut Builder, &Expr),
) -> Vec<[Expr; 2]> {
    let n_slots = s.slots;
    let dev = |i: usize, c: usize| -> Expr {
        if i == 0 || i == n_slots {
            Expr::default()
        } else {
            Expr::term(d[i - 1][c], 1.0)
        }
    };
    let mut steps = Vec::with_capacity(n_slots);
    for i in 0..n_slots {
        let mut step = [Expr::default(), Expr::default()];
        for (c, st) in step.iter_mut().enumerate() {
            *st = dev(i + 1, c)
                .add_scaled(&dev(i, c), -1.0)
                .plus_const((p[i + 1][c] - p[i][c]) / dev_m);
            per_coordinate(b, st);
        }
        let [sx, sy] = step.clone();
        b.constrain(
            Cone::SecondOrder,
            &[
                Expr::constant((1.0 - margin_speed) * s.speed_limit_mps() * s.slot_s() / dev_m),
                sx,
                sy,
            ],
        );
        steps.push(step);
    }
    steps
}

impl Linearisation {
    /// The exact model at `q` for user `k`, with Theorem 2's tangents in `ζ` there:
    /// harvest `δηPu β0/(H²+ζ) ≥ E_h(z) − E_h(z)/(H²+z) (ζ − z)` (convexity in ζ) and
    /// `log(H²+ζ) ≤ log(H²+z) + (ζ − z)/(H²+z)` (concavity), both tight at `ζ = z`.
    pub(crate) fn tangent(s: &Scenario, q: [f64; 2], k: usize) -> Linearisation {
        let p = s.users[k].position_m;
        let z = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
        let g = s.altitude_m * s.altitude_m + z;
        let harvest_j = s.harvested_j(s.channel_gain(q, p));
        Linearisation {
            z_ref_m2: z,
            harvest_j,
            harvest_slope_j_per_m2: harvest_j / g,
            log_slope_per_m2: 1.0 / g,
        }
    }

    /// Tangent linearisations along a trajectory, `[k][n]`.
    pub(crate) fn along(s: &Scenario, trajectory: &Trajectory) -> Vec<Vec<Linearisation>> {
        (0..s.users.len())
            .map(|k| {
                trajectory[..s.slots]
                    .iter()
                    .map(|&q| Linearisation::tangent(s, q, k))
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(slots: usize) -> Scenario {
        let mut file = Scenario::paper().file().clone();
        file.slots = slots;
        Scenario::from_file(file).expect("valid")
    }

    /// The joint step's matrix grows linearly in N (running totals, not cumulative sums).
    #[test]
    fn nonzeros_grow_linearly_in_slots() {
        let per_slot = |slots: usize| {
            let s = paper(slots);
            let channels = Linearisation::along(&s, &straight_line(&s));
            let spec = Spec {
                channels: &channels,
                path: Path::Free {
                    reference: &straight_line(&s),
                    disks: None,
                },
                alloc: Alloc::Free,
                purpose: Purpose::Plan,
                tolerance: super::super::solve::STANDARD,
                with_propulsion: true,
            };
            let (b, _, _) = build(&s, &spec, None);
            b.assemble().a.nzval.len() as f64 / slots as f64
        };
        let (small, large) = (per_slot(50), per_slot(400));
        assert!(
            (large - small).abs() < 0.05 * small,
            "{small} vs {large} per slot"
        );
    }
}
