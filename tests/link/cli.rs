//! The link subcommands as a user runs them: the binary against `mavplan mock` on
//! 127.0.0.1 port 0, and bad input giving errors that name the value.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mavplan::wire::connection;
use mavplan::wire::signing::SecretKey;

const BIN: &str = env!("CARGO_BIN_EXE_mavplan");

/// A `mavplan mock` child on an ephemeral port, killed on drop.
pub(crate) struct MockProcess {
    child: Child,
    port: u16,
}

impl MockProcess {
    pub(crate) fn start(args: &[&str]) -> Self {
        let mut child = Command::new(BIN)
            // A heartbeat every 100 ms instead of ArduPilot's second: each command finds the
            // vehicle at once (finding it at the real pace is `udp.rs`'s to test).
            .args([
                "mock",
                "--listen",
                "udpin:127.0.0.1:0",
                "--heartbeat-ms",
                "100",
            ])
            .args(args)
            .env_remove("MAVPLAN_SIGNING_PASSPHRASE")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("mavplan mock starts");
        let stdout = child.stdout.take().expect("piped");
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("the mock prints its address");
        let port = line
            .trim()
            .rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no port in {line:?}"));
        Self { child, port }
    }

    pub(crate) fn url(&self) -> String {
        format!("udpout:127.0.0.1:{}", self.port)
    }
}

impl Drop for MockProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs mavplan with `args` under a safety bound; returns (exit code, stdout, stderr).
/// Signing timestamps go to a store of the tests' own, and no passphrase comes from the
/// caller's environment.
pub(crate) fn mavplan(args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .env(
            "MAVPLAN_STATE_DIR",
            std::env::temp_dir().join("mavplan-link-cli-tests"),
        )
        .env_remove("MAVPLAN_SIGNING_PASSPHRASE")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mavplan runs");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let out = child.wait_with_output().expect("output");
            return (
                status.code().unwrap_or(-1),
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("mavplan {args:?} exceeded its safety bound");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn mission_file(dir: &std::path::Path, n: u16) -> std::path::PathBuf {
    let items: Vec<String> = (0..n)
        .map(|seq| {
            format!(
                r#"{{"seq":{seq},"frame":6,"command":16,"current":0,"autocontinue":1,"param1":0,"param2":null,"param3":0,"param4":null,"x":{},"y":1491652300,"z":20,"mission_type":0}}"#,
                -353_632_610 + i32::from(seq) * 100
            )
        })
        .collect();
    let path = dir.join("mission.json");
    std::fs::write(
        &path,
        format!(
            r#"{{"kind":"mission","schema_version":1,"items":[{}]}}"#,
            items.join(",")
        ),
    )
    .unwrap();
    path
}

#[test]
fn upload_download_round_trip_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 40);
    let dump = dir.path().join("dump.json");
    let mock = MockProcess::start(&["--loss", "0.1", "--dump", dump.to_str().unwrap()]);
    let (code, out, err) = mavplan(&["upload", file.to_str().unwrap(), "--url", &mock.url()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("uploaded 40 items in"), "{out}");
    assert!(out.contains("resends"), "{out}");
    assert!(
        out.contains("verified by download") || out.contains("final ACK was lost"),
        "{out}"
    );
    let back = dir.path().join("back.json");
    let (code, out, err) = mavplan(&[
        "download",
        "--url",
        &mock.url(),
        "-o",
        back.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains(": mission 40 items"), "{out}");
    let text = std::fs::read_to_string(&back).unwrap();
    let parsed = mavplan::formats::mission_json::parse(&text).unwrap();
    assert_eq!(parsed.mission.len(), 40);
    // The mock's dump is the same mission.json the download wrote. The mock writes it when
    // the upload completes, a whole verification download and a reconnection ago.
    assert_eq!(
        std::fs::read_to_string(&dump).ok().as_deref(),
        Some(text.as_str()),
        "the dump is the downloaded mission"
    );
    let (code, out, _) = mavplan(&["set-current", "3", "--url", &mock.url()]);
    assert_eq!(code, 0);
    assert!(out.contains("item 3 is now current"), "{out}");
    let (code, out, _) = mavplan(&["clear", "--url", &mock.url()]);
    assert_eq!(code, 0);
    assert!(out.contains("cleared"), "{out}");
}

#[test]
fn nack_names_the_result_and_warns_of_a_mix() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 10);
    let mock = MockProcess::start(&["--nack-at", "4:INVALID_PARAM7"]);
    let (code, _, err) = mavplan(&["upload", file.to_str().unwrap(), "--url", &mock.url()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("MAV_MISSION_INVALID_PARAM7") && err.contains("at item 4"),
        "{err}"
    );
    assert!(err.contains("mix"), "{err}");
}

#[test]
fn bad_input_names_the_value_and_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 3);
    let f = file.to_str().unwrap();
    for (args, needle) in [
        (vec!["upload", f, "--url", "udpout:127.0.0.1"], "no :PORT"),
        (
            vec!["upload", f, "--url", "pigeon:1:2"],
            "expected udpin:HOST:PORT",
        ),
        (vec!["mock", "--nack-at", "4:BOGUS"], "BOGUS"),
        (vec!["mock", "--nack-at", "four"], "SEQ:CODE"),
        (vec!["mock", "--loss", "1.5"], "between 0 and 1"),
        (vec!["mock", "--home", "1,2"], "LAT,LON,ALT"),
        (
            vec!["download", "--url", "udpout:127.0.0.1:9", "-o", "x.txt"],
            "extension",
        ),
    ] {
        let (code, _, err) = mavplan(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let missing = dir.path().join("nope.json");
    let (code, _, err) = mavplan(&[
        "upload",
        missing.to_str().unwrap(),
        "--url",
        "udpout:127.0.0.1:9",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("nope.json"), "{err}");
}

#[test]
fn no_vehicle_is_a_clear_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 3);
    // Nothing listens on this port: no HEARTBEAT comes.
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let url = format!("udpout:{}", socket.local_addr().unwrap());
    let (code, _, err) = mavplan(&[
        "upload",
        file.to_str().unwrap(),
        "--url",
        &url,
        "--heartbeat-wait-ms",
        "500",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("no HEARTBEAT"), "{err}");
}

#[test]
fn signing_setup_then_only_the_key_is_answered_until_disabled() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 10);
    let f = file.to_str().unwrap();
    let mock = MockProcess::start(&[]);
    let url = mock.url();
    let key = ["--signing-passphrase", "cli secret"];
    let (code, out, err) = mavplan(&[&["signing", "setup", "--url", &url][..], &key].concat());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("signing key set on 1:1"), "{out}");

    let (code, out, err) = mavplan(&[&["upload", f, "--url", &url][..], &key].concat());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("uploaded 10 items") && out.contains("signed, no frame dropped"),
        "{out}"
    );
    let quick = ["--timeout-ms", "150", "--retries", "1"];
    let (code, _, _) = mavplan(&[&["clear", "--url", &url][..], &quick].concat());
    assert_eq!(code, 1, "an unsigned clear is ignored");
    let (code, _, err) = mavplan(&[
        "clear",
        "--url",
        &url,
        "--signing-passphrase",
        "other",
        "--heartbeat-wait-ms",
        "300",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("no signed reply with this key"), "{err}");

    // The store keeps the last timestamp used, not the rest of the run's reservation.
    let store = std::env::temp_dir().join("mavplan-link-cli-tests/signing.json");
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(store).unwrap()).unwrap();
    let fingerprint = SecretKey::from_passphrase("cli secret").fingerprint();
    let last = stored["keys"][&fingerprint].as_u64().unwrap();
    assert!(last <= connection::clock_timestamp(), "{stored}");
    assert!(!stored.to_string().contains(
        &SecretKey::from_passphrase("cli secret")
            .bytes()
            .map(|b| format!("{b:02x}"))
            .concat()
    ));

    let (code, out, err) =
        mavplan(&[&["signing", "setup", "--disable", "--url", &url][..], &key].concat());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("signing turned off") && out.contains("10 mission items"),
        "{out}"
    );
    let (code, _, err) = mavplan(&["clear", "--url", &url]);
    assert_eq!(code, 0, "unsigned again: {err}");
}

#[test]
fn unusable_signing_keys_are_argument_errors() {
    let dir = tempfile::tempdir().unwrap();
    let file = mission_file(dir.path(), 3);
    let f = file.to_str().unwrap();
    let short = dir.path().join("short.key");
    std::fs::write(&short, [7u8; 31]).unwrap();
    let not_hex = dir.path().join("text.key");
    std::fs::write(&not_hex, "z".repeat(64)).unwrap();
    let url = ["--url", "udpout:127.0.0.1:9"];
    for (args, needle) in [
        (
            vec![
                "--signing-key",
                short.to_str().unwrap(),
                "--signing-passphrase",
                "x",
            ],
            "--signing-key and --signing-passphrase",
        ),
        (
            vec!["--signing-key", short.to_str().unwrap()],
            "not 31 bytes",
        ),
        (
            vec!["--signing-key", not_hex.to_str().unwrap()],
            "hex digits",
        ),
    ] {
        let (code, _, err) = mavplan(&[&["upload", f][..], &url, &args].concat());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let (code, _, err) = mavplan(&["mock", "--mavlink1", "--signing-passphrase", "x"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("MAVLink 1"), "{err}");
    let (code, _, err) = mavplan(&[&["signing", "setup"][..], &url].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("needs a key"), "{err}");
}

#[test]
fn a_mock_told_to_refuse_setup_signing_stays_unsigned() {
    let mock = MockProcess::start(&["--no-setup-signing"]);
    let url = mock.url();
    let (code, _, err) = mavplan(&[
        "signing",
        "setup",
        "--url",
        &url,
        "--signing-passphrase",
        "refused",
        "--heartbeat-wait-ms",
        "300",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("did not take the key"), "{err}");
    let (code, _, err) = mavplan(&["clear", "--url", &url]);
    assert_eq!(code, 0, "still unsigned: {err}");
}
