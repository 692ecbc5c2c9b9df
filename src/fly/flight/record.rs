//! What the flight reports as it goes: a sample per position report (a row of
//! flight.csv), the events for the observer, and the counts for the record.

use crate::fly::Fix;

/// One position report with what the flight made of it: a row of flight.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub fix: Fix,
    /// The vehicle in the plan's frame (east, north).
    pub position_m: [f64; 2],
    /// Plan time (vehicle time − time zero), once time zero is known.
    pub plan_t_s: Option<f64>,
    /// Where the plan is then.
    pub plan_m: Option<[f64; 2]>,
    /// How far the vehicle is behind the plan along the path (negative: ahead).
    pub along_error_m: Option<f64>,
    /// Signed distance from the planned path (positive: left).
    pub cross_error_m: Option<f64>,
    /// The speed (pacing) or setpoint speed (following) in force.
    pub commanded_mps: Option<f64>,
    /// The battery's last voltage and current, V and A.
    pub battery_v: Option<f64>,
    pub battery_a: Option<f64>,
    /// Energy drawn since time zero, Wh, by the best source reported.
    pub consumed_wh: Option<f64>,
    /// Outside the fence by the last FENCE_STATUS (ArduPilot; `None` before one, on PX4
    /// and for a plan without zones).
    pub fence_breached: Option<bool>,
    /// Breaches so far in the flight (`None` until known: a plan without zones, or
    /// ArduPilot before its first FENCE_STATUS).
    pub fence_breaches: Option<u32>,
}

/// What the flight did, for the observer.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A step of the sequence, or what it waits for, in words.
    Said(String),
    /// A position report, recorded.
    Sample(Sample),
    /// The loop's time zero was found (vehicle time).
    TimeZero(f64),
    /// The vehicle said something (STATUSTEXT).
    VehicleText(String),
}

/// Counts for the record.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// DO_CHANGE_SPEED commands sent.
    pub speed_commands: u32,
    /// … of which the vehicle rejected.
    pub rejected_commands: u32,
}
