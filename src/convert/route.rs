//! A mission in the plan's local frame as the replay flies it: legs to waypoints, each with
//! its speed command and hold time. Shared by the path geometry (`path.rs`), the
//! replay ([`super::fidelity`]) and whoever builds routes (the converter, the flying mock);
//! owns no behaviour. Must not: know about formats or the replay.

/// One leg of a route: fly to `to_m` at `speed_mps` (the speed command in force for this
/// leg, applied when the previous waypoint completes), then hold `hold_s` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub to_m: [f64; 2],
    pub speed_mps: f64,
    pub hold_s: f64,
}

/// A mission in the plan's local frame, as the replay flies it.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Where the vehicle is after the takeoff, at rest at altitude H.
    pub start_m: [f64; 2],
    pub legs: Vec<Leg>,
    /// True when the first leg is a run-up: time zero is passing its end (q0) instead of
    /// leaving the start.
    pub run_up: bool,
}
