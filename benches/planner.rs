//! Planner scaling on a release build: `cargo bench --bench planner`.
//!
//! Prints the whole default job on the paper scenario, exactly as `mavplan plan` runs it
//! (joint, Schemes 1 and 2, Algorithm 1 from the line and from the half circle, the
//! certified bound, on two threads), the same on `missions/field-rotary.toml`, joint on a
//! random rotary scenario, and `joint` alone on seeded random scenarios against N and K
//! (`--k=K`, `--n=N` pick rows; `--paper-only` stops after the first table,
//! `--rotary-only` after the rotary ones). Wall time is measured here, at the edge;
//! Clarabel's time is what it reports for itself (setup + solve). In the second table "wall" is `joint` as
//! `--no-baselines` runs it (the start's P2 beside the first step, on two threads); the
//! same run is then repeated in its parts on one thread, the start's P2 and the steps,
//! and "Clarabel" is the share of the steps' wall time spent in Clarabel over every
//! program solved, retried ones included; the rest is this crate's own (building
//! programs, checking plans).
#[path = "../tests/planner/random_scenarios.rs"]
mod random_scenarios;

use std::time::Instant;

use mavplan::planner::job::{self, Algorithm, Init, JobSpec};
use mavplan::planner::{baselines, joint, joint_from, RunOptions, Start};
use mavplan::scenario::Scenario;
use random_scenarios::{scenario, Shape};
use std::sync::{Arc, Mutex};
use tracing::field::{Field, Visit};
use tracing::{Event, Subscriber};
use tracing_subscriber::layer::{self, Layer, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::EnvFilter;

/// The whole default `plan` job as the CLI runs it (two threads; no files written);
/// returns (wall s, Clarabel s summed over both threads).
fn default_job(s: &Scenario, tally: &Tally) -> (f64, f64) {
    let spec = JobSpec {
        algorithm: Algorithm::Joint,
        init: Init::Straight,
        baselines: true,
        options: RunOptions::default(),
    };
    tally.take();
    let t0 = Instant::now();
    let job = job::run(s, &spec, &mut ()).expect("the job runs");
    let wall = t0.elapsed().as_secs_f64();
    assert!(job.lower_bound_j().is_some(), "the bound is certified");
    (wall, tally.take().seconds)
}

/// Sums what Clarabel reports for every solve, failed and retried ones included (the
/// planner's `clarabel` debug event), so the bench sees all of Clarabel's time.
#[derive(Clone, Default)]
struct Tally(Arc<Mutex<Solves>>);

/// Clarabel's solves since the last [`Tally::take`].
#[derive(Clone, Copy, Default)]
struct Solves {
    /// Seconds Clarabel reported.
    seconds: f64,
    /// Programs solved.
    programs: usize,
    /// Interior-point iterations over all of them.
    iterations: u64,
}

impl Tally {
    fn take(&self) -> Solves {
        std::mem::take(&mut *self.0.lock().expect("tally"))
    }
}

/// The fields of one `clarabel` event.
#[derive(Default)]
struct SolveFields {
    solve_ms: Option<f64>,
    iterations: u64,
}

impl Visit for SolveFields {
    fn record_f64(&mut self, field: &Field, value: f64) {
        if field.name() == "solve_ms" {
            self.solve_ms = Some(value);
        }
    }
    fn record_u64(&mut self, field: &Field, value: u64) {
        if field.name() == "iterations" {
            self.iterations = value;
        }
    }
    fn record_debug(&mut self, _: &Field, _: &dyn std::fmt::Debug) {}
}

impl<S: Subscriber> Layer<S> for Tally {
    fn on_event(&self, event: &Event<'_>, _: layer::Context<'_, S>) {
        let mut fields = SolveFields::default();
        event.record(&mut fields);
        if let Some(ms) = fields.solve_ms {
            let mut t = self.0.lock().expect("tally");
            t.seconds += ms / 1e3;
            t.programs += 1;
            t.iterations += fields.iterations;
        }
    }
}

/// Times the whole default job on `s` `runs` times and prints the table `title` names.
fn job_table(title: &str, s: &Scenario, runs: usize, tally: &Tally) {
    let mut walls = Vec::new();
    let mut solver = 0.0;
    for _ in 0..runs {
        let (w, so) = default_job(s, tally);
        walls.push(w);
        solver += so / runs as f64;
    }
    walls.sort_by(f64::total_cmp);
    println!("{title}, whole default job as `mavplan plan` runs it ({runs} runs):");
    println!("| wall s, median | wall s, min–max | Clarabel s (both threads) |");
    println!("|---|---|---|");
    println!(
        "| {:.3} | {:.3}–{:.3} | {solver:.3} |",
        walls[runs / 2],
        walls[0],
        walls[runs - 1]
    );
}

/// Joint from the line on a seeded random rotary scenario (K = 10, N = 200, C9 only).
fn rotary_row(tally: &Tally) {
    let shape = Shape {
        users: 10,
        slots: 200,
        mass_kg: 2.0,
        duration_s: 20.0,
        load: 2.0,
    };
    let s = random_scenarios::rotary_scenario(&shape, 1);
    let line = baselines::straight(&s).expect("line");
    tally.take();
    let t0 = Instant::now();
    let run = joint(&s, &line, &RunOptions::default(), &mut ()).expect("joint runs");
    let wall = t0.elapsed().as_secs_f64();
    let solves = tally.take();
    println!();
    println!("joint --no-baselines, seeded random rotary scenario (K = 10, N = 200, T = 20 s):");
    println!("| wall s | iterations | programs | Clarabel s | stop |");
    println!("|---|---|---|---|---|");
    println!(
        "| {wall:.2} | {} | {} | {:.2} | {:?} |",
        run.objectives_j.len() - 1,
        solves.programs,
        solves.seconds,
        run.stop
    );
}

fn joint_row(users: usize, slots: usize, tally: &Tally) {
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
    let opts = RunOptions::default();
    // What `mavplan plan --no-baselines` runs: the start's P2 beside the first step.
    let t0 = Instant::now();
    let run = joint(&s, &line, &opts, &mut ()).expect("joint");
    let wall = t0.elapsed().as_secs_f64();
    // The same run again in its parts, on one thread: the start, then the steps.
    let t0 = Instant::now();
    let start = Start::new(&s, &line).expect("P2 on the line");
    let start_s = t0.elapsed().as_secs_f64();
    tally.take();
    let t0 = Instant::now();
    let again = joint_from(&s, &start, &opts, &mut ());
    let steps_wall = t0.elapsed().as_secs_f64();
    let steps = tally.take();
    assert_eq!(again.trajectory, run.trajectory, "the two runs agree");
    let per_program = steps.seconds / steps.programs as f64;
    let per_iteration = steps.seconds / steps.iterations as f64;
    println!(
        "| {users:>3} | {slots:>5} | {wall:>8.3} | {start_s:>7.3} | {:>5} | {:>8} | {steps_wall:>8.3} | {:>5.1}% | {per_program:>9.3} | {:>5.1} | {:>11.2} |",
        run.objectives_j.len() - 1,
        steps.programs,
        100.0 * steps.seconds / steps_wall,
        steps.iterations as f64 / steps.programs as f64,
        1e6 * per_iteration / (users * slots) as f64,
    );
    if !run.stop.converged() {
        println!("  (K = {users}, N = {slots} stopped: {:?})", run.stop);
    }
}

fn main() {
    // `RUST_LOG=mavplan=debug` shows every Clarabel solve; the tally counts them all.
    let tally = Tally::default();
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_filter(EnvFilter::from_default_env()),
        )
        .with(tally.clone())
        .init();
    let s = Scenario::paper();
    let _ = default_job(&s, &tally); // warm-up
    job_table("Paper scenario", &s, 9, &tally);
    if std::env::args().any(|a| a == "--paper-only") {
        return;
    }
    println!();
    let rotary = Scenario::from_toml(include_str!("../missions/field-rotary.toml"))
        .expect("field-rotary is valid");
    job_table("Rotary field scenario", &rotary, 3, &tally);
    println!();
    let survey = random_scenarios::survey_scenario(0, 380);
    job_table(
        "Random survey (seed 0, N = 380, ArduPilot's defaults)",
        &survey,
        1,
        &tally,
    );
    rotary_row(&tally);
    if std::env::args().any(|a| a == "--rotary-only") {
        return;
    }
    println!();
    println!("joint --no-baselines, seeded random scenarios (W = 1 kg, T = 4 s, load 2):");
    println!(
        "|   K |     N |   wall s | start P2 s | accepted steps | programs | steps s | Clarabel | s/program | Clarabel iterations/program | µs per Clarabel iteration per N·K |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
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
            joint_row(users, slots, &tally);
        }
    }
}
