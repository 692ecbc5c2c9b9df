//! `mavplan plan` and `mavplan sweep`: the edge of the library's plan job
//! ([`crate::planner::job`]). Arguments become a typed [`JobSpec`], the scenario (and an
//! `--init` plan) is read here, the job runs with a `Stopwatch` that timestamps its
//! events and ticks a spinner, and the outputs are written atomically: plan.json, the
//! figures, the printed comparison table, sweep.csv.
//!
//! The table and sweep.csv are formatted here, not in the library: they are this
//! command's reports, and the table's wall times are the edge's own measurements.

use std::convert::Infallible;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::io;
use super::plots::{self, Chart, Marker, Outline, Series};
use super::stopwatch::Stopwatch;
use mavplan::fence::Piece;
use mavplan::plan;
use mavplan::planner::job::{self, Algorithm, Baseline, Init, JobResult, JobSpec, RunId};
use mavplan::planner::{PlannedRun, RunOptions};
use mavplan::scenario::Scenario;

/// `--algorithm`: which algorithm plans the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AlgorithmArg {
    /// SCA over trajectory and allocation together (monotone, to a KKT point).
    Joint,
    /// The paper's Algorithm 1: P2 and P4 in turn.
    Alternating,
}

impl From<AlgorithmArg> for Algorithm {
    fn from(arg: AlgorithmArg) -> Algorithm {
        match arg {
            AlgorithmArg::Joint => Algorithm::Joint,
            AlgorithmArg::Alternating => Algorithm::Alternating,
        }
    }
}

/// `--init`: a named start, or any other value as a plan.json to start from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InitArg {
    /// `straight`.
    Straight,
    /// `semicircle`.
    Semicircle,
    /// A plan.json whose trajectory to start from.
    Plan(PathBuf),
}

impl FromStr for InitArg {
    type Err = Infallible;
    fn from_str(s: &str) -> Result<Self, Infallible> {
        Ok(match s {
            "straight" => InitArg::Straight,
            "semicircle" => InitArg::Semicircle,
            path => InitArg::Plan(PathBuf::from(path)),
        })
    }
}

impl fmt::Display for InitArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitArg::Straight => f.write_str("straight"),
            InitArg::Semicircle => f.write_str("semicircle"),
            InitArg::Plan(path) => write!(f, "{}", path.display()),
        }
    }
}

/// Arguments shared by `plan` and `sweep`: the algorithm and its start.
#[derive(Debug, Clone, clap::Args)]
pub struct AlgorithmArgs {
    /// The algorithm for the plan.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Joint)]
    pub algorithm: AlgorithmArg,
    /// Initial trajectory: `straight`, `semicircle`, or a plan.json whose trajectory to start from.
    #[arg(long, default_value = "straight")]
    pub init: InitArg,
    /// Run the chosen algorithm alone: no baselines, no bound.
    #[arg(long)]
    pub no_baselines: bool,
    /// Limit on (outer) iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
}

impl AlgorithmArgs {
    /// The job these arguments ask for; an `--init` plan file is read and parsed here.
    fn spec(&self) -> anyhow::Result<JobSpec> {
        let init = match &self.init {
            InitArg::Straight => Init::Straight,
            InitArg::Semicircle => Init::Semicircle,
            InitArg::Plan(path) => {
                let text = io::read_text(path)?;
                let loaded = plan::parse_plan_json(&text)
                    .with_context(|| format!("--init {}", path.display()))?;
                Init::Given(loaded.trajectory())
            }
        };
        Ok(JobSpec {
            algorithm: self.algorithm.into(),
            init,
            baselines: !self.no_baselines,
            options: RunOptions {
                max_iterations: self.max_iterations,
            },
        })
    }

    /// What a failed job was: "joint from --init straight".
    fn what(&self) -> String {
        format!(
            "{} from --init {}",
            Algorithm::from(self.algorithm).name(),
            self.init
        )
    }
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

/// A spinner on a terminal (indicatif draws nothing when stderr is not one).
fn spinner() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    // The template is a constant known to parse.
    if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}") {
        bar.set_style(style);
    }
    bar
}

/// The comparison table `plan` prints.
fn table(s: &Scenario, job: &JobResult, watch: &Stopwatch) -> String {
    use std::fmt::Write;
    let lb = job.lower_bound_j();
    let radiated = s.duration_s * s.transmit_power_w;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<24} {:>14} {:>14} {:>14} {:>11} {:>5} {:>9} {:>10}",
        "plan", "propulsion J", "UAV comp. J", "objective J", "T·Pu J", "iter", "wall ms", "gap"
    );
    let row = |out: &mut String, name: &str, run: &PlannedRun, id: RunId| {
        let e = &run.energies;
        // The margin-1 run solves another problem than the bound's: no gap for it.
        let g = lb
            .filter(|_| id != RunId::MarginOne)
            .map_or("-".to_string(), |lb| {
                format!("{:.2e}", job::relative_gap(e.objective, lb))
            });
        let _ = writeln!(
            out,
            "{name:<24} {:>14.6} {:>14.6} {:>14.6} {:>11.4e} {:>5} {:>9.1} {:>10}",
            e.propulsion,
            e.uav_computing,
            e.objective,
            radiated,
            run.objectives_j.len().saturating_sub(1),
            watch.run(id).wall.as_secs_f64() * 1e3,
            g
        );
    };
    row(&mut out, job.algorithm.name(), &job.chosen, job.chosen_run);
    let zone_free = job.zone_free.iter().map(|r| Baseline {
        run: RunId::ZoneFree,
        result: r.clone(),
    });
    for b in job
        .baselines
        .iter()
        .flatten()
        .chain(&job.starts)
        .cloned()
        .chain(zone_free)
    {
        let name = run_name(job, b.run);
        match &b.result {
            Ok(run) => row(&mut out, &name, run, b.run),
            Err(e) => {
                let _ = writeln!(out, "{name:<24} {e}");
            }
        }
    }
    if let Some(Ok(free)) = &job.zone_free {
        let _ = writeln!(
            out,
            "zones' price: {:.6} J over the zone-free plan's {:.6} J (the bound is the zone-free problem's)",
            job.chosen.energies.objective - free.energies.objective,
            free.energies.objective
        );
    }
    match &job.bound {
        Some(Ok(b)) => {
            let _ = writeln!(
                out,
                "{:<24} {:>14} {:>14} {:>14.6} {:>11} {:>5} {:>9.1}   (simple bound {:.6} J)",
                "certified lower bound",
                "",
                "",
                b.lower_bound_j,
                "",
                b.rounds.len(),
                watch.bound.as_secs_f64() * 1e3,
                b.simple_j
            );
        }
        Some(Err(e)) => {
            let _ = writeln!(out, "{:<24} failed: {e}", "certified lower bound");
        }
        None => {}
    }
    if let (Some(one), Some(cost_j)) = (&job.margin_one, job.margin_cost_j()) {
        row(&mut out, RunId::MarginOne.name(), one, RunId::MarginOne);
        let _ = writeln!(
            out,
            "{:<24} {:>14} {:>14} {:>14.6}   ({:.2}% of the margin-1 objective)",
            "margin cost",
            "",
            "",
            cost_j,
            100.0 * cost_j / one.energies.objective
        );
    }
    out
}

/// A run's name in the table and the figures: a detour's says which side of which zone.
fn run_name(job: &JobResult, run: RunId) -> String {
    match run {
        RunId::JointDetour(i) => format!("joint, {}", job.detour_labels[i]),
        _ => run.name().to_string(),
    }
}

/// Fig. 2: trajectories with the users and their bits. A run that coincides with one
/// already drawn (the same trajectory and energies, as the chosen plan and the start it
/// came from) is not drawn again: the first's label names it, "joint (= joint_loop)".
fn trajectories_svg(s: &Scenario, job: &JobResult) -> anyhow::Result<String> {
    let mut runs: Vec<(String, Vec<String>, &PlannedRun)> =
        vec![(job.algorithm.name().to_string(), vec![], &job.chosen)];
    for b in job.baselines.iter().flatten().chain(&job.starts) {
        if let Ok(run) = &b.result {
            let same = runs
                .iter_mut()
                .find(|(_, _, r)| r.trajectory == run.trajectory && r.energies == run.energies);
            match same {
                Some((_, also, _)) => also.push(run_name(job, b.run)),
                None => runs.push((run_name(job, b.run), vec![], run)),
            }
        }
    }
    let series = runs
        .into_iter()
        .map(|(name, also, run)| Series {
            name: if also.is_empty() {
                name.into()
            } else {
                format!("{name} (= {})", also.join(", ")).into()
            },
            points: points(&run.trajectory),
        })
        .collect();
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
        outlines: fence_outlines(s),
        equal_axes: true,
    })
}

/// The scenario's keep-out zones (filled) and area (outlined) for Fig. 2.
fn fence_outlines(s: &Scenario) -> Vec<Outline> {
    let ring = |piece: &Piece| -> Vec<(f64, f64)> {
        match piece {
            Piece::Circle { center_m, radius_m } => (0..96)
                .map(|i| {
                    let t = 2.0 * std::f64::consts::PI * f64::from(i) / 96.0;
                    (
                        center_m[0] + radius_m * t.cos(),
                        center_m[1] + radius_m * t.sin(),
                    )
                })
                .collect(),
            Piece::Convex(v) => v.iter().map(|p| (p[0], p[1])).collect(),
        }
    };
    let zones = s.fence.zones.iter().map(|z| Outline {
        label: z.label.trim_start_matches("keep_out ").to_string(),
        points: ring(&z.outline),
        filled: true,
    });
    let area = s.fence.area.iter().map(|v| Outline {
        label: "area".into(),
        points: v.iter().map(|p| (p[0], p[1])).collect(),
        filled: false,
    });
    zones.chain(area).collect()
}

/// Fig. 4: objective against iteration for the iterative runs.
fn convergence_svg(s: &Scenario, job: &JobResult) -> anyhow::Result<String> {
    let trace = |run: &PlannedRun| -> Vec<(f64, f64)> {
        run.objectives_j
            .iter()
            .enumerate()
            .map(|(i, &j)| (i as f64, j))
            .collect()
    };
    let mut series = vec![Series {
        name: job.algorithm.name().into(),
        points: trace(&job.chosen),
    }];
    for b in job.baselines.iter().flatten().chain(&job.starts) {
        let iterative = !matches!(b.run, RunId::Straight | RunId::Semicircle);
        if let (true, Ok(run)) = (iterative, &b.result) {
            series.push(Series {
                name: b.run.name().into(),
                points: trace(run),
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
        outlines: Vec::new(),
        equal_axes: false,
    })
}

fn points(q: &[[f64; 2]]) -> Vec<(f64, f64)> {
    q.iter().map(|p| (p[0], p[1])).collect()
}

/// Loads and validates a scenario file; errors name the file.
pub fn load_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let text = io::read_text(path)?;
    Scenario::from_toml(&text)
        .with_context(|| format!("{} is not a usable scenario", path.display()))
}

/// `mavplan plan`.
///
/// Fails when the scenario or `--init` file cannot be used, the chosen algorithm fails,
/// or an output cannot be written.
pub fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let s = load_scenario(&args.scenario)?;
    let spec = args.algorithm.spec()?;
    let bar = spinner();
    let mut watch = Stopwatch::new(&bar, spec.algorithm);
    let job = job::run(&s, &spec, &mut watch).with_context(|| args.algorithm.what())?;
    bar.finish_and_clear();
    s.airframe
        .check_battery_plan(job.chosen.energies.objective, s.max_speed_mps)
        .context("the plan does not fit the battery: nothing written")?;
    let file = job.plan_file(&s, &watch.run(job.chosen_run).iteration_ms);
    let plan_path = args.out.join("plan.json");
    io::write_atomic(&plan_path, plan::write_plan_json(&file).as_bytes())?;
    io::write_atomic(
        &args.out.join("trajectories.svg"),
        trajectories_svg(&s, &job)?.as_bytes(),
    )?;
    io::write_atomic(
        &args.out.join("convergence.svg"),
        convergence_svg(&s, &job)?.as_bytes(),
    )?;
    super::print(format_args!("{}", table(&s, &job, &watch)))?;
    outln!(
        "wrote {} (max violation {:.2e}), trajectories.svg, convergence.svg",
        plan_path.display(),
        file.max_violation
    )?;
    if args.mission {
        let loaded = plan::parse_plan_json(&plan::write_plan_json(&file))
            .context("the plan just written does not read back")?;
        super::mission::export_plan(&loaded, &args.out, &args.export)?;
    }
    Ok(())
}

/// `mavplan sweep`: the paper's Fig. 3 as CSV and SVG.
///
/// Fails when the scenario cannot be used at one of the durations (all are checked before
/// the first is planned), its job fails, or an output cannot be written.
pub fn run_sweep(args: SweepArgs) -> anyhow::Result<()> {
    let base = load_scenario(&args.scenario)?;
    let spec = args.algorithm.spec()?;
    let bar = ProgressBar::with_draw_target(
        Some(args.duration.len() as u64),
        ProgressDrawTarget::stderr(),
    );
    let mut csv = String::from(
        "duration_s,chosen_j,straight_j,semicircle_j,alternating_straight_j,alternating_semicircle_j,lower_bound_j,gap\n",
    );
    let names: Vec<&str> = std::iter::once(spec.algorithm.name())
        .chain(RunId::BASELINES.map(RunId::name))
        .collect();
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); names.len()];
    // Every duration is checked before the first is planned: a bad one is known at once.
    let scenarios = args
        .duration
        .iter()
        .map(|&t| {
            base.with_duration(t)
                .map(|s| (t, s))
                .with_context(|| format!("--duration {t}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (t, s) in scenarios {
        bar.set_message(format!("T = {t} s"));
        let job = job::run(&s, &spec, &mut ()).with_context(|| args.algorithm.what())?;
        let mut values = vec![Some(job.chosen.energies.objective)];
        for b in job.baselines.iter().flatten() {
            values.push(b.result.as_ref().ok().map(|r| r.energies.objective));
        }
        values.resize(names.len(), None);
        let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.9}"));
        let row: Vec<String> = values.iter().map(|&v| cell(v)).collect();
        csv.push_str(&format!(
            "{t},{},{},{}\n",
            row.join(","),
            cell(job.lower_bound_j()),
            job.gap().map_or(String::new(), |g| format!("{g:.3e}"))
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
            .map(|(name, points)| Series {
                name: (*name).into(),
                points,
            })
            .collect(),
        markers: Vec::new(),
        outlines: Vec::new(),
        equal_axes: false,
    })?;
    io::write_atomic(&args.out.join("sweep.csv"), csv.as_bytes())?;
    io::write_atomic(&args.out.join("sweep.svg"), svg.as_bytes())?;
    super::print(format_args!("{csv}"))?;
    outln!("wrote {}", args.out.join("sweep.csv").display())?;
    Ok(())
}
