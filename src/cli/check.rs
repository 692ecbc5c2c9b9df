//! `mavplan check PLAN.json`: the independent checker of C1–C8 (and C9, C10 when the
//! vehicle limits acceleration) on any plan file, and its energy against the battery.

use std::path::PathBuf;

use anyhow::Context;

use super::io;
use mavplan::{plan, system};

/// Arguments of `mavplan check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// A plan.json (written by `mavplan plan` or by any other tool following its schema).
    pub plan: PathBuf,
    /// Largest relative violation accepted.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
}

/// Checks every constraint and prints each violation and the energies; fails above
/// tolerance, or when the plan's energy exceeds its battery less the reserve.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    let text = io::read_text(&args.plan)?;
    let loaded = plan::parse_plan_json(&text)
        .with_context(|| format!("{} is not a usable plan.json", args.plan.display()))?;
    let (s, q, a) = (&loaded.scenario, loaded.trajectory(), loaded.allocation());
    // parse_plan_json has checked the shapes; a ShapeError here still names the array.
    let v = system::check(s, &q, &a)
        .with_context(|| format!("{} is not a usable plan.json", args.plan.display()))?;
    let e = system::energies(s, &q, &a);
    for (i, value) in v.numbered() {
        outln!("C{i}  {value:.3e}")?;
    }
    if let Some(w) = system::zone_clearance(s, &q) {
        outln!(
            "keep-out: worst clearance {:.3} m from {} (slot {}), margin {} m",
            w.clearance_m,
            w.of,
            w.at,
            s.fence.margin_m
        )?;
    }
    if let Some(w) = system::area_clearance(s, &q) {
        outln!(
            "area: worst depth inside {:.3} m (point {}), margin {} m",
            w.clearance_m,
            w.at,
            s.fence.margin_m
        )?;
    }
    outln!(
        "propulsion {:.9} J, UAV computing {:.9} J, objective {:.9} J (T·Pu {:.6e} J beside it)",
        e.propulsion,
        e.uav_computing,
        e.objective,
        e.radiated
    )?;
    if let Some(b) = s.airframe.battery {
        outln!(
            "battery: the plan uses {:.3} Wh of {} Wh ({:.1}%; {:.0}% held in reserve)",
            e.objective / 3600.0,
            b.capacity_wh,
            100.0 * e.objective / 3600.0 / b.capacity_wh,
            100.0 * b.reserve_fraction
        )?;
        s.airframe
            .check_battery_plan(e.objective, s.max_speed_mps)
            .with_context(|| format!("{} does not fit its battery", args.plan.display()))?;
    }
    if v.max() > args.tolerance {
        anyhow::bail!(
            "max violation {:.3e} exceeds tolerance {:.1e}",
            v.max(),
            args.tolerance
        );
    }
    outln!("ok: max violation {:.3e}", v.max())?;
    Ok(())
}
