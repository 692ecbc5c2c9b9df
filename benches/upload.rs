//! Upload speed against the in-process mock (ArduPilot behaviour: it re-requests a missing
//! item only once a second) over loopback UDP: 100 and 1000 items at 0%, 10% and 30% loss
//! each way, default settings, median of `BENCH_RUNS` runs (default 7), each run a fresh
//! mock with its own seed. The time is from MISSION_COUNT to the final ACK; each run is
//! then checked against the mock's store. Run with `cargo bench --bench upload`.

#[path = "../tests/link/common.rs"]
mod link_common;

use std::time::Duration;

use link_common::{connect_to, mission, start_mock, MISSION};
use mavlink::MavlinkVersion;
use mavplan::link::autopilot::compare;
use mavplan::link::faults::Faults;
use mavplan::link::proto::server::Config;
use mavplan::link::proto::Settings;
use mavplan::link::session::{never_cancel, SessionError};
use mavplan::mission::Autopilot;

/// One upload; `None` when it failed or the mock does not hold the mission.
async fn run_once(n: u16, loss: f64, seed: u64) -> Option<(Duration, u32)> {
    let faults = Faults {
        loss,
        seed,
        ..Faults::default()
    };
    // The mock and the connection are the tests' own; their failures are bugs, not runs.
    let handle = start_mock(Config::default(), MavlinkVersion::V2, faults).await;
    let mut gcs = connect_to(handle.local_addr(), Settings::default()).await;
    let started = std::time::Instant::now();
    let result = gcs
        .upload(&mission(n), false, &mut |_| {}, &never_cancel())
        .await;
    let elapsed = started.elapsed();
    let resends = match result {
        Ok(report) => report.resends,
        // A lost final ACK: the upload itself completed; the store check below decides.
        Err(SessionError::Unknown { .. }) => 0,
        Err(err) => {
            eprintln!("  run n={n} loss={loss} seed={seed}: {err}");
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

fn main() {
    let runs: u64 = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio runtime");
    println!("upload to the ArduPilot-behaviour mock over loopback UDP, {runs} runs each, default settings");
    println!("| items | loss each way | median s | min s | max s | median resends | failed |");
    println!("|------:|--------------:|---------:|------:|------:|---------------:|-------:|");
    for n in [100u16, 1000] {
        for loss in [0.0, 0.1, 0.3] {
            let mut times = Vec::new();
            let mut resends = Vec::new();
            let mut failed = 0;
            for seed in 1..=runs {
                match runtime.block_on(run_once(n, loss, seed)) {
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
    }
}
