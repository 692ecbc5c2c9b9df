//! Shared helpers for the integration tests: a sample mission and golden files.
#![allow(dead_code)] // each test binary uses its own part of this module

use std::path::PathBuf;

use mavlink::dialects::common::{MavCmd, MavFrame};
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
        ..MissionItem::mission(command, frame, params, xyz)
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

/// A plan.json for `scenario_toml` flying `q` (N+1 points, t = i·δ), with an all-zero
/// allocation: enough for the converter, which reads the scenario and the trajectory.
pub fn plan_json(scenario_toml: &str, q: &[[f64; 2]]) -> String {
    use mavplan::plan::{self, PlanFile};
    use mavplan::scenario::Scenario;
    use mavplan::system::Allocation;
    let s = Scenario::from_toml(scenario_toml).expect("scenario");
    let (k, n) = (s.users.len(), s.slots);
    let alloc = Allocation {
        offload_bits: vec![vec![0.0; n]; k],
        user_cpu_hz: vec![vec![0.0; n]; k],
        uav_cpu_hz: vec![0.0; n],
    };
    plan::write_plan_json(&PlanFile::new(&s, "test", q, &alloc).expect("shapes"))
}

/// Runs the mavplan binary; its exit code and stdout followed by stderr.
pub fn mavplan(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mavplan"))
        .args(args)
        .output()
        .expect("the mavplan binary runs");
    let all =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap_or(-1), all)
}

/// The paper scenario's optimal trajectory at T = 2 s (tests/data/reference).
pub fn paper_optimum() -> Vec<[f64; 2]> {
    let v: serde_json::Value =
        serde_json::from_str(&read_data("reference/paper_T2.0.json")).expect("reference json");
    serde_json::from_value::<Vec<[f64; 2]>>(v["plans"]["joint_sca_from_line"]["q"].clone())
        .expect("q")
}

/// Reads mission.json, mission.waypoints and mission.plan through `read` (by file name),
/// asserts that the three hold the same items (a .plan carries no `current`, which the
/// converter never sets), and returns mission.json.
pub fn assert_mission_files_agree(
    read: impl Fn(&str) -> String,
) -> mavplan::formats::mission_json::MissionFile {
    use mavplan::formats::{self, mission_json, Format};
    let file = mission_json::parse(&read("mission.json")).expect("mission.json");
    assert_same(
        &formats::import(Format::Waypoints, &read("mission.waypoints")).expect("waypoints"),
        &file.mission,
    );
    assert_same(
        &formats::import(Format::QgcPlan, &read("mission.plan")).expect("plan"),
        &file.mission,
    );
    file
}
