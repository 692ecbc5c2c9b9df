//! The converter: a timed trajectory becomes a mission autopilots fly on time.
//!
//! Owns the mission's shape: home (ArduPilot), NAV_TAKEOFF to H, fly-through waypoints
//! (hold times where the plan dwells) in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, ground-speed
//! DO_CHANGE_SPEED items in MAV_FRAME_MISSION with no NaN, and the end action; the item
//! limit; and the fidelity report of the finished mission's replay. [`resample`] picks the
//! waypoints and shapes the speeds, [`fidelity`] replays a [`route`] with the [`vehicle`] model,
//! [`deviation`] compares the replay with the plan while shaping, [`figures`] gives the
//! reported flight figures (for a replay or a real flight), `warnings` says what the plan
//! asks beyond the vehicle, and [`export`](mod@export) spells the result as every mission
//! file. Must not: read files or print; only `export` knows file formats.

mod clearance;
pub mod deviation;
pub mod export;
pub mod fidelity;
pub mod figures;
pub(crate) mod path;
pub mod resample;
pub mod route;
pub mod vehicle;
mod warnings;
pub mod wpnav;
pub mod zones;

pub use export::{export, Exported};

use mavlink::dialects::common::{MavCmd, MavFrame};

use crate::fence::Fence;
use crate::geo::{deg_to_e7, e7_to_deg, Geodetic, LocalFrame};
use crate::mission::{
    is_global_frame, Autopilot, Home, Mission, MissionError, MissionItem, FRAME_RELATIVE_ALT_INT,
};
use crate::system::Timed;
use figures::{Departure, Figures, FiguresError};
use resample::Tolerances;
use route::Route;
use vehicle::Vehicle;

/// The replay must stay within this distance of the plan at every instant.
pub const GOAL_POSITION_M: f64 = 2.0;
/// … and arrive at qF within this many seconds of T.
pub const GOAL_ARRIVAL_S: f64 = 1.0;

/// Shaping replays at most this many times.
const SHAPING_ITERATIONS: usize = 40;

/// Why a trajectory cannot be converted, or a mission cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// A trajectory needs q0 and qF at least.
    #[error("the trajectory has {0} points, expected at least 2")]
    TooFewPoints(usize),
    /// A position that is not finite.
    #[error("trajectory[{index}] = {point:?}: expected finite metres")]
    BadPoint { index: usize, point: [f64; 2] },
    /// An option outside its range.
    #[error("option {name} = {value}: {expected}")]
    BadOption {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// The fixed items alone exceed the item limit.
    #[error("a limit of {max_items} items leaves no room for a waypoint (the mission needs at least {needed})")]
    MaxItemsTooSmall { max_items: usize, needed: usize },
    /// No geo-reference: the plan's scenario has no `[origin]` and none was given.
    #[error("the plan's scenario has no [origin] to place its local frame (the mission, and its fence and rally points if any) on the Earth")]
    NoOrigin,
    /// The items broke a mission invariant (a bug if it ever happens).
    #[error("mission: {0}")]
    Mission(#[from] MissionError),
    /// A leg, the run-up or the take-off point would enter a zone's margin or leave the
    /// area less it: refused rather than loosened into the zone.
    #[error("{what} comes {clearance_m:.3} m from {zone}, inside `fence_margin_m` = {margin_m} m: refused (the converter never loosens a leg into a zone's margin)")]
    Fence {
        /// Which leg.
        what: String,
        /// The zone's label, or "the area".
        zone: String,
        /// Its clearance (the area: depth inside it), m.
        clearance_m: f64,
        /// d_f, m.
        margin_m: f64,
    },
    /// The item limit cannot be met without a leg cutting a zone's margin.
    #[error("a limit of {max_items} items cannot keep `fence_margin_m` from the zones: the legs that keep it need {needed} items")]
    FenceItems { max_items: usize, needed: usize },
    /// A mission the replay cannot fly.
    #[error("cannot replay the mission: {0}")]
    Replay(#[from] RouteError),
    /// A replay the flight figures cannot judge (a bug if it ever happens).
    #[error("the replay's figures: {0}")]
    Figures(#[from] FiguresError),
}

/// Why a mission's items describe no route the replay can fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RouteError {
    /// The route starts at a NAV_TAKEOFF.
    #[error("no NAV_TAKEOFF item")]
    NoTakeoff,
    /// … and needs a NAV_WAYPOINT after it.
    #[error("no NAV_WAYPOINT after the takeoff")]
    NoWaypoint,
    /// The replayed vehicle never came within 2 m of qF after half the plan.
    #[error("the replayed vehicle never reaches qF")]
    NeverArrives,
}

/// What the mission does after the last waypoint (qF).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum EndAction {
    /// NAV_RETURN_TO_LAUNCH.
    Rtl,
    /// NAV_LAND at qF.
    Land,
    /// NAV_LOITER_UNLIM at qF, altitude H.
    #[default]
    Loiter,
}

impl EndAction {
    /// The name the command line and mission.json use.
    pub fn name(self) -> &'static str {
        match self {
            EndAction::Rtl => "rtl",
            EndAction::Land => "land",
            EndAction::Loiter => "loiter",
        }
    }
}

impl std::str::FromStr for EndAction {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rtl" => Ok(EndAction::Rtl),
            "land" => Ok(EndAction::Land),
            "loiter" => Ok(EndAction::Loiter),
            other => Err(format!(
                "unknown end action {other:?}: expected rtl, land or loiter"
            )),
        }
    }
}

/// The converter's settings (the `mavplan mission` flags).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub autopilot: Autopilot,
    pub end: EndAction,
    pub tolerances: Tolerances,
    pub max_items: usize,
    /// Add a straight run-up before q0 when the plan starts moving, so that the vehicle
    /// passes q0 at the planned speed instead of starting there from rest.
    pub run_up: bool,
    pub vehicle: Vehicle,
    /// The plan's C10 bound a_max δ/2 ([`export`](mod@export) takes it from the scenario):
    /// a first (last) planned speed within it starts (ends) at rest: no run-up, no stop dead.
    pub rest_mps: Option<f64>,
}

impl Options {
    /// Whether an end speed is at rest by the plan's bound (to the checker's 1e-6).
    fn at_rest(&self, speed_mps: f64) -> bool {
        self.rest_mps.is_some_and(|b| speed_mps <= b * (1.0 + 1e-6))
    }
}

impl Default for Options {
    fn default() -> Self {
        Self {
            autopilot: Autopilot::ArduPilot,
            end: EndAction::Loiter,
            tolerances: Tolerances {
                max_deviation_m: 0.5,
                max_speed_step_mps: 0.5,
                min_speed_mps: 0.3,
            },
            max_items: 500,
            run_up: true,
            vehicle: Vehicle::ARDUCOPTER,
            rest_mps: None,
        }
    }
}

/// What the converter reads: the planned trajectory in local metres (x east, y north) on
/// its clock (point i at t = i·δ), the flight altitude H above the origin, and the origin.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    pub trajectory: Timed<'a>,
    pub altitude_m: f64,
    /// The local frame's (0, 0); its altitude (AMSL) is the ground level under the flight
    /// and becomes home's altitude.
    pub origin: Geodetic,
    /// The keep-out zones and the area that every leg keeps the margin from (none: `None`).
    pub fence: Option<&'a Fence>,
}

/// The converter's report on the finished mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The replay of the mission items (decoded back from degE7) against the plan, by the
    /// flight figures' definitions ([`figures`]); its arrival is always set.
    pub figures: Figures,
    /// Largest distance of a planned point from the mission's straight legs.
    pub path_deviation_m: f64,
    /// Length of the run-up before q0 (0 without one).
    pub run_up_m: f64,
    /// Factor the item limit forced on the tolerances (1 when they were met).
    pub tolerance_scale: f64,
    /// Waypoints (NAV_WAYPOINT items).
    pub waypoints: usize,
    /// What the plan asks that the vehicle cannot do, and goals the replay misses.
    pub warnings: Vec<String>,
}

/// A converted mission: items, whose conventions, home, and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Converted {
    pub mission: Mission,
    pub autopilot: Autopilot,
    pub home: Home,
    pub report: Report,
}

fn check_input(input: &Input<'_>, options: &Options) -> Result<(), ConvertError> {
    let points = input.trajectory.points_m;
    if points.len() < 2 {
        return Err(ConvertError::TooFewPoints(points.len()));
    }
    if let Some((index, &point)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        return Err(ConvertError::BadPoint { index, point });
    }
    let tol = &options.tolerances;
    let slot_s = input.trajectory.slot_s;
    for (name, value, ok, expected) in [
        (
            "slot_s",
            slot_s,
            slot_s.is_finite() && slot_s > 0.0,
            "expected a finite duration > 0 s",
        ),
        (
            "altitude_m",
            input.altitude_m,
            input.altitude_m > 0.0,
            "expected > 0",
        ),
        (
            "max_deviation_m",
            tol.max_deviation_m,
            tol.max_deviation_m > 0.0,
            "expected > 0",
        ),
        (
            "max_speed_step_mps",
            tol.max_speed_step_mps,
            tol.max_speed_step_mps > 0.0,
            "expected > 0",
        ),
        (
            "min_speed_mps",
            tol.min_speed_mps,
            tol.min_speed_mps >= 0.0,
            "expected ≥ 0",
        ),
    ] {
        if !(ok && value.is_finite()) {
            return Err(ConvertError::BadOption {
                name,
                value,
                expected,
            });
        }
    }
    Ok(())
}

/// Items besides the waypoints and their speed commands: home (ArduPilot), takeoff, end.
fn fixed_items(options: &Options) -> usize {
    usize::from(options.autopilot == Autopilot::ArduPilot) + 2
}

/// Converts `input` into a mission shaped against the replay, with its report. Fails when
/// the trajectory or an option is out of range, or the item limit leaves no room for a
/// waypoint.
pub fn convert(input: &Input<'_>, options: &Options) -> Result<Converted, ConvertError> {
    check_input(input, options)?;
    let plan = input.trajectory;
    let vehicle = &options.vehicle;
    let first_speed = plan.speed_mps(0);
    // A plan that leaves q0 from rest (C10) is flown from rest: no run-up.
    let moving = first_speed >= options.tolerances.min_speed_mps && !options.at_rest(first_speed);
    let run_up_m = if options.run_up && moving {
        // Reach the planned speed, settle for a second, and complete the run-up's waypoint
        // (a radius before q0) at it.
        vehicle.accelerating_m(first_speed) + first_speed + vehicle.wp_radius_m
    } else {
        0.0
    };
    // Home (ArduPilot), takeoff, end, and the run-up's waypoint with its speed command.
    let fixed = fixed_items(options) + if run_up_m > 0.0 { 2 } else { 0 };
    if options.max_items < fixed + 2 {
        return Err(ConvertError::MaxItemsTooSmall {
            max_items: options.max_items,
            needed: fixed + 2,
        });
    }
    // The limit wins over the tolerances (loosened until every waypoint and its speed
    // command fit), never over the fence: legs that would cut a zone's margin get the
    // plan's own points back, whatever the scale.
    let no_fence = Fence::new(1.0, None, &[]).expect("an empty fence is valid");
    let fence = input.fence.unwrap_or(&no_fence);
    let mut scale = 1.0;
    let marks = loop {
        let picked = resample::waypoints(plan, &options.tolerances, vehicle, scale);
        let (picked, added) = clearance::fenced_marks(plan, picked, fence);
        let marks = resample::lead_ins(plan, &picked, vehicle);
        let needed = fixed + 2 * marks.len();
        if needed <= options.max_items || marks.len() <= 1 {
            break marks;
        }
        if added > 0 && scale > 1e3 {
            return Err(ConvertError::FenceItems {
                max_items: options.max_items,
                needed,
            });
        }
        scale *= 1.25;
    };
    let route = resample::initial_route(plan, &marks, run_up_m);
    let (route, _) = resample::shape(route, &marks, plan, vehicle, SHAPING_ITERATIONS);
    let frame = LocalFrame::new(input.origin);
    let launch = frame.to_geodetic([route.start_m[0], route.start_m[1], 0.0]);
    let home = Home {
        lat_e7: deg_to_e7(launch.lat_deg),
        lon_e7: deg_to_e7(launch.lon_deg),
        alt_amsl_m: input.origin.alt_m as f32,
    };
    let mission = build_mission(&route, &frame, input.altitude_m, home, options)?;
    // The honest figures: replay what the items say, not the route they came from.
    let flown = route_from_mission(&mission, &frame, route.run_up, vehicle)?;
    clearance::check(&flown, fence)?;
    let departure = if flown.run_up {
        Departure::Moving
    } else {
        Departure::FromRest
    };
    let figures = figures::figures(&fidelity::replay(&flown, vehicle).samples, plan, departure)?;
    if figures.arrival_error_s.is_none() {
        return Err(RouteError::NeverArrives.into());
    }
    let path_deviation_m = resample::path_deviation_m(plan, plan.points_m[0], &marks);
    let mut report = Report {
        figures,
        path_deviation_m,
        run_up_m,
        tolerance_scale: scale,
        waypoints: route.legs.len(),
        warnings: Vec::new(),
    };
    report.warnings = warnings::warnings(plan, &report, options);
    Ok(Converted {
        mission,
        autopilot: options.autopilot,
        home,
        report,
    })
}

/// DO_CHANGE_SPEED to a ground speed: speed type 1, throttle -1 (unchanged), param4 0,
/// no NaN anywhere (ArduPilot rejects it), in MAV_FRAME_MISSION (PX4 rejects a global one).
fn speed_item(speed_mps: f32) -> MissionItem {
    MissionItem::mission(
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        MavFrame::MAV_FRAME_MISSION,
        [1.0, speed_mps, -1.0, 0.0],
        (0, 0, 0.0),
    )
}

fn build_mission(
    route: &Route,
    frame: &LocalFrame,
    altitude_m: f64,
    home: Home,
    options: &Options,
) -> Result<Mission, ConvertError> {
    let at = |p: [f64; 2]| {
        let g = frame.to_geodetic([p[0], p[1], altitude_m]);
        (deg_to_e7(g.lat_deg), deg_to_e7(g.lon_deg))
    };
    let h = altitude_m as f32;
    let nan = f32::NAN;
    let mut items = Vec::new();
    if options.autopilot == Autopilot::ArduPilot {
        items.push(home.item());
    }
    let (x, y) = at(route.start_m);
    // Yaw NaN: keep the heading mode (NAV params may be NaN; only DO_* may not).
    items.push(MissionItem::mission(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        FRAME_RELATIVE_ALT_INT,
        [0.0, 0.0, 0.0, nan],
        (x, y, h),
    ));
    let mut speed: Option<f32> = None;
    for leg in &route.legs {
        let v = leg.speed_mps as f32;
        if speed.is_none_or(|s| (s - v).abs() > 1e-6) {
            items.push(speed_item(v));
            speed = Some(v);
        }
        let (x, y) = at(leg.to_m);
        items.push(MissionItem::mission(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            FRAME_RELATIVE_ALT_INT,
            [leg.hold_s as f32, 0.0, 0.0, nan],
            (x, y, h),
        ));
    }
    let end = route.legs.last().map_or(route.start_m, |l| l.to_m);
    let (x, y) = at(end);
    items.push(match options.end {
        EndAction::Loiter => MissionItem::mission(
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
            FRAME_RELATIVE_ALT_INT,
            [0.0, 0.0, 0.0, nan],
            (x, y, h),
        ),
        EndAction::Land => MissionItem::mission(
            MavCmd::MAV_CMD_NAV_LAND,
            FRAME_RELATIVE_ALT_INT,
            [0.0, 0.0, 0.0, nan],
            (x, y, 0.0),
        ),
        EndAction::Rtl => MissionItem::mission(
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            MavFrame::MAV_FRAME_MISSION,
            [0.0; 4],
            (0, 0, 0.0),
        ),
    });
    for (seq, i) in items.iter_mut().enumerate() {
        i.seq = u16::try_from(seq).map_err(|_| MissionError::TooMany { count: seq + 1 })?;
    }
    Ok(Mission::new(items)?)
}

/// The route a mission's items describe, in `frame`: from its NAV_TAKEOFF, through its
/// NAV_WAYPOINTs (param1 the hold) with the speed of the DO_CHANGE_SPEED before each, to
/// the first other NAV command (before any speed command, `vehicle`'s default speed).
/// `run_up` says whether the first waypoint is q0 after a
/// run-up (mission.json's converter options record it). Fails when the items have no
/// NAV_TAKEOFF or no NAV_WAYPOINT after it.
pub fn route_from_mission(
    mission: &Mission,
    frame: &LocalFrame,
    run_up: bool,
    vehicle: &Vehicle,
) -> Result<Route, RouteError> {
    let local = |i: &MissionItem| {
        let g = Geodetic {
            lat_deg: e7_to_deg(i.x),
            lon_deg: e7_to_deg(i.y),
            alt_m: frame.origin().alt_m + f64::from(i.z),
        };
        let p = frame.to_enu(&g);
        [p[0], p[1]]
    };
    let items = mission.items();
    let takeoff = items
        .iter()
        .position(|i| i.command == MavCmd::MAV_CMD_NAV_TAKEOFF)
        .ok_or(RouteError::NoTakeoff)?;
    let mut route = Route {
        start_m: local(&items[takeoff]),
        legs: Vec::new(),
        run_up,
    };
    let mut speed = vehicle.default_speed_mps;
    for i in &items[takeoff + 1..] {
        match i.command {
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => speed = f64::from(i.param2),
            MavCmd::MAV_CMD_NAV_WAYPOINT if is_global_frame(i.frame) => {
                route.legs.push(route::Leg {
                    to_m: local(i),
                    speed_mps: speed,
                    hold_s: if i.param1.is_finite() {
                        f64::from(i.param1)
                    } else {
                        0.0
                    },
                })
            }
            c if crate::mission::is_do_command(c) => {}
            _ => break,
        }
    }
    if route.legs.is_empty() {
        return Err(RouteError::NoWaypoint);
    }
    Ok(route)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORIGIN: Geodetic = Geodetic {
        lat_deg: 51.0,
        lon_deg: 0.0,
        alt_m: 10.0,
    };

    /// Converts points on the east axis, `slot_s` apart.
    fn run(east_m: &[f64], slot_s: f64, altitude_m: f64) -> Result<Converted, ConvertError> {
        let points: Vec<[f64; 2]> = east_m.iter().map(|&x| [x, 0.0]).collect();
        let input = Input {
            fence: None,
            trajectory: Timed {
                points_m: &points,
                slot_s,
            },
            altitude_m,
            origin: ORIGIN,
        };
        convert(&input, &Options::default())
    }

    #[test]
    fn bad_trajectories_and_options_are_named() {
        assert_eq!(
            run(&[0.0], 1.0, 10.0).unwrap_err(),
            ConvertError::TooFewPoints(1)
        );
        let e = run(&[0.0, 1.0, 2.0], 0.0, 10.0).unwrap_err();
        assert!(e.to_string().contains("slot_s = 0"), "{e}");
        let e = run(&[0.0, f64::NAN], 1.0, 10.0).unwrap_err();
        assert!(
            e.to_string().starts_with("trajectory[1] = [NaN, 0.0]"),
            "{e}"
        );
        let e = run(&[0.0, 1.0], 1.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("altitude_m = 0"), "{e}");
    }

    #[test]
    fn a_mission_without_takeoff_cannot_be_replayed() {
        let c = run(&[0.0, 20.0], 10.0, 10.0).unwrap();
        let frame = LocalFrame::new(ORIGIN);
        let no_takeoff: Vec<MissionItem> = c
            .mission
            .items()
            .iter()
            .filter(|i| i.command != MavCmd::MAV_CMD_NAV_TAKEOFF)
            .enumerate()
            .map(|(seq, i)| MissionItem {
                seq: seq as u16,
                ..*i
            })
            .collect();
        let m = Mission::new(no_takeoff).unwrap();
        let e = route_from_mission(&m, &frame, false, &Vehicle::ARDUCOPTER).unwrap_err();
        assert_eq!(e, RouteError::NoTakeoff);
        let back = route_from_mission(&c.mission, &frame, true, &Vehicle::ARDUCOPTER).unwrap();
        let end = back.legs.last().unwrap().to_m;
        assert!(
            (end[0] - 20.0).abs() < 0.01 && end[1].abs() < 0.01,
            "{end:?}"
        );
    }
}
