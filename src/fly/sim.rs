//! A small kinematic autopilot for the flight's tests, on simulated time: modes, arming
//! refused until a GPS fix, GUIDED take-off, AUTO flying the mission's waypoints at their
//! speed items (a DO_CHANGE_SPEED command in force until the next speed item), GUIDED
//! position+velocity targets, a speed factor and GPS noise on what it reports.

use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};

use super::{AckResult, Command, CommandKind, Fix, Mode, Telemetry};
use crate::convert::fidelity::Route;
use crate::geo::{Geodetic, LocalFrame};
use crate::plane::{dist, norm, sub};

const ACCEL_MPS2: f64 = 2.0;
const BRAKE_MPS2: f64 = 2.6;
const CLIMB_MPS: f64 = 2.5;
const WP_RADIUS_M: f64 = 2.0;
const STEP_S: f64 = 0.01;

/// How the simulated vehicle misbehaves.
#[derive(Debug, Clone, Copy)]
pub struct Faults {
    /// It flies this factor × the commanded speed.
    pub speed_scale: f64,
    /// Standard deviation of the noise on reported positions, each axis, metres (as the
    /// mock's --gps-noise-m).
    pub gps_noise_m: f64,
    /// Arming is refused until this vehicle time.
    pub gps_fix_s: f64,
    /// Speed commands are answered MAV_RESULT_DENIED.
    pub reject_speed: bool,
    /// AUTO is refused (MAV_RESULT_DENIED).
    pub refuse_auto: bool,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            speed_scale: 1.0,
            gps_noise_m: 0.0,
            gps_fix_s: 3.0,
            reject_speed: false,
            refuse_auto: false,
        }
    }
}

/// The simulated vehicle.
pub struct SimVehicle {
    frame: LocalFrame,
    route: Route,
    takeoff_alt_m: f64,
    /// Whether leg i's speed came with its own speed item (which resets a command).
    speed_item: Vec<bool>,
    faults: Faults,
    rng: SmallRng,
    pub t_s: f64,
    pub p_m: [f64; 2],
    v_mps: [f64; 2],
    pub alt_m: f64,
    climb_to_m: Option<f64>,
    pub armed: bool,
    pub mode: Mode,
    leg: usize,
    commanded_mps: Option<f64>,
    target: Option<(f64, [f64; 2], [f64; 2])>,
    positions_hz: f64,
    next_position_s: f64,
    next_heartbeat_s: f64,
    out: Vec<Telemetry>,
}

impl SimVehicle {
    /// A vehicle on the ground at `start_m` holding the mission `route`.
    pub fn new(
        frame: LocalFrame,
        route: Route,
        takeoff_alt_m: f64,
        start_m: [f64; 2],
        faults: Faults,
    ) -> Self {
        let speed_item = route
            .legs
            .iter()
            .enumerate()
            .map(|(i, l)| i == 0 || (l.speed_mps - route.legs[i - 1].speed_mps).abs() > 1e-6)
            .collect();
        Self {
            frame,
            route,
            takeoff_alt_m,
            speed_item,
            faults,
            rng: SmallRng::seed_from_u64(7),
            t_s: 100.0,
            p_m: start_m,
            v_mps: [0.0, 0.0],
            alt_m: 0.0,
            climb_to_m: None,
            armed: false,
            mode: Mode::Loiter,
            leg: 0,
            commanded_mps: None,
            target: None,
            positions_hz: 1.0,
            next_position_s: 100.0,
            next_heartbeat_s: 100.0,
            out: Vec::new(),
        }
    }

    fn ack(&mut self, command: CommandKind, result: AckResult) {
        self.out.push(Telemetry::Ack { command, result });
    }

    /// Takes one command.
    pub fn command(&mut self, command: &Command) {
        let ok = AckResult::Accepted;
        let denied = AckResult::Failed(2);
        match *command {
            Command::StreamPositions { hz } => {
                self.positions_hz = hz;
                self.ack(CommandKind::MessageInterval, ok);
            }
            Command::SetMode(Mode::Auto) if self.faults.refuse_auto => {
                self.ack(CommandKind::SetMode, denied)
            }
            Command::SetMode(mode) => {
                self.mode = mode;
                self.target = None;
                self.ack(CommandKind::SetMode, ok);
            }
            Command::Arm if self.t_s < self.faults.gps_fix_s + 100.0 => {
                self.out.push(Telemetry::Text("PreArm: Need 3D Fix".into()));
                self.ack(CommandKind::Arm, AckResult::Failed(4));
            }
            Command::Arm => {
                self.armed = true;
                self.ack(CommandKind::Arm, ok);
            }
            Command::Takeoff { alt_m } if self.armed && self.mode == Mode::Guided => {
                self.climb_to_m = Some(alt_m);
                self.ack(CommandKind::Takeoff, ok);
            }
            Command::Takeoff { .. } => self.ack(CommandKind::Takeoff, denied),
            Command::MissionStart => {
                self.mode = Mode::Auto;
                self.ack(CommandKind::MissionStart, ok);
            }
            Command::ChangeSpeed { .. } if self.faults.reject_speed => {
                self.ack(CommandKind::ChangeSpeed, denied)
            }
            Command::ChangeSpeed { mps } => {
                self.commanded_mps = Some(mps);
                self.ack(CommandKind::ChangeSpeed, ok);
            }
            Command::Setpoint(s) => {
                let enu = self.frame.to_enu(&Geodetic {
                    lat_deg: s.lat_deg,
                    lon_deg: s.lon_deg,
                    alt_m: self.frame.origin().alt_m + s.alt_rel_m,
                });
                let [vn, ve] = s.velocity_ne_mps;
                self.target = Some((s.time_s, [enu[0], enu[1]], [ve, vn]));
                if self.mode == Mode::Offboard && self.armed {
                    self.climb_to_m = Some(s.alt_rel_m);
                }
            }
        }
    }

    /// Advances the vehicle by `dt_s` and returns what it sent meanwhile.
    pub fn run(&mut self, dt_s: f64) -> Vec<Telemetry> {
        let end = self.t_s + dt_s;
        while self.t_s < end - 1e-9 {
            self.step();
            self.t_s += STEP_S;
            if self.t_s >= self.next_position_s - 1e-9 {
                self.next_position_s += 1.0 / self.positions_hz;
                let fix = self.fix();
                self.out.push(Telemetry::Position(fix));
            }
            if self.t_s >= self.next_heartbeat_s - 1e-9 {
                self.next_heartbeat_s += 1.0;
                self.out.push(Telemetry::Heartbeat {
                    armed: self.armed,
                    mode: self.mode,
                });
            }
        }
        std::mem::take(&mut self.out)
    }

    fn fix(&mut self) -> Fix {
        let sigma = self.faults.gps_noise_m;
        let mut gauss = || {
            // Box–Muller.
            let (u, v): (f64, f64) = (self.rng.random::<f64>().max(1e-12), self.rng.random());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let noisy = [self.p_m[0] + sigma * gauss(), self.p_m[1] + sigma * gauss()];
        let g = self.frame.to_geodetic([noisy[0], noisy[1], self.alt_m]);
        Fix {
            time_s: self.t_s,
            lat_deg: g.lat_deg,
            lon_deg: g.lon_deg,
            alt_rel_m: self.alt_m,
        }
    }

    fn step(&mut self) {
        if let Some(to) = self.climb_to_m {
            self.alt_m = (self.alt_m + CLIMB_MPS * STEP_S).min(to);
            if self.alt_m >= to {
                self.climb_to_m = None;
            }
        }
        let airborne = self.armed && self.alt_m > 1.0;
        let want = match self.mode {
            Mode::Auto if self.armed && self.alt_m < self.takeoff_alt_m - 0.5 => {
                self.climb_to_m = Some(self.takeoff_alt_m);
                [0.0, 0.0]
            }
            Mode::Auto if airborne => self.auto_velocity(),
            Mode::Guided | Mode::Offboard if airborne => self.guided_velocity(),
            _ => [0.0, 0.0],
        };
        // Acceleration-limited towards the wanted velocity.
        let dv = sub(want, self.v_mps);
        let limit = if norm(want) < norm(self.v_mps) {
            BRAKE_MPS2
        } else {
            ACCEL_MPS2
        } * STEP_S;
        let n = norm(dv);
        let k = if n > limit { limit / n } else { 1.0 };
        self.v_mps = [self.v_mps[0] + k * dv[0], self.v_mps[1] + k * dv[1]];
        self.p_m = [
            self.p_m[0] + self.v_mps[0] * STEP_S,
            self.p_m[1] + self.v_mps[1] * STEP_S,
        ];
    }

    fn auto_velocity(&mut self) -> [f64; 2] {
        let legs = &self.route.legs;
        if self.leg >= legs.len() {
            return [0.0, 0.0];
        }
        let last = self.leg + 1 == legs.len();
        let to = legs[self.leg].to_m;
        let d = dist(self.p_m, to);
        if !last && d <= WP_RADIUS_M {
            self.leg += 1;
            if self.speed_item[self.leg] {
                self.commanded_mps = None;
            }
            return self.auto_velocity();
        }
        let leg_speed = self.commanded_mps.unwrap_or(legs[self.leg].speed_mps);
        let mut speed = leg_speed * self.faults.speed_scale;
        if last {
            speed = speed.min((2.0 * BRAKE_MPS2 * d).sqrt());
            if d < 0.05 {
                self.leg += 1;
                return [0.0, 0.0];
            }
        }
        // Along the leg's line, as the autopilot's position controller tracks it.
        let from = match self.leg {
            0 => self.route.start_m,
            k => legs[k - 1].to_m,
        };
        let u = crate::plane::unit(sub(to, from));
        let rel = sub(self.p_m, from);
        let off = rel[0] * u[1] - rel[1] * u[0];
        let back = [-u[1] * off, u[0] * off];
        [u[0] * speed + back[0], u[1] * speed + back[1]]
    }

    fn guided_velocity(&self) -> [f64; 2] {
        let Some((t, p, v)) = self.target else {
            return [0.0, 0.0];
        };
        // ArduPilot advances a position+velocity target by its velocity.
        let ahead = self.t_s - t;
        let goal = [p[0] + v[0] * ahead, p[1] + v[1] * ahead];
        let e = sub(goal, self.p_m);
        [
            (v[0] + 1.5 * e[0]) * self.faults.speed_scale,
            (v[1] + 1.5 * e[1]) * self.faults.speed_scale,
        ]
    }
}
