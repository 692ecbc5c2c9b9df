//! The vehicle that flies the plan: its propulsion model and its dynamic limits.
//!
//! Owns the scenario's `[vehicle]` table (as written, and resolved with defaults), the
//! rotary-wing power model of Zeng, Xu and Zhang ("Energy Minimization for Wireless
//! Communication With Rotary-Wing UAV", IEEE Trans. Wireless Commun. 18(4), 2019) and the
//! discrete reach under the acceleration limit (C9) and rest at the ends (C10), with the
//! jerk limit (C11) and the tracking margin that scales them, and the battery a rotary
//! plan must fit in.
//! Must not: evaluate a plan (that is [`crate::system`]) or read files.

mod battery;
mod file;
mod rotary;

pub use battery::{Battery, BatteryError};
pub use file::{
    Autopilot, FirmwareDefault, VehicleError, VehicleFile, DEFAULT_RESERVE_FRACTION,
    DEFAULT_TRACKING_MARGIN,
};
pub use rotary::RotaryWing;

/// Standard gravity, m/s²: the weight of a vehicle of `mass_kg` is `mass_kg · G0`.
pub const G0_MPS2: f64 = 9.80665;

/// The vehicle a scenario plans for. The default is the paper's: its propulsion term and
/// no dynamic limits, so a scenario without `[vehicle]` plans exactly as the paper does.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Airframe {
    /// How flying costs energy.
    pub propulsion: Propulsion,
    /// Acceleration and jerk limits, rest at the ends, the tracking margin.
    pub dynamics: Dynamics,
    /// The firmware whose defaults filled missing limits (`vehicle.autopilot`).
    pub autopilot: Option<Autopilot>,
    /// The battery the plan must fit in (rotary model only); `None`: not checked.
    pub battery: Option<Battery>,
}

/// A propulsion energy model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Propulsion {
    /// The paper's `κ v²` per slot, `κ = 0.5 W δ` (J·s in truth; hovering is free).
    #[default]
    Paper,
    /// The rotary-wing model: `δ · P(V)` per slot.
    Rotary(RotaryWing),
}

impl Propulsion {
    /// The model's name as `vehicle.model` spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Propulsion::Paper => "paper",
            Propulsion::Rotary(_) => "rotary",
        }
    }
}

/// Dynamic limits, for either propulsion model (C9, C10, C11), and the share of each
/// limit (C6 included) that a plan may use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// a_max: C9 `‖v[n+1] − v[n]‖ ≤ m a_max δ`; `None` = unlimited, as in the paper.
    pub max_acceleration_mps2: Option<f64>,
    /// j_max: C11 `‖v[n+1] − 2v[n] + v[n−1]‖ ≤ m j_max δ²`; `None` = unlimited.
    pub max_jerk_mps3: Option<f64>,
    /// C10 at the start: `‖v[0]‖ ≤ m a_max δ/2` (needs `max_acceleration_mps2`), and C11
    /// at n = 0 with `v[−1] = 0`.
    pub start_at_rest: bool,
    /// C10 at the end: `‖v[N−1]‖ ≤ m a_max δ/2` (needs `max_acceleration_mps2`), and C11
    /// at n = N−1 with `v[N] = 0`.
    pub end_at_rest: bool,
    /// m ∈ (0, 1]: the share of Vmax, a_max and j_max a plan may use (1 = all of it).
    pub tracking_margin: f64,
}

impl Default for Dynamics {
    /// The paper's: no limits, no rest, the whole of Vmax.
    fn default() -> Self {
        Dynamics {
            max_acceleration_mps2: None,
            max_jerk_mps3: None,
            start_at_rest: false,
            end_at_rest: false,
            tracking_margin: 1.0,
        }
    }
}

impl Dynamics {
    /// Acceleration limited to `max_acceleration_mps2`, at rest at both ends.
    pub fn rest_to_rest(max_acceleration_mps2: f64) -> Self {
        Dynamics {
            max_acceleration_mps2: Some(max_acceleration_mps2),
            start_at_rest: true,
            end_at_rest: true,
            ..Dynamics::default()
        }
    }

    /// The speed a plan may fly, m · `max_speed_mps` (C6 as the programs and the checker
    /// state it).
    pub fn speed_limit_mps(&self, max_speed_mps: f64) -> f64 {
        self.tracking_margin * max_speed_mps
    }

    /// The acceleration a plan may use, m · a_max (C9, C10), if limited.
    pub fn acceleration_limit_mps2(&self) -> Option<f64> {
        self.max_acceleration_mps2.map(|a| self.tracking_margin * a)
    }

    /// The jerk a plan may use, m · j_max (C11), if limited.
    pub fn jerk_limit_mps3(&self) -> Option<f64> {
        self.max_jerk_mps3.map(|j| self.tracking_margin * j)
    }

    /// Whether any of C9, C10, C11 applies.
    pub fn limited(&self) -> bool {
        self.max_acceleration_mps2.is_some() || self.max_jerk_mps3.is_some()
    }

    /// The largest speed in slot `n` of `slots` (slot length `slot_s`) that C9 and C10 allow
    /// when the vehicle starts and/or ends at rest, ignoring Vmax: a δ (n + ½) from the
    /// start, a δ (N − 1 − n + ½) from the end (a = m a_max), the smaller of the two;
    /// infinite when neither end is at rest or there is no limit. C11 is not counted: with
    /// a jerk limit this is a relaxation (an upper bound) of the reachable speed.
    pub fn speed_cap_mps(&self, n: usize, slots: usize, slot_s: f64) -> f64 {
        let Some(a) = self.acceleration_limit_mps2() else {
            return f64::INFINITY;
        };
        let mut cap = f64::INFINITY;
        if self.start_at_rest {
            cap = cap.min(a * slot_s * (n as f64 + 0.5));
        }
        if self.end_at_rest {
            cap = cap.min(a * slot_s * ((slots - 1 - n) as f64 + 0.5));
        }
        cap
    }

    /// The farthest a vehicle can get in `slots` slots of `duration_s / slots` under C6
    /// (`speed_limit_mps`, i.e. m Vmax), C9 and C10, metres: δ Σ_n min(m Vmax, cap_n). C11
    /// is not counted, so with a jerk limit this is a relaxation (an upper bound on the
    /// reach). Flying straight at
    /// the cap profile is optimal (any plan's progress along q0→qF obeys the same limits),
    /// and the profile itself meets C9 (a minimum of sequences that change by at most
    /// a_max δ per slot changes by at most that). From rest to rest with N even and Vmax
    /// not binding it is a_max T²/4; from rest at one end a_max T²/2.
    pub fn reach_m(&self, duration_s: f64, slots: usize, speed_limit_mps: f64) -> f64 {
        let slot_s = duration_s / slots as f64;
        (0..slots)
            .map(|n| self.speed_cap_mps(n, slots, slot_s).min(speed_limit_mps) * slot_s)
            .sum()
    }

    /// Whether `distance_m` is within [`Self::reach_m`], up to a relative 1e-12 for the
    /// rounding of its sum (so that the horizon the limit gives exactly, e.g. 2√(d/a), passes).
    pub fn reaches(
        &self,
        distance_m: f64,
        duration_s: f64,
        slots: usize,
        speed_limit_mps: f64,
    ) -> bool {
        distance_m <= self.reach_m(duration_s, slots, speed_limit_mps) * (1.0 + 1e-12)
    }

    /// The shortest horizon T in which `slots` slots reach `distance_m` ([`Self::reach_m`]),
    /// seconds. Reach grows strictly with T (every slot's cap and length grow), so a
    /// bisection finds it; the result is the upper end of the last bracket, so it [`Self::reaches`].
    pub fn shortest_duration_s(&self, distance_m: f64, slots: usize, speed_limit_mps: f64) -> f64 {
        if distance_m <= 0.0 {
            return 0.0;
        }
        let reaches = |t: f64| self.reaches(distance_m, t, slots, speed_limit_mps);
        let mut hi = distance_m / speed_limit_mps;
        while !reaches(hi) {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if reaches(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests;
