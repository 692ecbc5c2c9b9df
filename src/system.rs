//! The paper's system model (MODEL.md, `docs/model.md`): channel gains, harvested energy,
//! computing and offloading energies, propulsion by the scenario's model (the paper's or
//! the rotary wing's), and the independent checker of constraints C1–C8 and, where the
//! vehicle has an acceleration limit, C9 and C10, where it has a jerk limit, C11 (C6, C9,
//! C10 and C11 at the tracking margin's share of each limit), and where the scenario has
//! them, C12 (keep-out zones) and C13 (the area).
//!
//! Pure functions of a [`Scenario`], a trajectory and an allocation. The planner builds its
//! conic programs from the same formulas but never calls back into this checker's logic to
//! decide feasibility of its own output: every plan is judged here, independently.
//! Indices are 0-based: the paper's slot n is index n−1.

use serde::{Deserialize, Serialize};

use crate::airframe::Propulsion;
use crate::plane::{dist, norm, sub};
use crate::scenario::Scenario;

/// Horizontal UAV positions q[0..=N] in metres (east, north); point i is at t = i·δ.
pub type Trajectory = Vec<[f64; 2]>;

/// A trajectory on its clock: point i of `points_m` is where the UAV is at t = i·`slot_s`.
/// What the converter reads: the planner's points with the δ they were planned at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timed<'a> {
    /// q[0..=N], metres (east, north).
    pub points_m: &'a [[f64; 2]],
    /// δ, seconds.
    pub slot_s: f64,
}

impl Timed<'_> {
    /// Time of point `i`, i·δ.
    pub fn t_s(&self, i: usize) -> f64 {
        i as f64 * self.slot_s
    }

    /// Time of the last point, N·δ.
    pub fn end_s(&self) -> f64 {
        self.t_s(self.points_m.len().saturating_sub(1))
    }

    /// Planned speed in slot `i` (between points i and i + 1), m/s.
    pub fn speed_mps(&self, i: usize) -> f64 {
        dist(self.points_m[i], self.points_m[i + 1]) / (self.t_s(i + 1) - self.t_s(i))
    }

    /// Planned velocity in slot `i`, m/s (east, north).
    pub fn velocity_mps(&self, i: usize) -> [f64; 2] {
        let dt = self.t_s(i + 1) - self.t_s(i);
        let d = sub(self.points_m[i + 1], self.points_m[i]);
        [d[0] / dt, d[1] / dt]
    }
}

/// The resource allocation: per user and slot, offloaded bits and CPU frequency; per slot,
/// the UAV's CPU frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Allocation {
    /// `l_k[n]`, bits, `[K][N]`.
    pub offload_bits: Vec<Vec<f64>>,
    /// `f_k[n]`, cycles/s, `[K][N]`.
    pub user_cpu_hz: Vec<Vec<f64>>,
    /// `f_u[n]`, cycles/s, `[N]`.
    pub uav_cpu_hz: Vec<f64>,
}

/// The UAV's energies in joules; `objective` = propulsion + UAV computing (without T·Pu).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Energies {
    /// By the scenario's model: the paper's `Σ κ v[n]²` (J·s in truth: see MODEL.md) or
    /// the rotary wing's `Σ δ P(V[n])`.
    pub propulsion: f64,
    /// `Σ_{n≥1} γc δ f_u[n]³`.
    pub uav_computing: f64,
    /// propulsion + uav_computing: what the planner minimises.
    pub objective: f64,
    /// T·Pu, radiated RF energy, a constant of the scenario.
    pub radiated: f64,
}

/// A plan whose arrays do not have the scenario's shape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// An array has the wrong length.
    #[error("`{field}` has {found} entries, expected {expected}")]
    Length {
        field: String,
        found: usize,
        expected: usize,
    },
}

/// Relative violation of each constraint C1..C8, on MODEL.md's scales (0 = satisfied), and
/// of C9 and C10 on the scale a_max δ where the scenario has them (absent otherwise, so a
/// plan without dynamic limits reports exactly C1..C8). A NaN counts as infinite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Violations {
    #[serde(rename = "C1")]
    pub c1: f64,
    #[serde(rename = "C2")]
    pub c2: f64,
    #[serde(rename = "C3")]
    pub c3: f64,
    #[serde(rename = "C4")]
    pub c4: f64,
    #[serde(rename = "C5")]
    pub c5: f64,
    #[serde(rename = "C6")]
    pub c6: f64,
    #[serde(rename = "C7")]
    pub c7: f64,
    #[serde(rename = "C8")]
    pub c8: f64,
    /// Acceleration, `‖v[n+1] − v[n]‖ ≤ a_max δ`: present when the vehicle has a_max.
    #[serde(rename = "C9", default, skip_serializing_if = "Option::is_none")]
    pub c9: Option<f64>,
    /// Rest at the ends, `‖v[0]‖, ‖v[N−1]‖ ≤ a_max δ/2` (each where asked): present when
    /// the vehicle has a_max, 0 when neither end is at rest.
    #[serde(rename = "C10", default, skip_serializing_if = "Option::is_none")]
    pub c10: Option<f64>,
    /// Jerk, `‖v[n+1] − 2v[n] + v[n−1]‖ ≤ j_max δ²` (with `v[−1] = 0`, `v[N] = 0` at an end
    /// at rest): present when the vehicle has j_max.
    #[serde(rename = "C11", default, skip_serializing_if = "Option::is_none")]
    pub c11: Option<f64>,
    /// Keep-out, `(d_f − clearance)⁺ / d_f` over every segment and zone: present when the
    /// scenario has keep-out zones.
    #[serde(rename = "C12", default, skip_serializing_if = "Option::is_none")]
    pub c12: Option<f64>,
    /// Area, `(d_f − depth inside the area)⁺ / d_f` over every point: present with an area.
    #[serde(rename = "C13", default, skip_serializing_if = "Option::is_none")]
    pub c13: Option<f64>,
}

impl Violations {
    /// The worst of those present.
    pub fn max(&self) -> f64 {
        self.as_array().into_iter().fold(0.0, f64::max)
    }

    /// The values present, in order C1..C8, then C9, C10, C11, C12, C13 where present.
    pub fn as_array(&self) -> Vec<f64> {
        self.numbered().into_iter().map(|(_, v)| v).collect()
    }

    /// The values present with their constraint numbers, `(i, C_i)`, in order.
    pub fn numbered(&self) -> Vec<(usize, f64)> {
        let fixed = [
            self.c1, self.c2, self.c3, self.c4, self.c5, self.c6, self.c7, self.c8,
        ];
        let optional = [
            (9, self.c9),
            (10, self.c10),
            (11, self.c11),
            (12, self.c12),
            (13, self.c13),
        ];
        (1..)
            .zip(fixed)
            .chain(optional.into_iter().filter_map(|(i, v)| Some((i, v?))))
            .collect()
    }
}

/// Propulsion energy by the scenario's model, joules, with `V[n] = ‖q[n+1] − q[n]‖/δ`:
/// the paper's `Σ κ V[n]²`, or the rotary wing's exact `Σ δ P(V[n])`.
pub fn propulsion_j(s: &Scenario, trajectory: &[[f64; 2]]) -> f64 {
    slot_propulsion_j(s, trajectory).sum()
}

/// Each slot's propulsion energy, joules: `κ V[n]²` or `δ P(V[n])` ([`propulsion_j`]).
fn slot_propulsion_j<'a>(
    s: &'a Scenario,
    trajectory: &'a [[f64; 2]],
) -> impl Iterator<Item = f64> + 'a {
    let delta = s.slot_s();
    trajectory.windows(2).map(move |w| {
        let v = dist(w[0], w[1]) / delta;
        match &s.airframe.propulsion {
            Propulsion::Paper => s.kappa() * v * v,
            Propulsion::Rotary(r) => delta * r.power_w(v),
        }
    })
}

/// Each slot's share of the objective, joules: its propulsion plus the UAV's computing in
/// it (none in slot 0). The sum is [`Energies::objective`]; the flight compares the
/// vehicle's consumption with its running total. The caller must have checked shapes.
pub fn slot_objective_j(s: &Scenario, trajectory: &[[f64; 2]], alloc: &Allocation) -> Vec<f64> {
    slot_propulsion_j(s, trajectory)
        .enumerate()
        .map(|(n, e)| {
            let computing = if n == 0 {
                0.0
            } else {
                s.computing_j(alloc.uav_cpu_hz[n])
            };
            e + computing
        })
        .collect()
}

/// `v[n] = (q[n+1] − q[n]) / δ` for n = 0..N−1, m/s (east, north).
pub fn velocities_mps(s: &Scenario, trajectory: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let delta = s.slot_s();
    trajectory
        .windows(2)
        .map(|w| {
            let d = sub(w[1], w[0]);
            [d[0] / delta, d[1] / delta]
        })
        .collect()
}

/// The largest `‖v[n+1] − v[n]‖ / δ` of a trajectory, m/s² (what C9 bounds by a_max).
pub fn max_acceleration_mps2(s: &Scenario, trajectory: &[[f64; 2]]) -> f64 {
    velocities_mps(s, trajectory)
        .windows(2)
        .map(|w| norm(sub(w[1], w[0])) / s.slot_s())
        .fold(0.0, f64::max)
}

/// The second differences `v[n+1] − 2v[n] + v[n−1]` that C11 bounds, m/s: n = 1..N−2,
/// and n = 0 with `v[−1] = 0` where the scenario starts at rest, n = N−1 with `v[N] = 0`
/// where it ends at rest.
pub fn velocity_second_differences(s: &Scenario, trajectory: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let d = s.airframe.dynamics;
    let v = velocities_mps(s, trajectory);
    let mut padded = Vec::with_capacity(v.len() + 2);
    padded.extend(d.start_at_rest.then_some([0.0, 0.0]));
    padded.extend_from_slice(&v);
    padded.extend(d.end_at_rest.then_some([0.0, 0.0]));
    padded
        .windows(3)
        .map(|w| sub(sub(w[2], w[1]), sub(w[1], w[0])))
        .collect()
}

/// The largest C11 second difference over δ², m/s³ (what C11 bounds by j_max).
pub fn max_jerk_mps3(s: &Scenario, trajectory: &[[f64; 2]]) -> f64 {
    let delta2 = s.slot_s() * s.slot_s();
    velocity_second_differences(s, trajectory)
        .into_iter()
        .map(|d| norm(d) / delta2)
        .fold(0.0, f64::max)
}

/// Every energy of a plan. The caller must have checked shapes (see [`check`]).
pub fn energies(s: &Scenario, trajectory: &[[f64; 2]], alloc: &Allocation) -> Energies {
    let propulsion = propulsion_j(s, trajectory);
    let uav_computing = alloc
        .uav_cpu_hz
        .iter()
        .skip(1)
        .map(|&f| s.computing_j(f))
        .sum::<f64>();
    Energies {
        propulsion,
        uav_computing,
        objective: propulsion + uav_computing,
        radiated: s.duration_s * s.transmit_power_w,
    }
}

/// Checks that the trajectory and allocation have the scenario's shapes.
///
/// Fails with a [`ShapeError`] naming the first array whose length is not the scenario's.
pub fn check_shapes(
    s: &Scenario,
    trajectory: &[[f64; 2]],
    alloc: &Allocation,
) -> Result<(), ShapeError> {
    let (k, n) = (s.user_count(), s.slots);
    let len = |field: String, found: usize, expected: usize| {
        if found == expected {
            Ok(())
        } else {
            Err(ShapeError::Length {
                field,
                found,
                expected,
            })
        }
    };
    len("trajectory".into(), trajectory.len(), n + 1)?;
    len("uav_cpu_hz".into(), alloc.uav_cpu_hz.len(), n)?;
    for (name, rows) in [
        ("offload_bits", &alloc.offload_bits),
        ("user_cpu_hz", &alloc.user_cpu_hz),
    ] {
        len(name.into(), rows.len(), k)?;
        for (i, row) in rows.iter().enumerate() {
            len(format!("{name}[{i}]"), row.len(), n)?;
        }
    }
    Ok(())
}

/// The independent checker: relative violation of every constraint C1–C8 of MODEL.md, and
/// of C9, C10 (`docs/model.md`) when the scenario's vehicle has an acceleration limit and
/// C11 when it has a jerk limit. C6, C9, C10 and C11 are judged against the tracking
/// margin's share m of each limit, on the scale of that share.
///
/// Fails only when the shapes are wrong (see [`check_shapes`]); a violated constraint is
/// a value in the result, not an error.
pub fn check(
    s: &Scenario,
    trajectory: &[[f64; 2]],
    alloc: &Allocation,
) -> Result<Violations, ShapeError> {
    check_shapes(s, trajectory, alloc)?;
    let n_slots = s.slots;
    let total_bits = s.total_bits();
    let mut v = Violations {
        c1: 0.0,
        c2: 0.0,
        c3: 0.0,
        c4: 0.0,
        c5: 0.0,
        c6: 0.0,
        c7: 0.0,
        c8: 0.0,
        c9: None,
        c10: None,
        c11: None,
        c12: None,
        c13: None,
    };
    for (k, user) in s.users.iter().enumerate() {
        let (l, f) = (&alloc.offload_bits[k], &alloc.user_cpu_hz[k]);
        let r = user.bits;
        // C1: local bits over all N slots plus offloaded bits over slots 0..N−2.
        let done: f64 = f.iter().map(|&x| s.computed_bits(x)).sum::<f64>()
            + l[..n_slots - 1].iter().sum::<f64>();
        worst(&mut v.c1, (done - r).abs() / r);
        // C2: cumulative use never exceeds cumulative harvest.
        let (mut used, mut harvested) = (0.0, 0.0);
        for n in 0..n_slots {
            let h = s.channel_gain(trajectory[n], user.position_m);
            used += s.computing_j(f[n]) + s.offload_j(l[n], h);
            harvested += s.harvested_j(h);
            worst(&mut v.c2, (used - harvested).max(0.0) / harvested);
        }
        // C5 (user part) and C8 (user part).
        worst(&mut v.c5, l[n_slots - 1].abs() / r);
        for n in 0..n_slots {
            worst(&mut v.c8, (-l[n]).max(0.0) / r);
            worst(&mut v.c8, (-s.computed_bits(f[n])).max(0.0) / r);
        }
    }
    // C3/C4: the UAV computes only bits already offloaded, and all of them by the end.
    let (mut offloaded, mut computed) = (0.0, 0.0);
    for m in 1..n_slots {
        offloaded += alloc.offload_bits.iter().map(|row| row[m - 1]).sum::<f64>();
        computed += s.computed_bits(alloc.uav_cpu_hz[m]);
        if m < n_slots - 1 {
            worst(&mut v.c3, (computed - offloaded).max(0.0) / total_bits);
        } else {
            worst(&mut v.c4, (computed - offloaded).abs() / total_bits);
        }
    }
    worst(
        &mut v.c5,
        s.computed_bits(alloc.uav_cpu_hz[0]).abs() / total_bits,
    );
    for &f in &alloc.uav_cpu_hz {
        worst(&mut v.c8, (-s.computed_bits(f)).max(0.0) / total_bits);
    }
    // C6: speed limit (m Vmax) on every segment.
    let step_max = s.speed_limit_mps() * s.slot_s();
    for w in trajectory.windows(2) {
        worst(&mut v.c6, (dist(w[0], w[1]) - step_max).max(0.0) / step_max);
    }
    // C7: endpoints, on the scale of the whole of Vmax δ.
    let scale = dist(s.start_m, s.end_m).max(s.max_speed_mps * s.slot_s());
    let end_error = dist(trajectory[0], s.start_m).max(dist(trajectory[n_slots], s.end_m));
    worst(&mut v.c7, end_error / scale);
    // C9, C10: acceleration limit and rest at the ends, on the scale m a_max δ.
    let dynamics = s.airframe.dynamics;
    if let Some(a) = dynamics.acceleration_limit_mps2() {
        let step = a * s.slot_s();
        let vel = velocities_mps(s, trajectory);
        let (mut c9, mut c10) = (0.0, 0.0);
        for w in vel.windows(2) {
            worst(&mut c9, (norm(sub(w[1], w[0])) - step).max(0.0) / step);
        }
        let ends = [
            (dynamics.start_at_rest, vel[0]),
            (dynamics.end_at_rest, vel[n_slots - 1]),
        ];
        for (at_rest, v_end) in ends {
            if at_rest {
                worst(&mut c10, (norm(v_end) - step / 2.0).max(0.0) / step);
            }
        }
        v.c9 = Some(c9);
        v.c10 = Some(c10);
    }
    // C11: jerk, on the scale m j_max δ².
    if let Some(j) = dynamics.jerk_limit_mps3() {
        let step = j * s.slot_s() * s.slot_s();
        let mut c11 = 0.0;
        for d in velocity_second_differences(s, trajectory) {
            worst(&mut c11, (norm(d) - step).max(0.0) / step);
        }
        v.c11 = Some(c11);
    }
    // C12, C13: every segment against every zone, every point inside the area, with the margin.
    let margin_m = s.fence.margin_m;
    let short = |w: Option<Worst>| w.map(|w| (margin_m - w.clearance_m).max(0.0) / margin_m);
    v.c12 = short(zone_clearance(s, trajectory));
    v.c13 = short(area_clearance(s, trajectory));
    Ok(v)
}

/// The least clearance of a trajectory from the fence, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Worst {
    /// The distance, m (a zone's: 0 where a segment meets it; the area's: depth inside
    /// its nearest edge, negative outside).
    pub clearance_m: f64,
    /// The zone's label (`keep_out 'NAME'`, `keep_out[i]`) or "the area".
    pub of: String,
    /// The slot (segment `q[n] → q[n+1]`) or, for the area, the point.
    pub at: usize,
}

/// The segment of `trajectory` nearest a keep-out zone: every segment against every
/// zone, so a segment that cuts a corner between two points outside it is caught. `None`
/// without zones.
pub fn zone_clearance(s: &Scenario, trajectory: &[[f64; 2]]) -> Option<Worst> {
    trajectory
        .windows(2)
        .enumerate()
        .filter_map(|(n, w)| {
            let (zone, clearance_m) = s.fence.nearest_zone(w[0], w[1])?;
            Some(Worst {
                clearance_m: nan_low(clearance_m),
                of: zone.label.clone(),
                at: n,
            })
        })
        .min_by(|a, b| a.clearance_m.total_cmp(&b.clearance_m))
}

/// The point of `trajectory` least deep inside the area (a convex area holds a segment
/// when it holds its ends). `None` without an area.
pub fn area_clearance(s: &Scenario, trajectory: &[[f64; 2]]) -> Option<Worst> {
    s.fence.area.as_ref()?;
    trajectory
        .iter()
        .enumerate()
        .map(|(i, &p)| Worst {
            clearance_m: nan_low(s.fence.inside_area_m(p)),
            of: "the area".into(),
            at: i,
        })
        .min_by(|a, b| a.clearance_m.total_cmp(&b.clearance_m))
}

/// A NaN distance counts as the worst.
fn nan_low(x: f64) -> f64 {
    if x.is_nan() {
        f64::NEG_INFINITY
    } else {
        x
    }
}

/// Raises `slot` to `value`, treating NaN as an infinite violation.
fn worst(slot: &mut f64, value: f64) {
    let value = if value.is_nan() { f64::INFINITY } else { value };
    *slot = slot.max(value);
}
