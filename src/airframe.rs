//! The vehicle that flies the plan: its propulsion model and its dynamic limits.
//!
//! Owns the scenario's `[vehicle]` table (as written, and resolved with defaults), the
//! rotary-wing power model of Zeng, Xu and Zhang ("Energy Minimization for Wireless
//! Communication With Rotary-Wing UAV", IEEE Trans. Wireless Commun. 18(4), 2019) and the
//! discrete reach under the acceleration limit (C9) and rest at the ends (C10), and the
//! battery a rotary plan must fit in.
//! Must not: evaluate a plan (that is [`crate::system`]) or read files.

use serde::{Deserialize, Serialize};

mod battery;
pub use battery::{Battery, BatteryError};

/// Standard gravity, m/s²: the weight of a vehicle of `mass_kg` is `mass_kg · G0`.
pub const G0_MPS2: f64 = 9.80665;

/// The vehicle a scenario plans for. The default is the paper's: its propulsion term and
/// no dynamic limits, so a scenario without `[vehicle]` plans exactly as the paper does.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Airframe {
    /// How flying costs energy.
    pub propulsion: Propulsion,
    /// Acceleration limit and rest at the ends.
    pub dynamics: Dynamics,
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

/// Rotary-wing parameters (Zeng-Xu-Zhang 2019, eq. (12) and Table I), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotaryWing {
    /// R, metres.
    pub rotor_radius_m: f64,
    /// A, m² (Table I gives 0.503; πR² = 0.5027).
    pub rotor_disc_area_m2: f64,
    /// Ω, rad/s.
    pub blade_angular_velocity_radps: f64,
    /// δ (the paper's symbol; not the slot length).
    pub profile_drag_coefficient: f64,
    /// s.
    pub rotor_solidity: f64,
    /// d0.
    pub fuselage_drag_ratio: f64,
    /// ρ, kg/m³.
    pub air_density_kgpm3: f64,
    /// k.
    pub induced_power_correction: f64,
    /// W, newtons (the scenario's `mass_kg · G0`).
    pub weight_n: f64,
}

impl RotaryWing {
    /// Table I of Zeng-Xu-Zhang 2019 for a vehicle of weight `weight_n` (Table I's is 20 N).
    pub fn table_i(weight_n: f64) -> Self {
        RotaryWing {
            rotor_radius_m: 0.4,
            rotor_disc_area_m2: 0.503,
            blade_angular_velocity_radps: 300.0,
            profile_drag_coefficient: 0.012,
            rotor_solidity: 0.05,
            fuselage_drag_ratio: 0.6,
            air_density_kgpm3: 1.225,
            induced_power_correction: 0.1,
            weight_n,
        }
    }

    /// P0 = (δ/8) ρ s A Ω³ R³: blade profile power in hover, watts.
    pub fn blade_profile_w(&self) -> f64 {
        self.profile_drag_coefficient / 8.0
            * self.air_density_kgpm3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
            * self.blade_angular_velocity_radps.powi(3)
            * self.rotor_radius_m.powi(3)
    }

    /// Pi = (1 + k) W^{3/2} / √(2ρA): induced power in hover, watts.
    pub fn induced_w(&self) -> f64 {
        (1.0 + self.induced_power_correction) * self.weight_n.powf(1.5)
            / (2.0 * self.air_density_kgpm3 * self.rotor_disc_area_m2).sqrt()
    }

    /// U_tip = ΩR: rotor blade tip speed, m/s.
    pub fn tip_speed_mps(&self) -> f64 {
        self.blade_angular_velocity_radps * self.rotor_radius_m
    }

    /// v0 = √(W / (2ρA)): mean rotor induced velocity in hover, m/s.
    pub fn mean_induced_velocity_mps(&self) -> f64 {
        (self.weight_n / (2.0 * self.air_density_kgpm3 * self.rotor_disc_area_m2)).sqrt()
    }

    /// ½ d0 ρ s A: the parasite power is this times V³ (W per (m/s)³).
    pub fn parasite_coefficient(&self) -> f64 {
        0.5 * self.fuselage_drag_ratio
            * self.air_density_kgpm3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
    }

    /// (√(1 + V⁴/(4v0⁴)) − V²/(2v0²))^{1/2}: induced power relative to hover, in (0, 1].
    /// Computed as (√(1 + u²) + u)^{−1/2} with u = V²/(2v0²), which has no cancellation.
    pub fn induced_factor(&self, speed_mps: f64) -> f64 {
        let v0 = self.mean_induced_velocity_mps();
        let u = speed_mps * speed_mps / (2.0 * v0 * v0);
        ((1.0 + u * u).sqrt() + u).sqrt().recip()
    }

    /// P(V) = P0 (1 + 3V²/U_tip²) + Pi · induced_factor(V) + ½ d0 ρ s A V³, watts: the
    /// exact power of level flight at speed V.
    pub fn power_w(&self, speed_mps: f64) -> f64 {
        let v = speed_mps;
        let u_tip = self.tip_speed_mps();
        self.blade_profile_w() * (1.0 + 3.0 * v * v / (u_tip * u_tip))
            + self.induced_w() * self.induced_factor(v)
            + self.parasite_coefficient() * v.powi(3)
    }

    /// The speed in [0, `max_speed_mps`] at which P is least, and that power, (m/s, W).
    ///
    /// No speed above (Pi / (½ d0 ρ s A))^{1/3} beats hovering (its parasite power alone
    /// exceeds Pi), so the search runs on [0, min(that, max)]: a 1024-cell grid, then a
    /// golden-section search on the two cells around the best grid point.
    pub fn min_power(&self, max_speed_mps: f64) -> (f64, f64) {
        let hi = (self.induced_w() / self.parasite_coefficient())
            .cbrt()
            .min(max_speed_mps.max(0.0));
        const CELLS: usize = 1024;
        let at = |i: usize| hi * i as f64 / CELLS as f64;
        let best = (0..=CELLS)
            .min_by(|&i, &j| self.power_w(at(i)).total_cmp(&self.power_w(at(j))))
            .unwrap_or(0); // the range 0..=CELLS is never empty
        let (mut lo, mut up) = (at(best.saturating_sub(1)), at((best + 1).min(CELLS)));
        let phi = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..100 {
            let a = up - phi * (up - lo);
            let b = lo + phi * (up - lo);
            if self.power_w(a) < self.power_w(b) {
                up = b;
            } else {
                lo = a;
            }
        }
        let v = 0.5 * (lo + up);
        let grid = at(best);
        if self.power_w(grid) < self.power_w(v) {
            (grid, self.power_w(grid))
        } else {
            (v, self.power_w(v))
        }
    }
}

/// Dynamic limits, for either propulsion model (C9, C10).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dynamics {
    /// a_max: C9 `‖v[n+1] − v[n]‖ ≤ a_max δ`; `None` = unlimited, as in the paper.
    pub max_acceleration_mps2: Option<f64>,
    /// C10 at the start: `‖v[0]‖ ≤ a_max δ/2` (needs `max_acceleration_mps2`).
    pub start_at_rest: bool,
    /// C10 at the end: `‖v[N−1]‖ ≤ a_max δ/2` (needs `max_acceleration_mps2`).
    pub end_at_rest: bool,
}

impl Dynamics {
    /// Acceleration limited to `max_acceleration_mps2`, at rest at both ends.
    pub fn rest_to_rest(max_acceleration_mps2: f64) -> Self {
        Dynamics {
            max_acceleration_mps2: Some(max_acceleration_mps2),
            start_at_rest: true,
            end_at_rest: true,
        }
    }

    /// Whether any of C9, C10 applies.
    pub fn limited(&self) -> bool {
        self.max_acceleration_mps2.is_some()
    }

    /// The largest speed in slot `n` of `slots` (slot length `slot_s`) that C9 and C10 allow
    /// when the vehicle starts and/or ends at rest, ignoring Vmax: a_max δ (n + ½) from the
    /// start, a_max δ (N − 1 − n + ½) from the end, the smaller of the two; infinite when
    /// neither end is at rest or there is no limit.
    pub fn speed_cap_mps(&self, n: usize, slots: usize, slot_s: f64) -> f64 {
        let Some(a) = self.max_acceleration_mps2 else {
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
    /// (`max_speed_mps`), C9 and C10, metres: δ Σ_n min(Vmax, cap_n). Flying straight at
    /// the cap profile is optimal (any plan's progress along q0→qF obeys the same limits),
    /// and the profile itself meets C9 (a minimum of sequences that change by at most
    /// a_max δ per slot changes by at most that). From rest to rest with N even and Vmax
    /// not binding it is a_max T²/4; from rest at one end a_max T²/2.
    pub fn reach_m(&self, duration_s: f64, slots: usize, max_speed_mps: f64) -> f64 {
        let slot_s = duration_s / slots as f64;
        (0..slots)
            .map(|n| self.speed_cap_mps(n, slots, slot_s).min(max_speed_mps) * slot_s)
            .sum()
    }

    /// Whether `distance_m` is within [`Self::reach_m`], up to a relative 1e-12 for the
    /// rounding of its sum (so that the horizon the limit gives exactly, e.g. 2√(d/a), passes).
    pub fn reaches(
        &self,
        distance_m: f64,
        duration_s: f64,
        slots: usize,
        max_speed_mps: f64,
    ) -> bool {
        distance_m <= self.reach_m(duration_s, slots, max_speed_mps) * (1.0 + 1e-12)
    }

    /// The shortest horizon T in which `slots` slots reach `distance_m` ([`Self::reach_m`]),
    /// seconds. Reach grows strictly with T (every slot's cap and length grow), so a
    /// bisection finds it; the result is the upper end of the last bracket, so it [`Self::reaches`].
    pub fn shortest_duration_s(&self, distance_m: f64, slots: usize, max_speed_mps: f64) -> f64 {
        if distance_m <= 0.0 {
            return 0.0;
        }
        let reaches = |t: f64| self.reaches(distance_m, t, slots, max_speed_mps);
        let mut hi = distance_m / max_speed_mps;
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

/// A `[vehicle]` table that cannot be used, naming the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// `model` is neither "paper" nor "rotary".
    #[error("`vehicle.model` = {0:?}: expected \"paper\" or \"rotary\"")]
    UnknownModel(String),
    /// A rotary-wing parameter given for the paper model.
    #[error(
        "`vehicle.{key}` is a rotary-wing parameter, but `vehicle.model` is \"paper\": \
         set `model = \"rotary\"` or remove the key"
    )]
    NotForModel {
        /// The key, without the `vehicle.` prefix.
        key: &'static str,
    },
    /// A value that must be positive and finite is not.
    #[error("`vehicle.{key}` = {value}: expected a positive finite number")]
    NotPositive {
        /// The key, without the `vehicle.` prefix.
        key: &'static str,
        /// The value as given.
        value: f64,
    },
    /// Rest at an end asked for without an acceleration limit to define it.
    #[error("`vehicle.{key}` = true needs `vehicle.max_acceleration_mps2`")]
    RestWithoutLimit {
        /// `start_at_rest` or `end_at_rest`.
        key: &'static str,
    },
    /// A battery given for the paper model, whose propulsion term is not an energy.
    #[error(
        "`vehicle.battery_wh` needs `vehicle.model = \"rotary\"`: the paper model's \
         propulsion term κ V² is in J·s, not joules, so no battery can be checked against it"
    )]
    BatteryNeedsRotary,
    /// `reserve_fraction` outside [0, 1).
    #[error("`vehicle.reserve_fraction` = {0}: expected a number in [0, 1)")]
    Reserve(f64),
    /// `reserve_fraction` without a battery to reserve.
    #[error("`vehicle.reserve_fraction` needs `vehicle.battery_wh`")]
    ReserveWithoutBattery,
}

/// The `[vehicle]` table exactly as written (absent keys stay absent, so plan.json echoes
/// the file); [`VehicleFile::resolve`] fills the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// "paper" (the default) or "rotary".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// R, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_radius_m: Option<f64>,
    /// A, m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_disc_area_m2: Option<f64>,
    /// Ω, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blade_angular_velocity_radps: Option<f64>,
    /// δ (blade profile drag).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_drag_coefficient: Option<f64>,
    /// s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_solidity: Option<f64>,
    /// d0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fuselage_drag_ratio: Option<f64>,
    /// ρ, kg/m³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub air_density_kgpm3: Option<f64>,
    /// k.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub induced_power_correction: Option<f64>,
    /// a_max, m/s² (C9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration_mps2: Option<f64>,
    /// C10 at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_at_rest: Option<bool>,
    /// C10 at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_at_rest: Option<bool>,
    /// Battery capacity, Wh (rotary model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_wh: Option<f64>,
    /// The share of the battery held back, in [0, 1); default 0.2 with `battery_wh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reserve_fraction: Option<f64>,
}

/// The reserve held back when `battery_wh` is given without `reserve_fraction`.
pub const DEFAULT_RESERVE_FRACTION: f64 = 0.2;

impl VehicleFile {
    /// The rotary-wing keys with their values as written, in file order.
    fn rotary_keys(&self) -> [(&'static str, Option<f64>); 8] {
        [
            ("rotor_radius_m", self.rotor_radius_m),
            ("rotor_disc_area_m2", self.rotor_disc_area_m2),
            (
                "blade_angular_velocity_radps",
                self.blade_angular_velocity_radps,
            ),
            ("profile_drag_coefficient", self.profile_drag_coefficient),
            ("rotor_solidity", self.rotor_solidity),
            ("fuselage_drag_ratio", self.fuselage_drag_ratio),
            ("air_density_kgpm3", self.air_density_kgpm3),
            ("induced_power_correction", self.induced_power_correction),
        ]
    }

    /// The airframe this table describes for a vehicle of `mass_kg`, defaults filled
    /// (rotary parameters from Table I, no limits, not at rest).
    ///
    /// Fails with a [`VehicleError`] naming the key: an unknown model, a rotary key with
    /// the paper model, a non-positive value, rest at an end without
    /// `max_acceleration_mps2`, a battery with the paper model, or a reserve outside [0, 1)
    /// or without a battery.
    pub fn resolve(&self, mass_kg: f64) -> Result<Airframe, VehicleError> {
        let rotary = match self.model.as_deref() {
            None | Some("paper") => false,
            Some("rotary") => true,
            Some(other) => return Err(VehicleError::UnknownModel(other.to_string())),
        };
        for (key, value) in self.rotary_keys() {
            if let Some(value) = value {
                if !rotary {
                    return Err(VehicleError::NotForModel { key });
                }
                positive(key, value)?;
            }
        }
        if let Some(a) = self.max_acceleration_mps2 {
            positive("max_acceleration_mps2", a)?;
        }
        let start_at_rest = self.start_at_rest.unwrap_or(false);
        let end_at_rest = self.end_at_rest.unwrap_or(false);
        if self.max_acceleration_mps2.is_none() {
            for (key, set) in [
                ("start_at_rest", start_at_rest),
                ("end_at_rest", end_at_rest),
            ] {
                if set {
                    return Err(VehicleError::RestWithoutLimit { key });
                }
            }
        }
        let battery = self.battery(rotary)?;
        let propulsion = if rotary {
            let d = RotaryWing::table_i(mass_kg * G0_MPS2);
            Propulsion::Rotary(RotaryWing {
                rotor_radius_m: self.rotor_radius_m.unwrap_or(d.rotor_radius_m),
                rotor_disc_area_m2: self.rotor_disc_area_m2.unwrap_or(d.rotor_disc_area_m2),
                blade_angular_velocity_radps: self
                    .blade_angular_velocity_radps
                    .unwrap_or(d.blade_angular_velocity_radps),
                profile_drag_coefficient: self
                    .profile_drag_coefficient
                    .unwrap_or(d.profile_drag_coefficient),
                rotor_solidity: self.rotor_solidity.unwrap_or(d.rotor_solidity),
                fuselage_drag_ratio: self.fuselage_drag_ratio.unwrap_or(d.fuselage_drag_ratio),
                air_density_kgpm3: self.air_density_kgpm3.unwrap_or(d.air_density_kgpm3),
                induced_power_correction: self
                    .induced_power_correction
                    .unwrap_or(d.induced_power_correction),
                weight_n: d.weight_n,
            })
        } else {
            Propulsion::Paper
        };
        Ok(Airframe {
            propulsion,
            dynamics: Dynamics {
                max_acceleration_mps2: self.max_acceleration_mps2,
                start_at_rest,
                end_at_rest,
            },
            battery,
        })
    }

    /// The battery of `battery_wh` and `reserve_fraction`, checked.
    fn battery(&self, rotary: bool) -> Result<Option<Battery>, VehicleError> {
        let Some(capacity_wh) = self.battery_wh else {
            return match self.reserve_fraction {
                Some(_) => Err(VehicleError::ReserveWithoutBattery),
                None => Ok(None),
            };
        };
        if !rotary {
            return Err(VehicleError::BatteryNeedsRotary);
        }
        positive("battery_wh", capacity_wh)?;
        let reserve_fraction = self.reserve_fraction.unwrap_or(DEFAULT_RESERVE_FRACTION);
        if !(0.0..1.0).contains(&reserve_fraction) {
            return Err(VehicleError::Reserve(reserve_fraction));
        }
        Ok(Some(Battery {
            capacity_wh,
            reserve_fraction,
        }))
    }
}

fn positive(key: &'static str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(VehicleError::NotPositive { key, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table I at W = 20 N (mass 2.0394324 kg).
    fn table_i_20n() -> RotaryWing {
        RotaryWing::table_i(2.0394324 * G0_MPS2)
    }

    fn close(found: f64, expected: f64, tol: f64) {
        assert!(
            (found - expected).abs() <= tol,
            "found {found}, expected {expected} ± {tol}"
        );
    }

    #[test]
    fn derived_quantities_match_the_hand_computed_values() {
        let r = table_i_20n();
        close(r.weight_n, 20.0, 1e-6);
        close(r.blade_profile_w(), 79.856, 5e-4);
        close(r.induced_w(), 88.628, 5e-4);
        close(r.tip_speed_mps(), 120.0, 1e-12);
        close(r.mean_induced_velocity_mps(), 4.029, 5e-4);
    }

    #[test]
    fn power_matches_the_hand_computed_values() {
        let r = table_i_20n();
        close(r.power_w(0.0), 168.48, 5e-3);
        close(r.power_w(1.0), 167.16, 5e-3);
        close(r.power_w(10.0), 126.02, 5e-3);
        let (v, p) = r.min_power(f64::INFINITY);
        close(v, 10.21, 5e-3);
        close(p, 125.99, 5e-3);
        // A lower speed limit moves the minimum to the limit (P falls up to 10.21 m/s).
        let (v, p) = r.min_power(5.0);
        close(v, 5.0, 1e-9);
        close(p, r.power_w(5.0), 1e-12);
    }

    #[test]
    fn induced_factor_is_the_printed_formula() {
        let r = table_i_20n();
        let v0 = r.mean_induced_velocity_mps();
        for v in [0.0f64, 0.5, 3.0, 10.0, 30.0] {
            let printed =
                ((1.0 + v.powi(4) / (4.0 * v0.powi(4))).sqrt() - v * v / (2.0 * v0 * v0)).sqrt();
            close(r.induced_factor(v), printed, 1e-9);
        }
        assert_eq!(r.induced_factor(0.0), 1.0);
    }

    #[test]
    fn reach_from_rest_to_rest_is_a_t_squared_over_four() {
        let d = Dynamics::rest_to_rest(2.5);
        // The example: 2 s at 2.5 m/s² reach 2.5 m; the paper's 10 m needs 4 s.
        close(d.reach_m(2.0, 50, 10.0), 2.5, 1e-12);
        close(d.shortest_duration_s(10.0, 50, 10.0), 4.0, 1e-9);
        // One end at rest: a T²/2.
        let one = Dynamics {
            end_at_rest: false,
            ..d
        };
        close(one.reach_m(2.0, 50, 10.0), 5.0, 1e-12);
        // Without rest the limit does not shorten the reach: Vmax T.
        let none = Dynamics {
            start_at_rest: false,
            end_at_rest: false,
            ..d
        };
        close(none.reach_m(2.0, 50, 10.0), 20.0, 1e-12);
    }

    #[test]
    fn reach_is_capped_by_the_speed_limit() {
        let d = Dynamics::rest_to_rest(1.0);
        // 1 s slots, a δ = 1: caps 0.5, 1.5, 2.5, … capped at Vmax = 2 → 0.5 + 1.5 + 2·6 +
        // 1.5 + 0.5 over 10 slots.
        close(d.reach_m(10.0, 10, 2.0), 16.0, 1e-12);
        close(d.shortest_duration_s(16.0, 10, 2.0), 10.0, 1e-9);
    }

    #[test]
    fn defaults_resolve_to_the_paper_model_without_limits() {
        let a = VehicleFile::default().resolve(9.65).unwrap();
        assert_eq!(a, Airframe::default());
        let rotary = VehicleFile {
            model: Some("rotary".into()),
            rotor_radius_m: Some(0.3),
            ..VehicleFile::default()
        };
        let Propulsion::Rotary(r) = rotary.resolve(2.0394324).unwrap().propulsion else {
            panic!("rotary model expected");
        };
        assert_eq!(
            r,
            RotaryWing {
                rotor_radius_m: 0.3,
                ..RotaryWing::table_i(2.0394324 * G0_MPS2)
            }
        );
    }
}
