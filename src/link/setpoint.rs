//! A setpoint in MAVLink's spelling: SET_POSITION_TARGET_GLOBAL_INT (AMSL) for a target on
//! the Earth, SET_POSITION_TARGET_LOCAL_NED for one from the EKF origin, both with position,
//! velocity and acceleration used.
//!
//! Owns every field of the two messages. Must not: decide where the target is or when it
//! is sent ([`crate::fly::flight`]).

use mavlink::dialects::common::{
    MavFrame, MavMessage, PositionTargetTypemask, SET_POSITION_TARGET_GLOBAL_INT_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};

use crate::fly::{Place, Setpoint};
use crate::geo::deg_to_e7;
use crate::mission::FRAME_GLOBAL_INT;
use crate::wire::protocol::Peer;

/// A setpoint as SET_POSITION_TARGET_GLOBAL_INT (frame 5, altitude above mean sea level) or
/// SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED, from the EKF origin): position,
/// velocity and acceleration used, yaw and yaw rate ignored (type_mask 0xC00).
pub fn message(s: &Setpoint, target: Peer) -> MavMessage {
    let type_mask = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    let time_boot_ms = (s.time_s * 1000.0).round().max(0.0) as u32;
    let [vx, vy] = s.velocity_ne_mps.map(|v| v as f32);
    let [afx, afy] = s.acceleration_ne_mps2.map(|a| a as f32);
    match s.place {
        Place::Global {
            lat_deg,
            lon_deg,
            alt_amsl_m,
        } => MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            time_boot_ms,
            lat_int: deg_to_e7(lat_deg),
            lon_int: deg_to_e7(lon_deg),
            alt: alt_amsl_m as f32,
            vx,
            vy,
            vz: 0.0,
            afx,
            afy,
            afz: 0.0,
            yaw: 0.0,
            yaw_rate: 0.0,
            type_mask,
            target_system: target.system,
            target_component: target.component,
            coordinate_frame: FRAME_GLOBAL_INT,
        }),
        Place::Local { ned_m } => {
            let [x, y, z] = ned_m.map(|c| c as f32);
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
                time_boot_ms,
                x,
                y,
                z,
                vx,
                vy,
                vz: 0.0,
                afx,
                afy,
                afz: 0.0,
                yaw: 0.0,
                yaw_rate: 0.0,
                type_mask,
                target_system: target.system,
                target_component: target.component,
                coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame::encode;
    use mavlink::{MavHeader, MavlinkVersion};

    const TARGET: Peer = Peer {
        system: 1,
        component: 1,
    };

    /// The payload MAVLink's message definition lays out, by hand: time_boot_ms (u32), the
    /// twelve floats x … yaw_rate, type_mask (u16), target system, component and frame.
    fn payload(ms: u32, floats: [f32; 11], mask: u16, frame: u8) -> Vec<u8> {
        let mut out = ms.to_le_bytes().to_vec();
        for f in floats {
            out.extend_from_slice(&f.to_le_bytes());
        }
        out.extend_from_slice(&mask.to_le_bytes());
        out.extend_from_slice(&[1, 1, frame]);
        out
    }

    /// `msg` as a MAVLink 2 frame from system 255, component 190, sequence 7.
    fn frame(msg: &MavMessage) -> Vec<u8> {
        let header = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 7,
        };
        let mut out = Vec::new();
        encode(MavlinkVersion::V2, header, msg, &mut out).expect("a v2 frame");
        out
    }

    #[test]
    fn a_local_target_is_set_position_target_local_ned_from_the_ekf_origin_byte_for_byte() {
        let msg = message(
            &Setpoint {
                time_s: 12.3456,
                place: Place::Local {
                    ned_m: [12.5, -3.25, -20.0],
                },
                velocity_ne_mps: [1.5, -0.5],
                acceleration_ne_mps2: [0.25, -0.125],
            },
            TARGET,
        );
        let bytes = frame(&msg);
        // MAVLink 2: magic, length 53, no flags, sequence, system, component, id 84.
        let header = [0xFD, 53, 0, 0, 7, 255, 190, 84, 0, 0];
        let floats = [
            12.5, -3.25, -20.0, 1.5, -0.5, 0.0, 0.25, -0.125, 0.0, 0.0, 0.0,
        ];
        // Position, velocity and acceleration used; yaw and yaw rate ignored; frame 1.
        let body = payload(12_346, floats, 0x0C00, 1);
        assert_eq!(bytes.len(), 10 + 53 + 2, "{bytes:02X?}");
        assert_eq!(&bytes[..10], &header);
        assert_eq!(&bytes[10..63], body.as_slice());
        // The checksum the crate computes, pinned: X.25 over the frame with CRC_EXTRA 143.
        assert_eq!(&bytes[63..], &crc(&bytes[1..63], 143).to_le_bytes());
    }

    #[test]
    fn a_global_target_uses_position_velocity_and_acceleration() {
        let msg = message(
            &Setpoint {
                time_s: 1.05,
                place: Place::Global {
                    lat_deg: 47.3977621,
                    lon_deg: 8.5456721,
                    alt_amsl_m: 509.4,
                },
                velocity_ne_mps: [1.0, 2.0],
                acceleration_ne_mps2: [0.5, -0.25],
            },
            TARGET,
        );
        let MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s) = &msg else {
            panic!("{msg:?}");
        };
        // PX4 OFFBOARD reads all three; only yaw and yaw rate are ignored.
        assert_eq!(s.type_mask.bits(), 0x0C00);
        assert_eq!(
            (s.lat_int, s.lon_int, s.alt),
            (473_977_621, 85_456_721, 509.4)
        );
        assert_eq!(
            (s.time_boot_ms, s.vx, s.vy, s.afx, s.afy),
            (1050, 1.0, 2.0, 0.5, -0.25)
        );
        // AMSL: PX4's frame-6 conversion adds home's height over its EKF origin twice.
        assert_eq!(s.coordinate_frame as u8, 5, "GLOBAL_INT");
        // Its frame: id 86, CRC_EXTRA 5.
        let bytes = frame(&msg);
        assert_eq!(&bytes[7..10], &[86, 0, 0]);
        let n = bytes.len();
        assert_eq!(&bytes[n - 2..], &crc(&bytes[1..n - 2], 5).to_le_bytes());
    }

    /// MAVLink's X.25 checksum (CRC-16/MCRF4XX) of `bytes`, then the message's CRC_EXTRA.
    fn crc(bytes: &[u8], extra: u8) -> u16 {
        let mut crc: u16 = 0xFFFF;
        for &b in bytes.iter().chain(std::iter::once(&extra)) {
            let mut tmp = b ^ (crc & 0xFF) as u8;
            tmp ^= tmp << 4;
            crc =
                (crc >> 8) ^ (u16::from(tmp) << 8) ^ (u16::from(tmp) << 3) ^ (u16::from(tmp) >> 4);
        }
        crc
    }
}
