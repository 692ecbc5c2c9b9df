//! `mavplan fly` end to end against the flying mock over loopback UDP: the field mission
//! flown paced to qF and recorded, and bad input and vehicle failures with their exit
//! codes and messages. Every wait is bounded; the figures themselves are the simulated-time
//! tests' (`mavplan::fly`), not these.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mavplan");

/// The committed field plan.
fn field_plan() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/field/plan.json")
}

/// A flying mock on a free loopback port, killed when dropped.
struct Mock {
    child: Child,
    address: String,
}

impl Mock {
    fn start(extra: &[&str]) -> Self {
        let mut child = Command::new(BIN)
            .args([
                "mock",
                "--fly",
                "--listen",
                "udpin:127.0.0.1:0",
                "--heartbeat-ms",
                "100",
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("mavplan mock starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let address = line
            .trim()
            .rsplit_once("udpin:")
            .map(|(_, a)| format!("udpout:{a}"))
            .unwrap_or_else(|| panic!("the mock prints its address: {line}"));
        Self { child, address }
    }
}

impl Drop for Mock {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `mavplan fly PLAN` with `args`, at most 120 s: exit code and stdout + stderr.
fn fly(plan: &Path, args: &[&str]) -> (i32, String) {
    let mut child = Command::new(BIN)
        .arg("fly")
        .arg(plan)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mavplan fly starts");
    let start = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status.code().unwrap_or(-1);
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("mavplan fly did not end within 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut text = String::new();
    for pipe in [
        child
            .stdout
            .take()
            .map(|p| Box::new(p) as Box<dyn std::io::Read>),
        child
            .stderr
            .take()
            .map(|p| Box::new(p) as Box<dyn std::io::Read>),
    ]
    .into_iter()
    .flatten()
    {
        let mut pipe = pipe;
        pipe.read_to_string(&mut text).unwrap();
    }
    (code, text)
}

use std::io::Read;

#[test]
fn a_paced_flight_over_udp_reaches_qf_and_is_recorded() {
    let mock = Mock::start(&["--time-scale", "100", "--speed-scale", "0.9"]);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, text) = fly(
        &field_plan(),
        &["--url", &mock.address, "--arm", "--out", out],
    );
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("uploaded and verified"), "{text}");
    assert!(text.contains("flown to qF: max "), "{text}");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("flight.json")).unwrap())
            .unwrap();
    assert_eq!(record["kind"], "flight");
    let samples = record["samples"].as_u64().unwrap();
    // 10 Hz of vehicle time over 200 s of plan, with the take-off before.
    assert!(samples > 2000, "{record}");
    assert!(record["speed_commands"].as_u64().unwrap() > 300, "{record}");
    assert_eq!(record["rejected_commands"], 0);
    for key in [
        "time_zero_s",
        "fitted_offset_s",
        "max_deviation_m",
        "rms_deviation_m",
        "path_deviation_m",
        "arrival_error_s",
    ] {
        assert!(record[key].is_f64(), "{key}: {record}");
    }
    // flight.json is on the clock flown: the time zero the loop announced, the offset
    // that fits the record best beside it.
    let announced: f64 = text
        .split("passed q0 at vehicle time ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no time zero announced: {text}"));
    let t0 = record["time_zero_s"].as_f64().unwrap();
    assert!((t0 - announced).abs() <= 0.005, "{t0} against {announced}");
    assert!(text.contains("on the clock flown"), "{text}");
    let csv = std::fs::read_to_string(dir.path().join("flight.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,lat_deg,lon_deg,alt_rel_m,east_m,north_m,plan_east_m,plan_north_m,along_error_m,cross_error_m,commanded_speed_mps,battery_v,battery_a,consumed_wh,fence_breached,fence_breaches")
    );
    assert_eq!(lines.clone().count() as u64, samples);
    let last: Vec<&str> = lines.clone().last().unwrap().split(',').collect();
    assert_eq!(last.len(), 16);
    // The field plan has no zones: no fence watched, its columns empty.
    assert!(record.get("fence").is_none(), "{record}");
    assert_eq!(last[14..], ["", ""]);
    // The mock's ArduPilot reports energy_consumed: the record has it from q0 to T, and the
    // last row's count since q0 is at least that (the vehicle flew on to qF and settled).
    assert_eq!(
        record["source"], "battery_status.energy_consumed",
        "{record}"
    );
    assert!(
        record["plan_wh"].is_null(),
        "the paper model predicts no joules: {record}"
    );
    let consumed = record["consumed_wh"].as_f64().unwrap();
    let last_consumed: f64 = last[13].parse().unwrap();
    assert!(
        consumed > 1.0 && last_consumed >= consumed,
        "{consumed} {last_consumed}"
    );
    let battery_v: f64 = last[11].parse().unwrap();
    assert!(battery_v > 14.0 && battery_v <= 16.8, "{battery_v}");
    assert!(
        text.contains("energy from q0 to T: the vehicle drew"),
        "{text}"
    );
    let (east, north): (f64, f64) = (last[4].parse().unwrap(), last[5].parse().unwrap());
    assert!(
        (east - 200.0).hypot(north) < 2.0,
        "ends at qF: {east}, {north}"
    );
    let svg = std::fs::read_to_string(dir.path().join("flight.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("deviation"),
        "{}",
        &svg[..100]
    );
}

#[test]
fn bad_input_exits_2_and_vehicle_failures_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    // A mission somewhere else entirely: checked before any vehicle is asked.
    let elsewhere =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mission_planner.waypoints");
    let (code, text) = fly(
        &field_plan(),
        &[
            "--mission-file",
            elsewhere.to_str().unwrap(),
            "--url",
            "udpout:127.0.0.1:9",
            "--out",
            out,
        ],
    );
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("the mission does not fly the plan") && text.contains("q0"),
        "{text}"
    );
    let (code, text) = fly(Path::new("no-such-plan.json"), &["--out", out]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("no-such-plan.json"), "{text}");

    // The vehicle stands 50 m north of the take-off point: not armed, and told where.
    let far = Mock::start(&["--time-scale", "10", "--home", "51.8097696,-0.3726755,128"]);
    let (code, text) = fly(
        &field_plan(),
        &["--url", &far.address, "--arm", "--out", out],
    );
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("m from the mission's take-off point") && text.contains("51.8097"),
        "{text}"
    );
    assert!(!text.contains("arming"), "{text}");
    drop(far);

    // Nobody starts the mission: it says what it waits for, then gives up.
    let idle = Mock::start(&["--time-scale", "10"]);
    let (code, text) = fly(
        &field_plan(),
        &["--url", &idle.address, "--wait-s", "0.3", "--out", out],
    );
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("waiting up to 0.3 s for the pilot to arm and switch to AUTO"),
        "{text}"
    );
    assert!(
        text.contains("the pilot did not arm and switch to AUTO"),
        "{text}"
    );
    // The record so far stays.
    let csv = std::fs::read_to_string(dir.path().join("out/flight.csv")).unwrap();
    assert!(csv.lines().count() > 1, "{csv}");
    assert!(dir.path().join("out/flight.json").exists());
}

#[test]
fn ctrl_c_mid_flight_exits_130_and_keeps_the_record() {
    let mock = Mock::start(&["--time-scale", "50"]);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mut child = Command::new(BIN)
        .arg("fly")
        .arg(field_plan())
        .args(["--url", &mock.address, "--arm", "--out", out])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mavplan fly starts");
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    // Interrupt once the loop keeps time.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) if line.starts_with("passed q0") => break,
            Ok(_) => {}
            Err(_) => {
                let _ = child.kill();
                panic!("mavplan fly never passed q0 within 60 s");
            }
        }
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "did not end on Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(code, Some(130));
    // The reader may still hold lines the exited process wrote: read to its end of file.
    let mut said = Vec::new();
    while let Ok(line) = rx.recv_timeout(Duration::from_secs(5)) {
        said.push(line);
    }
    assert!(
        said.iter().any(|l| l.contains("interrupted (Ctrl-C)")),
        "{said:?}"
    );
    let record = std::fs::read_to_string(dir.path().join("flight.json")).unwrap();
    assert!(record.contains("\"kind\": \"flight\""), "{record}");
    assert!(dir.path().join("flight.csv").exists() && dir.path().join("flight.svg").exists());
}

/// The case end to end: the committed field-rotary plan of ad8b782 is refused
/// before arming (exit 2), paced against ArduCopter's defaults and followed with the
/// mock's ANGLE_MAX at 10°; a parameter the mock lacks is bad input.
#[test]
fn a_plan_beyond_the_vehicles_limits_exits_2_before_arming() {
    let plan = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/flights/field-rotary-arducopter/plan.json");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mock = Mock::start(&["--time-scale", "10"]);
    let (code, text) = fly(&plan, &["--url", &mock.address, "--arm", "--out", out]);
    assert_eq!(code, 2, "{text}");
    for part in [
        "WPNAV_SPEED = 1000 cm/s (plan 10.0 m/s)",
        "WPNAV_ACCEL = 250 cm/s² (plan 2.5 m/s²)",
        "WPNAV_JERK = 1 m/s³ (plan 2.75 m/s³)",
        "MAVProxy `param set WPNAV_ACCEL 278`",
    ] {
        assert!(text.contains(part), "{part:?} in {text}");
    }
    assert!(!text.lines().any(|l| l == "arming"), "{text}");
    drop(mock);
    let lean = Mock::start(&["--time-scale", "10", "--param", "ANGLE_MAX=1000"]);
    let (code, text) = fly(
        &plan,
        &["--url", &lean.address, "--arm", "--follow", "--out", out],
    );
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("ANGLE_MAX = 1000 cdeg"), "{text}");
    drop(lean);
    let bad = Command::new(BIN)
        .args([
            "mock",
            "--fly",
            "--listen",
            "udpin:127.0.0.1:0",
            "--param",
            "NO_SUCH=1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{text}");
    assert!(text.contains("NO_SUCH is not a parameter"), "{text}");
}

/// A zoned plan end to end: the field-zones mission.plan (mission, fence, rally) uploaded,
/// then flown followed with the fence check enabling the mock's fence; flight.json's
/// `fence` says FENCE_STATUS came and no breach, and every row after the first report
/// says 0 breaches.
#[test]
fn a_zoned_flight_records_its_fence_reports_in_flight_json_and_csv() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/field-zones");
    let mock = Mock::start(&["--time-scale", "100"]);
    let upload = Command::new(BIN)
        .arg("upload")
        .arg(root.join("mission.plan"))
        .args(["--url", &mock.address])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&upload.stderr);
    assert_eq!(upload.status.code(), Some(0), "{said}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (code, text) = fly(
        &root.join("plan.json"),
        &["--url", &mock.address, "--arm", "--follow", "--out", out],
    );
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("enabled it with MAV_CMD_DO_FENCE_ENABLE"),
        "{text}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("flight.json")).unwrap())
            .unwrap();
    let fence = &record["fence"];
    assert_eq!(fence["watched"], "FENCE_STATUS", "{record}");
    assert_eq!(fence["status"], "no breach", "{record}");
    assert_eq!(fence["breaches"], 0, "{record}");
    assert!(fence["reports"].as_u64().unwrap() > 10, "{record}");
    assert!(
        fence["type"].is_null() && fence["first_t_s"].is_null(),
        "{record}"
    );
    let csv = std::fs::read_to_string(dir.path().join("flight.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!(last[14..], ["0", "0"], "{last:?}");
}
