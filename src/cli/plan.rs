//! `mavplan plan` and `mavplan sweep`: run the planner on a scenario file, write
//! plan.json (atomically), the figures, and print the comparison table.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::plots::{self, Chart, Marker, Series};
use super::{io, InputError};
use mavplan::plan::{self, BaselineEntry, Baselines, IterationRecord, PlanFile};
use mavplan::planner::{self, bound, Observer, Options, PlannedRun, PlannerError, Start};
use mavplan::scenario::Scenario;
use mavplan::system::{self, Trajectory};

/// Which algorithm plans the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// SCA over trajectory and allocation together (monotone, to a KKT point).
    Joint,
    /// The paper's Algorithm 1: P2 and P4 in turn.
    Alternating,
}

impl Algorithm {
    fn name(self) -> &'static str {
        match self {
            Algorithm::Joint => "joint",
            Algorithm::Alternating => "alternating",
        }
    }
}

/// Arguments shared by `plan` and `sweep`: the algorithm and its start.
#[derive(Debug, Clone, clap::Args)]
pub struct AlgorithmArgs {
    /// The algorithm for the plan.
    #[arg(long, value_enum, default_value_t = Algorithm::Joint)]
    pub algorithm: Algorithm,
    /// Initial trajectory: `straight`, `semicircle`, or a plan.json whose trajectory to start from.
    #[arg(long, default_value = "straight")]
    pub init: String,
    /// Run the chosen algorithm alone: no baselines, no bound.
    #[arg(long)]
    pub no_baselines: bool,
    /// Limit on (outer) iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
}

/// Arguments of `mavplan plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Scenario file (missions/*.toml).
    pub scenario: PathBuf,
    /// Output folder for plan.json and the figures.
    #[arg(long, short)]
    pub out: PathBuf,
    #[command(flatten)]
    pub algorithm: AlgorithmArgs,
    /// Also export the mission files (as `mavplan mission DIR/plan.json` would).
    #[arg(long)]
    pub mission: bool,
    #[command(flatten)]
    pub export: super::mission::ConvertFlags,
}

/// Arguments of `mavplan sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Scenario file (missions/*.toml); its duration is replaced by each swept value.
    pub scenario: PathBuf,
    /// Durations T to plan for, seconds, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub duration: Vec<f64>,
    /// Output folder for sweep.csv and sweep.svg.
    #[arg(long, short)]
    pub out: PathBuf,
    #[command(flatten)]
    pub algorithm: AlgorithmArgs,
}

/// One algorithm run's outcome with its wall time, or why it could not run.
pub struct Outcome {
    pub name: &'static str,
    pub result: Result<Timed, PlannerError>,
}

/// A run with the wall times the edge measured.
#[derive(Clone)]
pub struct Timed {
    pub run: PlannedRun,
    pub wall: Duration,
    /// Wall time since the start of the run at each reported iteration, ms.
    pub iteration_wall_ms: Vec<f64>,
}

/// Everything the default job computes for one scenario.
pub struct Job {
    pub chosen: Timed,
    pub baselines: Option<[Outcome; 4]>,
    pub bound: Option<(Result<bound::Bound, PlannerError>, Duration)>,
}

/// Times iterations as the core reports them and ticks a progress spinner.
struct Clock<'a> {
    start: Instant,
    /// Wall time already spent before `start` (a shared start's P2).
    offset: Duration,
    wall_ms: Vec<f64>,
    bar: &'a ProgressBar,
    label: &'static str,
}

impl Observer for Clock<'_> {
    fn on_iteration(&mut self, k: usize, objective_j: f64) {
        self.wall_ms
            .push((self.offset + self.start.elapsed()).as_secs_f64() * 1e3);
        self.bar
            .set_message(format!("{}: iteration {k}, {objective_j:.9} J", self.label));
        self.bar.tick();
    }
}

/// A spinner on a terminal (indicatif draws nothing when stderr is not one).
fn spinner() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    // The template is a constant known to parse.
    if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}") {
        bar.set_style(style);
    }
    bar
}

/// Runs `f` and times it; `offset` (a shared start's time) counts as already spent.
fn timed_run(
    label: &'static str,
    bar: &ProgressBar,
    offset: Duration,
    f: impl FnOnce(&mut dyn Observer) -> Result<PlannedRun, PlannerError>,
) -> Result<Timed, PlannerError> {
    let mut clock = Clock {
        start: Instant::now(),
        offset,
        wall_ms: Vec::new(),
        bar,
        label,
    };
    let run = f(&mut clock)?;
    Ok(Timed {
        run,
        wall: offset + clock.start.elapsed(),
        iteration_wall_ms: clock.wall_ms,
    })
}

/// A start solved once for several runs, with the wall time of its P2.
struct Begun {
    start: Result<Start, PlannerError>,
    wall: Duration,
}

fn begin(s: &Scenario, path: Result<Trajectory, PlannerError>) -> Begun {
    let t0 = Instant::now();
    let start = path.and_then(|q| Start::new(s, &q));
    Begun {
        start,
        wall: t0.elapsed(),
    }
}

/// A run from a shared start, timed as if it had solved the start itself.
fn timed_from(
    label: &'static str,
    bar: &ProgressBar,
    begun: &Begun,
    f: impl FnOnce(&Start, &mut dyn Observer) -> PlannedRun,
) -> Result<Timed, PlannerError> {
    timed_run(label, bar, begun.wall, |obs| {
        Ok(f(begun.start.as_ref().map_err(Clone::clone)?, obs))
    })
}

fn run_algorithm(
    s: &Scenario,
    algorithm: Algorithm,
    init: &Trajectory,
    opts: &Options,
    obs: &mut dyn Observer,
) -> Result<PlannedRun, PlannerError> {
    match algorithm {
        Algorithm::Joint => planner::joint(s, init, opts, obs),
        Algorithm::Alternating => planner::alternating(s, init, opts, obs),
    }
}

fn run_from(
    s: &Scenario,
    algorithm: Algorithm,
    start: &Start,
    opts: &Options,
    obs: &mut dyn Observer,
) -> PlannedRun {
    match algorithm {
        Algorithm::Joint => planner::joint_from(s, start, opts, obs),
        Algorithm::Alternating => planner::alternating_from(s, start, opts, obs),
    }
}

/// The initial trajectory named by `--init`.
fn initial(s: &Scenario, init: &str) -> anyhow::Result<Trajectory> {
    match init {
        "straight" => Ok(planner::baselines::straight(s)?),
        "semicircle" => Ok(planner::baselines::semicircle(s)
            .map_err(|e| InputError(format!("--init semicircle: {e}")))?),
        path => {
            let text = io::read_text(Path::new(path))?;
            let loaded = plan::parse_plan_json(&text)
                .map_err(|e| InputError(format!("--init {path}: {e}")))?;
            let q = loaded.trajectory();
            if q.len() != s.slots + 1 {
                return Err(InputError(format!(
                    "--init {path}: its trajectory has {} points, this scenario needs N+1 = {}",
                    q.len(),
                    s.slots + 1
                ))
                .into());
            }
            Ok(q)
        }
    }
}

/// A certificate at least this tight (relative gap) is not redone from a better incumbent.
const TIGHT_GAP: f64 = 1e-6;

/// A panic on a helper thread is a bug: pass it on as one.
fn join<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}

/// Runs the chosen algorithm and, unless `--no-baselines`, the four baselines and the bound.
///
/// Two threads, in two phases. First P2 on the line and on the half circle, each solved
/// once: they are Schemes 1 and 2 and the starts of Algorithm 1 (and of the chosen
/// algorithm from `--init straight|semicircle`). Then the chosen algorithm and
/// Algorithm 1 from both starts on one thread, and the bound on the other, from the best
/// scheme as incumbent (any incumbent is sound; a better one only shrinks its disks).
/// When a better plan is then known and the certificate's gap on it exceeds
/// 1e-6 (`TIGHT_GAP`), the bound is certified again from that plan and the higher bound kept.
pub fn run_job(s: &Scenario, args: &AlgorithmArgs, bar: &ProgressBar) -> anyhow::Result<Job> {
    let opts = Options {
        max_iterations: args.max_iterations,
    };
    let init = initial(s, &args.init)?;
    let label = args.algorithm.name();
    let context = || format!("{label} from --init {}", args.init);
    if args.no_baselines {
        let chosen = timed_run(label, bar, Duration::ZERO, |obs| {
            run_algorithm(s, args.algorithm, &init, &opts, obs)
        })
        .with_context(context)?;
        return Ok(Job {
            chosen,
            baselines: None,
            bound: None,
        });
    }
    let (line, semi) = std::thread::scope(|scope| {
        let semi = scope.spawn(|| begin(s, planner::baselines::semicircle(s)));
        let line = begin(s, planner::baselines::straight(s));
        (line, join(semi))
    });
    let objective = |b: &Begun| {
        b.start
            .as_ref()
            .map_or(f64::INFINITY, |st| st.allocated.energies.objective)
    };
    let incumbent_j = objective(&line).min(objective(&semi));
    let (chosen, alternating, certified) = std::thread::scope(|scope| {
        let side = incumbent_j
            .is_finite()
            .then(|| scope.spawn(|| certify(s, incumbent_j, bar)));
        let alternate = |label, begun: &Begun| {
            timed_from(label, bar, begun, |start, obs| {
                planner::alternating_from(s, start, &opts, obs)
            })
        };
        let alternating = [
            alternate("alternating (straight)", &line),
            alternate("alternating (semicircle)", &semi),
        ];
        // Algorithm 1 from the line or the half circle is one of those runs already.
        let given;
        let chosen = match (args.algorithm, args.init.as_str()) {
            (Algorithm::Alternating, "straight") => alternating[0].clone(),
            (Algorithm::Alternating, "semicircle") => alternating[1].clone(),
            (algorithm, init_name) => {
                let begun = match init_name {
                    "straight" => &line,
                    "semicircle" => &semi,
                    _ => {
                        given = begin(s, Ok(init.clone()));
                        &given
                    }
                };
                timed_from(label, bar, begun, |start, obs| {
                    run_from(s, algorithm, start, &opts, obs)
                })
            }
        };
        (chosen, alternating, side.map(join))
    });
    let chosen = chosen.with_context(context)?;
    let fixed = |label, begun: &Begun| {
        timed_from(label, bar, begun, |start, obs| {
            PlannedRun::from_start(start, obs)
        })
    };
    let [alt_line, alt_semi] = alternating;
    let baselines = [
        Outcome {
            name: "straight",
            result: fixed("scheme 1", &line),
        },
        Outcome {
            name: "semicircle",
            result: fixed("scheme 2", &semi),
        },
        Outcome {
            name: "alternating_straight",
            result: alt_line,
        },
        Outcome {
            name: "alternating_semicircle",
            result: alt_semi,
        },
    ];
    let best_j = baselines
        .iter()
        .filter_map(|o| o.result.as_ref().ok())
        .map(|t| t.run.energies.objective)
        .fold(chosen.run.energies.objective, f64::min);
    let certified = match certified {
        Some(first) if !redo_bound(&first.0, incumbent_j, best_j) => first,
        first => {
            let (again, wall) = certify(s, best_j, bar);
            let earlier = first.as_ref().map_or(Duration::ZERO, |f| f.1);
            (higher(again, first.map(|f| f.0)), earlier + wall)
        }
    };
    Ok(Job {
        chosen,
        baselines: Some(baselines),
        bound: Some(certified),
    })
}

/// Whether a bound certified from `incumbent_j` is worth certifying again from the best
/// plan, `best_j`: only when that plan is better and the bound failed or leaves a gap
/// above [`TIGHT_GAP`] on it.
fn redo_bound(first: &Result<bound::Bound, PlannerError>, incumbent_j: f64, best_j: f64) -> bool {
    best_j < incumbent_j
        && first.as_ref().map_or(true, |b| {
            gap(best_j, Some(b.lower_bound_j)).is_none_or(|g| g > TIGHT_GAP)
        })
}

/// Of two certified bounds (both sound), the higher, or the one that succeeded.
fn higher(
    again: Result<bound::Bound, PlannerError>,
    first: Option<Result<bound::Bound, PlannerError>>,
) -> Result<bound::Bound, PlannerError> {
    match (again, first) {
        (Ok(a), Some(Ok(f))) if f.lower_bound_j > a.lower_bound_j => Ok(f),
        (Err(_), Some(Ok(f))) => Ok(f),
        (again, _) => again,
    }
}

/// The certified lower bound for `incumbent_j`, with its wall time.
fn certify(
    s: &Scenario,
    incumbent_j: f64,
    bar: &ProgressBar,
) -> (Result<bound::Bound, PlannerError>, Duration) {
    let start = Instant::now();
    let mut clock = Clock {
        offset: Duration::ZERO,
        start,
        wall_ms: Vec::new(),
        bar,
        label: "bound",
    };
    let certified = bound::certified(s, incumbent_j, &mut clock);
    (certified, start.elapsed())
}

impl Job {
    /// The certified lower bound, if it was computed and succeeded.
    pub fn lower_bound_j(&self) -> Option<f64> {
        self.bound
            .as_ref()
            .and_then(|(b, _)| b.as_ref().ok())
            .map(|b| b.lower_bound_j)
    }
}

/// The relative gap (objective − bound) / objective.
fn gap(objective_j: f64, lower_bound_j: Option<f64>) -> Option<f64> {
    lower_bound_j.map(|lb| (objective_j - lb) / objective_j)
}

fn max_violation(s: &Scenario, run: &PlannedRun) -> f64 {
    // Planner output always has the scenario's shapes.
    system::check(s, &run.trajectory, &run.allocation)
        .map(|v| v.max())
        .unwrap_or(f64::INFINITY)
}

/// plan.json for a finished job.
pub fn plan_file(s: &Scenario, algorithm: Algorithm, job: &Job) -> PlanFile {
    let run = &job.chosen.run;
    // Planner output always has the scenario's shapes (PlannedRun is checked on return).
    let mut file = PlanFile::new(s, algorithm.name(), &run.trajectory, &run.allocation)
        .expect("planner output has the scenario's shapes");
    let entry = |o: &Outcome| match &o.result {
        Ok(t) => BaselineEntry::Planned {
            trajectory: plan::timed(s, &t.run.trajectory),
            energy_j: t.run.energies,
            max_violation: max_violation(s, &t.run),
        },
        Err(e) => BaselineEntry::Infeasible {
            infeasible: e.to_string(),
        },
    };
    file.lower_bound_j = job.lower_bound_j();
    file.gap = gap(run.energies.objective, file.lower_bound_j);
    file.iterations = run
        .iterations
        .iter()
        .zip(&job.chosen.iteration_wall_ms)
        .map(|(it, &wall_ms)| IterationRecord {
            objective_j: it.objective_j,
            wall_ms,
        })
        .collect();
    file.baselines = job.baselines.as_ref().map(|b| Baselines {
        straight: entry(&b[0]),
        semicircle: entry(&b[1]),
        alternating_straight: entry(&b[2]),
        alternating_semicircle: entry(&b[3]),
    });
    file
}

/// The comparison table `plan` prints.
pub fn table(s: &Scenario, algorithm: Algorithm, job: &Job) -> String {
    use std::fmt::Write;
    let lb = job.lower_bound_j();
    let radiated = s.duration_s * s.transmit_power_w;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<24} {:>14} {:>14} {:>14} {:>11} {:>5} {:>9} {:>10}",
        "plan", "propulsion J", "UAV comp. J", "objective J", "T·Pu J", "iter", "wall ms", "gap"
    );
    let row = |out: &mut String, name: &str, t: &Timed| {
        let e = &t.run.energies;
        let g = gap(e.objective, lb).map_or("-".to_string(), |g| format!("{g:.2e}"));
        let _ = writeln!(
            out,
            "{name:<24} {:>14.6} {:>14.6} {:>14.6} {:>11.4e} {:>5} {:>9.1} {:>10}",
            e.propulsion,
            e.uav_computing,
            e.objective,
            radiated,
            t.run.iterations.len().saturating_sub(1),
            t.wall.as_secs_f64() * 1e3,
            g
        );
    };
    row(&mut out, algorithm.name(), &job.chosen);
    if let Some(baselines) = &job.baselines {
        for o in baselines {
            match &o.result {
                Ok(t) => row(&mut out, o.name, t),
                Err(e) => {
                    let _ = writeln!(out, "{:<24} {e}", o.name);
                }
            }
        }
    }
    match &job.bound {
        Some((Ok(b), wall)) => {
            let _ = writeln!(
                out,
                "{:<24} {:>14} {:>14} {:>14.6} {:>11} {:>5} {:>9.1}   (simple bound {:.6} J)",
                "certified lower bound",
                "",
                "",
                b.lower_bound_j,
                "",
                b.rounds.len(),
                wall.as_secs_f64() * 1e3,
                b.simple_j
            );
        }
        Some((Err(e), _)) => {
            let _ = writeln!(out, "{:<24} failed: {e}", "certified lower bound");
        }
        None => {}
    }
    out
}

/// Fig. 2: trajectories with the users and their bits.
fn trajectories_svg(s: &Scenario, job: &Job, algorithm: Algorithm) -> anyhow::Result<String> {
    let mut series = vec![Series {
        name: algorithm.name(),
        points: points(&job.chosen.run.trajectory),
    }];
    for o in job.baselines.iter().flatten() {
        if let Ok(t) = &o.result {
            series.push(Series {
                name: o.name,
                points: points(&t.run.trajectory),
            });
        }
    }
    let markers = s
        .users
        .iter()
        .map(|u| Marker {
            label: format!("{} {} Mbit", u.name, u.bits / 1e6),
            at: (u.position_m[0], u.position_m[1]),
        })
        .collect();
    plots::render(&Chart {
        title: &format!("{}: trajectories, T = {} s", s.name, s.duration_s),
        x_label: "east (m)",
        y_label: "north (m)",
        series,
        markers,
        equal_axes: true,
    })
}

/// Fig. 4: objective against iteration for the iterative runs.
fn convergence_svg(s: &Scenario, job: &Job, algorithm: Algorithm) -> anyhow::Result<String> {
    let trace = |run: &PlannedRun| -> Vec<(f64, f64)> {
        run.iterations
            .iter()
            .enumerate()
            .map(|(i, it)| (i as f64, it.objective_j))
            .collect()
    };
    let mut series = vec![Series {
        name: algorithm.name(),
        points: trace(&job.chosen.run),
    }];
    for o in job.baselines.iter().flatten() {
        if let (true, Ok(t)) = (o.name.starts_with("alternating"), &o.result) {
            series.push(Series {
                name: o.name,
                points: trace(&t.run),
            });
        }
    }
    plots::render(&Chart {
        title: &format!(
            "{}: objective per iteration, T = {} s",
            s.name, s.duration_s
        ),
        x_label: "iteration",
        y_label: "propulsion + UAV computing (J)",
        series,
        markers: Vec::new(),
        equal_axes: false,
    })
}

fn points(q: &[[f64; 2]]) -> Vec<(f64, f64)> {
    q.iter().map(|p| (p[0], p[1])).collect()
}

/// Loads and validates a scenario file; errors are input errors naming the file.
pub fn load_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let text = io::read_text(path)?;
    Scenario::from_toml(&text)
        .map_err(|e| InputError(e.to_string()))
        .with_context(|| format!("{} is not a usable scenario", path.display()))
}

/// `mavplan plan`.
pub fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let s = load_scenario(&args.scenario)?;
    let bar = spinner();
    let job = run_job(&s, &args.algorithm, &bar)?;
    bar.finish_and_clear();
    let file = plan_file(&s, args.algorithm.algorithm, &job);
    let plan_path = args.out.join("plan.json");
    io::write_atomic(&plan_path, plan::write_plan_json(&file).as_bytes())?;
    io::write_atomic(
        &args.out.join("trajectories.svg"),
        trajectories_svg(&s, &job, args.algorithm.algorithm)?.as_bytes(),
    )?;
    io::write_atomic(
        &args.out.join("convergence.svg"),
        convergence_svg(&s, &job, args.algorithm.algorithm)?.as_bytes(),
    )?;
    print!("{}", table(&s, args.algorithm.algorithm, &job));
    println!(
        "wrote {} (max violation {:.2e}), trajectories.svg, convergence.svg",
        plan_path.display(),
        file.max_violation
    );
    if args.mission {
        let loaded = plan::parse_plan_json(&plan::write_plan_json(&file))
            .context("the plan just written does not read back")?;
        super::mission::export_plan(&loaded, &args.out, &args.export)?;
    }
    Ok(())
}

/// `mavplan sweep`: the paper's Fig. 3 as CSV and SVG.
pub fn run_sweep(args: SweepArgs) -> anyhow::Result<()> {
    let base = load_scenario(&args.scenario)?;
    let bar = ProgressBar::with_draw_target(
        Some(args.duration.len() as u64),
        ProgressDrawTarget::stderr(),
    );
    let mut csv = String::from(
        "duration_s,chosen_j,straight_j,semicircle_j,alternating_straight_j,alternating_semicircle_j,lower_bound_j,gap\n",
    );
    let names = [
        args.algorithm.algorithm.name(),
        "straight",
        "semicircle",
        "alternating_straight",
        "alternating_semicircle",
    ];
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); names.len()];
    for &t in &args.duration {
        let s = base
            .with_duration(t)
            .map_err(|e| InputError(format!("--duration {t}: {e}")))?;
        bar.set_message(format!("T = {t} s"));
        let job = run_job(&s, &args.algorithm, &ProgressBar::hidden())?;
        let mut values = vec![Some(job.chosen.run.energies.objective)];
        for o in job.baselines.iter().flatten() {
            values.push(o.result.as_ref().ok().map(|r| r.run.energies.objective));
        }
        values.resize(names.len(), None);
        let lb = job.lower_bound_j();
        let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.9}"));
        let row: Vec<String> = values.iter().map(|&v| cell(v)).collect();
        csv.push_str(&format!(
            "{t},{},{},{}\n",
            row.join(","),
            cell(lb),
            gap(job.chosen.run.energies.objective, lb)
                .map_or(String::new(), |g| format!("{g:.3e}"))
        ));
        for (line, v) in series.iter_mut().zip(&values) {
            if let Some(v) = v {
                line.push((t, *v));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let svg = plots::render(&Chart {
        title: &format!("{}: energy against the flight time T", base.name),
        x_label: "T (s)",
        y_label: "propulsion + UAV computing (J)",
        series: names
            .iter()
            .zip(series)
            .filter(|(_, p)| !p.is_empty())
            .map(|(name, points)| Series { name, points })
            .collect(),
        markers: Vec::new(),
        equal_axes: false,
    })?;
    io::write_atomic(&args.out.join("sweep.csv"), csv.as_bytes())?;
    io::write_atomic(&args.out.join("sweep.svg"), svg.as_bytes())?;
    print!("{csv}");
    println!("wrote {}", args.out.join("sweep.csv").display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bound_at(lower_bound_j: f64) -> Result<bound::Bound, PlannerError> {
        Ok(bound::Bound {
            lower_bound_j,
            simple_j: 0.0,
            rounds: Vec::new(),
            final_radius_m: 0.0,
            solver_time_s: 0.0,
        })
    }

    fn failed() -> Result<bound::Bound, PlannerError> {
        Err(PlannerError::Solver {
            program: "bound (total)",
            status: "NumericalError".into(),
        })
    }

    #[test]
    fn a_bound_is_redone_only_for_a_better_plan_it_leaves_loose() {
        // The incumbent is already the best plan: nothing to gain.
        assert!(!redo_bound(&bound_at(90.0), 100.0, 100.0));
        // A better plan, but the certificate is tight on it (gap 1e-7).
        assert!(!redo_bound(
            &bound_at(99.99999),
            100.0,
            99.99999 / (1.0 - 1e-7)
        ));
        // A better plan with a loose certificate, or a failed one.
        assert!(redo_bound(&bound_at(90.0), 100.0, 95.0));
        assert!(redo_bound(&failed(), 100.0, 95.0));
    }

    #[test]
    fn of_two_bounds_the_higher_or_the_successful_one_is_kept() {
        let lb = |b: Result<bound::Bound, PlannerError>| b.map(|b| b.lower_bound_j).ok();
        assert_eq!(lb(higher(bound_at(90.0), Some(bound_at(91.0)))), Some(91.0));
        assert_eq!(lb(higher(bound_at(92.0), Some(bound_at(91.0)))), Some(92.0));
        assert_eq!(lb(higher(failed(), Some(bound_at(91.0)))), Some(91.0));
        assert_eq!(lb(higher(bound_at(92.0), Some(failed()))), Some(92.0));
        assert_eq!(lb(higher(bound_at(92.0), None)), Some(92.0));
        assert_eq!(lb(higher(failed(), None)), None);
    }
}
