//! Shared helpers for the integration tests: a sample mission and golden files.
#![allow(dead_code)] // each test binary uses its own part of this module

use std::path::PathBuf;

use mavlink::dialects::common::{MavCmd, MavFrame, MavMissionType};
use mavplan::mission::{Home, Mission, MissionItem, FRAME_RELATIVE_ALT_INT};

/// An item with the common defaults: MISSION type, autocontinue, not current.
pub fn item(
    seq: u16,
    frame: MavFrame,
    command: MavCmd,
    params: [f32; 4],
    xyz: (i32, i32, f32),
) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: 0,
        autocontinue: 1,
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        x: xyz.0,
        y: xyz.1,
        z: xyz.2,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

pub const HOME: Home = Home {
    lat_e7: -353_632_610,
    lon_e7: 1_491_652_300,
    alt_amsl_m: 584.0,
};

/// A converter-shaped ArduPilot mission: home, takeoff, speed, waypoints (one with a hold
/// and awkward param values), loiter. `with_home: false` gives the PX4 form.
pub fn sample_mission(with_home: bool) -> Mission {
    let nan = f32::NAN;
    let g = FRAME_RELATIVE_ALT_INT;
    let m = MavFrame::MAV_FRAME_MISSION;
    let mut items = vec![
        item(
            0,
            g,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, nan],
            (-353_632_610, 1_491_652_300, 10.0),
        ),
        item(
            0,
            m,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, 4.25, -1.0, 0.0],
            (0, 0, 0.0),
        ),
        item(
            0,
            g,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            [0.0, 0.0, 0.0, nan],
            (-353_631_712, 1_491_653_401, 10.0),
        ),
        item(
            0,
            m,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, 0.1, -1.0, 0.0],
            (0, 0, 0.0),
        ),
        item(
            0,
            g,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            [2.5, 0.0, 0.0, nan],
            (-353_630_001, 1_491_654_999, 10.000_001),
        ),
        item(
            0,
            m,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, 1.0e-7, -1.0, -0.0],
            (0, 0, 0.0),
        ),
        item(
            0,
            g,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            [0.0, 0.0, 0.0, nan],
            (-1, -1_800_000_000, 12.5),
        ),
        item(
            0,
            g,
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
            [0.0, 0.0, 0.0, nan],
            (-1, -1_800_000_000, 12.5),
        ),
    ];
    if with_home {
        items.insert(0, HOME.item());
    }
    for (seq, i) in items.iter_mut().enumerate() {
        i.seq = seq as u16;
    }
    Mission::new(items).expect("sample mission is valid")
}

/// Asserts that two missions agree bit for bit (NaN equal to NaN).
pub fn assert_same(got: &Mission, want: &Mission) {
    assert_eq!(got.len(), want.len(), "item count");
    for (g, w) in got.items().iter().zip(want.items()) {
        assert!(
            mavplan::mission::same_bits(g, w),
            "item {}:\n got {g:?}\nwant {w:?}",
            w.seq
        );
    }
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A hand-made input file under tests/data.
pub fn read_data(name: &str) -> String {
    std::fs::read_to_string(data(name)).unwrap_or_else(|e| panic!("tests/data/{name}: {e}"))
}

/// Compares `got` with tests/data/golden/`name`; `MAVPLAN_BLESS=1` rewrites the file.
/// A mismatch shows each differing line as expected/got.
pub fn golden(name: &str, got: &str) {
    let path = data(&format!("golden/{name}"));
    if std::env::var_os("MAVPLAN_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, got).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with MAVPLAN_BLESS=1 to create it)",
            path.display()
        )
    });
    if want == got {
        return;
    }
    let mut diff = String::new();
    let (w, g): (Vec<_>, Vec<_>) = (want.split('\n').collect(), got.split('\n').collect());
    for k in 0..w.len().max(g.len()) {
        let (a, b) = (w.get(k).copied(), g.get(k).copied());
        if a != b {
            diff.push_str(&format!(
                "line {}:\n  expected: {:?}\n  got:      {:?}\n",
                k + 1,
                a.unwrap_or("<none>"),
                b.unwrap_or("<none>")
            ));
        }
    }
    panic!("golden file {name} differs (MAVPLAN_BLESS=1 to accept):\n{diff}");
}
