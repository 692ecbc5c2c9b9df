//! Flight modes and their numbers on the wire: ArduCopter's custom mode numbers, and PX4's
//! main/sub mode packed into the custom mode. One table for both sides: the flying mock
//! reports and takes modes with it, and the flight's commands ([`crate::link::command`]) ask
//! for them and read them back through it.
//!
//! Owns the encoding both ways (HEARTBEAT's custom_mode, SET_MODE, MAV_CMD_DO_SET_MODE's
//! params). Must not: decide which mode changes are allowed (the vehicle does).

use crate::mission::Autopilot;

/// A flight mode, as ArduCopter and PX4 number them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// ArduCopter STABILIZE (0) / PX4 STABILIZED: manual; with no pilot it holds still.
    Stabilize,
    /// PX4 POSCTL: position-held manual flight; the mock's PX4 boots in it.
    Position,
    /// ArduCopter GUIDED (4): take-off command and position targets.
    Guided,
    /// ArduCopter AUTO (3) / PX4 AUTO.MISSION: flies the stored mission.
    Auto,
    /// ArduCopter LOITER (5) / PX4 AUTO.LOITER (HOLD): holds its position.
    Loiter,
    /// ArduCopter RTL (6) / PX4 AUTO.RTL: flies home and lands.
    Rtl,
    /// ArduCopter LAND (9) / PX4 AUTO.LAND: lands where it is.
    Land,
    /// PX4 AUTO.TAKEOFF: climbs to the take-off altitude, then holds.
    Takeoff,
    /// PX4 OFFBOARD: follows the position targets streamed to it.
    Offboard,
}

/// PX4's main modes (`px4_custom_mode.h`).
const PX4_POSCTL: u8 = 3;
const PX4_AUTO: u8 = 4;
const PX4_OFFBOARD: u8 = 6;
const PX4_STABILIZED: u8 = 7;
/// PX4's AUTO sub modes.
const PX4_AUTO_TAKEOFF: u8 = 2;
const PX4_AUTO_LOITER: u8 = 3;
const PX4_AUTO_MISSION: u8 = 4;
const PX4_AUTO_RTL: u8 = 5;
const PX4_AUTO_LAND: u8 = 6;

/// PX4's custom mode word: main mode in bits 16–23, sub mode in bits 24–31.
pub fn px4_custom_mode(main: u8, sub: u8) -> u32 {
    (u32::from(main) << 16) | (u32::from(sub) << 24)
}

const ARDUCOPTER: [(Mode, u32); 6] = [
    (Mode::Stabilize, 0),
    (Mode::Auto, 3),
    (Mode::Guided, 4),
    (Mode::Loiter, 5),
    (Mode::Rtl, 6),
    (Mode::Land, 9),
];

const PX4: [(Mode, u8, u8); 8] = [
    (Mode::Stabilize, PX4_STABILIZED, 0),
    (Mode::Position, PX4_POSCTL, 0),
    (Mode::Offboard, PX4_OFFBOARD, 0),
    (Mode::Takeoff, PX4_AUTO, PX4_AUTO_TAKEOFF),
    (Mode::Loiter, PX4_AUTO, PX4_AUTO_LOITER),
    (Mode::Auto, PX4_AUTO, PX4_AUTO_MISSION),
    (Mode::Rtl, PX4_AUTO, PX4_AUTO_RTL),
    (Mode::Land, PX4_AUTO, PX4_AUTO_LAND),
];

impl Mode {
    /// The mode a vehicle of `autopilot` boots in: STABILIZE on ArduCopter, POSCTL on PX4.
    pub fn initial(autopilot: Autopilot) -> Self {
        match autopilot {
            Autopilot::ArduPilot => Mode::Stabilize,
            Autopilot::Px4 => Mode::Position,
        }
    }

    /// HEARTBEAT's custom_mode for this mode on `autopilot`; `None` where the autopilot has
    /// no such mode (GUIDED on PX4; POSCTL, AUTO.TAKEOFF and OFFBOARD on ArduCopter).
    pub fn custom_mode(self, autopilot: Autopilot) -> Option<u32> {
        match autopilot {
            Autopilot::ArduPilot => ARDUCOPTER.iter().find(|(m, _)| *m == self).map(|(_, n)| *n),
            Autopilot::Px4 => self
                .px4_main_sub()
                .map(|(main, sub)| px4_custom_mode(main, sub)),
        }
    }

    /// PX4's (main, sub) mode for this mode, as MAV_CMD_DO_SET_MODE's param2 and param3
    /// carry it; `None` for a mode PX4 lacks (GUIDED).
    pub fn px4_main_sub(self) -> Option<(u8, u8)> {
        PX4.iter()
            .find(|(m, _, _)| *m == self)
            .map(|(_, main, sub)| (*main, *sub))
    }

    /// The mode `custom_mode` names on `autopilot`, if it names one the mock flies (a PX4
    /// mode other than AUTO is known by its main mode alone).
    pub fn from_custom_mode(autopilot: Autopilot, custom_mode: u32) -> Option<Self> {
        match autopilot {
            Autopilot::ArduPilot => ARDUCOPTER
                .iter()
                .find(|(_, n)| *n == custom_mode)
                .map(|(m, _)| *m),
            Autopilot::Px4 => {
                let [_, _, main, sub] = custom_mode.to_le_bytes();
                PX4.iter()
                    .find(|(_, m, s)| *m == main && (main != PX4_AUTO || *s == sub))
                    .map(|(mode, _, _)| *mode)
            }
        }
    }

    /// The custom mode MAV_CMD_DO_SET_MODE asks for: param2 is ArduPilot's mode number,
    /// or PX4's main mode with param3 its sub mode. `None` for params that are no
    /// whole number 0..=255 (or, on ArduPilot, 0..=2³²−1).
    pub fn commanded(autopilot: Autopilot, param2: f32, param3: f32) -> Option<u32> {
        let whole = |p: f32, max: f32| {
            (p.is_finite() && p >= 0.0 && p <= max && p.fract() == 0.0).then_some(p)
        };
        match autopilot {
            // Checked whole and within range just above.
            Autopilot::ArduPilot => whole(param2, u32::MAX as f32).map(|p| p as u32),
            Autopilot::Px4 => {
                let main = whole(param2, 255.0)? as u8;
                let sub = whole(param3, 255.0).unwrap_or(0.0) as u8;
                Some(px4_custom_mode(main, sub))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mode_round_trips_through_its_number() {
        for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
            let modes = [
                Mode::Stabilize,
                Mode::Position,
                Mode::Guided,
                Mode::Auto,
                Mode::Loiter,
                Mode::Rtl,
                Mode::Land,
                Mode::Takeoff,
                Mode::Offboard,
            ];
            for mode in modes {
                if let Some(n) = mode.custom_mode(autopilot) {
                    assert_eq!(Mode::from_custom_mode(autopilot, n), Some(mode));
                }
            }
        }
    }

    #[test]
    fn the_numbers_are_the_autopilots_own() {
        let ap = Autopilot::ArduPilot;
        assert_eq!(Mode::Guided.custom_mode(ap), Some(4));
        assert_eq!(Mode::Auto.custom_mode(ap), Some(3));
        assert_eq!(Mode::Land.custom_mode(ap), Some(9));
        assert_eq!(Mode::Offboard.custom_mode(ap), None);
        let px4 = Autopilot::Px4;
        // AUTO.MISSION = 4 << 16 | 4 << 24, as MAVSDK and QGroundControl decode it.
        assert_eq!(Mode::Auto.custom_mode(px4), Some(0x0404_0000));
        assert_eq!(Mode::Offboard.custom_mode(px4), Some(0x0006_0000));
        assert_eq!(Mode::Guided.custom_mode(px4), None);
        assert_eq!(Mode::commanded(px4, 4.0, 3.0), Some(0x0304_0000));
        assert_eq!(Mode::commanded(ap, 4.0, 0.0), Some(4));
        assert_eq!(Mode::commanded(ap, 4.5, 0.0), None);
        assert_eq!(Mode::from_custom_mode(px4, px4_custom_mode(4, 9)), None);
    }
}
