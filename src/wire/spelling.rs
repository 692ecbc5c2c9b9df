//! What autopilots do to a mission's spelling, and how to compare by meaning.
//!
//! Owns: telling ArduPilot from PX4 by HEARTBEAT, preparing a mission written for one
//! convention ([`Autopilot`]: ArduPilot's home row at seq 0, or PX4's none) for the vehicle
//! at hand, the frame rewrites ArduPilot applies on download, and the item-by-item
//! comparison of what was sent with what came back. Must not: do I/O or know the
//! protocol's messages beyond HEARTBEAT's autopilot field.

use mavlink::dialects::common::{MavAutopilot, MavCmd, MavFrame};

use crate::mission::{
    is_do_command, is_global_frame, Autopilot, Home, Mission, MissionError, MissionItem,
};

/// The autopilot family a HEARTBEAT's autopilot field names; `None` for any other, whose
/// missions are sent and compared exactly as written.
pub fn family(autopilot: MavAutopilot) -> Option<Autopilot> {
    match autopilot {
        MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA => Some(Autopilot::ArduPilot),
        MavAutopilot::MAV_AUTOPILOT_PX4 => Some(Autopilot::Px4),
        _ => None,
    }
}

/// The frame ArduPilot hands back for `frame`: the `_INT` spellings become their plain
/// twins (5→0, 6→3, 11→10); they mean the same in MISSION_ITEM_INT.
#[allow(deprecated)]
pub fn ardupilot_frame(frame: MavFrame) -> MavFrame {
    use MavFrame as F;
    match frame {
        F::MAV_FRAME_GLOBAL_INT => F::MAV_FRAME_GLOBAL,
        F::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => F::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        F::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => F::MAV_FRAME_GLOBAL_TERRAIN_ALT,
        other => other,
    }
}

/// True for items whose frame autopilots ignore and rewrite: DO_* actions and RTL.
pub fn frame_is_free(item: &MissionItem) -> bool {
    is_do_command(item.command) || item.command == MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH
}

/// An item as ArduPilot hands it back: `_INT` frames as their plain twins, DO_* and RTL
/// in frame 0, NaN (which it cannot store) as 0.
pub fn ardupilot_view(item: &MissionItem) -> MissionItem {
    let mut out = *item;
    out.frame = if frame_is_free(item) {
        MavFrame::MAV_FRAME_GLOBAL
    } else {
        ardupilot_frame(item.frame)
    };
    for p in [
        &mut out.param1,
        &mut out.param2,
        &mut out.param3,
        &mut out.param4,
    ] {
        if p.is_nan() {
            *p = 0.0;
        }
    }
    out.current = 0;
    out
}

/// The mission as the `vehicle` wants it uploaded, from a mission written for
/// `convention` (with its `home` when the file carries one): PX4 gets no home row (seq 0
/// dropped, the rest renumbered, as QGroundControl sends it) and its DO_* items in
/// MAV_FRAME_MISSION, which it requires; ArduPilot gets a home row at seq 0 if the mission
/// has none (it overwrites it with its own home anyway). Other autopilots get it as written.
///
/// Fails only if renumbering breaks the mission invariants, which a valid mission cannot.
pub fn prepare(
    mission: &Mission,
    convention: Autopilot,
    home: Option<Home>,
    vehicle: Option<Autopilot>,
) -> Result<Mission, MissionError> {
    let renumber = |items: Vec<MissionItem>| {
        Mission::new(
            items
                .into_iter()
                .zip(0u16..)
                .map(|(mut item, seq)| {
                    item.seq = seq;
                    item
                })
                .collect(),
        )
    };
    match (convention, vehicle) {
        (Autopilot::ArduPilot, Some(Autopilot::Px4)) => renumber(
            mission
                .items()
                .iter()
                .skip(1)
                .map(|item| {
                    let mut item = *item;
                    if is_do_command(item.command) && is_global_frame(item.frame) {
                        item.frame = MavFrame::MAV_FRAME_MISSION;
                    }
                    item
                })
                .collect(),
        ),
        (Autopilot::Px4, Some(Autopilot::ArduPilot)) => {
            let home = Home::or_fallback(home, mission);
            renumber(
                std::iter::once(home.item())
                    .chain(mission.items().iter().copied())
                    .collect(),
            )
        }
        _ => Ok(mission.clone()),
    }
}

/// A downloaded mission that does not mean what was uploaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the vehicle's mission differs from the one sent: {}", describe(.differences, *.sent, *.got))]
pub struct Mismatch {
    /// Items sent and items the vehicle returned.
    pub sent: usize,
    /// Items the vehicle returned.
    pub got: usize,
    /// Each differing item's seq and what differs.
    pub differences: Vec<(u16, String)>,
}

fn describe(differences: &[(u16, String)], sent: usize, got: usize) -> String {
    let mut parts: Vec<String> = Vec::new();
    if sent != got {
        parts.push(format!("{sent} items sent, {got} returned"));
    }
    const SHOWN: usize = 8;
    for (seq, what) in differences.iter().take(SHOWN) {
        parts.push(format!("item {seq}: {what}"));
    }
    if differences.len() > SHOWN {
        parts.push(format!("and {} more items", differences.len() - SHOWN));
    }
    parts.join("; ")
}

/// Compares what `autopilot` returned (`got`) with what was uploaded (`sent`, as prepared)
/// by meaning: ArduPilot's seq 0 is its own home, so it is skipped; frames compare by what
/// they mean (6 = 3, 5 = 0, 11 = 10) and not at all for DO_* and RTL; NaN parameters
/// ("autopilot default") match NaN or 0; altitudes within 1 cm; `current` is the
/// vehicle's business.
///
/// Fails with a [`Mismatch`] listing every item that differs, or a count that does.
pub fn compare(
    sent: &Mission,
    got: &[MissionItem],
    vehicle: Option<Autopilot>,
) -> Result<(), Mismatch> {
    let skip_home = usize::from(vehicle == Some(Autopilot::ArduPilot));
    let differences: Vec<(u16, String)> = sent
        .items()
        .iter()
        .zip(got)
        .skip(skip_home)
        .filter_map(|(a, b)| difference(a, b).map(|d| (a.seq, d)))
        .collect();
    if differences.is_empty() && sent.len() == got.len() {
        return Ok(());
    }
    Err(Mismatch {
        sent: sent.len(),
        got: got.len(),
        differences,
    })
}

fn param_same(a: f32, b: f32) -> bool {
    let default = |v: f32| v.is_nan() || v == 0.0;
    (a.is_nan() || b.is_nan()) && default(a) && default(b)
        || (a - b).abs() <= 1e-4 * a.abs().max(1.0)
}

/// What differs between two items in meaning, if anything.
fn difference(a: &MissionItem, b: &MissionItem) -> Option<String> {
    let mut what = Vec::new();
    if a.seq != b.seq {
        what.push(format!("seq {} vs {}", a.seq, b.seq));
    }
    if a.command != b.command {
        what.push(format!("command {:?} vs {:?}", a.command, b.command));
    }
    if a.autocontinue != b.autocontinue {
        what.push(format!(
            "autocontinue {} vs {}",
            a.autocontinue, b.autocontinue
        ));
    }
    for (i, (p, q)) in a.params().into_iter().zip(b.params()).enumerate() {
        if !param_same(p, q) {
            what.push(format!("param{} {p} vs {q}", i + 1));
        }
    }
    if !frame_is_free(a) {
        if ardupilot_frame(a.frame) != ardupilot_frame(b.frame) {
            what.push(format!("frame {:?} vs {:?}", a.frame, b.frame));
        }
        if a.x != b.x {
            what.push(format!("x {} vs {}", a.x, b.x));
        }
        if a.y != b.y {
            what.push(format!("y {} vs {}", a.y, b.y));
        }
        if (a.z - b.z).abs() > 0.01 {
            what.push(format!("z {} m vs {} m", a.z, b.z));
        }
    }
    (!what.is_empty()).then(|| what.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::FRAME_RELATIVE_ALT_INT;
    use mavlink::dialects::common::MavMissionType;

    fn item(seq: u16, command: MavCmd, frame: MavFrame) -> MissionItem {
        MissionItem {
            seq,
            frame,
            command,
            current: 0,
            autocontinue: 1,
            param1: 0.0,
            param2: 2.0,
            param3: 0.0,
            param4: f32::NAN,
            x: 473_977_420 + i32::from(seq),
            y: 85_455_940,
            z: 20.0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    fn mission() -> Mission {
        let mut speed = item(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, FRAME_RELATIVE_ALT_INT);
        speed.param4 = 0.0;
        Mission::new(vec![
            item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE_ALT_INT),
            item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE_ALT_INT),
            speed,
            item(
                3,
                MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
                FRAME_RELATIVE_ALT_INT,
            ),
        ])
        .unwrap()
    }

    #[test]
    fn ardupilot_spelling_compares_equal() {
        let sent = mission();
        let mut got: Vec<_> = sent.items().to_vec();
        got[0].x = 0; // the vehicle's own home
        got[0].frame = MavFrame::MAV_FRAME_GLOBAL;
        got[1].frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        got[1].param4 = 0.0;
        got[2].frame = MavFrame::MAV_FRAME_GLOBAL;
        got[3].frame = MavFrame::MAV_FRAME_GLOBAL;
        assert_eq!(compare(&sent, &got, Some(Autopilot::ArduPilot)), Ok(()));
    }

    #[test]
    fn a_mismatch_names_the_items() {
        let sent = mission();
        let mut got: Vec<_> = sent.items().to_vec();
        got[1].x += 1;
        got[2].param1 = 5.0;
        got.pop();
        let err = compare(&sent, &got, Some(Autopilot::ArduPilot))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("item 1: x") && err.contains("item 2: param1"),
            "{err}"
        );
        assert!(err.contains("4 items sent, 3 returned"), "{err}");
    }

    #[test]
    fn px4_gets_no_home_row_and_do_items_in_mission_frame() {
        let ap = Autopilot::ArduPilot;
        let px4 = prepare(&mission(), ap, None, Some(Autopilot::Px4)).unwrap();
        assert_eq!(px4.len(), 3);
        assert_eq!(px4.items()[0].x, mission().items()[1].x);
        assert_eq!(px4.items()[1].frame, MavFrame::MAV_FRAME_MISSION);
        for vehicle in [Some(ap), None] {
            let same = prepare(&mission(), ap, None, vehicle).unwrap();
            assert!(same
                .items()
                .iter()
                .zip(mission().items())
                .all(|(a, b)| crate::mission::same_bits(a, b)));
        }
    }

    #[test]
    fn a_px4_mission_gets_a_home_row_for_ardupilot() {
        let px4 = prepare(&mission(), Autopilot::ArduPilot, None, Some(Autopilot::Px4)).unwrap();
        let home = Home {
            lat_e7: 1,
            lon_e7: 2,
            alt_amsl_m: 3.0,
        };
        let ap = prepare(&px4, Autopilot::Px4, Some(home), Some(Autopilot::ArduPilot)).unwrap();
        assert_eq!(ap.len(), 4);
        assert_eq!((ap.items()[0].x, ap.items()[0].z), (1, 3.0));
        assert_eq!(ap.items()[1].x, mission().items()[1].x);
        assert_eq!(ap.items()[3].seq, 3);
    }
}
