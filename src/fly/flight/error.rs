//! Why a flight fails: one variant per way the vehicle, the link or the pilot can end it.

use super::{ARRIVED_M, PASS_Q0_S, TAKEOFF_RADIUS_M};
use crate::fly::limits::Exceeded;
use crate::fly::params::{RESEND, TRIES};
use crate::fly::Mode;

/// Why the flight failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlyError {
    /// No position reports came at all.
    #[error("no GLOBAL_POSITION_INT from the vehicle within {waited_s:.0} s of asking for it")]
    NoTelemetry { waited_s: f64 },
    /// Position reports came, but never with a position (ArduPilot's 0°, 0° before a fix).
    #[error("the vehicle reported no position (GLOBAL_POSITION_INT at 0°, 0°: no GPS fix) for {waited_s:.0} s")]
    NoPosition { waited_s: f64 },
    /// Position reports stopped.
    #[error("telemetry stopped: no position report for {silent_s:.1} s{}", if *.following { "; the vehicle's own failsafe applies" } else { "; the vehicle flies its mission on, open loop" })]
    TelemetryStopped { silent_s: f64, following: bool },
    /// The vehicle is not at the take-off point.
    #[error("the vehicle is {distance_m:.1} m from the mission's take-off point (it is at {lat_deg:.7}, {lon_deg:.7}: east {east_m:.1} m, north {north_m:.1} m of the plan's origin; the take-off point is at east {takeoff_east_m:.1} m, north {takeoff_north_m:.1} m); expected within {TAKEOFF_RADIUS_M} m")]
    FarFromTakeoff {
        distance_m: f64,
        lat_deg: f64,
        lon_deg: f64,
        east_m: f64,
        north_m: f64,
        takeoff_east_m: f64,
        takeoff_north_m: f64,
    },
    /// The pilot never started it.
    #[error("the pilot did not {wanted} within {waited_s:.0} s (the vehicle is {state})")]
    NeverStarted {
        wanted: String,
        waited_s: f64,
        state: String,
    },
    /// Arming was refused until the wait ended.
    #[error("arming refused for {waited_s:.0} s{}", .last_text.as_ref().map_or_else(String::new, |t| format!(" (the vehicle said: {t})")))]
    ArmingRefused {
        waited_s: f64,
        last_text: Option<String>,
    },
    /// A command of the sequence failed or had no effect.
    #[error("{what} failed: {why}")]
    Command { what: String, why: String },
    /// The vehicle did not reach the take-off altitude.
    #[error("the vehicle climbed to {alt_m:.1} m of the {target_m:.1} m take-off altitude in {waited_s:.0} s")]
    NoClimb {
        alt_m: f64,
        target_m: f64,
        waited_s: f64,
    },
    /// The vehicle left the mode the flight needs (a pilot took over, a failsafe).
    #[error("the vehicle left {wanted} for {now} at plan time {at_s:.1} s; stopped commanding")]
    LeftMode { wanted: Mode, now: Mode, at_s: f64 },
    /// The vehicle never passed q0.
    #[error("the vehicle did not pass q0 within {PASS_Q0_S} s of starting (it is {distance_m:.1} m from it)")]
    NeverPassedQ0 { distance_m: f64 },
    /// The vehicle did not reach qF.
    #[error("the vehicle did not come within {ARRIVED_M} m of qF by plan time {at_s:.0} s (it is {distance_m:.1} m from it)")]
    NotArrived { at_s: f64, distance_m: f64 },
    /// Speed commands were rejected: the flight was (partly) open loop.
    #[error("the vehicle rejected {rejected} of {sent} speed commands (last MAV_RESULT {result}); those stretches were flown open loop")]
    SpeedRejected {
        rejected: u32,
        sent: u32,
        result: u8,
    },
    /// The plan needs more than the allowed share of a limit the vehicle's parameters set.
    #[error("the plan exceeds {:.0}% of the vehicle's limits in {mode}; not arming (--no-limit-check flies it anyway):{}", 100.0 * .share, .exceeded.iter().map(|e| format!("\n  {e}")).collect::<String>())]
    BeyondLimits {
        mode: &'static str,
        share: f64,
        exceeded: Vec<Exceeded>,
    },
    /// The vehicle did not answer for some of the parameters that bound the mode.
    #[error("the vehicle did not answer PARAM_REQUEST_READ for {} ({TRIES} asks, {} s apart); not arming without its limits (--no-limit-check flies without them)", crate::fly::params::spelled(.missing), RESEND.as_secs())]
    ParamsUnanswered { missing: Vec<&'static str> },
    /// The vehicle sent no EKF origin: ArduCopter's LOCAL_NED targets are relative to it.
    #[error("the vehicle sent no GPS_GLOBAL_ORIGIN ({}); LOCAL_NED targets are relative to the EKF origin: no origin, no follow", match .refused { Some(r) => format!("MAV_CMD_REQUEST_MESSAGE 49 answered MAV_RESULT {r}"), None => format!("asked {} times, 1.5 s apart, with MAV_CMD_REQUEST_MESSAGE 49", .asks) })]
    NoOrigin { asks: u32, refused: Option<u8> },
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
}
