//! How far a replayed flight strays from the timed plan at every replay step: the
//! objective the converter's shaping minimises.
//!
//! Owns the dense comparison at the same instants from time zero (every 10 ms step, and
//! a vehicle waiting at qF while the plan still moves), and the planned position at any
//! time. The figures a flight is judged and reported by are [`super::figures`]'s. Must
//! not: replay (see [`super::fidelity`]), read files or print.

use super::fidelity::{Flight, DT_S};
use crate::plane::{dist, lerp};
use crate::system::Timed;

/// The shaping's view of a replay: dense in time, arrival as stopping at qF.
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
pub fn planned_at(plan: Timed<'_>, t_s: f64, hint: &mut usize) -> [f64; 2] {
    let points = plan.points_m;
    let (Some(&first), Some(&last)) = (points.first(), points.last()) else {
        return [0.0, 0.0];
    };
    if t_s <= plan.t_s(0) {
        return first;
    }
    if t_s >= plan.end_s() {
        return last;
    }
    while *hint + 2 < points.len() && plan.t_s(*hint + 1) <= t_s {
        *hint += 1;
    }
    let (t_p, t_q) = (plan.t_s(*hint), plan.t_s(*hint + 1));
    let w = if t_q > t_p {
        (t_s - t_p) / (t_q - t_p)
    } else {
        0.0
    };
    lerp(points[*hint], points[*hint + 1], w)
}

/// Compares a flight with the plan at the same instants, from time zero until both the
/// plan and the vehicle have reached qF.
pub fn compare(flight: &Flight, plan: Timed<'_>) -> Deviation {
    let t_end = plan.end_s();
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
