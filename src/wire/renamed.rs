//! ArduPilot's parameters that ArduCopter 4.7 renamed, as both sides of the link read
//! them: the ground station asks for either name, the mock can answer by the new ones.
//!
//! ArduCopter 4.7 (AC_PosControl and AC_AttitudeControl in metres, 2025–26) renamed the
//! position controller's gains and jerk, and moved ANGLE_MAX (centidegrees) to
//! ATC_ANGLE_MAX (degrees); a PARAM_REQUEST_READ by the old name goes unanswered there.
//! Must not: know what a parameter bounds.

/// One rename: the name before 4.7, the name since, and the new value per unit of the old.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Renamed {
    pub before: &'static str,
    pub since: &'static str,
    pub since_per_before: f64,
}

/// Every rename a flight reads through.
pub const ARDUCOPTER_4_7: [Renamed; 5] = [
    Renamed {
        before: "ANGLE_MAX",
        since: "ATC_ANGLE_MAX",
        since_per_before: 0.01,
    },
    Renamed {
        before: "PSC_JERK_XY",
        since: "PSC_JERK_NE",
        since_per_before: 1.0,
    },
    Renamed {
        before: "PSC_POSXY_P",
        since: "PSC_NE_POS_P",
        since_per_before: 1.0,
    },
    Renamed {
        before: "PSC_VELXY_P",
        since: "PSC_NE_VEL_P",
        since_per_before: 1.0,
    },
    Renamed {
        before: "PSC_VELXY_I",
        since: "PSC_NE_VEL_I",
        since_per_before: 1.0,
    },
];

/// The rename of the parameter called `before` before 4.7, if it was renamed.
pub fn renamed(before: &str) -> Option<&'static Renamed> {
    ARDUCOPTER_4_7.iter().find(|r| r.before == before)
}
