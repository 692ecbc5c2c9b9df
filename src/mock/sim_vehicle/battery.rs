//! The simulated vehicle's battery: the power its flight draws, the pack's voltage and
//! charge, and BATTERY_STATUS and SYS_STATUS as each autopilot spells them.
//!
//! Owns the power model (the rotary-wing level-flight power of Zeng, Xu and Zhang at the
//! pack's airframe weight, plus the climb power W·v_up, idling at a tenth of hover armed on
//! the ground, nothing disarmed), the pack (a linear open-circuit voltage from 4.2 V to 3.3 V
//! a cell over its charge) and the two messages' fields in MAVLink's units: ArduPilot fills
//! `energy_consumed` (hJ) and `current_consumed` (mAh) and the pack voltage in cell 0; PX4
//! sends `energy_consumed` = −1 and the cells one by one. Must not: move the vehicle.

use mavlink::dialects::common::{
    MavBatteryChargeState, MavBatteryFault, MavBatteryFunction, MavBatteryMode, MavBatteryType,
    MavMessage, MavSysStatusSensor, MavSysStatusSensorExtended, BATTERY_STATUS_DATA,
    SYS_STATUS_DATA,
};

use super::SimVehicle;
use crate::airframe::RotaryWing;
use crate::mission::Autopilot;

/// Which of its consumption fields the vehicle reports (a fault knob, to exercise each way
/// a ground station can get the energy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reported {
    /// As the autopilot does (ArduPilot: `energy_consumed` too; PX4: no energy).
    #[default]
    AsAutopilot,
    /// BATTERY_STATUS without `energy_consumed` (−1), whatever the autopilot.
    NoEnergy,
    /// No BATTERY_STATUS at all: SYS_STATUS alone.
    SysStatusOnly,
}

/// The pack and what it powers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryConfig {
    /// Capacity, mAh.
    pub capacity_mah: f64,
    /// Cells in series.
    pub cells: u8,
    /// The airframe whose level-flight power the pack delivers (Table I at 20 N by default).
    pub rotary: RotaryWing,
    /// Which consumption fields are reported.
    pub reported: Reported,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self {
            capacity_mah: 5000.0,
            cells: 4,
            rotary: RotaryWing::table_i(20.0),
            reported: Reported::AsAutopilot,
        }
    }
}

/// How the vehicle flies now, for the power it draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    pub armed: bool,
    pub airborne: bool,
    /// Horizontal speed, m/s.
    pub speed_mps: f64,
    /// Climb rate, m/s (negative descending).
    pub climb_mps: f64,
}

/// The pack's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    config: BatteryConfig,
    /// Energy drawn since boot, J.
    drawn_j: f64,
    /// Charge drawn since boot, C.
    drawn_c: f64,
    power_w: f64,
}

/// Open-circuit voltage of a full and an empty cell, V.
const FULL_CELL_V: f64 = 4.2;
const EMPTY_CELL_V: f64 = 3.3;

impl Battery {
    /// A full pack.
    pub fn new(config: BatteryConfig) -> Self {
        Self {
            config,
            drawn_j: 0.0,
            drawn_c: 0.0,
            power_w: 0.0,
        }
    }

    /// The power `load` draws, W.
    pub fn power_w(&self, load: Load) -> f64 {
        let r = &self.config.rotary;
        match (load.armed, load.airborne) {
            (false, _) => 0.0,
            (true, false) => 0.1 * r.power_w(0.0),
            (true, true) => r.power_w(load.speed_mps) + r.weight_n * load.climb_mps.max(0.0),
        }
    }

    /// Energy drawn since boot, J.
    pub fn drawn_j(&self) -> f64 {
        self.drawn_j
    }

    /// The pack's voltage now, V.
    pub fn voltage_v(&self) -> f64 {
        let used = (self.drawn_c / (self.config.capacity_mah * 3.6)).clamp(0.0, 1.0);
        f64::from(self.config.cells) * (FULL_CELL_V - (FULL_CELL_V - EMPTY_CELL_V) * used)
    }

    /// The current drawn now, A.
    pub fn current_a(&self) -> f64 {
        self.power_w / self.voltage_v()
    }

    /// Draws `load` for `dt_s` seconds.
    pub fn step(&mut self, load: Load, dt_s: f64) {
        self.power_w = self.power_w(load);
        let current_a = self.current_a();
        self.drawn_j += self.power_w * dt_s;
        self.drawn_c += current_a * dt_s;
    }

    /// Whether BATTERY_STATUS is sent at all.
    pub fn sends_battery_status(&self) -> bool {
        self.config.reported != Reported::SysStatusOnly
    }

    /// BATTERY_STATUS as `autopilot` fills it.
    pub fn battery_status(&self, autopilot: Autopilot) -> MavMessage {
        let pack_mv = (self.voltage_v() * 1000.0).round();
        let mut voltages = [u16::MAX; 10];
        match autopilot {
            // ArduPilot without cell monitoring: the pack in cell 0.
            Autopilot::ArduPilot => voltages[0] = pack_mv as u16,
            Autopilot::Px4 => {
                let cells = usize::from(self.config.cells).min(voltages.len());
                let cell_mv = (pack_mv / cells as f64).round() as u16;
                voltages[..cells].fill(cell_mv);
            }
        }
        let energy =
            autopilot == Autopilot::ArduPilot && self.config.reported == Reported::AsAutopilot;
        let capacity_c = self.config.capacity_mah * 3.6;
        MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
            current_consumed: (self.drawn_c / 3.6).floor() as i32,
            energy_consumed: if energy {
                (self.drawn_j / 100.0).floor() as i32
            } else {
                -1
            },
            temperature: i16::MAX,
            voltages,
            current_battery: (self.current_a() * 100.0).round() as i16,
            id: 0,
            battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
            mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
            battery_remaining: (100.0 * (1.0 - self.drawn_c / capacity_c))
                .round()
                .clamp(0.0, 100.0) as i8,
            time_remaining: 0,
            charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
            voltages_ext: [0; 4],
            mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
            fault_bitmask: MavBatteryFault::empty(),
        })
    }

    /// SYS_STATUS with the battery's voltage and current.
    pub fn sys_status(&self) -> MavMessage {
        let capacity_c = self.config.capacity_mah * 3.6;
        MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            onboard_control_sensors_present: MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY,
            onboard_control_sensors_enabled: MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY,
            onboard_control_sensors_health: MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY,
            load: 0,
            voltage_battery: (self.voltage_v() * 1000.0).round() as u16,
            current_battery: (self.current_a() * 100.0).round() as i16,
            battery_remaining: (100.0 * (1.0 - self.drawn_c / capacity_c))
                .round()
                .clamp(0.0, 100.0) as i8,
            drop_rate_comm: 0,
            errors_comm: 0,
            errors_count1: 0,
            errors_count2: 0,
            errors_count3: 0,
            errors_count4: 0,
            onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
        })
    }
}

impl SimVehicle {
    /// The battery draws what the flight needs for `dt_s`; its reports go out when due.
    pub(super) fn draw_power(&mut self, dt_s: f64) {
        let load = Load {
            armed: self.armed,
            airborne: !self.on_ground(),
            speed_mps: self.kin.ground_speed(),
            climb_mps: self.kin.v[2],
        };
        self.battery.step(load, dt_s);
        for stream in 0..2 {
            let (interval, at) = self.power_streams[stream];
            let Some(interval) = interval else { continue };
            if self.ticks < at {
                continue;
            }
            self.power_streams[stream].1 = self.ticks + interval;
            let msg = match stream {
                0 if self.battery.sends_battery_status() => {
                    self.battery.battery_status(self.config.autopilot)
                }
                0 => continue,
                _ => self.with_fence_bits(self.battery.sys_status()),
            };
            self.send(None, msg);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover() -> Load {
        Load {
            armed: true,
            airborne: true,
            speed_mps: 0.0,
            climb_mps: 0.0,
        }
    }

    #[test]
    fn the_pack_draws_the_rotary_power_and_sags_with_its_charge() {
        let mut b = Battery::new(BatteryConfig::default());
        assert_eq!(b.voltage_v(), 16.8);
        // Table I's hover power, 168.48 W, for 100 s.
        for _ in 0..10_000 {
            b.step(hover(), 0.01);
        }
        assert!((b.drawn_j() - 16_848.0).abs() < 1.0, "{}", b.drawn_j());
        assert!(
            b.voltage_v() < 16.8 && b.voltage_v() > 16.0,
            "{}",
            b.voltage_v()
        );
        assert!((b.current_a() * b.voltage_v() - 168.48).abs() < 0.01);
        let climbing = Load {
            climb_mps: 2.0,
            ..hover()
        };
        assert!((b.power_w(climbing) - b.power_w(hover()) - 40.0).abs() < 1e-9);
        let idle = Load {
            airborne: false,
            ..hover()
        };
        assert!((b.power_w(idle) - 16.848).abs() < 1e-3);
        assert_eq!(
            b.power_w(Load {
                armed: false,
                ..hover()
            }),
            0.0
        );
    }

    #[test]
    fn each_autopilot_spells_the_consumption_its_way() {
        let mut b = Battery::new(BatteryConfig::default());
        for _ in 0..1000 {
            b.step(hover(), 0.01);
        }
        let MavMessage::BATTERY_STATUS(a) = b.battery_status(Autopilot::ArduPilot) else {
            panic!("BATTERY_STATUS expected");
        };
        assert_eq!(a.energy_consumed, (b.drawn_j() / 100.0).floor() as i32);
        assert_eq!(a.voltages[0], (b.voltage_v() * 1000.0).round() as u16);
        assert_eq!(a.voltages[1], u16::MAX);
        let MavMessage::BATTERY_STATUS(p) = b.battery_status(Autopilot::Px4) else {
            panic!("BATTERY_STATUS expected");
        };
        assert_eq!(p.energy_consumed, -1);
        assert_eq!(p.current_consumed, a.current_consumed);
        assert!(p.voltages[..4].iter().all(|&mv| mv == p.voltages[0]));
        assert_eq!(p.voltages[4], u16::MAX);
    }
}
