//! Every mission text for a plan: the converted mission as `.waypoints`, `.plan` and
//! mission.json (with the replay's figures and the converter's settings), and the GeoJSON
//! map of the planned trajectory, the users and the mission.
//!
//! Owns what those files carry beyond the items: the map layers in WGS-84, mission.json's
//! `fidelity` and `options` sections, and the name of the vehicle model replayed. Must not:
//! write files or print (the command line does both).

use crate::formats::{self, geojson, mission_json, Document, Format};
use crate::geo::{Geodetic, LocalFrame};
use crate::geofence::Zones;
use crate::mission::Autopilot;
use crate::plan::LoadedPlan;
use crate::system::Timed;

use super::{convert, ConvertError, Converted, Input, Options};

/// The vehicle model mission.json names beside the replay's figures.
pub const VEHICLE_MODEL: &str = "ArduCopter SITL, kinematic model (mavplan convert::fidelity)";

/// A plan's converted mission and its four files' texts.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The mission, whose conventions, home, and the replay's report.
    pub converted: Converted,
    /// mission.waypoints (QGC WPL 110).
    pub waypoints: String,
    /// mission.plan (QGroundControl).
    pub qgc_plan: String,
    /// mission.geojson: trajectory, users and mission on a map.
    pub geojson: String,
    /// mission.json with the `fidelity` and `options` sections.
    pub mission_json: String,
    /// The plan's fence and rally points on the Earth (in the .plan and the GeoJSON;
    /// [`formats::side_files`] spells them for Mission Planner).
    pub zones: Zones,
}

/// Converts `plan` into a mission and spells it as every mission file. `origin`, when
/// given, ties the local frame to the Earth instead of the scenario's `[origin]`. Fails
/// with [`ConvertError::NoOrigin`] when there is neither, or as [`convert`] fails.
pub fn export(
    plan: &LoadedPlan,
    origin: Option<Geodetic>,
    options: &Options,
) -> Result<Exported, ConvertError> {
    let origin = origin
        .or(plan.scenario.origin)
        .ok_or(ConvertError::NoOrigin)?;
    let altitude_m = plan.scenario.altitude_m;
    let rest_mps = (plan.scenario.airframe.dynamics.max_acceleration_mps2)
        .map(|a| a * plan.scenario.slot_s() / 2.0);
    let options = &Options {
        rest_mps: options.rest_mps.or(rest_mps),
        ..*options
    };
    let points = plan.trajectory();
    let trajectory = Timed {
        points_m: &points,
        slot_s: plan.scenario.slot_s(),
    };
    let converted = convert(
        &Input {
            trajectory,
            altitude_m,
            origin,
            fence: Some(&plan.scenario.fence),
        },
        options,
    )?;
    let frame = LocalFrame::new(origin);
    let zones = super::zones::zones(&plan.scenario, &frame);
    let doc = Document {
        mission: converted.mission.clone(),
        autopilot: converted.autopilot,
        home: Some(converted.home),
        zones,
    };
    let at = |x: f64, y: f64| frame.to_geodetic([x, y, altitude_m]);
    let track: Vec<geojson::TrackPoint> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let g = at(p[0], p[1]);
            geojson::TrackPoint {
                t_s: trajectory.t_s(i),
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
            }
        })
        .collect();
    let users: Vec<geojson::Site> = plan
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
            vehicle: VEHICLE_MODEL.into(),
            max_position_error_m: r.figures.max_deviation_m,
            rms_position_error_m: r.figures.rms_deviation_m,
            arrival_error_s: r.figures.arrival_error_s.unwrap_or(0.0),
            path_deviation_m: r.path_deviation_m,
            run_up_m: r.run_up_m,
            warnings: r.warnings.clone(),
        }),
        options: Some(mission_json::Options {
            autopilot: converted.autopilot,
            home: (converted.autopilot == Autopilot::Px4).then_some(converted.home),
            converter: Some(mission_json::ConverterOptions {
                origin,
                altitude_m,
                end: options.end.name().into(),
                max_deviation_m: options.tolerances.max_deviation_m,
                max_speed_step_mps: options.tolerances.max_speed_step_mps,
                min_speed_mps: options.tolerances.min_speed_mps,
                max_items: options.max_items,
                run_up: options.run_up,
            }),
        }),
    };
    Ok(Exported {
        waypoints: formats::export_document(Format::Waypoints, &doc),
        qgc_plan: formats::export_document(Format::QgcPlan, &doc),
        geojson: geojson::write(&geojson::Layers {
            trajectory: &track,
            altitude_m,
            users: &users,
            mission: &converted.mission,
            zones: &doc.zones,
        }),
        mission_json: mission_json::write(&file),
        zones: doc.zones,
        converted,
    })
}
