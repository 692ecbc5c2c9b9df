//! Planner scaling on a release build: `cargo bench --bench planner`.
//!
//! Prints two tables: the whole default job on the paper scenario (joint, Schemes 1 and 2,
//! Algorithm 1 from the line and from the half circle, the certified bound), and `joint`
//! alone on seeded random scenarios against N and K. Wall time is measured here, at the
//! edge; "solver" is the time Clarabel reports for itself (setup + solve), so
//! "outside" is this crate's own share: building programs, checking plans.
#[path = "../tests/random_scenarios/mod.rs"]
mod random_scenarios;

use std::time::Instant;

use mavplan::planner::{
    allocate, alternating::alternating, baselines, bound, joint::joint, Options, PlannedRun,
};
use mavplan::scenario::Scenario;
use random_scenarios::{scenario, Shape};

fn solver_s(run: &PlannedRun) -> f64 {
    run.iterations.iter().map(|r| r.solver_time_s).sum()
}

fn paper() -> Scenario {
    let text = std::fs::read_to_string("missions/paper.toml").expect("missions/paper.toml");
    Scenario::from_toml(&text).expect("paper.toml is valid")
}

/// The whole default `plan` job; returns (wall s, solver s).
fn default_job(s: &Scenario) -> (f64, f64) {
    let opts = Options::default();
    let t0 = Instant::now();
    let line = baselines::straight(s).expect("line");
    let semi = baselines::semicircle(s).expect("half circle");
    let best = joint(s, &line, &opts, &mut ()).expect("joint");
    let scheme1 = allocate(s, &line).expect("scheme 1");
    let scheme2 = allocate(s, &semi).expect("scheme 2");
    let alt_line = alternating(s, &line, &opts, &mut ()).expect("alternating, line");
    let alt_semi = alternating(s, &semi, &opts, &mut ()).expect("alternating, half circle");
    let t1 = Instant::now();
    let b = bound::certified(s, best.energies.objective, &mut ()).expect("bound");
    let wall = t0.elapsed().as_secs_f64();
    if std::env::var_os("BENCH_DETAIL").is_some() {
        eprintln!(
            "joint {:.3} ({} it) s1 {:.3} s2 {:.3} alt-line {:.3} ({} it) alt-semi {:.3} ({} it) bound {:.3} solver / {:.3} wall ({} rounds)",
            solver_s(&best), best.iterations.len(), scheme1.solver_time_s, scheme2.solver_time_s,
            solver_s(&alt_line), alt_line.iterations.len(), solver_s(&alt_semi), alt_semi.iterations.len(),
            b.solver_time_s, t1.elapsed().as_secs_f64(), b.rounds.len()
        );
    }
    let solver = solver_s(&best)
        + scheme1.solver_time_s
        + scheme2.solver_time_s
        + solver_s(&alt_line)
        + solver_s(&alt_semi)
        + b.solver_time_s;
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
    let solver = solver_s(&run);
    // Programs solved: the starting P2 plus one per accepted step, plus the final
    // (rejected or converged) step when the run did not hit the limit.
    let programs = run.iterations.len() + usize::from(run.stop.converged());
    let per_program = wall / programs as f64;
    println!(
        "| {users:>3} | {slots:>5} | {wall:>8.3} | {solver:>8.3} | {:>5.1}% | {:>5} | {per_program:>9.4} | {:>11.3} |",
        100.0 * solver / wall,
        run.iterations.len() - 1,
        1e6 * per_program / (users * slots) as f64,
    );
    if !run.stop.converged() {
        println!("  (K = {users}, N = {slots} stopped: {:?})", run.stop);
    }
}

fn main() {
    let s = paper();
    let _ = default_job(&s); // warm-up
    if std::env::args().any(|a| a == "--paper-only") {
        return;
    }
    let runs = 5;
    let (mut wall, mut solver) = (0.0, 0.0);
    for _ in 0..runs {
        let (w, so) = default_job(&s);
        wall += w / runs as f64;
        solver += so / runs as f64;
    }
    println!("Paper scenario, whole default job (mean of {runs}):");
    println!("| wall s | solver s | solver share |");
    println!("|---|---|---|");
    println!(
        "| {wall:.3} | {solver:.3} | {:.1}% |",
        100.0 * solver / wall
    );
    println!();
    println!("joint alone, seeded random scenarios (W = 1 kg, T = 4 s, load 2):");
    println!(
        "|   K |     N |   wall s | solver s | share | iters | s/program | µs/program/(N·K) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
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
