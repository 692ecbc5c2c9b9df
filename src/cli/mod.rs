//! The command line, the binary's modules: clap arguments parsed once into typed values,
//! file I/O, terminal output and progress, tracing set-up, and [`exit`], the one place that
//! maps errors to exit codes.
//!
//! Owns every file and terminal interaction of the tool; the library it calls stays pure.
//! Errors are `anyhow` with context here and only here. Everything printed to stdout goes
//! through [`print`] (`outln!`), so a closed stdout ends the command quietly.

use clap::{Parser, Subcommand};
use mavplan::geo::Geodetic;

/// `println!` through [`print`]: returns a failure to write, for `?`.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::print(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub mod check;
pub mod exit;
pub mod fly;
mod fly_fence;
pub mod io;
pub mod keys;
pub mod link;
pub mod mission;
pub mod mock;
pub mod plan;
pub mod plots;
pub mod signing;
mod stopwatch;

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
    /// Fly a plan on time: the mission paced by speed commands (or open loop, or the plan
    /// streamed as setpoints with --follow), recorded in --out.
    Fly(fly::FlyArgs),
    /// Run a mock autopilot on UDP (ArduCopter behaviour; --px4 for PX4's).
    Mock(mock::MockArgs),
    /// MAVLink 2 message signing: give a vehicle our key.
    #[command(subcommand)]
    Signing(signing::SigningCommand),
}

/// Runs one parsed command line.
///
/// Fails as the command does; [`exit`] turns the error into the exit code.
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
        Command::Fly(args) => fly::run(args),
        Command::Mock(args) => mock::mock(args),
        Command::Signing(command) => signing::run(command),
    }
}

/// Parses `LAT,LON,ALT` (degrees, degrees, metres) for `--origin` and `--home`: the
/// numbers as written, finite, latitude within ±90 and longitude within ±180.
fn parse_geodetic(text: &str) -> Result<Geodetic, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [lat, lon, alt] = parts.as_slice() else {
        return Err(format!("{text:?}: expected LAT,LON,ALT (three numbers)"));
    };
    let number = |s: &str, name: &str| {
        parse_number(s, |_| true, "a number").map_err(|e| format!("{name} {e}"))
    };
    let point = Geodetic {
        lat_deg: number(lat, "latitude")?,
        lon_deg: number(lon, "longitude")?,
        alt_m: number(alt, "altitude")?,
    };
    if point.lat_deg.abs() > 90.0 || point.lon_deg.abs() > 180.0 {
        return Err(format!(
            "{text:?}: latitude within ±90 and longitude within ±180"
        ));
    }
    Ok(point)
}

/// Parses a finite number for which `ok` holds; the error names the text and `expected`.
fn parse_number(text: &str, ok: impl Fn(f64) -> bool, expected: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && ok(v) => Ok(v),
        _ => Err(format!("{text:?} is not {expected}")),
    }
}

/// Parses a finite number > 0 (an argument's value parser).
fn parse_positive(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v > 0.0, "a number > 0")
}

/// Parses a finite number ≥ 0 (an argument's value parser).
fn parse_non_negative(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v >= 0.0, "a number ≥ 0")
}

/// Writes `args` to stdout and flushes it. A closed stdout (`mavplan … | head -1`) is
/// [`exit::StdoutClosed`], which ends the command quietly with exit code 0.
/// Fails with that, or with the write error when stdout fails otherwise.
pub fn print(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => exit::StdoutClosed.into(),
            _ => anyhow::Error::new(e).context("cannot write to stdout"),
        })
}

/// Sets up tracing on stderr: warnings by default, more with `-v`; RUST_LOG overrides.
pub fn init_tracing(verbose: u8) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_values_parse_as_written_and_name_what_is_wrong() {
        let o = parse_geodetic(" 51.80934, -0.37259 ,128").unwrap();
        assert_eq!((o.lat_deg, o.lon_deg, o.alt_m), (51.80934, -0.37259, 128.0));
        let sitl = parse_geodetic("-35.36326104,149.16523,584").unwrap();
        assert_eq!(sitl.lat_deg, -35.36326104, "no rounding to degE7 here");
        assert!(parse_geodetic("51.8,-0.37")
            .unwrap_err()
            .contains("LAT,LON,ALT (three numbers)"));
        assert!(parse_geodetic("north,-0.37,1")
            .unwrap_err()
            .contains("latitude"));
        assert!(parse_geodetic("1,2,inf").unwrap_err().contains("altitude"));
        assert!(parse_geodetic("95,0,0").unwrap_err().contains("±90"));
        assert!(parse_geodetic("0,180.5,0").unwrap_err().contains("±180"));
    }
}
