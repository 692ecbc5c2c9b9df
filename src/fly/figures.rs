//! PLACEHOLDER until the fit helper's flight figures land: issue 11's definitions over a
//! track of (t_s, east_m, north_m) at the vehicle's own times and the timed plan.

use crate::convert::deviation::planned_at;
use crate::plane::{dist, segment_distance};
use crate::system::Timed;

/// The flight's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightFigures {
    pub time_zero_s: f64,
    pub max_deviation_m: f64,
    pub rms_deviation_m: f64,
    pub path_deviation_m: f64,
    pub arrival_error_s: f64,
}

fn at(track: &[[f64; 3]], t: f64) -> [f64; 2] {
    let i = track.partition_point(|s| s[0] <= t);
    if i == 0 {
        return [track[0][1], track[0][2]];
    }
    if i >= track.len() {
        let s = track[track.len() - 1];
        return [s[1], s[2]];
    }
    let (a, b) = (track[i - 1], track[i]);
    let w = (t - a[0]) / (b[0] - a[0]);
    [a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])]
}

/// The figures of `track` against `plan`; `moving` when q0 is passed after a run-up.
pub fn flight_figures(track: &[[f64; 3]], plan: Timed<'_>, moving: bool) -> Option<FlightFigures> {
    let q0 = plan.points_m[0];
    let qf = *plan.points_m.last()?;
    let d = |s: &[f64; 3]| dist([s[1], s[2]], q0);
    let near = track.iter().position(|s| d(s) < 5.0)?;
    let away = track[near..]
        .iter()
        .position(|s| d(s) >= 5.0)
        .map_or(track.len(), |k| near + k);
    let span = &track[near..away];
    let closest = span.iter().map(d).fold(f64::INFINITY, f64::min);
    let time_zero_s = if moving {
        span.iter().find(|s| d(s) == closest)?[0]
    } else {
        span.iter().rev().find(|s| d(s) <= closest + 0.3)?[0]
    };
    let half = 0.5 * plan.end_s();
    let first_near = |mut pts: Box<dyn Iterator<Item = (f64, [f64; 2])> + '_>| {
        pts.find(|(t, p)| *t >= half && dist(*p, qf) <= 2.0)
            .map(|(t, _)| t)
    };
    let flown = first_near(Box::new(
        track.iter().map(|s| (s[0] - time_zero_s, [s[1], s[2]])),
    ))?;
    let planned = first_near(Box::new(
        (0..plan.points_m.len()).map(|i| (plan.t_s(i), plan.points_m[i])),
    ))?;
    let mut hint = 0;
    let (mut max, mut sum) = (0.0_f64, 0.0);
    for i in 0..plan.points_m.len() {
        let t = plan.t_s(i);
        let e = dist(at(track, time_zero_s + t), planned_at(plan, t, &mut hint));
        max = max.max(e);
        sum += e * e;
    }
    let path_deviation_m = track
        .iter()
        .filter(|s| s[0] >= time_zero_s && s[0] <= time_zero_s + flown)
        .map(|s| {
            plan.points_m
                .windows(2)
                .map(|w| segment_distance([s[1], s[2]], w[0], w[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    Some(FlightFigures {
        time_zero_s,
        max_deviation_m: max,
        rms_deviation_m: (sum / plan.points_m.len() as f64).sqrt(),
        path_deviation_m,
        arrival_error_s: flown - planned,
    })
}
