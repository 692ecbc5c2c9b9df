//! `mavplan fly` with a zoned plan: the fence check before arming ([`mavplan::link::fence_check`])
//! and the warnings about a breach's straight return crossing a keep-out zone.
//!
//! Owns what the terminal says about the fence. Must not: decide (the judgement is
//! [`mavplan::fly::fence`]'s).

use serde::Serialize;

use mavplan::convert::zones::zones;
use mavplan::fly::fence::return_crossings;
use mavplan::fly::flight::Flight;
use mavplan::formats::Document;
use mavplan::geo::{e7_to_deg, Geodetic, LocalFrame};
use mavplan::link::fence_check::{check_fence, FenceCheckError};
use mavplan::link::session::{Cancel, Session};
use mavplan::plan::LoadedPlan;
use mavplan::plane::Point;

use super::exit::Interrupted;

/// Warns where a breach's return crosses a zone, then, unless `skip`, checks the vehicle's
/// fence against the plan's (refusing with exit 2 when it differs or is off; enabling an
/// ArduPilot fence that is configured but off). A plan without zones is not checked.
///
/// Fails with the refusal, or when the link does.
pub async fn check(
    vehicle: &mut Session,
    loaded: &LoadedPlan,
    frame: &LocalFrame,
    doc: &Document,
    points: &[Point],
    skip: bool,
    cancel: &Cancel,
) -> anyhow::Result<()> {
    let scenario = &loaded.scenario;
    if scenario.fence.is_empty() {
        return Ok(());
    }
    let home = doc.home_or_fallback();
    let home_m = frame.to_enu(&Geodetic {
        lat_deg: e7_to_deg(home.lat_e7),
        lon_deg: e7_to_deg(home.lon_e7),
        alt_m: frame.origin().alt_m,
    });
    let rally: Vec<Point> = scenario.rally.iter().map(|r| r.position_m).collect();
    for w in return_crossings(&scenario.fence, points, &rally, [home_m[0], home_m[1]]) {
        eprintln!("warning: a breach's RTL: {w}");
    }
    if skip {
        eprintln!("warning: --no-fence-check: flying without checking the vehicle's fence");
        return Ok(());
    }
    let plan_fence = zones(scenario, frame).fence;
    match check_fence(vehicle, &plan_fence, cancel).await {
        Ok(c) if c.enabled_by_us => {
            outln!("the vehicle holds the plan's fence; enabled it with MAV_CMD_DO_FENCE_ENABLE")?
        }
        Ok(_) => outln!("the vehicle holds the plan's fence, enabled")?,
        Err(err) if *cancel.borrow() => return Err(anyhow::Error::new(err).context(Interrupted)),
        Err(FenceCheckError::Refused(r)) => {
            return Err(anyhow::Error::new(r).context("not flying: the fence check failed"))
        }
        Err(other) => return Err(other.into()),
    }
    Ok(())
}

/// flight.json's `fence`: the breaches the vehicle reported, from which message, and
/// whether it reported at all.
#[derive(Debug, Serialize)]
pub struct FenceJson {
    /// "FENCE_STATUS" (ArduPilot) or "STATUSTEXT" (PX4).
    watched: &'static str,
    /// "breached", "no breach", "no breach reported" (PX4) or "not reported" (no
    /// FENCE_STATUS came).
    status: &'static str,
    /// FENCE_STATUS messages received, or breach texts matched.
    reports: u32,
    /// Breaches in the flight (`null` when not reported).
    breaches: Option<u32>,
    /// When the first and last began: the vehicle's time (flight.csv's `t_s`) and plan
    /// time (from `time_zero_s`'s loop clock).
    first_t_s: Option<f64>,
    last_t_s: Option<f64>,
    first_plan_t_s: Option<f64>,
    last_plan_t_s: Option<f64>,
    /// The last breach's kind: "boundary", "max_altitude" or "min_altitude".
    #[serde(rename = "type")]
    kind: Option<&'static str>,
}

/// The fence's part of flight.json (`None` for a plan without zones).
pub fn record(flight: &Flight) -> Option<FenceJson> {
    let b = flight.breaches()?;
    let plan = |t: Option<f64>| Some(t? - flight.time_zero_s()?);
    let status = b.status();
    Some(FenceJson {
        watched: b.source.name(),
        status,
        reports: b.reports,
        breaches: (status != "not reported").then_some(b.breaches),
        first_t_s: b.first_t_s,
        last_t_s: b.last_t_s,
        first_plan_t_s: plan(b.first_t_s),
        last_plan_t_s: plan(b.last_t_s),
        kind: b.kind.map(|k| k.name()),
    })
}
