//! Flying with the fence on, as a sans-IO judgement: does the vehicle hold the plan's
//! fence, and is it enabled; and where would a breach's return cross a keep-out zone.
//!
//! Enabled means on ArduPilot: SYS_STATUS `onboard_control_sensors_enabled` has
//! MAV_SYS_STATUS_GEOFENCE (which MAV_CMD_DO_FENCE_ENABLE turns on), FENCE_TYPE has the
//! polygon bit (4) and FENCE_ACTION ≠ 0 (0 only reports); on PX4: GF_ACTION ≥ 2 (1 only
//! warns; PX4 has no command to enable a fence). Parameters are read, never written.
//! Must not: spell MAVLink or do I/O.

use crate::fence::Fence;
use crate::fly::params::Values;
use crate::geofence::{compare, BreachKind, Geofence, Zones, ZonesMismatch};
use crate::mission::Autopilot;
use crate::plane::Point;

/// One FENCE_STATUS (ArduPilot), as the flight reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceReport {
    /// Outside the fence now (breach_status 1).
    pub breached: bool,
    /// Breaches since boot (breach_count).
    pub count: u16,
    /// The breach in force (`None` for FENCE_BREACH_NONE).
    pub kind: Option<BreachKind>,
    /// When the last breach began, the vehicle's time since boot (breach_time), seconds.
    pub time_s: f64,
}

/// FENCE_TYPE's polygon bit (ArduPilot: 1 max altitude, 2 circle, 4 polygon, 8 min altitude).
pub const POLYGON_BIT: u32 = 4;

/// The parameters the judgement reads on `autopilot` (none for another family).
pub fn params(autopilot: Option<Autopilot>) -> &'static [&'static str] {
    match autopilot {
        Some(Autopilot::ArduPilot) => &["FENCE_TYPE", "FENCE_ACTION"],
        Some(Autopilot::Px4) => &["GF_ACTION"],
        None => &[],
    }
}

/// Why `fly` does not take off with this vehicle's fence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FenceRefusal {
    /// The vehicle's fence is not the plan's.
    #[error("the vehicle's fence differs from the plan's ({0}); upload the plan's mission.plan (or its fence file) first, or fly with --no-fence-check")]
    Differs(ZonesMismatch),
    /// FENCE_TYPE without the polygon bit: the polygons are not enforced.
    #[error("FENCE_TYPE = {0} lacks the polygon bit (4): the vehicle would not enforce the plan's polygons; set it with your ground station (mavplan never writes a parameter), or fly with --no-fence-check")]
    NoPolygon(f64),
    /// FENCE_ACTION = 0: a breach is only reported.
    #[error("FENCE_ACTION = 0 (report only): a breach would not be acted on; set it with your ground station (e.g. 1, RTL), or fly with --no-fence-check")]
    ReportOnly,
    /// GF_ACTION below 2: PX4 only warns (1) or does nothing (0).
    #[error("GF_ACTION = {0}: PX4 would only {action} on a breach; set GF_ACTION to 2 (hold), 3 (return), 4 (terminate) or 5 (land) with your ground station (QGroundControl: Vehicle Setup > Safety > Geofence Failsafe, or `param set GF_ACTION 3` in the MAVLink console) — PX4 has no command to enable a fence and mavplan never writes a parameter; or fly with --no-fence-check", action = if *.0 >= 1.0 { "warn" } else { "ignore it" })]
    Px4Action(f64),
    /// The vehicle did not answer a parameter the judgement needs.
    #[error("the vehicle did not answer PARAM_REQUEST_READ for {}; not flying without knowing its fence is on (--no-fence-check flies anyway)", .0.join(", "))]
    Unanswered(Vec<&'static str>),
    /// ArduPilot did not enable the fence when asked.
    #[error(
        "the vehicle's fence is not enabled and MAV_CMD_DO_FENCE_ENABLE did not enable it ({0})"
    )]
    NotEnabled(String),
}

/// What the judgement asks before taking off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The fence is held and enabled.
    Enabled,
    /// Held and configured, but off: ArduPilot's MAV_CMD_DO_FENCE_ENABLE turns it on.
    EnableFirst,
}

/// Judges the vehicle's `held` fence against the plan's, with its `params` and, on
/// ArduPilot, whether SYS_STATUS says MAV_SYS_STATUS_GEOFENCE is enabled.
///
/// Fails naming the difference, the parameter or the missing answer.
pub fn judge(
    autopilot: Option<Autopilot>,
    plan: &Geofence,
    held: &Geofence,
    values: &Values,
    geofence_enabled: bool,
) -> Result<Verdict, FenceRefusal> {
    let zones = |fence: &Geofence| Zones {
        fence: fence.clone(),
        rally: Vec::new(),
    };
    compare(&zones(plan), &zones(held)).map_err(FenceRefusal::Differs)?;
    let missing: Vec<&'static str> = params(autopilot)
        .iter()
        .copied()
        .filter(|n| values.get(n).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(FenceRefusal::Unanswered(missing));
    }
    let value = |n: &str| values.get(n).unwrap_or(0.0);
    match autopilot {
        Some(Autopilot::ArduPilot) => {
            let fence_type = value("FENCE_TYPE");
            // A bitmask parameter: its value is a small whole number.
            if !plan.polygons.is_empty() && (fence_type as u32) & POLYGON_BIT == 0 {
                return Err(FenceRefusal::NoPolygon(fence_type));
            }
            if value("FENCE_ACTION") == 0.0 {
                return Err(FenceRefusal::ReportOnly);
            }
            Ok(if geofence_enabled {
                Verdict::Enabled
            } else {
                Verdict::EnableFirst
            })
        }
        Some(Autopilot::Px4) if value("GF_ACTION") < 2.0 => {
            Err(FenceRefusal::Px4Action(value("GF_ACTION")))
        }
        _ => Ok(Verdict::Enabled),
    }
}

/// Where a breach's return would cross a keep-out zone: for qF and every point of the
/// plan, the straight line to the nearest of the rally points and home (the RTL a breach
/// action flies), when it cuts a zone. Each warning names the point, the destination and
/// the zone; points with the same crossing in a row are reported once, as a run.
pub fn return_crossings(
    fence: &Fence,
    points: &[Point],
    rally: &[Point],
    home: Point,
) -> Vec<String> {
    let mut out = Vec::new();
    let mut run: Option<(usize, usize, String)> = None;
    let flush = |run: &mut Option<(usize, usize, String)>, out: &mut Vec<String>| {
        if let Some((a, b, what)) = run.take() {
            let at = if a == b {
                format!("plan point {a}")
            } else {
                format!("plan points {a}–{b}")
            };
            out.push(format!("the straight return from {at} {what}"));
        }
    };
    let targets: Vec<(String, Point)> = std::iter::once(("home".to_string(), home))
        .chain(
            rally
                .iter()
                .enumerate()
                .map(|(i, p)| (format!("rally point {i}"), *p)),
        )
        .collect();
    for (i, &p) in points.iter().enumerate() {
        let (name, to) = targets
            .iter()
            .min_by(|a, b| crate::plane::dist(p, a.1).total_cmp(&crate::plane::dist(p, b.1)))
            .cloned()
            .unwrap_or(("home".into(), home));
        // A segment that meets a zone has clearance 0 from it.
        let cut = fence.zones.iter().find(|z| z.clearance_m(p, to) <= 0.0);
        let what = cut.map(|z| format!("to {name} crosses {}", z.label));
        match (what, &mut run) {
            (Some(w), Some((_, b, last))) if *last == w && *b + 1 == i => *b = i,
            (Some(w), _) => {
                flush(&mut run, &mut out);
                run = Some((i, i, w));
            }
            (None, _) => flush(&mut run, &mut out),
        }
    }
    flush(&mut run, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fence::KeepOutFile;
    use crate::geofence::tests::sample;

    fn values(pairs: &[(&'static str, f64)]) -> Values {
        let mut reads =
            crate::fly::params::Reads::new(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
        for (n, v) in pairs {
            reads.answer(n, *v);
        }
        match reads.progress(std::time::Instant::now()) {
            crate::fly::params::Progress::Read(v) => v,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn ardupilot_flies_a_held_enabled_fence_and_enables_one_that_is_off() {
        let f = sample().fence;
        let ap = Some(Autopilot::ArduPilot);
        let ok = values(&[("FENCE_TYPE", 7.0), ("FENCE_ACTION", 1.0)]);
        assert_eq!(judge(ap, &f, &f, &ok, true), Ok(Verdict::Enabled));
        assert_eq!(judge(ap, &f, &f, &ok, false), Ok(Verdict::EnableFirst));
        let circle_only = values(&[("FENCE_TYPE", 3.0), ("FENCE_ACTION", 1.0)]);
        let err = judge(ap, &f, &f, &circle_only, true).unwrap_err();
        assert!(err.to_string().contains("FENCE_TYPE = 3"), "{err}");
        let report = values(&[("FENCE_TYPE", 7.0), ("FENCE_ACTION", 0.0)]);
        assert_eq!(
            judge(ap, &f, &f, &report, true),
            Err(FenceRefusal::ReportOnly)
        );
        let partial = values(&[("FENCE_TYPE", 7.0)]);
        assert_eq!(
            judge(ap, &f, &f, &partial, true),
            Err(FenceRefusal::Unanswered(vec!["FENCE_ACTION"]))
        );
    }

    #[test]
    fn a_different_fence_and_px4_s_warn_only_action_are_refused_naming_why() {
        let f = sample().fence;
        let mut other = f.clone();
        other.circles[0].radius_m = 30.0;
        let ap = Some(Autopilot::ArduPilot);
        let ok = values(&[("FENCE_TYPE", 7.0), ("FENCE_ACTION", 1.0)]);
        let err = judge(ap, &f, &other, &ok, true).unwrap_err().to_string();
        assert!(err.contains("circle 0") && err.contains("differs"), "{err}");
        let px4 = Some(Autopilot::Px4);
        let warn = values(&[("GF_ACTION", 1.0)]);
        let err = judge(px4, &f, &f, &warn, false).unwrap_err().to_string();
        assert!(
            err.contains("GF_ACTION = 1")
                && err.contains("warn")
                && err.contains("param set GF_ACTION"),
            "{err}"
        );
        let ret = values(&[("GF_ACTION", 3.0)]);
        assert_eq!(judge(px4, &f, &f, &ret, false), Ok(Verdict::Enabled));
    }

    #[test]
    fn returns_across_a_zone_are_named_as_runs() {
        let mast = KeepOutFile {
            name: Some("mast".into()),
            center_m: Some([50.0, 0.0]),
            radius_m: Some(10.0),
            vertices_m: None,
        };
        let fence = Fence::new(5.0, None, &[mast]).unwrap();
        let points: Vec<Point> = (0..=10).map(|k| [10.0 * f64::from(k), 20.0]).collect();
        // Home at the origin: points east of the mast return across it; a rally point
        // in the east takes the far ones home another way.
        let w = return_crossings(&fence, &points, &[], [0.0, 0.0]);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("to home crosses keep_out 'mast'"), "{w:?}");
        let w = return_crossings(&fence, &points, &[[100.0, 0.0]], [0.0, 0.0]);
        assert!(
            w.iter().all(|s| !s.contains("rally point 0 crosses")),
            "{w:?}"
        );
        assert!(return_crossings(&fence, &points[..3], &[], [0.0, 0.0]).is_empty());
    }
}
