//! Upload speed against the in-process mock (ArduPilot behaviour: it re-requests a missing
//! item only once a second) over loopback UDP, default settings, seeded loss each way, each
//! run a fresh mock with its own seed and checked against the mock's store afterwards.
//! `cargo bench --bench upload` runs the cells `BENCH_CELLS` names (default `upload`):
//!
//! - `upload`: 100 and 1000 items at 0%, 10% and 30% loss, median of `BENCH_RUNS` runs
//!   (default 7), timed from the upload's start to the final ACK;
//! - `verify`: the speed targets, upload plus the verifying download, median of seeds
//!   1..=`BENCH_RUNS` (default 3): 100 items at 40% and 10% loss, 1000 items at 0%;
//! - `all`: both.

#[path = "../tests/link/common.rs"]
mod link_common;

use std::time::{Duration, Instant};

use link_common::{connect_to, mission, start_mock, MISSION};
use mavlink::MavlinkVersion;
use mavplan::link::session::{never_cancel, SessionError};
use mavplan::mission::Autopilot;
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::wire::protocol::Settings;
use mavplan::wire::spelling::compare;

/// One upload (with the verifying download if `verify`); `None` when it failed or the mock
/// does not hold the mission.
async fn run_once(n: u16, loss: f64, seed: u64, verify: bool) -> Option<(Duration, u32)> {
    let faults = Faults {
        loss,
        seed,
        ..Faults::default()
    };
    // The mock and the connection are the tests' own; their failures are bugs, not runs.
    let handle = start_mock(Config::default(), MavlinkVersion::V2, faults).await;
    let mut gcs = connect_to(handle.local_addr(), Settings::default()).await;
    let started = Instant::now();
    let result = gcs
        .upload(&mission(n), verify, &mut |_| {}, &never_cancel())
        .await;
    let elapsed = started.elapsed();
    let resends = match result {
        Ok(report) => report.resends,
        // A lost final ACK: the upload itself completed; the store check below decides.
        Err(SessionError::Unknown { .. }) if !verify => 0,
        Err(err) => {
            eprintln!("  run n={n} loss={loss} seed={seed} verify={verify}: {err}");
            return None;
        }
    };
    let held = handle.mission(MISSION);
    let _ = handle.stop().await;
    compare(&mission(n), &held, Some(Autopilot::ArduPilot)).ok()?;
    Some((elapsed, resends))
}

fn median<T: Copy + Ord>(values: &mut [T]) -> Option<T> {
    values.sort();
    values.get(values.len() / 2).copied()
}

/// Runs `n` items at `loss` for seeds `1..=runs` and prints the table row.
fn cell(runtime: &tokio::runtime::Runtime, n: u16, loss: f64, runs: u64, verify: bool) {
    let mut times = Vec::new();
    let mut resends = Vec::new();
    let mut failed = 0;
    for seed in 1..=runs {
        match runtime.block_on(run_once(n, loss, seed, verify)) {
            Some((t, r)) => {
                times.push(t);
                resends.push(r);
            }
            None => failed += 1,
        }
    }
    let secs = |d: Option<Duration>| d.map_or(f64::NAN, |d| d.as_secs_f64());
    let min = times.iter().min().copied();
    let max = times.iter().max().copied();
    println!(
        "| {n} | {:.0}% | {:.3} | {:.3} | {:.3} | {} | {failed} |",
        loss * 100.0,
        secs(median(&mut times)),
        secs(min),
        secs(max),
        median(&mut resends).map_or("-".to_string(), |r| r.to_string()),
    );
}

fn header(what: &str, runs: u64) {
    println!("{what} against the ArduPilot-behaviour mock over loopback UDP, seeds 1..={runs}, default settings");
    println!("| items | loss each way | median s | min s | max s | median resends | failed |");
    println!("|------:|--------------:|---------:|------:|------:|---------------:|-------:|");
}

fn main() {
    let runs = |default: u64| {
        std::env::var("BENCH_RUNS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let cells = std::env::var("BENCH_CELLS").unwrap_or_else(|_| "upload".into());
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio runtime");
    if matches!(cells.as_str(), "upload" | "all") {
        let runs = runs(7);
        header("upload", runs);
        for n in [100u16, 1000] {
            for loss in [0.0, 0.1, 0.3] {
                cell(&runtime, n, loss, runs, false);
            }
        }
    }
    if matches!(cells.as_str(), "verify" | "all") {
        let runs = runs(3);
        header(
            "upload and verifying download (targets: < 6 s, < 1 s, < 1 s)",
            runs,
        );
        for (n, loss) in [(100u16, 0.4), (100, 0.1), (1000, 0.0)] {
            cell(&runtime, n, loss, runs, true);
        }
    }
}
