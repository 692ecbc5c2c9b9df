//! Exit codes as a user meets them: 0 also when stdout is closed under us, 1 when the work
//! fails, 2 for bad input, 130 for Ctrl-C; and errors that say where a file is wrong.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{mavplan, paper_optimum, plan_json, read_data};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::link::transport;
use mavplan::scenario::PAPER_TOML;
use mavplan::wire::frame;

const BIN: &str = env!("CARGO_BIN_EXE_mavplan");

/// Waits for `child` at most 10 s; its exit code (`None`: ended by a signal).
fn wait(child: &mut Child) -> Option<i32> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return status.code();
        }
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("mavplan did not end within 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A loopback UDP socket whose reads give up after 10 s.
fn listener() -> UdpSocket {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    socket
}

/// Waits for a datagram on `socket` (at most its read timeout).
fn heard_from(socket: &UdpSocket) {
    let mut buf = [0u8; 512];
    socket.recv_from(&mut buf).expect("a datagram within 10 s");
}

fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

#[test]
fn bad_input_exits_2_and_says_what_and_where() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let out = path("out.json");
    // Not UTF-8: the byte and its line.
    let mut latin1 = read_data("mission_planner.waypoints").into_bytes();
    let at = latin1.len();
    latin1.extend_from_slice(b"# Jos\xe9\n");
    std::fs::write(path("latin1.waypoints"), &latin1).unwrap();
    let (code, text) = mavplan(&["convert", &path("latin1.waypoints"), &out]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains(&format!("byte {} (line 8, column 6)", at + 5)),
        "{text}"
    );
    // Missing file, unusable plan.json, an argument clap rejects, an item limit too small.
    let (code, text) = mavplan(&["convert", &path("none.waypoints"), &out]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("none.waypoints"), "{text}");
    std::fs::write(path("plan.json"), "{\"kind\": \"mission\"}").unwrap();
    let (code, text) = mavplan(&["mission", &path("plan.json"), "--out", &path("m")]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("is not a usable plan.json"), "{text}");
    std::fs::write(path("plan.json"), plan_json(PAPER_TOML, &paper_optimum())).unwrap();
    let (code, text) = mavplan(&[
        "mission",
        &path("plan.json"),
        "--out",
        &path("m"),
        "--min-speed-mps=-1",
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--min-speed-mps"), "{text}");
    let (code, text) = mavplan(&[
        "mission",
        &path("plan.json"),
        "--out",
        &path("m"),
        "--max-items",
        "3",
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("--max-items: a limit of 3 items leaves no room"),
        "{text}"
    );
    // A cause its error already quotes is printed once.
    std::fs::write(path("two.waypoints"), "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n1\t1\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\n2\t1\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\n").unwrap();
    let (code, text) = mavplan(&["convert", &path("two.waypoints"), &out]);
    assert_eq!(code, 2, "{text}");
    assert_eq!(text.matches("both marked current").count(), 1, "{text}");
}

#[test]
fn work_that_fails_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    std::fs::write(&plan, plan_json(PAPER_TOML, &paper_optimum())).unwrap();
    // The output folder is a file: writing fails, and that is not the input's fault.
    let blocked = dir.path().join("blocked");
    std::fs::write(&blocked, "").unwrap();
    let (code, text) = mavplan(&[
        "mission",
        plan.to_str().unwrap(),
        "--out",
        blocked.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("cannot create"), "{text}");
}

#[test]
fn a_closed_stdout_ends_quietly_with_success() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("in.waypoints");
    std::fs::write(&src, read_data("mission_planner.waypoints")).unwrap();
    // The reader is gone before mavplan writes a byte (`mavplan … | head -0`).
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(BIN)
        .args(["convert", src.to_str().unwrap()])
        .arg(dir.path().join("out.json"))
        .stdout(writer)
        .output()
        .expect("mavplan runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn ctrl_c_exits_130() {
    // The mock runs until Ctrl-C.
    let mut mock = Command::new(BIN)
        .args([
            "mock",
            "--listen",
            "udpin:127.0.0.1:0",
            "--heartbeat-ms",
            "100",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mavplan mock starts");
    let mut line = String::new();
    BufReader::new(mock.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .rsplit_once("udpin:")
        .map(|(_, a)| a.to_string())
        .unwrap_or_else(|| panic!("the mock prints its address: {line}"));
    // Its Ctrl-C handler is in place once its loop runs: a HEARTBEAT back to a ground
    // station that spoke to it says so.
    let gcs = listener();
    let mut hello = Vec::new();
    frame::encode(
        MavlinkVersion::V2,
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        },
        &transport::gcs_heartbeat(),
        &mut hello,
    )
    .unwrap();
    gcs.send_to(&hello, &address).unwrap();
    heard_from(&gcs);
    interrupt(&mock);
    assert_eq!(wait(&mut mock), Some(130));
    // A vehicle command waiting for a HEARTBEAT that never comes.
    let silent = listener();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("m.waypoints");
    std::fs::write(&file, read_data("mission_planner.waypoints")).unwrap();
    let mut upload = Command::new(BIN)
        .arg("upload")
        .arg(&file)
        .args(["--url", &format!("udpout:{}", silent.local_addr().unwrap())])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mavplan upload starts");
    // It heartbeats once it waits for the vehicle, the wait in which its Ctrl-C handler runs.
    heard_from(&silent);
    interrupt(&upload);
    assert_eq!(wait(&mut upload), Some(130));
    let mut err = String::new();
    std::io::Read::read_to_string(&mut upload.stderr.take().unwrap(), &mut err).unwrap();
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
}
