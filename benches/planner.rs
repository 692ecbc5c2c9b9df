//! Planner scaling on a release build: `cargo bench --bench planner`.
//!
//! Prints two tables: the whole default job on the paper scenario, exactly as `mavplan
//! plan` runs it (joint, Schemes 1 and 2, Algorithm 1 from the line and from the half
//! circle, the certified bound, on two threads), and `joint` alone on seeded random
//! scenarios against N and K (`--k=K`, `--n=N` pick rows; `--paper-only` stops after the
//! first table). Wall time is measured here, at the edge; Clarabel's time is what it
//! reports for itself (setup + solve). In the second table the start's P2 runs beside the
//! first step, so the steps are the critical path: "share" is their Clarabel time over
//! the wall time, and the rest is this crate's own (building programs, checking plans).
#[path = "../tests/random_scenarios/mod.rs"]
mod random_scenarios;

use std::time::Instant;

use indicatif::ProgressBar;
use mavplan::cli::plan::{run_job, Algorithm, AlgorithmArgs};
use mavplan::planner::{baselines, joint, Options, PlannedRun, Stop};
use mavplan::scenario::Scenario;
use random_scenarios::{scenario, Shape};

fn solver_s(run: &PlannedRun) -> f64 {
    run.iterations.iter().map(|r| r.solver_time_s).sum()
}

fn paper() -> Scenario {
    let text = std::fs::read_to_string("missions/paper.toml").expect("missions/paper.toml");
    Scenario::from_toml(&text).expect("paper.toml is valid")
}

/// The whole default `plan` job as the CLI runs it (two threads; no files written);
/// returns (wall s, Clarabel s summed over both threads).
fn default_job(s: &Scenario) -> (f64, f64) {
    let args = AlgorithmArgs {
        algorithm: Algorithm::Joint,
        init: "straight".into(),
        no_baselines: false,
        max_iterations: 100,
    };
    let t0 = Instant::now();
    let job = run_job(s, &args, &ProgressBar::hidden()).expect("the paper job runs");
    let wall = t0.elapsed().as_secs_f64();
    let bound = job
        .bound
        .as_ref()
        .and_then(|(b, _)| b.as_ref().ok())
        .expect("the bound is certified");
    // Runs from a shared start repeat its P2 in their trace: count it once, from
    // Schemes 1 and 2 (the first two baselines).
    let runs: Vec<&PlannedRun> = std::iter::once(&job.chosen.run)
        .chain(
            job.baselines
                .iter()
                .flatten()
                .filter_map(|o| o.result.as_ref().ok().map(|t| &t.run)),
        )
        .collect();
    let after_start = |r: &PlannedRun| {
        r.iterations[1..]
            .iter()
            .map(|i| i.solver_time_s)
            .sum::<f64>()
    };
    let solver = runs.iter().map(|r| after_start(r)).sum::<f64>()
        + runs[1].iterations[0].solver_time_s
        + runs[2].iterations[0].solver_time_s
        + bound.solver_time_s;
    (wall, solver)
}

fn joint_row(users: usize, slots: usize) {
    let s = scenario(
        &Shape {
            users,
            slots,
            mass_kg: 1.0,
            duration_s: 4.0,
            load: 2.0,
        },
        7,
    );
    let line = baselines::straight(&s).expect("line");
    let t0 = Instant::now();
    let run = joint(&s, &line, &Options::default(), &mut ()).expect("joint");
    let wall = t0.elapsed().as_secs_f64();
    // The start's P2 runs on a second thread beside the first step; the steps are the
    // critical path. Steps solved: one per accepted iterate, plus the rejected last one
    // when the run stopped at solver precision.
    let start_s = run.iterations[0].solver_time_s;
    let steps_s = solver_s(&run) - start_s;
    let steps = run.iterations.len() - 1 + usize::from(run.stop == Stop::NoImprovement);
    let per_step = steps_s / steps as f64;
    println!(
        "| {users:>3} | {slots:>5} | {wall:>8.3} | {steps:>5} | {steps_s:>8.3} | {:>5.1}% | {per_step:>7.3} | {:>11.1} | {start_s:>7.3} |",
        100.0 * steps_s / wall,
        1e6 * per_step / (users * slots) as f64,
    );
    if !run.stop.converged() {
        println!("  (K = {users}, N = {slots} stopped: {:?})", run.stop);
    }
}

fn main() {
    // `RUST_LOG=mavplan=debug` shows every Clarabel solve.
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let s = paper();
    let _ = default_job(&s); // warm-up
    let runs = 9;
    let mut walls = Vec::new();
    let mut solver = 0.0;
    for _ in 0..runs {
        let (w, so) = default_job(&s);
        walls.push(w);
        solver += so / runs as f64;
    }
    walls.sort_by(f64::total_cmp);
    println!("Paper scenario, whole default job as `mavplan plan` runs it ({runs} runs):");
    println!("| wall s, median | wall s, min–max | Clarabel s (both threads) |");
    println!("|---|---|---|");
    println!(
        "| {:.3} | {:.3}–{:.3} | {solver:.3} |",
        walls[runs / 2],
        walls[0],
        walls[runs - 1]
    );
    if std::env::args().any(|a| a == "--paper-only") {
        return;
    }
    println!();
    println!("joint --no-baselines, seeded random scenarios (W = 1 kg, T = 4 s, load 2):");
    println!(
        "|   K |     N |   wall s | steps | steps' Clarabel s | share | s/step | µs/step/(N·K) | start P2 s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let only: Vec<usize> = std::env::args()
        .filter_map(|a| a.strip_prefix("--k=").and_then(|k| k.parse().ok()))
        .collect();
    let only_n: Option<usize> =
        std::env::args().find_map(|a| a.strip_prefix("--n=").and_then(|n| n.parse().ok()));
    let rows = [
        (10, 50),
        (10, 100),
        (10, 200),
        (10, 500),
        (10, 1000),
        (4, 200),
        (8, 200),
        (16, 200),
        (32, 200),
        (16, 1000),
    ];
    for (users, slots) in rows {
        if (only.is_empty() || only.contains(&users)) && only_n.is_none_or(|n| n == slots) {
            joint_row(users, slots);
        }
    }
}
