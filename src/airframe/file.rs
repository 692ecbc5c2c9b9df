//! The `[vehicle]` table as written, its errors, and its resolution into an [`Airframe`].

use serde::{Deserialize, Serialize};

use super::{Airframe, Battery, Dynamics, Propulsion, RotaryWing, G0_MPS2};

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
    /// `autopilot` is neither "ardupilot" nor "px4".
    #[error("`vehicle.autopilot` = {0:?}: expected \"ardupilot\" or \"px4\"")]
    UnknownAutopilot(String),
    /// `tracking_margin` outside (0, 1].
    #[error("`vehicle.tracking_margin` = {0}: expected a share of each limit in (0, 1]")]
    Margin(f64),
    /// Rest at an end asked for without an acceleration limit to define it.
    #[error(
        "`vehicle.{key}` = true needs `vehicle.max_acceleration_mps2` (or `vehicle.autopilot`)"
    )]
    RestWithoutLimit {
        /// `start_at_rest` or `end_at_rest`.
        key: &'static str,
    },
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
    /// "ardupilot" or "px4": fills a missing `max_acceleration_mps2` and `max_jerk_mps3`
    /// with that firmware's defaults ([`Autopilot::defaults`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub autopilot: Option<String>,
    /// j_max, m/s³ (C11).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk_mps3: Option<f64>,
    /// m ∈ (0, 1]: the share of each limit a plan may use; default 1, or 0.85 when
    /// `autopilot` or `max_jerk_mps3` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking_margin: Option<f64>,
}

/// A firmware whose limits a plan is made to respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autopilot {
    /// ArduCopter: WPNAV_ACCEL 250 cm/s², PSC_JERK_XY 5 m/s³ (the bounds of GUIDED).
    ArduPilot,
    /// PX4: MPC_ACC_HOR 3 m/s², MPC_JERK_AUTO 4 m/s³ (its AUTO limits).
    Px4,
}

/// A firmware default: the limit's value and the parameter it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirmwareDefault {
    /// The value in the scenario's unit (m/s² or m/s³).
    pub value: f64,
    /// The firmware's parameter, with its own value and unit.
    pub parameter: &'static str,
}

impl Autopilot {
    /// The name `vehicle.autopilot` spells.
    pub fn name(self) -> &'static str {
        match self {
            Autopilot::ArduPilot => "ardupilot",
            Autopilot::Px4 => "px4",
        }
    }

    /// The firmware's default acceleration and jerk limits, in that order.
    pub fn defaults(self) -> [FirmwareDefault; 2] {
        let d = |value, parameter| FirmwareDefault { value, parameter };
        match self {
            Autopilot::ArduPilot => [
                d(2.5, "WPNAV_ACCEL = 250 cm/s²"),
                d(5.0, "PSC_JERK_XY = 5 m/s³"),
            ],
            Autopilot::Px4 => [
                d(3.0, "MPC_ACC_HOR = 3 m/s²"),
                d(4.0, "MPC_JERK_AUTO = 4 m/s³"),
            ],
        }
    }
}

/// The reserve held back when `battery_wh` is given without `reserve_fraction`.
pub const DEFAULT_RESERVE_FRACTION: f64 = 0.2;

/// The tracking margin when `autopilot` or `max_jerk_mps3` is given and
/// `tracking_margin` is not.
pub const DEFAULT_TRACKING_MARGIN: f64 = 0.85;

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
    /// Fails with a [`VehicleError`] naming the key: an unknown model or autopilot, a
    /// rotary key with the paper model, a non-positive value, a tracking margin outside
    /// (0, 1], rest at an end without an acceleration limit, a battery with the paper
    /// model, or a reserve outside [0, 1) or without a battery.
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
        let autopilot = match self.autopilot.as_deref() {
            None => None,
            Some("ardupilot") => Some(Autopilot::ArduPilot),
            Some("px4") => Some(Autopilot::Px4),
            Some(other) => return Err(VehicleError::UnknownAutopilot(other.to_string())),
        };
        if let Some(a) = self.max_acceleration_mps2 {
            positive("max_acceleration_mps2", a)?;
        }
        if let Some(j) = self.max_jerk_mps3 {
            positive("max_jerk_mps3", j)?;
        }
        let tracking_margin = match self.tracking_margin {
            Some(m) if m > 0.0 && m <= 1.0 => m,
            Some(m) => return Err(VehicleError::Margin(m)),
            None if autopilot.is_some() || self.max_jerk_mps3.is_some() => DEFAULT_TRACKING_MARGIN,
            None => 1.0,
        };
        let [accel, jerk] = autopilot
            .map(|a| a.defaults().map(|d| Some(d.value)))
            .unwrap_or_default();
        let max_acceleration_mps2 = self.max_acceleration_mps2.or(accel);
        let max_jerk_mps3 = self.max_jerk_mps3.or(jerk);
        let start_at_rest = self.start_at_rest.unwrap_or(false);
        let end_at_rest = self.end_at_rest.unwrap_or(false);
        if max_acceleration_mps2.is_none() {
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
                max_acceleration_mps2,
                max_jerk_mps3,
                start_at_rest,
                end_at_rest,
                tracking_margin,
            },
            autopilot,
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
