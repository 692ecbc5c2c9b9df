//! The vehicle's limits against the plan's peaks: which parameters bound the mode a plan
//! is flown in, what each allows, and what a plan beyond a share of it needs changed.
//!
//! ArduCopter, followed in GUIDED: acceleration against g·tan(lean), lean = PSC_ANGLE_MAX
//! (degrees) when > 0, else ANGLE_MAX (centidegrees; ATC_ANGLE_MAX in degrees on 4.7),
//! which bounds the total (the stream
//! sends the acceleration as feed-forward, so WPNAV_ACCEL, which bounds only the
//! correction toward the target, does not carry it); jerk against PSC_JERK_XY (4.7:
//! PSC_JERK_NE). ArduCopter in AUTO: WPNAV_SPEED, WPNAV_ACCEL,
//! WPNAV_JERK. PX4 OFFBOARD: MPC_XY_VEL_MAX and g·tan(MPC_TILTMAX_AIR); PX4 AUTO:
//! MPC_XY_VEL_MAX, MPC_ACC_HOR, MPC_JERK_AUTO. Must not: read or write parameters (the
//! flight reads them through [`super::params`]; nothing here sets one).

use std::fmt;

use super::flight::How;
use super::params::Values;
use crate::mission::Autopilot;
use crate::scenario::Scenario;
use crate::system::{max_acceleration_mps2, max_jerk_mps3, velocities_mps};

/// Standard gravity, m/s².
const G_MPS2: f64 = 9.80665;
/// The share of each bound a plan may use unless told otherwise (`--limit-share`).
pub const DEFAULT_SHARE: f64 = 0.9;

/// A plan's peaks: speed max `‖v[n]‖`, acceleration max `‖v[n+1] − v[n]‖/δ`, jerk max
/// `‖v[n+1] − 2v[n] + v[n−1]‖/δ²` (from rest at an end at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    pub speed_mps: f64,
    pub acceleration_mps2: f64,
    pub jerk_mps3: f64,
}

impl Peaks {
    /// The peaks of `trajectory` planned for `s`.
    pub fn of(s: &Scenario, trajectory: &[[f64; 2]]) -> Self {
        Self {
            speed_mps: velocities_mps(s, trajectory)
                .into_iter()
                .map(crate::plane::norm)
                .fold(0.0, f64::max),
            acceleration_mps2: max_acceleration_mps2(s, trajectory),
            jerk_mps3: max_jerk_mps3(s, trajectory),
        }
    }
}

/// What a bound limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Speed,
    Acceleration,
    Jerk,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Speed => "speed",
            Quantity::Acceleration => "acceleration",
            Quantity::Jerk => "jerk",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Quantity::Speed => "m/s",
            Quantity::Acceleration => "m/s²",
            Quantity::Jerk => "m/s³",
        }
    }

    fn of(self, peaks: &Peaks) -> f64 {
        match self {
            Quantity::Speed => peaks.speed_mps,
            Quantity::Acceleration => peaks.acceleration_mps2,
            Quantity::Jerk => peaks.jerk_mps3,
        }
    }
}

/// How a parameter's value becomes a bound in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    /// The value times `si` (cm/s: 0.01).
    Linear { si: f64 },
    /// A lean angle of the value times `deg` degrees: g·tan(lean).
    Lean { deg: f64 },
}

/// One parameter bounding one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bound {
    param: &'static str,
    quantity: Quantity,
    unit: &'static str,
    scale: Scale,
    /// The resolution a suggested value is rounded up to, in the parameter's units.
    step: f64,
}

const fn linear(param: &'static str, quantity: Quantity, unit: &'static str, si: f64) -> Bound {
    let step = if si < 1.0 { 1.0 } else { 0.1 };
    Bound {
        param,
        quantity,
        unit,
        scale: Scale::Linear { si },
        step,
    }
}

/// A lean angle of the value times `deg` degrees, bounding the acceleration as g·tan(lean).
const fn lean(param: &'static str, unit: &'static str, deg: f64, step: f64) -> Bound {
    Bound {
        param,
        quantity: Quantity::Acceleration,
        unit,
        scale: Scale::Lean { deg },
        step,
    }
}

const WPNAV_SPEED: Bound = linear("WPNAV_SPEED", Quantity::Speed, "cm/s", 0.01);
const WPNAV_ACCEL: Bound = linear("WPNAV_ACCEL", Quantity::Acceleration, "cm/s²", 0.01);
const WPNAV_JERK: Bound = linear("WPNAV_JERK", Quantity::Jerk, "m/s³", 1.0);
const PSC_JERK_XY: Bound = linear("PSC_JERK_XY", Quantity::Jerk, "m/s³", 1.0);
const ANGLE_MAX: Bound = lean("ANGLE_MAX", "cdeg", 0.01, 1.0);
/// ArduCopter 4.7's names for ANGLE_MAX (now in degrees) and PSC_JERK_XY
/// ([`crate::wire::renamed`]).
const ATC_ANGLE_MAX: Bound = lean("ATC_ANGLE_MAX", "deg", 1.0, 0.1);
const PSC_JERK_NE: Bound = linear("PSC_JERK_NE", Quantity::Jerk, "m/s³", 1.0);
const PSC_ANGLE_MAX: Bound = lean("PSC_ANGLE_MAX", "deg", 1.0, 0.1);
const MPC_XY_VEL_MAX: Bound = linear("MPC_XY_VEL_MAX", Quantity::Speed, "m/s", 1.0);
const MPC_ACC_HOR: Bound = linear("MPC_ACC_HOR", Quantity::Acceleration, "m/s²", 1.0);
const MPC_JERK_AUTO: Bound = linear("MPC_JERK_AUTO", Quantity::Jerk, "m/s³", 1.0);
const MPC_TILTMAX_AIR: Bound = lean("MPC_TILTMAX_AIR", "deg", 1.0, 0.1);

/// The mode a plan flown `how` on `family` is in.
pub fn mode_name(family: Autopilot, how: How) -> &'static str {
    match (family, how) {
        (Autopilot::ArduPilot, How::Follow) => "GUIDED",
        (Autopilot::Px4, How::Follow) => "OFFBOARD",
        _ => "AUTO",
    }
}

/// The parameters that bound the mode a plan flown `how` on `family` is in.
pub fn params(family: Autopilot, how: How) -> &'static [&'static str] {
    match (family, how) {
        (Autopilot::ArduPilot, How::Follow) => &["PSC_JERK_XY", "ANGLE_MAX", "PSC_ANGLE_MAX"],
        (Autopilot::ArduPilot, _) => &["WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK"],
        (Autopilot::Px4, How::Follow) => &["MPC_XY_VEL_MAX", "MPC_TILTMAX_AIR"],
        (Autopilot::Px4, _) => &["MPC_XY_VEL_MAX", "MPC_ACC_HOR", "MPC_JERK_AUTO"],
    }
}

/// The bounds of the mode, the lean by whichever parameter sets it.
fn bounds(family: Autopilot, how: How, values: &Values) -> Vec<Bound> {
    match (family, how) {
        (Autopilot::ArduPilot, How::Follow) => {
            // Whichever name the vehicle answered (4.7's, or the one before).
            let lean = if values.get("PSC_ANGLE_MAX").is_some_and(|v| v > 0.0) {
                PSC_ANGLE_MAX
            } else if values.get(ATC_ANGLE_MAX.param).is_some() {
                ATC_ANGLE_MAX
            } else {
                ANGLE_MAX
            };
            let jerk = if values.get(PSC_JERK_NE.param).is_some() {
                PSC_JERK_NE
            } else {
                PSC_JERK_XY
            };
            vec![lean, jerk]
        }
        (Autopilot::ArduPilot, _) => vec![WPNAV_SPEED, WPNAV_ACCEL, WPNAV_JERK],
        (Autopilot::Px4, How::Follow) => vec![MPC_XY_VEL_MAX, MPC_TILTMAX_AIR],
        (Autopilot::Px4, _) => vec![MPC_XY_VEL_MAX, MPC_ACC_HOR, MPC_JERK_AUTO],
    }
}

impl Bound {
    /// What `value` (in the parameter's units) allows, SI.
    fn allows(&self, value: f64) -> f64 {
        match self.scale {
            Scale::Linear { si } => value * si,
            Scale::Lean { deg } => G_MPS2 * (value * deg).to_radians().tan(),
        }
    }

    /// The smallest value, to the parameter's step, whose `share` allows `needed`.
    fn needs(&self, needed: f64, share: f64) -> f64 {
        let bound = needed / share;
        let units = match self.scale {
            Scale::Linear { si } => bound / si,
            Scale::Lean { deg } => (bound / G_MPS2).atan().to_degrees() / deg,
        };
        (units / self.step - 1e-9).ceil() * self.step
    }
}

/// A parameter the plan needs more of than the share allows.
#[derive(Debug, Clone, PartialEq)]
pub struct Exceeded {
    pub param: &'static str,
    /// Its value, in the vehicle's units (`unit`).
    pub value: f64,
    pub unit: &'static str,
    pub quantity: Quantity,
    /// What it allows and the plan's peak, SI.
    pub allows: f64,
    pub plan: f64,
    pub share: f64,
    /// The smallest value that would allow the plan, in the vehicle's units.
    pub suggested: f64,
    /// The autopilot, for the command that changes it.
    pub family: Autopilot,
}

impl fmt::Display for Exceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = self.quantity.unit();
        let command = match self.family {
            Autopilot::ArduPilot => "MAVProxy",
            Autopilot::Px4 => "PX4 shell",
        };
        write!(
            f,
            "{} = {} {} (plan {} {unit}): allows {} {unit}, the plan's peak {} is more than \
             {:.0}% of it ({} {unit}); to change it: {command} `param set {} {}`",
            self.param,
            setting(self.value),
            self.unit,
            number(self.plan),
            number(self.allows),
            self.quantity.name(),
            100.0 * self.share,
            number(self.share * self.allows),
            self.param,
            setting(self.suggested),
        )
    }
}

/// A figure to two decimals, trailing zeros dropped but one (10.0, 2.5, 2.75, 1000).
fn number(x: f64) -> String {
    let text = format!("{x:.2}");
    let trimmed = text.trim_end_matches('0');
    match trimmed.strip_suffix('.') {
        Some(whole) if x.abs() >= 100.0 => whole.to_string(),
        Some(_) => format!("{trimmed}0"),
        None => trimmed.to_string(),
    }
}

/// A parameter's value as the vehicle holds it: whole numbers without decimals (1000, 1),
/// others to the decimals they have (0.3, 15.9).
fn setting(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        (x as f32).to_string()
    }
}

/// The bounds of the mode `how` flies on `family` that `peaks` exceed beyond `share`,
/// given the parameters read (a bound whose parameter is missing is not judged).
pub fn check(
    family: Autopilot,
    how: How,
    values: &Values,
    peaks: &Peaks,
    share: f64,
) -> Vec<Exceeded> {
    bounds(family, how, values)
        .into_iter()
        .filter_map(|b| {
            let value = values.get(b.param)?;
            let allows = b.allows(value);
            let plan = b.quantity.of(peaks);
            (plan > share * allows).then(|| Exceeded {
                param: b.param,
                value,
                unit: b.unit,
                quantity: b.quantity,
                allows,
                plan,
                share,
                suggested: b.needs(plan, share),
                family,
            })
        })
        .collect()
}

/// The jerk (m/s³) the mode `how` flies on `family` starts from rest with, by the
/// parameters read: AUTO's WPNAV_JERK or MPC_JERK_AUTO (the loop's time zero times a
/// departure from rest by it); `None` in GUIDED and OFFBOARD, whose clock is the
/// stream's, or when it was not read.
pub fn departure_jerk_mps3(family: Autopilot, how: How, values: &Values) -> Option<f64> {
    if how == How::Follow {
        return None;
    }
    let bound = bounds(family, how, values)
        .into_iter()
        .find(|b| b.quantity == Quantity::Jerk)?;
    values.get(bound.param).map(|v| bound.allows(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(pairs: &[(&'static str, f64)]) -> Values {
        let mut reads =
            super::super::params::Reads::new(&pairs.iter().map(|&(n, _)| n).collect::<Vec<_>>());
        for &(n, v) in pairs {
            reads.answer(n, v);
        }
        match reads.progress(std::time::Instant::now()) {
            super::super::params::Progress::Read(v) => v,
            other => panic!("{other:?}"),
        }
    }

    const ROTARY: Peaks = Peaks {
        speed_mps: 9.9999,
        acceleration_mps2: 2.499975,
        jerk_mps3: 2.7482,
    };

    #[test]
    fn arducopter_auto_names_each_bound_its_value_and_the_command() {
        let v = values(&[
            ("WPNAV_SPEED", 1000.0),
            ("WPNAV_ACCEL", 250.0),
            ("WPNAV_JERK", 1.0),
        ]);
        let over = check(Autopilot::ArduPilot, How::Pace, &v, &ROTARY, 0.9);
        let text: Vec<String> = over.iter().map(ToString::to_string).collect();
        assert_eq!(text.len(), 3, "{text:?}");
        assert!(
            text[0].starts_with("WPNAV_SPEED = 1000 cm/s (plan 10.0 m/s)"),
            "{}",
            text[0]
        );
        assert!(
            text[0].ends_with("MAVProxy `param set WPNAV_SPEED 1112`"),
            "{}",
            text[0]
        );
        assert!(
            text[1].starts_with("WPNAV_ACCEL = 250 cm/s² (plan 2.5 m/s²)"),
            "{}",
            text[1]
        );
        assert!(
            text[1].ends_with("`param set WPNAV_ACCEL 278`"),
            "{}",
            text[1]
        );
        assert!(
            text[2].starts_with("WPNAV_JERK = 1 m/s³ (plan 2.75 m/s³)"),
            "{}",
            text[2]
        );
        assert!(
            text[2].ends_with("`param set WPNAV_JERK 3.1`"),
            "{}",
            text[2]
        );
        // At 1.0 of a bound the plan only just fits: nothing but the jerk is over.
        let loose = values(&[
            ("WPNAV_SPEED", 1000.0),
            ("WPNAV_ACCEL", 250.0),
            ("WPNAV_JERK", 1.0),
        ]);
        let at_one = check(Autopilot::ArduPilot, How::Pace, &loose, &ROTARY, 1.0);
        assert_eq!(
            at_one.iter().map(|e| e.param).collect::<Vec<_>>(),
            ["WPNAV_JERK"]
        );
    }

    #[test]
    fn the_lean_comes_from_psc_angle_max_when_set_else_angle_max() {
        let lean = |psc: f64, angle: f64| {
            let v = values(&[
                ("PSC_JERK_XY", 5.0),
                ("ANGLE_MAX", angle),
                ("PSC_ANGLE_MAX", psc),
            ]);
            check(Autopilot::ArduPilot, How::Follow, &v, &ROTARY, 0.9)
        };
        // 30° allows g·tan 30° = 5.66 m/s²: the plan fits.
        assert!(lean(0.0, 3000.0).is_empty());
        // 10° allows 1.73 m/s², 90% of it 1.56: ANGLE_MAX, raised to atan(2.5/0.9/g) = 15.8°.
        let over = lean(0.0, 1000.0);
        assert_eq!(over.len(), 1, "{over:?}");
        assert_eq!((over[0].param, over[0].suggested), ("ANGLE_MAX", 1582.0));
        assert!((over[0].allows - 1.729).abs() < 1e-3, "{over:?}");
        // PSC_ANGLE_MAX > 0 is the lean instead, in degrees.
        let psc = lean(10.0, 3000.0);
        assert_eq!((psc[0].param, psc[0].suggested), ("PSC_ANGLE_MAX", 15.9));
        assert!(
            psc[0].to_string().contains("PSC_ANGLE_MAX = 10 deg"),
            "{}",
            psc[0]
        );
    }

    #[test]
    fn px4_bounds_offboard_by_speed_and_tilt_and_auto_by_its_shaping() {
        let v = values(&[
            ("MPC_XY_VEL_MAX", 12.0),
            ("MPC_TILTMAX_AIR", 45.0),
            ("MPC_ACC_HOR", 3.0),
            ("MPC_JERK_AUTO", 4.0),
        ]);
        assert!(check(Autopilot::Px4, How::Follow, &v, &ROTARY, 0.9).is_empty());
        assert!(check(Autopilot::Px4, How::Pace, &v, &ROTARY, 0.9).is_empty());
        let slow = values(&[
            ("MPC_XY_VEL_MAX", 8.0),
            ("MPC_ACC_HOR", 2.0),
            ("MPC_JERK_AUTO", 4.0),
        ]);
        let over = check(Autopilot::Px4, How::Record, &slow, &ROTARY, 0.9);
        let text: Vec<String> = over.iter().map(ToString::to_string).collect();
        assert_eq!(text.len(), 2, "{text:?}");
        assert!(
            text[0].ends_with("PX4 shell `param set MPC_XY_VEL_MAX 11.2`"),
            "{}",
            text[0]
        );
        assert!(
            text[1].ends_with("PX4 shell `param set MPC_ACC_HOR 2.8`"),
            "{}",
            text[1]
        );
        // A 5° tilt (0.86 m/s²) is under the plan's 2.5 m/s² in OFFBOARD.
        let tilt = values(&[("MPC_XY_VEL_MAX", 12.0), ("MPC_TILTMAX_AIR", 5.0)]);
        let over = check(Autopilot::Px4, How::Follow, &tilt, &ROTARY, 0.9);
        assert_eq!(
            over.iter().map(|e| e.param).collect::<Vec<_>>(),
            ["MPC_TILTMAX_AIR"]
        );
    }
}
