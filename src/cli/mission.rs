//! `mavplan mission PLAN.json --out DIR` and `mavplan convert IN OUT`: the converter's
//! edge. Reads the plan, has [`mavplan::convert::export`] spell the mission as every
//! mission file, writes the four files atomically and prints the fidelity figures;
//! converts between mission formats by extension.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::{io, parse_geodetic, parse_non_negative, parse_positive};
use mavplan::convert::{self, resample::Tolerances, ConvertError, EndAction, Options};
use mavplan::formats::{self, Format};
use mavplan::geo::Geodetic;
use mavplan::geofence::Zones;
use mavplan::mission::Autopilot;
use mavplan::plan::{self, LoadedPlan};

/// The converter's settings as flags (shared by `mission` and `plan --mission`).
#[derive(Debug, Clone, clap::Args)]
pub struct ConvertFlags {
    /// Geo-reference for a plan whose scenario has no `[origin]`: latitude and longitude in
    /// degrees, ground altitude in metres above mean sea level. Overrides the plan's.
    #[arg(long, value_name = "LAT,LON,ALT", value_parser = parse_geodetic, allow_hyphen_values = true)]
    pub origin: Option<Geodetic>,
    /// Whose mission conventions: ardupilot (home at seq 0) or px4 (no home item).
    #[arg(long, default_value = "ardupilot")]
    pub autopilot: Autopilot,
    /// After the last waypoint: rtl, land or loiter.
    #[arg(long, default_value = "loiter")]
    pub end: EndAction,
    /// Largest distance of a planned point from the mission's straight legs, metres.
    #[arg(long, default_value_t = 0.5, value_parser = parse_positive)]
    pub max_deviation_m: f64,
    /// Largest spread of planned speeds within one leg, m/s.
    #[arg(long, default_value_t = 0.5, value_parser = parse_positive)]
    pub max_speed_step_mps: f64,
    /// Slower than this the plan dwells: waypoint hold times stand for it, m/s.
    #[arg(long, default_value_t = 0.3, value_parser = parse_non_negative)]
    pub min_speed_mps: f64,
    /// Most mission items (PX4 holds 500; ArduPilot boards about 700). The limit wins over
    /// the tolerances, and the achieved deviation is reported.
    #[arg(long, default_value_t = 500)]
    pub max_items: usize,
    /// Start at q0 from rest instead of adding a run-up that passes q0 at speed.
    #[arg(long)]
    pub no_run_up: bool,
}

impl ConvertFlags {
    fn options(&self) -> Options {
        Options {
            autopilot: self.autopilot,
            end: self.end,
            tolerances: Tolerances {
                max_deviation_m: self.max_deviation_m,
                max_speed_step_mps: self.max_speed_step_mps,
                min_speed_mps: self.min_speed_mps,
            },
            max_items: self.max_items,
            run_up: !self.no_run_up,
            ..Options::default()
        }
    }
}

/// Arguments of `mavplan mission`.
#[derive(Debug, clap::Args)]
pub struct MissionArgs {
    /// A plan.json written by `mavplan plan`.
    pub plan: PathBuf,
    /// Folder for mission.waypoints, mission.plan, mission.geojson and mission.json.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub flags: ConvertFlags,
}

/// Arguments of `mavplan convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Mission file to read: .waypoints, .plan or mission .json.
    pub input: PathBuf,
    /// Mission file to write, format by extension: .waypoints, .plan or .json.
    pub output: PathBuf,
    /// Read the input as this autopilot's mission (a .waypoints file names none: its home
    /// row stays item 0 for ardupilot and is set apart for px4; a .plan says so itself).
    #[arg(long)]
    pub autopilot: Option<Autopilot>,
}

/// Runs `mavplan mission`.
///
/// Fails when the plan cannot be read or converted, or a file cannot be written.
pub fn run_mission(args: MissionArgs) -> anyhow::Result<()> {
    let text = io::read_text(&args.plan)?;
    let loaded = plan::parse_plan_json(&text)
        .with_context(|| format!("{} is not a usable plan.json", args.plan.display()))?;
    export_plan(&loaded, &args.out, &args.flags)
}

/// Converts a plan into a mission and writes the four mission files into `out_dir`
/// (`mavplan plan … --mission` calls this), printing the fidelity figures and warnings.
///
/// Fails when the plan has no origin (and none is given), cannot be converted, or a file
/// cannot be written.
pub fn export_plan(
    loaded: &LoadedPlan,
    out_dir: &Path,
    flags: &ConvertFlags,
) -> anyhow::Result<()> {
    let exported = convert::export(loaded, flags.origin, &flags.options()).map_err(|err| {
        // The library speaks of settings; the user set them as flags.
        let flag = match err {
            ConvertError::NoOrigin
                if !loaded.scenario.file().keep_out.is_empty()
                    || loaded.scenario.file().area.is_some()
                    || !loaded.scenario.rally.is_empty() =>
            {
                "the mission and the scenario's fence and rally points need --origin LAT,LON,ALT"
            }
            ConvertError::NoOrigin => "the mission needs --origin LAT,LON,ALT",
            ConvertError::MaxItemsTooSmall { .. } => "--max-items",
            _ => return anyhow::Error::new(err),
        };
        anyhow::Error::new(err).context(flag)
    })?;
    for (name, text) in [
        ("mission.waypoints", &exported.waypoints),
        ("mission.plan", &exported.qgc_plan),
        ("mission.geojson", &exported.geojson),
        ("mission.json", &exported.mission_json),
    ] {
        io::write_atomic(&out_dir.join(name), text.as_bytes())?;
    }
    for path in write_side_files(&out_dir.join("mission.waypoints"), &exported.zones)? {
        outln!(
            "{} written (Mission Planner's fence or rally file)",
            path.display()
        )?;
    }
    let converted = &exported.converted;
    let r = &converted.report;
    outln!(
        "mission: {} items ({} waypoints, {}), written to {}",
        converted.mission.len(),
        r.waypoints,
        converted.autopilot.name(),
        out_dir.display()
    )?;
    // Printed (and flushed) before the warnings go to stderr, also when both share a pipe.
    outln!(
        "fidelity (ArduCopter kinematic replay): max deviation {:.2} m at t = {:.1} s, rms {:.2} m, flown path within {:.2} m, arrival within 2 m of qF {:+.2} s, legs within {:.2} m of the path{}",
        r.figures.max_deviation_m,
        r.figures.max_deviation_at_s,
        r.figures.rms_deviation_m,
        r.figures.path_deviation_m,
        r.figures.arrival_error_s.unwrap_or(0.0),
        r.path_deviation_m,
        if r.run_up_m > 0.0 {
            format!(", run-up {:.1} m before q0", r.run_up_m)
        } else {
            String::new()
        }
    )?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// Runs `mavplan convert`.
///
/// Fails when either extension names no format, the input cannot be read or parsed, or
/// the output cannot be written.
pub fn run_convert(args: ConvertArgs) -> anyhow::Result<()> {
    let from = Format::of_path(&args.input)
        .with_context(|| format!("cannot read {}", args.input.display()))?;
    let to = Format::of_path(&args.output)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    let text = io::read_text(&args.input)?;
    let mut doc = formats::import_document(from, &text, args.autopilot)
        .with_context(|| format!("cannot read {}", args.input.display()))?;
    // A .plan carries its fence and rally points; the other formats have them beside.
    if from != Format::QgcPlan {
        doc.zones = read_side_files(&args.input)?;
    }
    io::write_atomic(&args.output, formats::export_document(to, &doc).as_bytes())?;
    if to != Format::QgcPlan {
        write_side_files(&args.output, &doc.zones)?;
    }
    let z = &doc.zones;
    outln!(
        "{} → {}: {} items ({}), fence: {} polygons, {} circles{}, {} rally points",
        args.input.display(),
        args.output.display(),
        doc.mission.len(),
        doc.autopilot.name(),
        z.fence.polygons.len(),
        z.fence.circles.len(),
        if z.fence.return_point.is_some() {
            " and a return point"
        } else {
            ""
        },
        z.rally.len()
    )?;
    Ok(())
}

/// The fence and rally points in the files beside `mission` (`NAME.fence.waypoints`,
/// `NAME.rally.waypoints`), where they exist.
///
/// Fails when one exists but cannot be read or spells no fence or rally points.
pub fn read_side_files(mission: &Path) -> anyhow::Result<Zones> {
    let (fence, rally) = formats::side_paths(mission);
    let read = |p: &Path| -> anyhow::Result<Option<String>> {
        if p.exists() {
            Ok(Some(io::read_text(p)?))
        } else {
            Ok(None)
        }
    };
    let (fence_text, rally_text) = (read(&fence)?, read(&rally)?);
    formats::read_side_files(fence_text.as_deref(), rally_text.as_deref()).with_context(|| {
        format!(
            "cannot read the fence and rally files {} and {}",
            fence.display(),
            rally.display()
        )
    })
}

/// Writes the fence and rally files beside `mission` for what `zones` holds (nothing
/// for an empty part), and says which it wrote.
///
/// Fails when a file cannot be written.
pub(super) fn write_side_files(mission: &Path, zones: &Zones) -> anyhow::Result<Vec<PathBuf>> {
    let (fence_path, rally_path) = formats::side_paths(mission);
    let (fence, rally) = formats::side_files(zones)?;
    let mut written = Vec::new();
    for (path, text) in [(fence_path, fence), (rally_path, rally)] {
        if let Some(text) = text {
            io::write_atomic(&path, text.as_bytes())?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_flags_name_what_is_wrong() {
        assert_eq!(parse_positive("0.25"), Ok(0.25));
        assert!(parse_positive("0").unwrap_err().contains("> 0"));
        assert!(parse_positive("NaN").unwrap_err().contains("> 0"));
        assert_eq!(parse_non_negative("0"), Ok(0.0));
        assert!(parse_non_negative("-0.1").unwrap_err().contains("≥ 0"));
    }
}
