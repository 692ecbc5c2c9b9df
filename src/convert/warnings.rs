//! The converter's plain-language warnings: what a plan asks beyond the vehicle, and the
//! fidelity goals a converted mission misses. Must not: replay or convert.

use super::{Options, Report, GOAL_ARRIVAL_S, GOAL_POSITION_M};
use crate::plane::dist;
use crate::system::Timed;

/// Plain statements of what the plan asks beyond the vehicle, and of missed goals.
pub(super) fn warnings(plan: Timed<'_>, report: &Report, options: &Options) -> Vec<String> {
    let v = &options.vehicle;
    let mut out = Vec::new();
    let n = plan.points_m.len() - 1;
    let (mut worst, mut at) = (0.0_f64, 0.0);
    for i in 1..n {
        let (a, b) = (plan.velocity_mps(i - 1), plan.velocity_mps(i));
        let dt = 0.5 * (plan.t_s(i + 1) - plan.t_s(i - 1));
        let acc = dist(b, a) / dt;
        if acc > worst {
            (worst, at) = (acc, plan.t_s(i));
        }
    }
    if worst > v.accel_mps2 {
        out.push(format!(
            "the plan changes velocity at {worst:.2} m/s² (t = {at:.2} s); the vehicle manages about {:.1} m/s² ({:.1} braking), jerk-limited at {:.1} m/s³",
            v.accel_mps2, v.brake_mps2, v.jerk_mps3
        ));
    }
    let v0 = plan.speed_mps(0);
    if report.run_up_m == 0.0 && v0 >= options.tolerances.min_speed_mps && !options.at_rest(v0) {
        out.push(format!(
            "the plan leaves q0 at {v0:.2} m/s but the vehicle starts from rest there (no run-up): it needs {:.1} s to reach that speed",
            v.ramp_s(v0, v.accel_mps2)
        ));
    }
    let vf = plan.speed_mps(n - 1);
    let stop_s = v.ramp_s(vf, v.brake_mps2);
    if 0.5 * stop_s > GOAL_ARRIVAL_S && !options.at_rest(vf) {
        out.push(format!(
            "the plan reaches qF at {vf:.2} m/s and stops dead; the vehicle needs {stop_s:.1} s and {:.1} m to stop",
            v.braking_m(vf, 0.0)
        ));
    }
    let fastest = (0..n).map(|i| plan.speed_mps(i)).fold(0.0, f64::max);
    if fastest > v.max_speed_mps {
        out.push(format!(
            "the plan flies at {fastest:.1} m/s, above the vehicle's {:.0} m/s",
            v.max_speed_mps
        ));
    }
    if report.tolerance_scale > 1.0 {
        out.push(format!(
            "the limit of {} items won over the tolerances (×{:.2}): the legs stray up to {:.2} m from the planned path",
            options.max_items, report.tolerance_scale, report.path_deviation_m
        ));
    }
    let f = &report.figures;
    if f.max_deviation_m > GOAL_POSITION_M {
        out.push(format!(
            "THE VEHICLE CANNOT FLY THIS PLAN ON TIME: the replay strays {:.2} m from the plan (at t = {:.2} s; goal {GOAL_POSITION_M} m)",
            f.max_deviation_m, f.max_deviation_at_s
        ));
    }
    let arrival_s = f.arrival_error_s.unwrap_or(0.0);
    if arrival_s.abs() > GOAL_ARRIVAL_S {
        out.push(format!(
            "the replay comes within 2 m of qF {:.2} s {} (goal {GOAL_ARRIVAL_S} s)",
            arrival_s.abs(),
            if arrival_s > 0.0 { "late" } else { "early" }
        ));
    }
    out
}
