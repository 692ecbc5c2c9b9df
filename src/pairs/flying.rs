//! The flight ([`crate::fly`]) against the flying mock's vehicle
//! ([`crate::mock::sim_vehicle`]) on simulated time, every command and report through its
//! MAVLink spelling ([`crate::link::command`]) and the HEARTBEAT the mock's server streams:
//! the field mission flown paced, open loop and followed (the sequence's failures are in
//! `failures.rs`).

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavMessage};

use super::ad8b782::Ad8b782Stream;
use crate::convert::figures::{figures_on, fitted_offset_s, Figures};
use crate::convert::{self, Options};
use crate::fly::energy::PlanEnergy;
use crate::fly::flight::{
    BreachRecord, Config, Counts, EnergyRecord, Event, Flight, FlyError, How, LimitCheck,
};
use crate::fly::limits::{Peaks, DEFAULT_SHARE};
use crate::fly::mission::agree;
use crate::fly::pace::Gains;
use crate::fly::path::PlannedPath;
use crate::fly::{Command, Mode, Setpoint, Telemetry};
use crate::formats;
use crate::geo::{deg_to_e7, LocalFrame};
use crate::geofence::Geofence;
use crate::link::command;
use crate::mission::{Autopilot, Home, MissionItem};
use crate::mock::server::{self, Server};
use crate::mock::sim_vehicle::{
    self, default_params, frame_at, set_param, BatteryConfig, EkfOrigin, SimConfig, SimVehicle,
    DEFAULT_GPS_FIX, STEP,
};
use crate::plan::parse_plan_json;
use crate::reference::Reference;
use crate::system::Timed;
use crate::wire::protocol::Peer;

pub(super) const FIELD_PLAN: &str = include_str!("../../missions/field/plan.json");

/// The flying mock without its socket: the vehicle, and the server's HEARTBEAT and
/// MISSION_CURRENT saying its state once a simulated second, as the mock's loop runs them.
struct Mock {
    autopilot: Autopilot,
    me: Peer,
    vehicle: SimVehicle,
    server: Server,
    /// The instant of simulated time zero (the server's clock).
    boot: Instant,
}

impl Mock {
    /// A vehicle of `config` booting at `boot` and holding `items`.
    fn new(config: SimConfig, items: &[MissionItem], boot: Instant) -> Self {
        let server = Server::new(
            server::Config {
                autopilot: config.autopilot,
                me: config.me,
                home: config.home,
                ..server::Config::default()
            },
            boot,
        );
        let (autopilot, me) = (config.autopilot, config.me);
        let mut vehicle = SimVehicle::new(config);
        vehicle.set_mission(items);
        Self {
            autopilot,
            me,
            vehicle,
            server,
            boot,
        }
    }

    /// Sends the flight's `command` at simulated time `now`, as MAVLink; the names of the
    /// parameters it reads go to `asked`. Every flight here holds that it never writes one.
    fn send(&mut self, c: &Command, now: Duration, asked: &mut Vec<String>) {
        let msg = command::message(c, Some(self.autopilot), self.me)
            .unwrap_or_else(|| panic!("{:?} has no way to say {c:?}", self.autopilot));
        match &msg {
            MavMessage::PARAM_SET(p) => panic!("the flight wrote a parameter: {p:?}"),
            MavMessage::PARAM_REQUEST_READ(r) => {
                assert_eq!(r.param_index, -1, "read by name");
                asked.push(r.param_id.to_str().unwrap_or("").to_string());
            }
            _ => {}
        }
        self.vehicle.handle_message(Peer::GROUND_STATION, &msg, now);
    }

    /// Flies on to simulated time `now`; what the vehicle and the server sent meanwhile,
    /// as the flight reads it.
    fn run_to(&mut self, now: Duration) -> Vec<Telemetry> {
        self.vehicle.advance_to(now);
        self.server.set_current_seq(self.vehicle.current_seq());
        self.server.set_status(self.vehicle.status());
        self.server.handle_timeout(self.boot + now);
        let mut heard = Vec::new();
        while let Some(out) = self
            .vehicle
            .poll_transmit()
            .or_else(|| self.server.poll_transmit())
        {
            heard.extend(command::telemetry(&out.msg, Some(self.autopilot)));
        }
        heard
    }

    /// The vehicle's mode as the flight names it.
    fn mode(&self) -> Mode {
        command::mode_of(Some(self.autopilot), self.vehicle.status().custom_mode)
    }
}

pub(super) struct Flown {
    pub(super) outcome: Result<(), FlyError>,
    pub(super) said: Vec<String>,
    pub(super) counts: Counts,
    /// The figures of the record (what the vehicle reported, GPS noise and all), on the
    /// clock flown (flight.json's).
    pub(super) figures: Option<Figures>,
    /// The figures of where the vehicle truly was at the same reports, on the same clock.
    pub(super) truth: Option<Figures>,
    /// The same track's figures as the observer's `flightmetrics.py` takes them (time
    /// zero at the closest approach to q0; leaving from rest, the clock that best fits
    /// within 2 s of the departure).
    pub(super) observed: Option<Figures>,
    /// The clock flown: the loop's time zero, or the stream's plan time 0 (vehicle time).
    pub(super) time_zero_s: Option<f64>,
    /// When the vehicle truly left rest near q0: the last simulated step it was still
    /// (under 1 mm/s) within 5 m of q0 before it got 2 m away (vehicle time).
    pub(super) departed_s: Option<f64>,
    /// The vehicle's mode at the end.
    pub(super) final_mode: Mode,
    /// The flight's energy record from the loop's time zero.
    pub(super) energy: EnergyRecord,
    /// What the mock's battery truly gave over the same span, Wh.
    pub(super) truth_wh: Option<f64>,
    /// flight.json's `fitted_offset_s`: the clock that best fits the record, less the
    /// loop's time zero.
    pub(super) fitted_offset_s: Option<f64>,
    /// The record's track: `[t_s, east_m, north_m]` per position report.
    pub(super) track: Vec<[f64; 3]>,
    /// The parameters read (PARAM_REQUEST_READ by name), each ask.
    pub(super) asked: Vec<String>,
    /// The vehicle was armed at some point.
    pub(super) armed: bool,
    /// The flight's fence record, and each sample's fence fields (vehicle time,
    /// breached, breaches).
    pub(super) breaches: Option<BreachRecord>,
    pub(super) fence_rows: Vec<(f64, Option<bool>, Option<u32>)>,
    /// Per position report after time zero: plan time, the loop's along-track error (m)
    /// and the mission item the vehicle flew to (MISSION_CURRENT).
    pub(super) along: Vec<(f64, f64, u16)>,
    /// Each setpoint sent, with the vehicle's true altitude above home then, metres.
    pub(super) setpoints: Vec<(Setpoint, f64)>,
}

/// How the simulated vehicle misbehaves: the flying mock's faults.
#[derive(Debug, Clone)]
pub(super) struct Faults {
    /// It flies this factor × the commanded speed.
    pub(super) speed_scale: f64,
    /// Standard deviation of the noise on reported positions, each axis, metres.
    pub(super) gps_noise_m: f64,
    /// The GPS fix comes this long after boot.
    pub(super) gps_fix_after: Duration,
    /// The pre-arm checks pass this long after the fix.
    pub(super) prearm_delay: Duration,
    /// Commands answered MAV_RESULT_DENIED.
    pub(super) denied: Vec<MavCmd>,
    /// Modes answered MAV_RESULT_DENIED.
    pub(super) denied_modes: Vec<sim_vehicle::Mode>,
    /// The battery and which of its fields are reported.
    pub(super) battery: BatteryConfig,
    /// Parameters set away from the firmware's defaults (`mock --param`).
    pub(super) params: Vec<(&'static str, f64)>,
    /// Parameters the vehicle does not answer for.
    pub(super) unanswered: Vec<&'static str>,
    /// Where the vehicle's EKF origin is.
    pub(super) ekf_origin: EkfOrigin,
    /// The vehicle answers by ArduCopter 4.7's renamed parameters.
    pub(super) renamed_params: bool,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            speed_scale: 1.0,
            gps_noise_m: 0.0,
            gps_fix_after: DEFAULT_GPS_FIX,
            prearm_delay: Duration::ZERO,
            denied: Vec::new(),
            denied_modes: Vec::new(),
            battery: BatteryConfig::default(),
            params: Vec::new(),
            unanswered: Vec::new(),
            ekf_origin: EkfOrigin::Home,
            renamed_params: false,
        }
    }
}

/// One simulated flight's set-up.
#[derive(Clone)]
pub(super) struct Run {
    /// The plan.json flown.
    pub(super) plan: &'static str,
    /// The mission flown (a .waypoints file's text), else the converter's of the plan.
    pub(super) mission: Option<&'static str>,
    pub(super) how: How,
    pub(super) arm: bool,
    pub(super) faults: Faults,
    /// Where the vehicle stands, off the take-off point.
    pub(super) offset_m: [f64; 2],
    pub(super) autopilot: Autopilot,
    pub(super) wait_s: u64,
    /// Ctrl-C at this simulated time from the start.
    pub(super) cancel_at_s: Option<f64>,
    /// The vehicle falls silent at this simulated time from the start.
    pub(super) silent_at_s: Option<f64>,
    /// `--limit-share`, and whether the limits are enforced (`--no-limit-check`: not).
    pub(super) limit_share: f64,
    pub(super) limit_check: bool,
    /// The pacing loop's gains.
    pub(super) gains: Gains,
    /// A fence the vehicle holds, placed from the plan's frame (the plan is then zoned:
    /// its breaches are watched).
    pub(super) fence: Option<fn(&LocalFrame, &[crate::plane::Point]) -> Geofence>,
    /// `--drag-per-s`.
    pub(super) drag_per_s: f64,
    /// `--pull`.
    pub(super) pull: f64,
    /// Setpoints go out as ad8b782's stream sent them (`ad8b782.rs`), which the follow
    /// records were flown with.
    pub(super) ad8b782_stream: bool,
}

impl Run {
    pub(super) fn new(how: How, faults: Faults) -> Self {
        Self {
            plan: FIELD_PLAN,
            mission: None,
            how,
            arm: true,
            faults,
            offset_m: [0.0, 0.0],
            autopilot: Autopilot::ArduPilot,
            wait_s: 60,
            cancel_at_s: None,
            silent_at_s: None,
            limit_share: DEFAULT_SHARE,
            limit_check: true,
            gains: Gains::default(),
            fence: None,
            drag_per_s: 0.0,
            pull: 0.0,
            ad8b782_stream: false,
        }
    }
}

/// Flies the run's plan (the field's by default) against the flying mock's vehicle until
/// the flight ends.
pub(super) fn fly(run: Run) -> Flown {
    let Run {
        plan,
        how,
        arm,
        faults,
        offset_m,
        autopilot,
        ..
    } = run.clone();
    let loaded = parse_plan_json(plan).unwrap();
    let options = Options {
        autopilot,
        ..Options::default()
    };
    let mission = match run.mission {
        Some(text) => {
            formats::import_document(formats::Format::Waypoints, text, Some(autopilot))
                .unwrap()
                .mission
        }
        None => {
            convert::export(&loaded, None, &options)
                .unwrap()
                .converted
                .mission
        }
    };
    let frame = LocalFrame::new(loaded.scenario.origin.unwrap());
    let points = loaded.trajectory();
    let plan = Timed {
        points_m: &points,
        slot_s: loaded.scenario.slot_s(),
    };
    let agreed = agree(&mission, &frame, points[0], points[points.len() - 1]).unwrap();
    let agreed_takeoff_m = agreed.takeoff_m;
    // The vehicle boots where it stands, on the ground, and stays there.
    let start = frame.to_geodetic([
        agreed.takeoff_m[0] + offset_m[0],
        agreed.takeoff_m[1] + offset_m[1],
        0.0,
    ]);
    let home = Home {
        lat_e7: deg_to_e7(start.lat_deg),
        lon_e7: deg_to_e7(start.lon_deg),
        alt_amsl_m: start.alt_m as f32,
    };
    let mut params = default_params(autopilot);
    for &(name, value) in &faults.params {
        set_param(&mut params, autopilot, name, value).unwrap();
    }
    params.retain(|p| !faults.unanswered.contains(&p.name.as_str()));
    let vehicle = SimConfig {
        params,
        stay_at_home: true,
        speed_scale: faults.speed_scale,
        gps_noise_m: faults.gps_noise_m,
        seed: 7,
        gps_fix_after: faults.gps_fix_after,
        prearm_delay: faults.prearm_delay,
        denied: faults.denied.clone(),
        denied_modes: faults.denied_modes.clone(),
        battery: faults.battery,
        ekf_origin: faults.ekf_origin,
        renamed_params: faults.renamed_params,
        ..SimConfig::new(autopilot, home)
    };
    let vehicle_frame = frame_at(home);
    let rest = loaded.scenario.airframe.dynamics;
    let config = Config {
        autopilot: Some(autopilot),
        how,
        arm,
        wait: Duration::from_secs(run.wait_s),
        max_speed_mps: loaded.scenario.max_speed_mps,
        gains: run.gains,
        frame: frame.clone(),
        path: PlannedPath::new(plan),
        reference: Reference::new(plan, rest.start_at_rest, rest.end_at_rest),
        mission: agreed,
        plan_energy: PlanEnergy::of(&loaded),
        limits: LimitCheck {
            peaks: Peaks::of(&loaded.scenario, &points),
            share: run.limit_share,
            enforce: run.limit_check,
        },
        watch_fence: run.fence.is_some(),
        drag_per_s: run.drag_per_s,
        pull: crate::fly::pull::Pull { share: run.pull },
    };
    let t0 = Instant::now();
    let mut mock = Mock::new(vehicle, mission.items(), t0);
    let old_stream = run.ad8b782_stream.then(|| Ad8b782Stream {
        path: PlannedPath::new(plan),
        start_m: agreed_takeoff_m,
        frame: frame.clone(),
        origin: vehicle_frame.origin(),
        today_lead_s: match autopilot {
            Autopilot::ArduPilot => 0.0,
            Autopilot::Px4 => 0.05,
        },
    });
    if let Some(place) = run.fence {
        let fence = place(&frame, &points).to_mission().unwrap();
        mock.vehicle.set_fence(fence.items());
    }
    let mut flight = Flight::new(config, t0);
    let (mut track, mut truth, mut said) = (Vec::new(), Vec::new(), Vec::new());
    let mut drawn: Vec<(f64, f64)> = Vec::new();
    let mut elapsed = Duration::ZERO;
    let (mut asked, mut armed, mut along) = (Vec::new(), false, Vec::new());
    let (mut fence_rows, mut setpoints) = (Vec::new(), Vec::new());
    let (mut still_s, mut departed_s) = (None, None);
    let outcome = loop {
        while let Some(c) = flight.poll_transmit() {
            let c = match (&old_stream, c, flight.time_zero_s()) {
                (Some(old), Command::Setpoint(s), Some(t0)) => {
                    Command::Setpoint(old.rewrite(&s, t0))
                }
                (_, c, _) => c,
            };
            if let Command::Setpoint(s) = &c {
                setpoints.push((*s, mock.vehicle.position_m()[2]));
            }
            mock.send(&c, elapsed, &mut asked);
        }
        armed |= mock.vehicle.is_armed();
        while let Some(event) = flight.poll_event() {
            match event {
                Event::Sample(s) => {
                    track.push([s.fix.time_s, s.position_m[0], s.position_m[1]]);
                    fence_rows.push((s.fix.time_s, s.fence_breached, s.fence_breaches));
                    if let (Some(t), Some(e)) = (s.plan_t_s, s.along_error_m) {
                        along.push((t, e, mock.vehicle.current_seq()));
                    }
                }
                Event::Said(text) => said.push(text),
                Event::TimeZero(_) | Event::VehicleText(_) => {}
            }
        }
        if let Some(outcome) = flight.outcome() {
            break outcome.clone();
        }
        assert!(elapsed.as_secs() < 600, "the flight never ended: {said:?}");
        elapsed += STEP;
        let now = t0 + elapsed;
        let secs = elapsed.as_secs_f64();
        if run
            .cancel_at_s
            .is_some_and(|t| secs >= t && secs < t + STEP.as_secs_f64())
        {
            flight.cancel(now);
        }
        let mut heard = mock.run_to(elapsed);
        if departed_s.is_none() {
            let p = frame.to_enu(&vehicle_frame.to_geodetic(mock.vehicle.position_m()));
            let v = mock.vehicle.velocity_mps();
            let from_q0 = crate::plane::dist([p[0], p[1]], points[0]);
            if from_q0 <= 5.0 && v[0].hypot(v[1]) < 1e-3 {
                still_s = Some(mock.vehicle.time().as_secs_f64());
            } else if from_q0 > 2.0 {
                departed_s = still_s;
            }
        }
        if run.silent_at_s.is_some_and(|t| secs >= t) {
            heard.clear();
        }
        for telemetry in heard {
            if let Telemetry::Position(fix) = &telemetry {
                let g = vehicle_frame.to_geodetic(mock.vehicle.position_m());
                let p = frame.to_enu(&g);
                truth.push([fix.time_s, p[0], p[1]]);
                drawn.push((fix.time_s, mock.vehicle.battery_drawn_j()));
            }
            flight.handle(&telemetry, now);
        }
        if flight.deadline().is_some_and(|d| d <= now) {
            flight.handle_timeout(now);
        }
    };
    let t0 = flight.time_zero_s();
    let on_clock = |track: &[[f64; 3]]| t0.and_then(|t0| figures_on(track, plan, t0).ok());
    let energy = flight.energy();
    // The mock's own count at the position reports bracketing t0 and t0 + T (the
    // flight's meter reads its battery reports at those same vehicle times).
    let drawn_at = |t: f64| drawn.iter().find(|&&(at, _)| at >= t).map(|&(_, j)| j);
    let truth_wh = t0.and_then(|t0| Some((drawn_at(t0 + plan.end_s())? - drawn_at(t0)?) / 3600.0));
    Flown {
        outcome,
        said,
        counts: flight.counts(),
        figures: on_clock(&track),
        truth: on_clock(&truth),
        observed: observed(&truth, plan),
        time_zero_s: t0,
        departed_s,
        final_mode: mock.mode(),
        energy,
        truth_wh,
        asked,
        armed,
        breaches: flight.breaches(),
        fence_rows,
        fitted_offset_s: fitted_offset_s(&track, plan, flight.time_zero_s()),
        track,
        along,
        setpoints,
    }
}

/// `track`'s figures as the observer's `flightmetrics.py` takes them
/// ([`Flown::observed`]): passing q0 moving (over 0.5 m/s at the closest approach, or
/// no closer than 0.3 m), time zero is the closest approach; leaving it from rest, the
/// clock that best fits the plan from 2 s before to 1 s after the departure (the first
/// time 1 m from q0, less the plan's own time to get 1 m from it).
pub(super) fn observed(track: &[[f64; 3]], plan: Timed<'_>) -> Option<Figures> {
    let q0 = plan.points_m[0];
    let d = |p: &[f64; 3]| crate::plane::dist([p[1], p[2]], q0);
    let start = track.iter().position(|p| d(p) <= 3.0)?;
    let close = track[start..]
        .iter()
        .take_while(|p| d(p) < 5.0)
        .min_by(|a, b| d(a).total_cmp(&d(b)))?;
    let near: Vec<&[f64; 3]> = track
        .iter()
        .filter(|p| (p[0] - close[0]).abs() <= 0.25)
        .collect();
    let (first, last) = (near[0], near[near.len() - 1]);
    let speed = if last[0] > first[0] {
        crate::plane::dist([first[1], first[2]], [last[1], last[2]]) / (last[0] - first[0])
    } else {
        0.0
    };
    if speed > 0.5 || d(close) > 0.3 {
        return figures_on(track, plan, close[0]).ok();
    }
    // The first time (interpolated) a sequence of (t, distance) gets 1 m from q0.
    let beyond = |ds: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut prev: Option<(f64, f64)> = None;
        for (t, r) in ds {
            if r >= 1.0 {
                return Some(prev.map_or(t, |(pt, pr)| pt + (t - pt) * (1.0 - pr) / (r - pr)));
            }
            prev = Some((t, r));
        }
        None
    };
    let left = beyond(&mut track[start..].iter().map(|p| (p[0], d(p))))?;
    let planned = beyond(
        &mut (0..plan.points_m.len())
            .map(|i| (plan.t_s(i), crate::plane::dist(plan.points_m[i], q0))),
    )?;
    let departure = left - planned;
    let t0 = departure + fitted_offset_s(track, plan, Some(departure))?;
    figures_on(track, plan, t0).ok()
}

pub(super) fn faults(speed_scale: f64, gps_noise_m: f64) -> Faults {
    Faults {
        speed_scale,
        gps_noise_m,
        ..Faults::default()
    }
}

/// The loop keeps time on a vehicle that flies 0.9× or 1.1× what it is told, and on
/// noisy positions: where the vehicle truly was stays within 1 m of the plan (1.5 m with
/// a speed fault) and arrives within 0.3 s. (The record itself carries the noise on top, which no loop can take
/// out.)
#[test]
fn paced_flights_keep_time_whatever_the_vehicle_makes_of_the_speed() {
    for (scale, noise) in [(0.9, 0.0), (1.1, 0.0), (1.0, 0.3), (0.9, 0.3)] {
        let flown = fly(Run::new(How::Pace, faults(scale, noise)));
        assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
        let (f, truth) = (flown.figures.unwrap(), flown.truth.unwrap());
        // A 10 % speed fault is learnt by the integral in about 40 s; until then the
        // proportional term alone holds it at 0.1 v / 0.2 /s ≈ 0.85 m, a little more
        // while the plan speeds up.
        let bound = if scale == 1.0 { 1.0 } else { 1.5 };
        assert!(
            truth.max_deviation_m <= bound,
            "×{scale}, {noise} m: {truth:?}"
        );
        assert!(
            truth.arrival_error_s.unwrap().abs() <= 0.3,
            "×{scale}, {noise} m: {truth:?}"
        );
        if noise == 0.0 {
            // The record is the truth to GLOBAL_POSITION_INT's resolution: 1e-7° rounds
            // to within 0.6 cm.
            assert!(
                (f.max_deviation_m - truth.max_deviation_m).abs() < 0.01,
                "{f:?}"
            );
        }
        assert!(flown.counts.speed_commands > 300, "{:?}", flown.counts);
        // The loop's clock is the one that fits the record (noise aside).
        let offset = flown.fitted_offset_s.unwrap();
        assert!(
            offset.abs() <= 0.3,
            "×{scale}, {noise} m: fitted {offset:+.3} s"
        );
    }
}

#[test]
fn open_loop_at_nine_tenths_arrives_late() {
    let flown = fly(Run::new(How::Record, faults(0.9, 0.0)));
    assert_eq!(flown.outcome, Ok(()), "{:?}", flown.said);
    let f = flown.figures.unwrap();
    assert!(f.arrival_error_s.unwrap() > 5.0, "{f:?}");
    assert_eq!(flown.counts.speed_commands, 0);
}
