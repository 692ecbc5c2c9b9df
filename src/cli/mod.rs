//! The command line: clap arguments, file I/O, terminal progress and tracing set-up.
//!
//! Owns every file and terminal interaction of the tool; the library modules it calls stay
//! pure. Errors are `anyhow` with context here and only here, printed with `{:#}`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod check;
pub mod io;
pub mod link;
pub mod mission;
pub mod plan;
pub mod plots;

/// Plan energy-minimal UAV edge-computing missions and hand them to autopilots.
#[derive(Debug, Parser)]
#[command(name = "mavplan", version, about)]
pub struct Cli {
    /// More log output (-v info, -vv debug); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan a scenario: the chosen algorithm, the paper's baselines and a certified bound.
    Plan(plan::PlanArgs),
    /// Plan a scenario for several durations T: the paper's Fig. 3 as CSV and SVG.
    Sweep(plan::SweepArgs),
    /// Check a plan.json against every constraint C1–C8 and print its energies.
    Check(check::CheckArgs),
    /// Convert a plan.json into mission.waypoints, .plan, .geojson and .json, replayed.
    Mission(mission::MissionArgs),
    /// Convert a mission file between .waypoints, .plan and .json (by extension).
    Convert(mission::ConvertArgs),
    /// Upload a mission file to a vehicle, then download it back and compare.
    Upload(link::UploadArgs),
    /// Download the vehicle's mission to a file.
    Download(link::DownloadArgs),
    /// Clear the vehicle's mission.
    Clear(link::ClearArgs),
    /// Make a mission item the vehicle's current one.
    SetCurrent(link::SetCurrentArgs),
    /// Run a mock autopilot on UDP (ArduCopter behaviour; --px4 for PX4's).
    Mock(link::MockArgs),
}

/// Exit code for bad input (scenario, mission file, arguments).
pub const EXIT_INPUT: u8 = 2;
/// Exit code for a failure of the work itself (solver, link, vehicle).
pub const EXIT_FAILURE: u8 = 1;

/// Entry point of the binary: parses arguments, sets up logging, runs, maps errors.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing(cli.verbose);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(exit_code(&err))
        }
    }
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Plan(args) => plan::run_plan(args),
        Command::Sweep(args) => plan::run_sweep(args),
        Command::Check(args) => check::run(args),
        Command::Mission(args) => mission::run_mission(args),
        Command::Convert(args) => mission::run_convert(args),
        Command::Upload(args) => link::upload(args),
        Command::Download(args) => link::download(args),
        Command::Clear(args) => link::clear(args),
        Command::SetCurrent(args) => link::set_current(args),
        Command::Mock(args) => link::mock(args),
    }
}

/// Input errors (anything that is the user's file or argument) exit with [`EXIT_INPUT`].
fn exit_code(err: &anyhow::Error) -> u8 {
    // Bridge until the edge's typed exit codes land: the library's input errors.
    let input = |e: &(dyn std::error::Error + 'static)| {
        e.is::<InputError>()
            || e.is::<crate::scenario::ScenarioError>()
            || e.is::<crate::plan::PlanError>()
            || e.is::<crate::planner::job::StartError>()
    };
    if err.chain().any(input) {
        EXIT_INPUT
    } else {
        EXIT_FAILURE
    }
}

/// Marks an error as the user's input being wrong, for the exit code.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn init_tracing(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}
