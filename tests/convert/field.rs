//! The key result on the field scenario's own plan (missions/field/plan.json, written by
//! `mavplan plan missions/field.toml --out missions/field --mission`): the replayed mission
//! stays within 2 m and 1 s of the timed plan, with the default and with tight tolerances;
//! and the committed example files agree with each other.

use crate::common::assert_mission_files_agree;
use mavplan::convert::{self, resample::Tolerances, Input, Options};
use mavplan::system::Timed;

fn read(name: &str) -> String {
    let path = format!("{}/missions/field/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn field_plan_replays_within_2_m_and_1_s() {
    let loaded = mavplan::plan::parse_plan_json(&read("plan.json")).unwrap();
    let o = loaded
        .scenario
        .origin
        .expect("field.toml is geo-referenced");
    let points = loaded.trajectory();
    let input = Input {
        fence: None,
        trajectory: Timed {
            points_m: &points,
            slot_s: loaded.scenario.slot_s(),
        },
        altitude_m: loaded.scenario.altitude_m,
        origin: o,
    };
    let tight = Options {
        tolerances: Tolerances {
            max_deviation_m: 0.1,
            max_speed_step_mps: 0.1,
            ..Options::default().tolerances
        },
        ..Options::default()
    };
    for (name, options) in [("default", Options::default()), ("tight", tight)] {
        let c = convert::convert(&input, &options).unwrap();
        let e = &c.report.figures;
        println!(
            "field {name}: {} items, max error {:.2} m at {:.1} s, rms {:.2} m, arrival {:+.2} s, warnings {:?}",
            c.mission.len(),
            e.max_deviation_m,
            e.max_deviation_at_s,
            e.rms_deviation_m,
            e.arrival_error_s.unwrap(),
            c.report.warnings
        );
        assert!(
            e.max_deviation_m < 2.0 && e.arrival_error_s.unwrap().abs() < 1.0,
            "{name}: {:?}",
            c.report
        );
        assert!(
            c.report.warnings.is_empty(),
            "{name}: {:?}",
            c.report.warnings
        );
    }
}

#[test]
fn committed_field_files_agree() {
    let file = assert_mission_files_agree(read);
    let f = file.fidelity.expect("fidelity");
    assert!(
        f.max_position_error_m < 2.0 && f.arrival_error_s.abs() < 1.0,
        "{f:?}"
    );
}
