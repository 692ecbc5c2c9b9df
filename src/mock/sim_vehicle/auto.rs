//! AUTO: the stored mission flown item by item from the current one. Runs of NAV_WAYPOINTs
//! (with the DO_CHANGE_SPEED items between them) are flown by the firmware's waypoint
//! navigation ([`WpNav`], its limits from the vehicle's parameters); take-off, loiter,
//! land and RTL items use the position controller. A speed item between two waypoints
//! runs when the second becomes current, as the vehicle passes the first (ArduPilot's
//! mission runs the DO items it passes over on its way to the next NAV item).
//!
//! Owns the mission's progress (current item, items reached, the speed in force) and the
//! mapping of route legs back to item seqs. Must not: know modes or send messages (it
//! reports [`Event`]s to the vehicle).

use mavlink::dialects::common::{MavCmd, MavFrame};

use crate::convert::route::{Leg, Route};
use crate::convert::vehicle::Vehicle;
use crate::convert::wpnav::{Shaping, WpNav};
use crate::geo::{e7_to_deg, Geodetic, LocalFrame};
use crate::mission::{is_do_command, is_global_frame, MissionItem};
use crate::mock::sim_vehicle::motion::{Kinematics, Vertical};
use crate::plane::dist;

/// A take-off item is complete this close below its altitude.
pub const ALTITUDE_REACHED_M: f64 = 0.1;

/// What the mission did in a step, for the vehicle to report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The item now current (MISSION_CURRENT).
    Current(u16),
    /// A NAV item was reached (MISSION_ITEM_REACHED).
    Reached(u16),
    /// A land item touched down.
    Landed,
    /// No items left: the mission is complete.
    Complete,
}

/// What the mission flies in: the stored items, the frame they are placed in, and the
/// vehicle that flies them.
pub struct Context<'a> {
    /// The mission as uploaded.
    pub items: &'a [MissionItem],
    /// The home frame (origin at home, on the ground).
    pub frame: &'a LocalFrame,
    /// The converter's vehicle model (the position controller's limits).
    pub vehicle: &'a Vehicle,
    /// AUTO's waypoint limits, from the parameters, and how speed changes are shaped.
    pub waypoints: &'a (Vehicle, Shaping),
    /// Climb and descent rates.
    pub vertical: &'a Vertical,
    /// The vehicle flies this many times the commanded ground speed.
    pub speed_scale: f64,
}

#[derive(Debug, Clone)]
enum Phase {
    /// About to start the current item.
    Next,
    /// Climbing to `alt_m` where it is.
    Takeoff { alt_m: f64 },
    /// A run of waypoints: the navigation, each leg's item seq and altitude, and how
    /// many of its passages were reported.
    Legs {
        flyer: Box<WpNav>,
        seqs: Vec<u16>,
        alts: Vec<f64>,
        reported: usize,
    },
    /// Flying to a point, then holding (LOITER_UNLIM) or landing (LAND, RTL).
    Goto { to: [f64; 3], land: bool },
    /// Descending where it is.
    Land,
    /// No items left: holding at `at`.
    Done { at: [f64; 3] },
}

/// The mission in progress.
#[derive(Debug, Clone)]
pub struct Auto {
    seq: u16,
    phase: Phase,
    /// The ground speed in force (unscaled): the last DO_CHANGE_SPEED, item or command.
    speed_mps: f64,
}

impl Auto {
    /// Starts the mission at item `seq`, flying `speed_mps` until a speed item says
    /// otherwise.
    pub fn start(seq: u16, speed_mps: f64) -> Self {
        Self {
            seq,
            phase: Phase::Next,
            speed_mps,
        }
    }

    /// A DO_CHANGE_SPEED command: flown at `speed_mps` (scaled by `speed_scale`) as the
    /// waypoint navigation takes it, until a later speed item; items flown outside a run
    /// of waypoints keep it.
    pub fn command_speed(&mut self, speed_mps: f64, speed_scale: f64) {
        self.speed_mps = speed_mps;
        if let Phase::Legs { flyer, .. } = &mut self.phase {
            flyer.change_speed(speed_mps * speed_scale);
        }
    }

    /// Flies `dt` seconds on, moving `kin`, and says what happened in `events`.
    pub fn step(
        &mut self,
        kin: &mut Kinematics,
        cx: &Context<'_>,
        dt: f64,
        events: &mut Vec<Event>,
    ) {
        if matches!(self.phase, Phase::Next) {
            self.begin(kin, cx, events);
        }
        let max_speed = (self.speed_mps * cx.speed_scale).min(cx.vehicle.max_speed_mps);
        match &mut self.phase {
            Phase::Next => {}
            Phase::Takeoff { alt_m } => {
                let (alt_m, xy) = (*alt_m, kin.xy());
                kin.pursue_xy(xy, [0.0; 2], max_speed, cx.vehicle, dt);
                kin.pursue_z(alt_m, cx.vertical, dt);
                if kin.p[2] >= alt_m - ALTITUDE_REACHED_M {
                    self.finish_item(events);
                }
            }
            Phase::Legs {
                flyer,
                seqs,
                alts,
                reported,
            } => {
                flyer.step(dt);
                let p = flyer.position_m();
                let v = flyer.velocity_mps();
                (kin.p[0], kin.p[1], kin.v[0], kin.v[1]) = (p[0], p[1], v[0], v[1]);
                kin.pursue_z(alts[flyer.leg()], cx.vertical, dt);
                while *reported < flyer.passages().len() {
                    events.push(Event::Reached(seqs[*reported]));
                    *reported += 1;
                }
                let last = seqs[seqs.len() - 1];
                let current = if flyer.done() {
                    last + 1
                } else {
                    seqs[flyer.leg()]
                };
                if current != self.seq {
                    self.seq = current;
                    events.push(Event::Current(current));
                }
                if flyer.done() {
                    self.phase = Phase::Next;
                }
            }
            Phase::Goto { to, land } => {
                let (to, land) = (*to, *land);
                kin.pursue_xy([to[0], to[1]], [0.0; 2], max_speed, cx.vehicle, dt);
                kin.pursue_z(to[2], cx.vertical, dt);
                let there = dist(kin.xy(), [to[0], to[1]]) < 0.5 && kin.ground_speed() < 0.2;
                if there {
                    self.phase = if land {
                        Phase::Land
                    } else {
                        events.push(Event::Reached(self.seq));
                        Phase::Done { at: kin.p }
                    };
                }
            }
            Phase::Land => {
                let xy = kin.xy();
                kin.pursue_xy(xy, [0.0; 2], max_speed, cx.vehicle, dt);
                kin.descend(cx.vertical, dt);
                if kin.p[2] <= 0.0 {
                    events.push(Event::Reached(self.seq));
                    events.push(Event::Landed);
                    self.phase = Phase::Done { at: kin.p };
                    events.push(Event::Complete);
                }
            }
            Phase::Done { at } => {
                let at = *at;
                if at[2] > 0.0 {
                    kin.pursue_xy([at[0], at[1]], [0.0; 2], max_speed, cx.vehicle, dt);
                    kin.pursue_z(at[2], cx.vertical, dt);
                }
            }
        }
    }

    /// The current item is reached: the next one is current.
    fn finish_item(&mut self, events: &mut Vec<Event>) {
        events.push(Event::Reached(self.seq));
        self.seq += 1;
        events.push(Event::Current(self.seq));
        self.phase = Phase::Next;
    }

    /// Starts the current item, skipping (and applying) DO items first.
    fn begin(&mut self, kin: &Kinematics, cx: &Context<'_>, events: &mut Vec<Event>) {
        let start = self.seq;
        loop {
            let Some(item) = cx.items.get(usize::from(self.seq)) else {
                self.phase = Phase::Done { at: kin.p };
                events.push(Event::Complete);
                break;
            };
            match item.command {
                MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
                    self.apply_speed_item(item);
                    self.seq += 1;
                }
                c if is_do_command(c) => self.seq += 1,
                MavCmd::MAV_CMD_NAV_TAKEOFF => {
                    self.phase = Phase::Takeoff {
                        alt_m: altitude_m(item, cx.frame),
                    };
                    break;
                }
                MavCmd::MAV_CMD_NAV_WAYPOINT | MavCmd::MAV_CMD_NAV_SPLINE_WAYPOINT
                    if is_global_frame(item.frame) =>
                {
                    self.phase = self.legs(kin, cx);
                    break;
                }
                MavCmd::MAV_CMD_NAV_LOITER_UNLIM | MavCmd::MAV_CMD_NAV_LAND => {
                    let to = if is_global_frame(item.frame) && (item.x, item.y) != (0, 0) {
                        let p = local(item, cx.frame);
                        [p[0], p[1], kin.p[2]]
                    } else {
                        kin.p
                    };
                    let land = item.command == MavCmd::MAV_CMD_NAV_LAND;
                    self.phase = Phase::Goto { to, land };
                    break;
                }
                MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                    self.phase = Phase::Goto {
                        to: [0.0, 0.0, kin.p[2]],
                        land: true,
                    };
                    break;
                }
                // A NAV command the mock does not fly: passed over.
                _ => self.seq += 1,
            }
        }
        if self.seq != start {
            events.push(Event::Current(self.seq));
        }
    }

    /// Applies a DO_CHANGE_SPEED item; true when it set a speed.
    fn apply_speed_item(&mut self, item: &MissionItem) -> bool {
        // Speed types 0 (air) and 1 (ground) are both the horizontal speed on a copter;
        // -1 and -2 (no change, default) leave it.
        let sets = item.param1 <= 1.0 && item.param2.is_finite() && item.param2 > 0.0;
        if sets {
            self.speed_mps = f64::from(item.param2);
        }
        sets
    }

    /// The run of waypoints from the current item, as one route for the flyer.
    fn legs(&mut self, kin: &Kinematics, cx: &Context<'_>) -> Phase {
        let mut legs = Vec::new();
        let (mut seqs, mut alts, mut items) = (Vec::new(), Vec::new(), Vec::new());
        let start_mps = self.speed_mps * cx.speed_scale;
        let mut own = None;
        for item in &cx.items[usize::from(self.seq)..] {
            match item.command {
                MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
                    if self.apply_speed_item(item) {
                        own = Some(self.speed_mps * cx.speed_scale);
                    }
                }
                MavCmd::MAV_CMD_NAV_WAYPOINT | MavCmd::MAV_CMD_NAV_SPLINE_WAYPOINT
                    if is_global_frame(item.frame) =>
                {
                    legs.push(Leg {
                        to_m: local(item, cx.frame),
                        speed_mps: self.speed_mps * cx.speed_scale,
                        hold_s: if item.param1.is_finite() {
                            f64::from(item.param1.max(0.0))
                        } else {
                            0.0
                        },
                    });
                    seqs.push(item.seq);
                    alts.push(altitude_m(item, cx.frame));
                    items.push(own.take());
                }
                c if is_do_command(c) => {}
                _ => break,
            }
        }
        let route = Route {
            start_m: kin.xy(),
            legs,
            run_up: false,
        };
        let (limits, shaping) = *cx.waypoints;
        Phase::Legs {
            flyer: Box::new(WpNav::new(&route, items, limits, shaping, start_mps)),
            seqs,
            alts,
            reported: 0,
        }
    }
}

/// An item's horizontal position in the home frame.
fn local(item: &MissionItem, frame: &LocalFrame) -> [f64; 2] {
    let g = Geodetic {
        lat_deg: e7_to_deg(item.x),
        lon_deg: e7_to_deg(item.y),
        alt_m: frame.origin().alt_m,
    };
    let p = frame.to_enu(&g);
    [p[0], p[1]]
}

/// An item's altitude above home: relative frames as they are, AMSL ones less home's.
#[allow(deprecated)]
fn altitude_m(item: &MissionItem, frame: &LocalFrame) -> f64 {
    match item.frame {
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => {
            f64::from(item.z) - frame.origin().alt_m
        }
        _ => f64::from(item.z),
    }
}
