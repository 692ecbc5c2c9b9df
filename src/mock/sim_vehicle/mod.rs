//! The flying mock's vehicle: a multirotor that arms, changes mode, takes off, flies its
//! stored mission in AUTO with the converter's vehicle model, follows position targets in
//! GUIDED (ArduCopter) or OFFBOARD (PX4), and reports where it is, all on simulated time.
//!
//! Sans-IO like the mission protocol: messages and the simulated time since boot in;
//! messages out ([`SimVehicle::poll_transmit`]), and the vehicle's state for the server's
//! HEARTBEAT and MISSION_CURRENT ([`SimVehicle::status`], [`SimVehicle::current_seq`]).
//! Time moves in steps of [`STEP`]; `time_boot_ms` is simulated time, so a mock running
//! faster than the wall clock measures the same. Owns the flight: modes ([`crate::wire::mode`]),
//! arming, the commands and their COMMAND_ACKs (`commands.rs`), the motion
//! (`motion.rs`), position targets and the EKF origin (`targets.rs`), the mission's
//! progress (`auto.rs`), its parameters (`params.rs`), its fence's breaches (`fence.rs`) and
//! the telemetry, with GPS noise
//! drawn from a seeded RNG. Must not: touch sockets, read the clock, or handle the
//! mission protocol (the server stores the mission and hands it over).

mod auto;
mod battery;
mod commands;
mod fence;
mod guided;
mod motion;
mod params;
mod targets;

use std::collections::VecDeque;
use std::time::Duration;

use mavlink::dialects::common::{
    MavCmd, MavMessage, MavModeFlag, MavSeverity, MavState, MissionState, GLOBAL_POSITION_INT_DATA,
    MISSION_ITEM_REACHED_DATA, STATUSTEXT_DATA,
};

use crate::convert::vehicle::Vehicle;
use crate::convert::wpnav::Shaping;
use crate::geo::{deg_to_e7, e7_to_deg, Geodetic, LocalFrame};
use crate::mission::{is_global_frame, Autopilot, Home, MissionItem};
use crate::mock::faults::GpsNoise;
use crate::mock::server::{Out, Status};
pub use crate::wire::mode::Mode;
use crate::wire::protocol::Peer;
use auto::{Auto, Context, Event};
use battery::Battery;
pub use battery::{BatteryConfig, Reported};
use motion::{Kinematics, Vertical};
pub use params::{defaults as default_params, set as set_param, Param, UnknownParam};
pub use targets::EkfOrigin;
use targets::Target;

/// The simulation step.
pub const STEP: Duration = Duration::from_millis(10);
/// GLOBAL_POSITION_INT's interval until a ground station asks for another: once a second.
pub const DEFAULT_POSITION_INTERVAL: Duration = Duration::from_secs(1);
/// How long after boot the simulated GPS gets its fix (arming is refused before).
pub const DEFAULT_GPS_FIX: Duration = Duration::from_secs(3);
/// PX4 leaves OFFBOARD for HOLD when no target came for this long (COM_OF_LOSS_T), and
/// refuses to enter it unless one came within it.
const OFFBOARD_LOSS_S: f64 = 1.0;
/// PX4's take-off altitude when NAV_TAKEOFF gives none (MIS_TAKEOFF_ALT).
const PX4_TAKEOFF_ALT_M: f64 = 2.5;

/// How the simulated vehicle behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// ArduCopter or PX4: mode numbers, command answers, what ends a mission.
    pub autopilot: Autopilot,
    /// Its system and component.
    pub me: Peer,
    /// Where it boots, on the ground.
    pub home: Home,
    /// Stay at `home` when a mission arrives; otherwise a mission's home row (ArduPilot)
    /// or first position (PX4, which uploads none) moves the vehicle there while it is
    /// disarmed on the ground.
    pub stay_at_home: bool,
    /// The converter's vehicle model, which AUTO flies with.
    pub vehicle: Vehicle,
    /// The vehicle flies this many times each commanded ground speed (a fault).
    pub speed_scale: f64,
    /// Standard deviation of the reported position's error, metres east and north each.
    pub gps_noise_m: f64,
    /// Seed of the GPS noise.
    pub seed: u64,
    /// When, after boot, the GPS has its fix (and position reports a position).
    pub gps_fix_after: Duration,
    /// How long after the fix the pre-arm checks pass: a real vehicle may report a
    /// position for a while before it lets itself be armed or flown.
    pub prearm_delay: Duration,
    /// GLOBAL_POSITION_INT's interval before any request (`None`: not sent).
    pub position_interval: Option<Duration>,
    /// Commands answered MAV_RESULT_DENIED whatever the state (a fault: a vehicle that
    /// rejects speed commands, say).
    pub denied: Vec<MavCmd>,
    /// Modes a change to is answered MAV_RESULT_DENIED whatever the state (a fault: a
    /// vehicle whose AUTO is disabled, say).
    pub denied_modes: Vec<Mode>,
    /// The battery, reported in BATTERY_STATUS and SYS_STATUS at `position_interval`'s
    /// default until asked otherwise.
    pub battery: BatteryConfig,
    /// The parameters PARAM_REQUEST_READ is answered from (by default the firmware's).
    pub params: Vec<Param>,
    /// PARAM_REQUEST_READ is answered by ArduCopter 4.7's names where it renamed one
    /// (ATC_ANGLE_MAX in degrees, PSC_JERK_NE, PSC_NE_POS_P, …), and the old names go
    /// unanswered, as on 4.7 ([`crate::wire::renamed`]).
    pub renamed_params: bool,
    /// Where the EKF's origin is (LOCAL_NED targets are relative to it).
    pub ekf_origin: EkfOrigin,
}

impl SimConfig {
    /// A vehicle of `autopilot` at `home`, as the converter models it, without faults.
    pub fn new(autopilot: Autopilot, home: Home) -> Self {
        Self {
            autopilot,
            me: Peer {
                system: 1,
                component: 1,
            },
            home,
            stay_at_home: false,
            vehicle: Vehicle::ARDUCOPTER,
            speed_scale: 1.0,
            gps_noise_m: 0.0,
            seed: 1,
            gps_fix_after: DEFAULT_GPS_FIX,
            prearm_delay: Duration::ZERO,
            position_interval: Some(DEFAULT_POSITION_INTERVAL),
            denied: Vec::new(),
            denied_modes: Vec::new(),
            battery: BatteryConfig::default(),
            params: params::defaults(autopilot),
            renamed_params: false,
            ekf_origin: EkfOrigin::Home,
        }
    }
}

/// What the vehicle's motion is doing.
#[derive(Debug, Clone)]
enum Task {
    /// On the ground, motors idle or off.
    Ground,
    /// Holding a point.
    Hold { at: [f64; 3] },
    /// Climbing where it is to `alt_m`, then holding in `then`.
    Climb { alt_m: f64, then: Mode },
    /// Following the position target.
    Follow,
    /// Flying the mission.
    Auto(Box<Auto>),
    /// Flying home, then landing.
    Rtl,
    /// Descending where it is.
    Land,
}

/// The simulated vehicle.
#[derive(Debug, Clone)]
pub struct SimVehicle {
    pub(crate) config: SimConfig,
    vertical: Vertical,
    frame: LocalFrame,
    home: Home,
    ticks: u64,
    kin: Kinematics,
    armed: bool,
    mode: Mode,
    task: Task,
    mission: Vec<MissionItem>,
    current_seq: u16,
    mission_state: MissionState,
    target: Option<Target>,
    /// The position controller's internal target while following (`guided.rs`).
    guided: guided::Guided,
    /// The ground speed in force outside AUTO's own items, unscaled.
    speed_mps: f64,
    /// AUTO's waypoint limits, from the parameters.
    waypoints: (Vehicle, Shaping),
    position_interval: Option<u64>,
    next_position: u64,
    /// BATTERY_STATUS's and SYS_STATUS's intervals and next times, ticks.
    power_streams: [(Option<u64>, u64); 2],
    battery: Battery,
    /// The stored fence and its breaches.
    fence: fence::FenceWatch,
    noise: GpsNoise,
    outbox: VecDeque<Out>,
}

/// The home frame of a vehicle at `home`: east, north, up metres, origin on the ground.
pub(crate) fn frame_at(home: Home) -> LocalFrame {
    LocalFrame::new(Geodetic {
        lat_deg: e7_to_deg(home.lat_e7),
        lon_deg: e7_to_deg(home.lon_e7),
        alt_m: f64::from(home.alt_amsl_m),
    })
}

fn ticks_of(d: Duration) -> u64 {
    u64::try_from(d.as_nanos() / STEP.as_nanos()).unwrap_or(u64::MAX)
}

impl SimVehicle {
    /// A vehicle booting now (simulated time zero), disarmed on the ground at home.
    pub fn new(config: SimConfig) -> Self {
        let interval = config.position_interval.map(|d| ticks_of(d).max(1));
        Self {
            vertical: match config.autopilot {
                Autopilot::ArduPilot => Vertical::ARDUCOPTER,
                Autopilot::Px4 => Vertical::PX4,
            },
            frame: frame_at(config.home),
            home: config.home,
            ticks: 0,
            kin: Kinematics::default(),
            armed: false,
            mode: Mode::initial(config.autopilot),
            task: Task::Ground,
            mission: Vec::new(),
            current_seq: 0,
            mission_state: MissionState::MISSION_STATE_NO_MISSION,
            target: None,
            guided: guided::Guided::new(&Kinematics::default()),
            speed_mps: config.vehicle.default_speed_mps,
            waypoints: params::waypoint_limits(&config.params, config.autopilot, &config.vehicle),
            position_interval: interval,
            next_position: 0,
            power_streams: [(interval, 0); 2],
            battery: Battery::new(config.battery),
            fence: fence::FenceWatch::default(),
            noise: GpsNoise::new(config.gps_noise_m, config.seed),
            outbox: VecDeque::new(),
            config,
        }
    }

    /// Simulated time since boot.
    pub fn time(&self) -> Duration {
        STEP * u32::try_from(self.ticks).unwrap_or(u32::MAX)
    }

    fn t_s(&self) -> f64 {
        self.ticks as f64 * STEP.as_secs_f64()
    }

    /// Home: where it booted, or where a mission moved it.
    pub fn home(&self) -> Home {
        self.home
    }

    /// The flight mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// True while armed.
    pub fn is_armed(&self) -> bool {
        self.armed
    }

    /// Where it truly is (east, north, up metres from home), without GPS noise.
    pub fn position_m(&self) -> [f64; 3] {
        self.kin.p
    }

    /// Its velocity (east, north, up m/s).
    pub fn velocity_mps(&self) -> [f64; 3] {
        self.kin.v
    }

    /// The energy its battery has given since boot, J.
    pub fn battery_drawn_j(&self) -> f64 {
        self.battery.drawn_j()
    }

    /// The mission item it is flying to (or would start at).
    pub fn current_seq(&self) -> u16 {
        self.current_seq
    }

    /// True once the simulated GPS has its fix.
    pub fn has_fix(&self) -> bool {
        self.time() >= self.config.gps_fix_after
    }

    /// True once the vehicle may be armed and flown: the fix and the pre-arm checks.
    fn ready(&self) -> bool {
        self.time() >= self.config.gps_fix_after + self.config.prearm_delay
    }

    fn on_ground(&self) -> bool {
        matches!(self.task, Task::Ground)
    }

    /// What HEARTBEAT and MISSION_CURRENT say: the mode (base flags and custom mode),
    /// armed or not, and the mission's state.
    pub fn status(&self) -> Status {
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
        if !matches!(self.mode, Mode::Stabilize | Mode::Position) {
            base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        }
        if self.mode == Mode::Auto {
            base |= MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
        }
        if self.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        Status {
            base_mode: base,
            custom_mode: self.mode.custom_mode(self.config.autopilot).unwrap_or(0),
            system_status: if self.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mission_state: Some(self.mission_state),
        }
    }

    /// The next message to send.
    pub fn poll_transmit(&mut self) -> Option<Out> {
        self.outbox.pop_front()
    }

    /// When [`SimVehicle::advance_to`] must next run: the next GLOBAL_POSITION_INT, and at
    /// least every tenth of a simulated second (mission progress, a stalled target stream).
    pub fn deadline(&self) -> Duration {
        let soon = self.ticks + 10;
        let next = self
            .position_interval
            .map_or(soon, |_| self.next_position.min(soon));
        let next = self
            .power_streams
            .iter()
            .chain([&self.fence.stream])
            .filter(|(interval, _)| interval.is_some())
            .fold(next, |n, &(_, at)| n.min(at));
        STEP * u32::try_from(next).unwrap_or(u32::MAX)
    }

    /// The stored mission changed (an upload completed, or a clear): `items` as uploaded.
    /// A vehicle on the ground and disarmed moves to the mission's home (unless told to
    /// stay); one in AUTO flies the new mission from its current item.
    pub fn set_mission(&mut self, items: &[MissionItem]) {
        self.mission = items.to_vec();
        self.current_seq = 0;
        self.mission_state = if items.is_empty() {
            MissionState::MISSION_STATE_NO_MISSION
        } else {
            MissionState::MISSION_STATE_NOT_STARTED
        };
        if !self.config.stay_at_home && !self.armed && self.on_ground() {
            if let Some(home) = self.mission_home() {
                self.home = home;
                self.frame = frame_at(home);
                self.kin = Kinematics::default();
                self.place_fence();
            }
        }
        if let Task::Auto(_) = self.task {
            self.start_auto();
        }
    }

    /// Where a mission puts home: ArduPilot's seq 0, PX4's first global position (at the
    /// present ground altitude, which PX4 missions do not carry).
    fn mission_home(&self) -> Option<Home> {
        let item = match self.config.autopilot {
            Autopilot::ArduPilot => self.mission.first().filter(|i| is_global_frame(i.frame)),
            Autopilot::Px4 => self.mission.iter().find(|i| is_global_frame(i.frame)),
        }
        .filter(|i| (i.x, i.y) != (0, 0))?;
        Some(match self.config.autopilot {
            Autopilot::ArduPilot => Home::of_item(item),
            Autopilot::Px4 => Home {
                alt_amsl_m: self.home.alt_amsl_m,
                ..Home::of_item(item)
            },
        })
    }

    /// The ground station made item `seq` current: AUTO flies on from it.
    pub fn set_current(&mut self, seq: u16) {
        self.current_seq = seq;
        if let Task::Auto(_) = self.task {
            self.start_auto();
        }
    }

    /// Feeds one message from `from` at simulated time `now` (the vehicle first flies on
    /// to `now`); messages for other systems and the mission protocol's are ignored.
    // SET_MODE is deprecated in the dialect but still sent by ground stations (MAVProxy).
    #[allow(deprecated)]
    pub fn handle_message(&mut self, from: Peer, msg: &MavMessage, now: Duration) {
        self.advance_to(now);
        if !self.config.me.is_addressed_by(msg) {
            return;
        }
        match msg {
            MavMessage::COMMAND_LONG(c) => self.command(from, commands::Command::long(c)),
            MavMessage::COMMAND_INT(c) => self.command(from, commands::Command::int(c)),
            MavMessage::SET_MODE(m) if m.target_system == self.config.me.system => {
                // SET_MODE has no COMMAND_ACK; the next HEARTBEAT tells.
                if let Some(mode) = Mode::from_custom_mode(self.config.autopilot, m.custom_mode) {
                    let _ = self.set_mode(mode);
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => self.target_global(t),
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) => self.target_local(t),
            MavMessage::PARAM_REQUEST_READ(r) => self.read_param(from, r),
            _ => {}
        }
    }

    /// Flies on to simulated time `now`, one [`STEP`] at a time.
    pub fn advance_to(&mut self, now: Duration) {
        let end = ticks_of(now);
        while self.ticks < end {
            self.tick();
        }
    }

    fn tick(&mut self) {
        self.ticks += 1;
        let dt = STEP.as_secs_f64();
        let t = self.t_s();
        let mut events = Vec::new();
        let vehicle = self.config.vehicle;
        let max_speed = vehicle.max_speed_mps;
        match &mut self.task {
            Task::Ground => {}
            Task::Hold { at } => {
                let at = *at;
                self.kin
                    .pursue_xy([at[0], at[1]], [0.0; 2], max_speed, &vehicle, dt);
                self.kin.pursue_z(at[2], &self.vertical, dt);
            }
            Task::Climb { alt_m, then } => {
                let (alt_m, then) = (*alt_m, *then);
                self.kin.pursue_z(alt_m, &self.vertical, dt);
                if self.kin.p[2] >= alt_m - auto::ALTITUDE_REACHED_M {
                    self.mode = then;
                    let [x, y, _] = self.kin.p;
                    self.task = Task::Hold { at: [x, y, alt_m] };
                }
            }
            Task::Follow => self.follow(t, dt),
            Task::Auto(flight) => {
                let cx = Context {
                    items: &self.mission,
                    frame: &self.frame,
                    vehicle: &vehicle,
                    waypoints: &self.waypoints,
                    vertical: &self.vertical,
                    speed_scale: self.config.speed_scale,
                };
                flight.step(&mut self.kin, &cx, dt, &mut events);
            }
            Task::Rtl => {
                let speed = (self.speed_mps * self.config.speed_scale).min(max_speed);
                self.kin.pursue_xy([0.0; 2], [0.0; 2], speed, &vehicle, dt);
                if crate::plane::norm(self.kin.xy()) < 0.5 && self.kin.ground_speed() < 0.2 {
                    self.task = Task::Land;
                }
            }
            Task::Land => {
                let xy = self.kin.xy();
                self.kin.pursue_xy(xy, [0.0; 2], max_speed, &vehicle, dt);
                self.kin.descend(&self.vertical, dt);
                if self.kin.p[2] <= 0.0 {
                    self.touch_down();
                }
            }
        }
        for event in events {
            self.on_mission_event(event);
        }
        if self.position_interval.is_some() && self.ticks >= self.next_position {
            self.send_position();
        }
        self.draw_power(dt);
        self.watch_fence();
    }

    fn on_mission_event(&mut self, event: Event) {
        match event {
            Event::Current(seq) => self.current_seq = seq,
            Event::Reached(seq) => self.send(
                None,
                MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }),
            ),
            Event::Landed => self.touch_down(),
            Event::Complete => {
                self.mission_state = MissionState::MISSION_STATE_COMPLETE;
                // PX4 holds in AUTO.LOITER after its mission; ArduCopter stays in AUTO.
                if self.config.autopilot == Autopilot::Px4 && self.armed {
                    self.mode = Mode::Loiter;
                    self.task = Task::Hold { at: self.kin.p };
                }
            }
        }
    }

    /// Landed: both autopilots disarm.
    fn touch_down(&mut self) {
        self.kin = Kinematics::at_rest([self.kin.p[0], self.kin.p[1], 0.0]);
        self.armed = false;
        self.task = Task::Ground;
        self.text(MavSeverity::MAV_SEVERITY_INFO, "Landed, disarmed");
    }

    /// Starts (or restarts) the mission at the current item; ArduPilot's seq 0 is home, so
    /// it starts at 1.
    fn start_auto(&mut self) {
        if self.config.autopilot == Autopilot::ArduPilot && self.current_seq == 0 {
            self.current_seq = 1;
        }
        self.mission_state = MissionState::MISSION_STATE_ACTIVE;
        self.task = Task::Auto(Box::new(Auto::start(self.current_seq, self.speed_mps)));
    }

    /// GLOBAL_POSITION_INT now, the position with GPS noise. Before the fix there is no
    /// position: ArduCopter reports 0°, 0° (its location unset), PX4 sends nothing.
    fn send_position(&mut self) {
        if let Some(interval) = self.position_interval {
            self.next_position = self.ticks + interval;
        }
        if !self.has_fix() {
            if self.config.autopilot == Autopilot::ArduPilot {
                let ms = u32::try_from(self.time().as_millis()).unwrap_or(u32::MAX);
                self.send(
                    None,
                    MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                        time_boot_ms: ms,
                        hdg: u16::MAX,
                        ..GLOBAL_POSITION_INT_DATA::default()
                    }),
                );
            }
            return;
        }
        let noise = self.noise.draw();
        let p = self.kin.p;
        let g = self
            .frame
            .to_geodetic([p[0] + noise[0], p[1] + noise[1], p[2]]);
        let v = self.kin.v;
        let cm = |x: f64| (x * 100.0).round().clamp(-32767.0, 32767.0) as i16;
        let hdg = if self.kin.ground_speed() > 0.1 {
            // Checked finite: the speed is above zero.
            (v[0].atan2(v[1]).to_degrees().rem_euclid(360.0) * 100.0).round() as u16
        } else {
            u16::MAX
        };
        let ms = u32::try_from(self.time().as_millis()).unwrap_or(u32::MAX);
        self.send(
            None,
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms,
                lat: deg_to_e7(g.lat_deg),
                lon: deg_to_e7(g.lon_deg),
                alt: (g.alt_m * 1000.0).round() as i32,
                relative_alt: (p[2] * 1000.0).round() as i32,
                vx: cm(v[1]),
                vy: cm(v[0]),
                vz: cm(-v[2]),
                hdg,
            }),
        );
    }

    fn send(&mut self, to: Option<Peer>, msg: MavMessage) {
        self.outbox.push_back(Out { to, msg });
    }

    fn text(&mut self, severity: MavSeverity, text: &str) {
        self.send(
            None,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: text.into(),
                id: 0,
                chunk_seq: 0,
            }),
        );
    }
}
