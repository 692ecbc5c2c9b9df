//! The battery a rotary plan must fit in, and the refusals when it does not.
//!
//! Owns the usable energy (capacity less the reserve), the load-time floor (every slot
//! costs at least δ·min P(V)) and the plan's check. Must not: plan, or count the radiated
//! T·Pu or take-off and landing, which are outside the model.

use super::{Airframe, Propulsion};

impl Airframe {
    /// Whether a horizon of `duration_s` can fit the battery at all ([`Battery::check_horizon`]);
    /// always without a battery (or under the paper model, which has none).
    pub fn check_battery_horizon(
        &self,
        duration_s: f64,
        max_speed_mps: f64,
    ) -> Result<(), BatteryError> {
        match (self.battery, self.propulsion) {
            (Some(b), Propulsion::Rotary(r)) => {
                b.check_horizon(duration_s, r.min_power(max_speed_mps).1)
            }
            _ => Ok(()),
        }
    }

    /// Whether a plan of `plan_j` joules (propulsion + UAV computing) fits the battery
    /// ([`Battery::fit`]); always without a battery.
    pub fn check_battery_plan(&self, plan_j: f64, max_speed_mps: f64) -> Result<(), BatteryError> {
        match (self.battery, self.propulsion) {
            (Some(b), Propulsion::Rotary(r)) => b.fit(plan_j, r.min_power(max_speed_mps).1),
            _ => Ok(()),
        }
    }
}

/// The battery a rotary plan must fit in: its capacity less a reserve the plan may not use.
///
/// Only propulsion and UAV computing draw on it. The radiated power `T·Pu` of the paper's
/// wireless power transfer (2e9 J in the field scenarios: a ground-powered transmitter's, not
/// a flight battery's) and take-off, climb and landing are outside the model and not counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    /// Capacity, watt-hours.
    pub capacity_wh: f64,
    /// The share of the capacity held back, in [0, 1).
    pub reserve_fraction: f64,
}

/// A plan, or every plan of its horizon, that does not fit the battery.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatteryError {
    /// The planned energy exceeds the usable capacity.
    #[error(
        "the plan needs {plan_wh:.3} Wh (propulsion + UAV computing) but `vehicle.battery_wh` \
         = {capacity_wh} less the {reserve_pct}% reserve (`vehicle.reserve_fraction`) gives \
         {usable_wh:.3} Wh: a battery of at least {smallest_battery_wh:.3} Wh fits this plan, \
         and no plan longer than {longest_s:.3} s can fit this battery (hovering at the least \
         power alone needs more); the radiated T·Pu and take-off, climb and landing are not \
         counted"
    )]
    PlanTooLarge {
        /// The plan's energy, Wh.
        plan_wh: f64,
        /// The battery's capacity, Wh.
        capacity_wh: f64,
        /// The reserve in per cent, as the message prints it.
        reserve_pct: f64,
        /// `(1 − reserve) · capacity`, Wh.
        usable_wh: f64,
        /// `plan_wh / (1 − reserve)`: the smallest capacity this plan fits, Wh.
        smallest_battery_wh: f64,
        /// The horizon beyond which even flying at the least power overruns it, s.
        longest_s: f64,
    },
    /// Even the least propulsion power over the whole horizon overruns the usable capacity.
    #[error(
        "`duration_s` = {duration_s}: at the vehicle's least power {min_power_w:.3} W any plan \
         needs at least {least_wh:.3} Wh, but `vehicle.battery_wh` = {capacity_wh} less the \
         {reserve_pct}% reserve (`vehicle.reserve_fraction`) gives {usable_wh:.3} Wh: no plan \
         longer than {longest_s:.3} s fits, or a battery of at least {smallest_battery_wh:.3} Wh \
         is needed; the radiated T·Pu and take-off, climb and landing are not counted"
    )]
    HorizonTooLong {
        /// T, s.
        duration_s: f64,
        /// The least level-flight power within the speed limit, W.
        min_power_w: f64,
        /// `T · min_power_w`, Wh.
        least_wh: f64,
        /// The battery's capacity, Wh.
        capacity_wh: f64,
        /// The reserve in per cent.
        reserve_pct: f64,
        /// `(1 − reserve) · capacity`, Wh.
        usable_wh: f64,
        /// `usable / min_power_w`, s.
        longest_s: f64,
        /// `least_wh / (1 − reserve)`, Wh.
        smallest_battery_wh: f64,
    },
}

impl Battery {
    /// The energy a plan may use, watt-hours: `(1 − reserve) · capacity`.
    pub fn usable_wh(&self) -> f64 {
        (1.0 - self.reserve_fraction) * self.capacity_wh
    }

    /// The longest horizon any plan can fit, s: every slot costs at least `δ · min_power_w`
    /// (an upper bound on the horizon, not the largest that a planned mission reaches).
    pub fn longest_s(&self, min_power_w: f64) -> f64 {
        self.usable_wh() * 3600.0 / min_power_w
    }

    /// Whether a horizon of `duration_s` can fit at all: refused when `T · min_power_w`
    /// alone exceeds the usable energy (checked at load, before planning).
    pub fn check_horizon(&self, duration_s: f64, min_power_w: f64) -> Result<(), BatteryError> {
        let least_wh = duration_s * min_power_w / 3600.0;
        if least_wh <= self.usable_wh() {
            return Ok(());
        }
        Err(BatteryError::HorizonTooLong {
            duration_s,
            min_power_w,
            least_wh,
            capacity_wh: self.capacity_wh,
            reserve_pct: self.reserve_fraction * 100.0,
            usable_wh: self.usable_wh(),
            longest_s: self.longest_s(min_power_w),
            smallest_battery_wh: least_wh / (1.0 - self.reserve_fraction),
        })
    }

    /// Whether a plan of `plan_j` joules (propulsion + UAV computing) fits, on a vehicle
    /// whose least power is `min_power_w` (for the message's longest horizon).
    pub fn fit(&self, plan_j: f64, min_power_w: f64) -> Result<(), BatteryError> {
        let plan_wh = plan_j / 3600.0;
        if plan_wh <= self.usable_wh() {
            return Ok(());
        }
        Err(BatteryError::PlanTooLarge {
            plan_wh,
            capacity_wh: self.capacity_wh,
            reserve_pct: self.reserve_fraction * 100.0,
            usable_wh: self.usable_wh(),
            smallest_battery_wh: plan_wh / (1.0 - self.reserve_fraction),
            longest_s: self.longest_s(min_power_w),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(found: f64, expected: f64, tol: f64) {
        assert!(
            (found - expected).abs() <= tol,
            "found {found}, expected {expected} ± {tol}"
        );
    }

    #[test]
    fn a_plan_fits_up_to_the_usable_energy_and_the_error_gives_what_would_fit() {
        let b = Battery {
            capacity_wh: 10.0,
            reserve_fraction: 0.25,
        };
        // 7.5 Wh usable: exactly 7.5 Wh (27 kJ) fits, a joule more does not.
        assert_eq!(b.fit(27_000.0, 100.0), Ok(()));
        let Err(BatteryError::PlanTooLarge {
            usable_wh,
            smallest_battery_wh,
            longest_s,
            ..
        }) = b.fit(27_001.0, 100.0)
        else {
            panic!("a joule over the usable energy must be refused");
        };
        close(usable_wh, 7.5, 1e-12);
        close(smallest_battery_wh, 27_001.0 / 3600.0 / 0.75, 1e-12);
        // 7.5 Wh at 100 W is 270 s.
        close(longest_s, 270.0, 1e-9);
        assert_eq!(b.check_horizon(270.0, 100.0), Ok(()));
        assert!(b.check_horizon(270.001, 100.0).is_err());
    }
}
