//! How far a replayed flight strays from the timed plan: the figures the converter is
//! judged by.
//!
//! Owns the comparison at the same instants from time zero, and the planned position at
//! any time. Must not: replay (see [`super::fidelity`]), read files or print.

use super::fidelity::{Flight, DT_S};
use crate::plan::TimedPoint;
use crate::plane::{dist, lerp};

/// The figures a replay is judged by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deviation {
    /// Largest distance between flown and planned positions at the same instant.
    pub max_position_m: f64,
    /// When that happened (s from time zero).
    pub max_position_at_s: f64,
    /// Root mean square of the same over the compared span.
    pub rms_position_m: f64,
    /// Flown arrival at qF minus the planned T (positive: late).
    pub arrival_s: f64,
}

/// The planned position at `t_s` (linear between points, held at the ends).
pub fn planned_at(plan: &[TimedPoint], t_s: f64, hint: &mut usize) -> [f64; 2] {
    let (Some(first), Some(last)) = (plan.first(), plan.last()) else {
        return [0.0, 0.0];
    };
    if t_s <= first.t_s {
        return [first.x_m, first.y_m];
    }
    if t_s >= last.t_s {
        return [last.x_m, last.y_m];
    }
    while *hint + 2 < plan.len() && plan[*hint + 1].t_s <= t_s {
        *hint += 1;
    }
    let (p, q) = (plan[*hint], plan[*hint + 1]);
    let w = if q.t_s > p.t_s {
        (t_s - p.t_s) / (q.t_s - p.t_s)
    } else {
        0.0
    };
    lerp([p.x_m, p.y_m], [q.x_m, q.y_m], w)
}

/// Compares a flight with the plan at the same instants, from time zero until both the
/// plan and the vehicle have reached qF.
pub fn compare(flight: &Flight, plan: &[TimedPoint]) -> Deviation {
    let t_end = plan.last().map_or(0.0, |p| p.t_s);
    let arrival = flight.arrival_s();
    let mut hint = 0;
    let (mut worst, mut worst_at, mut sum_sq, mut count) = (0.0_f64, 0.0, 0.0, 0usize);
    let mut last = None;
    for sample in &flight.samples {
        if sample[0] < 0.0 {
            continue;
        }
        let q = planned_at(plan, sample[0], &mut hint);
        let d = dist([sample[1], sample[2]], q);
        if d > worst {
            (worst, worst_at) = (d, sample[0]);
        }
        sum_sq += d * d;
        count += 1;
        last = Some(*sample);
    }
    // A vehicle that arrived early waits at qF while the plan is still moving.
    if let Some(end) = last {
        let mut t = end[0];
        while t < t_end {
            t += DT_S;
            let q = planned_at(plan, t, &mut hint);
            let d = dist([end[1], end[2]], q);
            if d > worst {
                (worst, worst_at) = (d, t);
            }
            sum_sq += d * d;
            count += 1;
        }
    }
    Deviation {
        max_position_m: worst,
        max_position_at_s: worst_at,
        rms_position_m: if count > 0 {
            (sum_sq / count as f64).sqrt()
        } else {
            0.0
        },
        arrival_s: arrival - t_end,
    }
}
