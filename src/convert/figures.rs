//! The flight figures: how closely a flown track kept to the timed plan, by one set of
//! definitions for every flight, replayed or real.
//!
//! Owns time zero (passing q0), the deviation at plan time t (max and rms over the plan's
//! samples), the path deviation and the arrival error, over a track of
//! `[t_s, east_m, north_m]` samples on the vehicle's own clock (so a simulator running
//! faster than real time measures the same). Must not: replay, read files or print.

use crate::plane::{along, dist, dot, segment_distance, sub};
use crate::system::Timed;

/// Passing q0 this close counts as coming to it; moving this far away again ends the
/// search for time zero.
pub const NEAR_Q0_M: f64 = 5.0;
/// Leaving q0 from rest: time zero is the last moment within this distance of the
/// closest approach.
pub const LEAVING_M: f64 = 0.3;
/// Within this distance of qF (after half the plan) counts as arriving.
pub const ARRIVED_M: f64 = 2.0;

/// How the vehicle leaves q0, which decides how time zero is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Departure {
    /// Passing q0 moving after a run-up: time zero is the closest approach.
    Moving,
    /// Leaving q0 from rest: time zero is the last moment within [`LEAVING_M`] of the
    /// closest approach.
    FromRest,
}

/// The figures a flight is judged by (issue 11's definitions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// Time zero on the track's clock (s): when the vehicle passed q0 (or the clock it was
    /// flown on, [`figures_on`]).
    pub time_zero_s: f64,
    /// Largest horizontal distance between the vehicle at time zero + t (interpolated
    /// between samples) and the plan at t, over the plan's samples.
    pub max_deviation_m: f64,
    /// The plan time t of that largest distance (s).
    pub max_deviation_at_s: f64,
    /// Root mean square of the same distances.
    pub rms_deviation_m: f64,
    /// Largest distance from the flown track, time zero to arrival, to the planned
    /// polyline.
    pub path_deviation_m: f64,
    /// (Vehicle's first time within [`ARRIVED_M`] of qF after half the plan − time zero)
    /// − (the plan's own first time within it after half the plan), s; `None` when the
    /// track never comes that close.
    pub arrival_error_s: Option<f64>,
    /// Track samples the figures were computed from.
    pub samples: usize,
}

/// Why a track yields no figures.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FiguresError {
    /// Fewer than two samples, or a plan of fewer than two points.
    #[error(
        "the track has {track} samples and the plan {plan} points: expected at least 2 of each"
    )]
    TooShort { track: usize, plan: usize },
    /// A sample with a non-finite value or a time before the previous sample's.
    #[error("track sample {index} (t_s = {t_s}): expected finite values at non-decreasing times")]
    BadSample { index: usize, t_s: f64 },
    /// The vehicle never came within [`NEAR_Q0_M`] of q0.
    #[error("the vehicle never came within {NEAR_Q0_M} m of q0 (closest {closest_m:.2} m)")]
    NeverNearQ0 { closest_m: f64 },
}

/// Position on `track` at `t_s`, linear between samples and held at the ends; `hint` is
/// the sample index to search forward from (times only grow between calls).
pub fn position_at(track: &[[f64; 3]], t_s: f64, hint: &mut usize) -> [f64; 2] {
    let (Some(first), Some(last)) = (track.first(), track.last()) else {
        return [0.0, 0.0];
    };
    if t_s <= first[0] {
        return [first[1], first[2]];
    }
    if t_s >= last[0] {
        return [last[1], last[2]];
    }
    while *hint + 2 < track.len() && track[*hint + 1][0] <= t_s {
        *hint += 1;
    }
    let (a, b) = (track[*hint], track[*hint + 1]);
    let w = if b[0] > a[0] {
        (t_s - a[0]) / (b[0] - a[0])
    } else {
        0.0
    };
    [a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])]
}

/// Where on the segment from sample `a` to sample `b` the vehicle crosses the circle of
/// radius `r` around `c`: the fraction of the way, entering (`entering`) or leaving it.
fn circle_crossing(a: [f64; 3], b: [f64; 3], c: [f64; 2], r: f64, entering: bool) -> Option<f64> {
    let p = [a[1] - c[0], a[2] - c[1]];
    let d = [b[1] - a[1], b[2] - a[2]];
    let (qa, qb, qc) = (dot(d, d), 2.0 * dot(p, d), dot(p, p) - r * r);
    if qa == 0.0 {
        return None;
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let w = if entering {
        (-qb - root) / (2.0 * qa)
    } else {
        (-qb + root) / (2.0 * qa)
    };
    (0.0..=1.0).contains(&w).then_some(w)
}

/// The time between samples `a` and `b` a fraction `w` of the way.
fn time_at(a: [f64; 3], b: [f64; 3], w: f64) -> f64 {
    a[0] + w * (b[0] - a[0])
}

fn point(sample: [f64; 3]) -> [f64; 2] {
    [sample[1], sample[2]]
}

/// When the vehicle passed `q0` (on the track's clock): the closest approach before it
/// first gets more than [`NEAR_Q0_M`] away after coming within half of it (so that noise
/// at the circle's edge on the way in does not close the search); leaving from rest,
/// the last moment within [`LEAVING_M`] of that closest distance. Fails when the track
/// never comes within [`NEAR_Q0_M`] of q0.
pub fn time_zero_s(
    track: &[[f64; 3]],
    q0: [f64; 2],
    departure: Departure,
) -> Result<f64, FiguresError> {
    let d = |k: usize| dist(point(track[k]), q0);
    let Some(near) = (0..track.len()).find(|&k| d(k) <= NEAR_Q0_M) else {
        let closest_m = (0..track.len()).map(d).fold(f64::INFINITY, f64::min);
        return Err(FiguresError::NeverNearQ0 { closest_m });
    };
    // The window closes when the vehicle gets more than NEAR_Q0_M away, counting only
    // exits after it came within half of that: a noisy track entering the circle crosses
    // its edge back and forth, and those crossings are not the vehicle leaving q0.
    let first_exit = |from: usize| (from..track.len()).find(|&k| d(k) > NEAR_Q0_M);
    let far = match (near..track.len()).find(|&k| d(k) <= 0.5 * NEAR_Q0_M) {
        Some(inner) => first_exit(inner),
        None => first_exit(near),
    }
    .unwrap_or(track.len());
    // Closest approach over the segments inside the window (and the one entering it).
    let (mut closest_m, mut at_s) = (d(near), track[near][0]);
    let mut closest_segment = near;
    for k in near.saturating_sub(1)..far.min(track.len()).saturating_sub(1) {
        let (a, b) = (track[k], track[k + 1]);
        let seg = sub(point(b), point(a));
        let len2 = dot(seg, seg);
        let w = if len2 > 0.0 {
            (dot(sub(q0, point(a)), seg) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let here = dist(along(point(a), seg, w), q0);
        if here < closest_m {
            (closest_m, at_s, closest_segment) = (here, time_at(a, b, w), k);
        }
    }
    if departure == Departure::Moving {
        return Ok(at_s);
    }
    // From rest: the moment the vehicle last leaves the circle of closest + 0.3 m.
    let r = closest_m + LEAVING_M;
    let mut leaving_s = at_s;
    for k in closest_segment..far.min(track.len()).saturating_sub(1) {
        let (a, b) = (track[k], track[k + 1]);
        if dist(point(a), q0) <= r && dist(point(b), q0) > r {
            if let Some(w) = circle_crossing(a, b, q0, r, false) {
                leaving_s = time_at(a, b, w);
            }
        }
    }
    Ok(leaving_s.max(at_s))
}

/// The clock offset that best fits `track` to `plan`, from the clock flown (time zero
/// `flown_s`): the time zero, from 2 s before `flown_s` to 1 s after it, minimising the sum
/// of squared distances between the vehicle at t0 + t and the plan at t over the plan's
/// samples, less `flown_s`; searched every 0.05 s, then every 0.005 s about the best (as
/// `flightmetrics.py` fits a start from rest). `None` without a clock or two samples.
pub fn fitted_offset_s(track: &[[f64; 3]], plan: Timed<'_>, flown_s: Option<f64>) -> Option<f64> {
    let flown = flown_s.filter(|_| track.len() >= 2)?;
    let squares = |t0: f64| {
        let mut hint = 0;
        let sum: f64 = (0..plan.points_m.len())
            .map(|i| {
                let d = dist(
                    position_at(track, t0 + plan.t_s(i), &mut hint),
                    plan.points_m[i],
                );
                d * d
            })
            .sum();
        sum
    };
    let best = |centre: f64, step: f64, ks: std::ops::RangeInclusive<i32>| {
        ks.map(|k| centre + f64::from(k) * step)
            .map(|t0| (squares(t0), t0))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(centre, |(_, t0)| t0)
    };
    Some(best(best(flown, 0.05, -40..=20), 0.005, -10..=10) - flown)
}

/// The first time at or after `after_s` that `track` comes within `r` of `c`.
fn first_within(track: &[[f64; 3]], c: [f64; 2], r: f64, after_s: f64) -> Option<f64> {
    for k in 0..track.len().saturating_sub(1) {
        let (a, b) = (track[k], track[k + 1]);
        if b[0] < after_s {
            continue;
        }
        let w = if dist(point(a), c) <= r {
            Some(0.0)
        } else {
            circle_crossing(a, b, c, r, true)
        };
        if let Some(w) = w {
            let t = time_at(a, b, w);
            // A segment that enters before `after_s` but ends inside counts from then.
            if t >= after_s || dist(point(b), c) <= r {
                return Some(t.max(after_s));
            }
        }
    }
    track
        .last()
        .filter(|p| p[0] >= after_s && dist(point(**p), c) <= r)
        .map(|p| p[0])
}

/// The figures of `track` (samples `[t_s, east_m, north_m]` on the vehicle's clock)
/// against `plan`, with time zero found as `departure` says. Fails when the track or the
/// plan is too short, a sample is not finite or goes back in time, or the vehicle never
/// came near q0.
pub fn figures(
    track: &[[f64; 3]],
    plan: Timed<'_>,
    departure: Departure,
) -> Result<Figures, FiguresError> {
    check(track, plan)?;
    let t0 = time_zero_s(track, plan.points_m[0], departure)?;
    Ok(figures_at(track, plan, t0))
}

/// The figures of `track` against `plan` on the clock `time_zero_s` (a flight's own: the
/// clock it was flown on). Fails when the track or the plan is too short, or a sample is
/// not finite or goes back in time.
pub fn figures_on(
    track: &[[f64; 3]],
    plan: Timed<'_>,
    time_zero_s: f64,
) -> Result<Figures, FiguresError> {
    check(track, plan)?;
    Ok(figures_at(track, plan, time_zero_s))
}

/// At least two samples and two plan points, every sample finite and none back in time.
fn check(track: &[[f64; 3]], plan: Timed<'_>) -> Result<(), FiguresError> {
    let points = plan.points_m;
    if track.len() < 2 || points.len() < 2 {
        return Err(FiguresError::TooShort {
            track: track.len(),
            plan: points.len(),
        });
    }
    for (index, s) in track.iter().enumerate() {
        let back = index > 0 && s[0] < track[index - 1][0];
        if back || !s.iter().all(|v| v.is_finite()) {
            return Err(FiguresError::BadSample { index, t_s: s[0] });
        }
    }
    Ok(())
}

/// The figures of a checked `track` with time zero `t0`.
fn figures_at(track: &[[f64; 3]], plan: Timed<'_>, t0: f64) -> Figures {
    let points = plan.points_m;
    let qf = points[points.len() - 1];
    // Deviation at the plan's own samples.
    let (mut worst, mut worst_at, mut sum_sq) = (0.0_f64, 0.0, 0.0);
    let mut hint = 0;
    for (i, &q) in points.iter().enumerate() {
        let t = plan.t_s(i);
        let d = dist(position_at(track, t0 + t, &mut hint), q);
        if d > worst {
            (worst, worst_at) = (d, t);
        }
        sum_sq += d * d;
    }
    // Arrival: the vehicle's and the plan's first time within 2 m of qF after half the plan.
    let plan_track: Vec<[f64; 3]> = points
        .iter()
        .enumerate()
        .map(|(i, p)| [plan.t_s(i), p[0], p[1]])
        .collect();
    let half_s = 0.5 * (plan.t_s(0) + plan.end_s());
    let plan_arrival = first_within(&plan_track, qf, ARRIVED_M, half_s).unwrap_or(plan.end_s());
    let arrival = first_within(track, qf, ARRIVED_M, t0 + half_s);
    // Path deviation from time zero to arrival (or the track's end).
    let t_end = arrival.unwrap_or(f64::INFINITY);
    let mut hint = 0;
    let flown = std::iter::once(position_at(track, t0, &mut hint))
        .chain(
            track
                .iter()
                .filter(|s| s[0] > t0 && s[0] < t_end)
                .map(|s| point(*s)),
        )
        .chain(arrival.map(|t| position_at(track, t, &mut 0)));
    let path_deviation_m = farthest_from_polyline(flown, points);
    Figures {
        time_zero_s: t0,
        max_deviation_m: worst,
        max_deviation_at_s: worst_at,
        rms_deviation_m: (sum_sq / points.len() as f64).sqrt(),
        path_deviation_m,
        arrival_error_s: arrival.map(|t| t - t0 - plan_arrival),
        samples: track.len(),
    }
}

/// The largest distance from any of `flown` to the polyline `points` (at least two): the
/// max over the flown points of the min over the segments, exactly.
///
/// Each point is first measured against the segment nearest the previous point (the track
/// moves along the polyline), and is done if that is within the largest distance found so
/// far, since it cannot raise the maximum. Otherwise the segments are searched in blocks of
/// [`BLOCK`], skipping a block whose bounding box is no nearer than the closest segment yet,
/// and stopping once one is within the maximum. A long track against a long plan then costs
/// about one segment per point instead of all of them.
fn farthest_from_polyline(flown: impl Iterator<Item = [f64; 2]>, points: &[[f64; 2]]) -> f64 {
    let segments = points.len() - 1;
    let distance = |p: [f64; 2], k: usize| segment_distance(p, points[k], points[k + 1]);
    let boxes: Vec<([f64; 2], [f64; 2])> = (0..segments)
        .step_by(BLOCK)
        .map(|first| {
            points[first..=(first + BLOCK).min(segments)].iter().fold(
                ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
                |(lo, hi), q| {
                    (
                        [lo[0].min(q[0]), lo[1].min(q[1])],
                        [hi[0].max(q[0]), hi[1].max(q[1])],
                    )
                },
            )
        })
        .collect();
    let (mut worst, mut near) = (0.0_f64, 0);
    for p in flown {
        let (mut closest, mut closest_at) = (distance(p, near), near);
        for (block, (lo, hi)) in boxes.iter().enumerate() {
            if closest <= worst {
                break;
            }
            let outside = [
                (lo[0] - p[0]).max(p[0] - hi[0]).max(0.0),
                (lo[1] - p[1]).max(p[1] - hi[1]).max(0.0),
            ];
            if outside[0].hypot(outside[1]) >= closest {
                continue;
            }
            for k in block * BLOCK..((block + 1) * BLOCK).min(segments) {
                let d = distance(p, k);
                if d < closest {
                    (closest, closest_at) = (d, k);
                }
            }
        }
        worst = worst.max(closest);
        near = closest_at;
    }
    worst
}

/// Segments per bounding box in [`farthest_from_polyline`].
const BLOCK: usize = 32;

/// How closely two tracks of the same mission agree: the RMS and the largest distance
/// between them at the same time from their own time zeros (`a_zero_s`, `b_zero_s`), over
/// `a`'s samples from its time zero on (`b` interpolated). `(0, 0)` when `a` has none.
pub fn agreement_m(a: &[[f64; 3]], a_zero_s: f64, b: &[[f64; 3]], b_zero_s: f64) -> (f64, f64) {
    let mut hint = 0;
    let (mut sum_sq, mut count, mut max) = (0.0, 0usize, 0.0_f64);
    for s in a.iter().filter(|s| s[0] >= a_zero_s) {
        let d = dist(
            position_at(b, b_zero_s + s[0] - a_zero_s, &mut hint),
            point(*s),
        );
        sum_sq += d * d;
        count += 1;
        max = max.max(d);
    }
    if count == 0 {
        return (0.0, 0.0);
    }
    ((sum_sq / count as f64).sqrt(), max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight pass east along y = 0 at `speed` m/s, sampled every `dt` s from `t_from`
    /// to `t_to`, crossing x = 0 at `t_cross` (vehicle clock).
    fn pass(speed: f64, t_cross: f64, dt: f64, t_from: f64, t_to: f64) -> Vec<[f64; 3]> {
        let n = ((t_to - t_from) / dt).round() as usize;
        (0..=n)
            .map(|k| {
                let t = t_from + k as f64 * dt;
                [t, speed * (t - t_cross), 0.0]
            })
            .collect()
    }

    /// The figures of `track` against a plan flying east at `speed` m/s for `slots` s.
    fn against_plan_east(track: &[[f64; 3]], speed: f64, slots: usize) -> Figures {
        let points: Vec<[f64; 2]> = (0..=slots).map(|i| [speed * i as f64, 0.0]).collect();
        let plan = Timed {
            points_m: &points,
            slot_s: 1.0,
        };
        figures(track, plan, Departure::Moving).unwrap()
    }

    #[test]
    fn a_perfect_pass_has_zero_figures_between_samples() {
        // 2 m/s, samples 0.1 s apart offset so q0 falls between two of them.
        let track = pass(2.0, 100.037, 0.1, 95.0, 160.0);
        let f = against_plan_east(&track, 2.0, 50);
        assert!((f.time_zero_s - 100.037).abs() < 1e-9, "{f:?}");
        assert!(
            f.max_deviation_m < 1e-9 && f.rms_deviation_m < 1e-9,
            "{f:?}"
        );
        assert!(f.path_deviation_m < 1e-9, "{f:?}");
        assert!(f.arrival_error_s.unwrap().abs() < 1e-9, "{f:?}");
        assert_eq!(f.samples, track.len());
        // On a clock flown 0.5 s after the passage it is 1 m ahead throughout, early.
        let points: Vec<[f64; 2]> = (0..=50).map(|i| [2.0 * f64::from(i), 0.0]).collect();
        let plan = Timed {
            points_m: &points,
            slot_s: 1.0,
        };
        let late = figures_on(&track, plan, 100.537).unwrap();
        assert!((late.max_deviation_m - 1.0).abs() < 1e-9, "{late:?}");
        assert!(
            (late.arrival_error_s.unwrap() + 0.5).abs() < 1e-9,
            "{late:?}"
        );
    }

    #[test]
    fn a_vehicle_ahead_leads_by_its_offset_and_arrives_early() {
        // Passes q0 on time but flies 10% fast: at plan time t it is 0.2 t m ahead.
        let track = pass(2.2, 10.0, 0.1, 0.0, 60.0);
        let f = against_plan_east(&track, 2.0, 40);
        assert!((f.max_deviation_m - 8.0).abs() < 1e-9, "{f:?}");
        assert_eq!(f.max_deviation_at_s, 40.0);
        // rms of 0.2 t over t = 0..40: 0.2 √(Σt²/41).
        let rms = 0.2 * ((0..=40).map(|t| f64::from(t * t)).sum::<f64>() / 41.0).sqrt();
        assert!((f.rms_deviation_m - rms).abs() < 1e-9, "{f:?}");
        // Within 2 m of qF (80, 0) at x = 78: the plan at 39 s, the vehicle at 78/2.2 s.
        let early = 78.0 / 2.2 - 39.0;
        assert!((f.arrival_error_s.unwrap() - early).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn the_farthest_point_search_equals_the_brute_force_one() {
        // Random walks against random polylines (an LCG, so the cases are fixed): the
        // widening search must give exactly the max-min over every segment.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..200 {
            let n = 2 + (case * 7) % 150;
            let mut at = [0.0, 0.0];
            let points: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    at = [at[0] + 10.0 * next(), at[1] + 10.0 * next()];
                    at
                })
                .collect();
            let flown: Vec<[f64; 2]> = (0..3 * n)
                .map(|k| {
                    let q = points[k * (n - 1) / (3 * n)];
                    [q[0] + 8.0 * next(), q[1] + 8.0 * next()]
                })
                .collect();
            let brute = flown
                .iter()
                .map(|&p| {
                    points
                        .windows(2)
                        .map(|w| segment_distance(p, w[0], w[1]))
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max);
            let fast = farthest_from_polyline(flown.iter().copied(), &points);
            assert_eq!(fast, brute, "case {case}");
        }
    }

    #[test]
    fn noise_at_the_circle_edge_on_the_way_in_does_not_close_the_search() {
        // Passes q0 at t = 100 s at 2 m/s; on the way in, around 5 m out, the samples
        // jitter ±0.2 m across the track so the distance crosses 5 m back and forth.
        let track: Vec<[f64; 3]> = pass(2.0, 100.0, 0.1, 95.0, 120.0)
            .into_iter()
            .enumerate()
            .map(|(k, s)| {
                let jitter = if (-5.5..-4.0).contains(&s[1]) && k % 2 == 1 {
                    [0.4, 0.0]
                } else {
                    [0.0, 0.0]
                };
                [s[0], s[1] + jitter[0], s[2] + jitter[1]]
            })
            .collect();
        assert!(track.iter().any(|s| s[1] > -5.0 && s[1] < -4.5));
        let t0 = time_zero_s(&track, [0.0, 0.0], Departure::Moving).unwrap();
        assert!((t0 - 100.0).abs() < 1e-9, "{t0}");
    }

    #[test]
    fn leaving_from_rest_is_the_last_moment_near_q0() {
        // Hovers at q0 from t = 0 to 5 s, then flies off east at 1 m/s; the hover wobbles
        // 0.1 m, so the closest approach is 0 and time zero is leaving 0.3 m.
        let mut track: Vec<[f64; 3]> = (0..50)
            .map(|k| {
                let t = f64::from(k) * 0.1;
                [t, if k % 2 == 0 { 0.0 } else { -0.1 }, 0.0]
            })
            .collect();
        track.extend((0..=300).map(|k| {
            let t = 5.0 + f64::from(k) * 0.1;
            [t, t - 5.0, 0.0]
        }));
        let t0 = time_zero_s(&track, [0.0, 0.0], Departure::FromRest).unwrap();
        assert!((t0 - 5.3).abs() < 1e-9, "{t0}");
        let moving = time_zero_s(&track, [0.0, 0.0], Departure::Moving).unwrap();
        assert!(moving < 5.0, "{moving}");
    }

    #[test]
    fn tracks_agree_by_their_own_time_zeros() {
        // The same pass on two clocks, one 0.5 m off to the side.
        let a = pass(2.0, 100.0, 0.1, 95.0, 120.0);
        let b: Vec<[f64; 3]> = pass(2.0, 7.0, 0.01, 0.0, 30.0)
            .iter()
            .map(|s| [s[0], s[1], s[2] + 0.5])
            .collect();
        let (rms, max) = agreement_m(&a, 100.0, &b, 7.0);
        assert!(
            (rms - 0.5).abs() < 1e-9 && (max - 0.5).abs() < 1e-9,
            "{rms} {max}"
        );
        // Misaligned by 1 s at 2 m/s: 2 m along the track as well.
        let (rms, _) = agreement_m(&a, 100.0, &b, 8.0);
        assert!((rms - 2f64.hypot(0.5)).abs() < 1e-6, "{rms}");
    }

    #[test]
    fn a_cut_corner_is_the_path_deviation_and_bad_tracks_are_named() {
        // The plan turns a right angle at (10, 0); the vehicle cuts it through (9, 1).
        let points = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let plan = Timed {
            points_m: &points,
            slot_s: 5.0,
        };
        let track = vec![
            [0.0, -5.0, 0.0],
            [5.0, 0.0, 0.0],
            [10.0, 9.0, 1.0],
            [15.0, 10.0, 10.0],
        ];
        let f = figures(&track, plan, Departure::Moving).unwrap();
        assert!((f.path_deviation_m - 1.0).abs() < 1e-9, "{f:?}");
        assert_eq!(f.time_zero_s, 5.0);
        let far: Vec<[f64; 3]> = track.iter().map(|s| [s[0], s[1], s[2] + 50.0]).collect();
        assert!(matches!(
            figures(&far, plan, Departure::Moving),
            Err(FiguresError::NeverNearQ0 { .. })
        ));
        let back = vec![track[1], track[0]];
        let e = figures(&back, plan, Departure::Moving).unwrap_err();
        assert!(e.to_string().contains("track sample 1"), "{e}");
    }
}
