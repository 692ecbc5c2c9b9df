//! `mavplan mission PLAN.json --out DIR` and `mavplan convert IN OUT`: the converter's
//! edge. Reads the plan, runs [`crate::convert`], writes the four mission files atomically
//! and prints the fidelity figures; converts between mission formats by extension.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::{io, InputError};
use crate::convert::{self, resample::Tolerances, EndAction, Input, Options};
use crate::formats::{self, geojson, mission_json, Document};
use crate::geo::{Geodetic, LocalFrame};
use crate::mission::Autopilot;
use crate::plan::{self, LoadedPlan};

/// The converter's settings as flags (shared by `mission` and `plan --mission`).
#[derive(Debug, Clone, clap::Args)]
pub struct ConvertFlags {
    /// Geo-reference for a plan whose scenario has no `[origin]`: latitude and longitude in
    /// degrees, ground altitude in metres above mean sea level. Overrides the plan's.
    #[arg(long, value_name = "LAT,LON,ALT", value_parser = parse_origin, allow_hyphen_values = true)]
    pub origin: Option<Geodetic>,
    /// Whose mission conventions: ardupilot (home at seq 0) or px4 (no home item).
    #[arg(long, default_value = "ardupilot")]
    pub autopilot: Autopilot,
    /// After the last waypoint: rtl, land or loiter.
    #[arg(long, default_value = "loiter")]
    pub end: EndAction,
    /// Largest distance of a planned point from the mission's straight legs, metres.
    #[arg(long, default_value_t = 0.5)]
    pub max_deviation_m: f64,
    /// Largest spread of planned speeds within one leg, m/s.
    #[arg(long, default_value_t = 0.5)]
    pub max_speed_step_mps: f64,
    /// Slower than this the plan dwells: waypoint hold times stand for it, m/s.
    #[arg(long, default_value_t = 0.3)]
    pub min_speed_mps: f64,
    /// Most mission items (PX4 holds 500; ArduPilot boards about 700). The limit wins over
    /// the tolerances, and the achieved deviation is reported.
    #[arg(long, default_value_t = 500)]
    pub max_items: usize,
    /// Start at q0 from rest instead of adding a run-up that passes q0 at speed.
    #[arg(long)]
    pub no_run_up: bool,
}

fn parse_origin(text: &str) -> Result<Geodetic, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [lat, lon, alt] = parts.as_slice() else {
        return Err(format!("{text:?}: expected LAT,LON,ALT (three numbers)"));
    };
    let number = |s: &str, name: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{name} {s:?} is not a number"))
    };
    let origin = Geodetic {
        lat_deg: number(lat, "latitude")?,
        lon_deg: number(lon, "longitude")?,
        alt_m: number(alt, "altitude")?,
    };
    if origin.lat_deg.abs() > 90.0 || origin.lon_deg.abs() > 180.0 {
        return Err(format!(
            "{text:?}: latitude within ±90 and longitude within ±180"
        ));
    }
    Ok(origin)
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
pub fn run_mission(args: MissionArgs) -> anyhow::Result<()> {
    let text = io::read_text(&args.plan)?;
    let loaded = plan::parse_plan_json(&text)
        .map_err(|e| InputError(e.to_string()))
        .with_context(|| format!("{} is not a usable plan.json", args.plan.display()))?;
    export_plan(&loaded, &args.out, &args.flags)
}

/// Converts a plan into a mission and writes the four mission files into `out_dir`
/// (`mavplan plan … --mission` calls this), printing the fidelity figures and warnings.
pub fn export_plan(
    loaded: &LoadedPlan,
    out_dir: &Path,
    flags: &ConvertFlags,
) -> anyhow::Result<()> {
    let origin = flags
        .origin
        .or_else(|| {
            loaded.scenario.origin.map(|o| Geodetic {
                lat_deg: o.lat_deg,
                lon_deg: o.lon_deg,
                alt_m: o.alt_m,
            })
        })
        .ok_or_else(|| {
            InputError("the plan's scenario has no [origin]: pass --origin LAT,LON,ALT".into())
        })?;
    let options = flags.options();
    let trajectory = &loaded.file.trajectory;
    let input = Input {
        trajectory,
        altitude_m: loaded.scenario.altitude_m,
        origin,
    };
    let converted = convert::convert(&input, &options).map_err(|e| InputError(e.to_string()))?;
    let doc = Document {
        mission: converted.mission.clone(),
        autopilot: converted.autopilot,
        home: Some(converted.home),
    };
    let frame = LocalFrame::new(origin);
    let at = |x: f64, y: f64| frame.to_geodetic([x, y, loaded.scenario.altitude_m]);
    let track: Vec<geojson::TrackPoint> = trajectory
        .iter()
        .map(|p| {
            let g = at(p.x_m, p.y_m);
            geojson::TrackPoint {
                t_s: p.t_s,
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
            }
        })
        .collect();
    let users: Vec<geojson::Site> = loaded
        .scenario
        .users
        .iter()
        .map(|u| {
            let g = at(u.position_m[0], u.position_m[1]);
            geojson::Site {
                name: u.name.clone(),
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                bits: u.bits,
            }
        })
        .collect();
    let r = &converted.report;
    let file = mission_json::MissionFile {
        mission: converted.mission.clone(),
        fidelity: Some(mission_json::Fidelity {
            vehicle: "ArduCopter SITL, kinematic model (mavplan convert::fidelity)".into(),
            max_position_error_m: r.errors.max_position_m,
            rms_position_error_m: r.errors.rms_position_m,
            arrival_error_s: r.errors.arrival_s,
            path_deviation_m: r.path_deviation_m,
            run_up_m: r.run_up_m,
            warnings: r.warnings.clone(),
        }),
        options: Some(mission_json::Options {
            autopilot: converted.autopilot,
            home: (converted.autopilot == Autopilot::Px4).then_some(converted.home),
            converter: Some(mission_json::ConverterOptions {
                origin: mission_json::OriginDeg {
                    lat_deg: origin.lat_deg,
                    lon_deg: origin.lon_deg,
                    alt_m: origin.alt_m,
                },
                altitude_m: loaded.scenario.altitude_m,
                end: options.end.name().into(),
                max_deviation_m: options.tolerances.max_deviation_m,
                max_speed_step_mps: options.tolerances.max_speed_step_mps,
                min_speed_mps: options.tolerances.min_speed_mps,
                max_items: options.max_items,
                run_up: options.run_up,
            }),
        }),
    };
    let outputs = [
        (
            "mission.waypoints",
            formats::export_document("waypoints", &doc)?,
        ),
        ("mission.plan", formats::export_document("plan", &doc)?),
        (
            "mission.geojson",
            geojson::write(&geojson::Layers {
                trajectory: &track,
                altitude_m: loaded.scenario.altitude_m,
                users: &users,
                mission: &converted.mission,
            }),
        ),
        ("mission.json", mission_json::write(&file)),
    ];
    for (name, text) in &outputs {
        io::write_atomic(&out_dir.join(name), text.as_bytes())?;
    }
    println!(
        "mission: {} items ({} waypoints, {}), written to {}",
        converted.mission.len(),
        r.waypoints,
        converted.autopilot.name(),
        out_dir.display()
    );
    println!(
        "fidelity (ArduCopter kinematic replay): max position error {:.2} m at t = {:.1} s, rms {:.2} m, arrival at qF {:+.2} s, legs within {:.2} m of the path{}",
        r.errors.max_position_m,
        r.errors.max_position_at_s,
        r.errors.rms_position_m,
        r.errors.arrival_s,
        r.path_deviation_m,
        if r.run_up_m > 0.0 {
            format!(", run-up {:.1} m before q0", r.run_up_m)
        } else {
            String::new()
        }
    );
    // The figures (stdout) before the warnings (stderr), also when both go to one pipe.
    std::io::Write::flush(&mut std::io::stdout()).context("cannot write to stdout")?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// Runs `mavplan convert`.
pub fn run_convert(args: ConvertArgs) -> anyhow::Result<()> {
    let text = io::read_text(&args.input)?;
    let doc = formats::import_document(&io::extension(&args.input), &text, args.autopilot)
        .map_err(|e| InputError(e.to_string()))
        .with_context(|| format!("cannot read {}", args.input.display()))?;
    let out = formats::export_document(&io::extension(&args.output), &doc)
        .map_err(|e| InputError(e.to_string()))
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    io::write_atomic(&args.output, out.as_bytes())?;
    println!(
        "{} → {}: {} items ({})",
        args.input.display(),
        args.output.display(),
        doc.mission.len(),
        doc.autopilot.name()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_flag_parses_and_names_what_is_wrong() {
        let o = parse_origin("51.80934,-0.37259,128").unwrap();
        assert_eq!((o.lat_deg, o.lon_deg, o.alt_m), (51.80934, -0.37259, 128.0));
        assert!(parse_origin("51.8,-0.37")
            .unwrap_err()
            .contains("three numbers"));
        assert!(parse_origin("north,-0.37,1")
            .unwrap_err()
            .contains("latitude"));
        assert!(parse_origin("95,0,0").unwrap_err().contains("±90"));
    }
}
