//! The loop's causal time zero: the moment the vehicle passes q0, known as soon as it has
//! happened, from position reports at the vehicle's own times.
//!
//! Owns the two cases of issue 11's definition as a loop can see them: passing q0 moving
//! (after a run-up: the moment it crosses the line through q0 across the path, from a
//! straight-line fit of its progress over the reports within [`WINDOW_M`] of that line,
//! so GPS noise does not make it cross early) and leaving q0 from rest (the moment it
//! started to move, back from its first 0.1 m as a start at the vehicle's jerk limit,
//! once it is clearly on its way). This is the clock the flight is flown on and judged by;
//! the record's best-fitting offset from it is reported beside it.
//! Must not: know about the link or the plan's timing.

use crate::plane::{dist, dot, sub};

/// A vehicle crossing the line through q0 further than this from q0 is not passing it.
const PASSING_M: f64 = 5.0;
/// Passing moving: the reports this far before and after the line through q0 are fitted.
pub const WINDOW_M: f64 = 1.5;
/// Leaving from rest: within this of the closest distance still counts as at q0.
const AT_REST_M: f64 = 0.3;
/// … and this much further than the closest distance is on its way (above GPS noise).
const LEFT_M: f64 = 1.0;
/// Leaving from rest: the reports from this far from where the vehicle rested (above
/// GLOBAL_POSITION_INT's 1e-7° steps, 1.1 cm) to [`FIT_TO_M`] time its departure.
const FIT_FROM_M: f64 = 0.02;
/// … up to this far: still within (or just past) the jerk ramp of a start toward 0.2 m/s
/// or more at 1–4 m/s³.
const FIT_TO_M: f64 = 0.1;
/// A departure is put at most this long before the last report at rest.
const MAX_BACK_S: f64 = 1.0;

/// True when a vehicle taking off at `takeoff_m` reaches q0 moving: the plan leaves q0 at
/// speed and the take-off point is a run-up away from it.
pub fn passes_moving(q0_m: [f64; 2], takeoff_m: [f64; 2], planned_mps: f64) -> bool {
    dist(takeoff_m, q0_m) > 1.0 && planned_mps >= 0.3
}

/// Watches position reports for the vehicle passing q0.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeZero {
    q0_m: [f64; 2],
    /// The path's direction at q0.
    direction: [f64; 2],
    /// True when the vehicle reaches q0 moving (a run-up), false when it starts there.
    moving: bool,
    /// Passing moving: (time, progress along the direction) of the reports in the window.
    window: Vec<(f64, f64)>,
    /// Leaving from rest: the closest distance so far, where and when (the last report
    /// there), the last time within [`AT_REST_M`] of it, and the reports since it within
    /// [`FIT_TO_M`] of that point.
    closest_m: f64,
    rest: Option<(f64, [f64; 2])>,
    /// The jerk the vehicle starts from rest with (its parameter), once read.
    jerk_mps3: Option<f64>,
    at_q0_s: Option<f64>,
    since_rest: Vec<(f64, [f64; 2])>,
    found: Option<f64>,
}

impl TimeZero {
    /// Watches for passing `q0_m` heading along `direction` (a unit vector), moving after
    /// a run-up when `moving`, else leaving it from rest.
    pub fn new(q0_m: [f64; 2], direction: [f64; 2], moving: bool) -> Self {
        Self {
            q0_m,
            direction,
            moving,
            window: Vec::new(),
            closest_m: f64::INFINITY,
            rest: None,
            jerk_mps3: None,
            at_q0_s: None,
            since_rest: Vec::new(),
            found: None,
        }
    }

    /// The jerk (m/s³) the vehicle starts from rest with in the mode flown (its
    /// parameter, e.g. WPNAV_JERK), which times a departure from rest; without it the
    /// departure is the last report within 0.3 m of the closest distance (issue 11's
    /// definition, late by the time a jerk-limited start takes to cover 0.3 m).
    pub fn set_jerk(&mut self, jerk_mps3: f64) {
        self.jerk_mps3 = (jerk_mps3.is_finite() && jerk_mps3 > 0.0).then_some(jerk_mps3);
    }

    /// Time zero, once found.
    pub fn time_s(&self) -> Option<f64> {
        self.found
    }

    /// Feeds the vehicle at `p_m` at vehicle time `t_s`; returns time zero the first time
    /// it is known.
    pub fn observe(&mut self, t_s: f64, p_m: [f64; 2]) -> Option<f64> {
        if self.found.is_some() {
            return None;
        }
        let found = if self.moving {
            self.crossing(t_s, p_m)
        } else {
            self.leaving(t_s, p_m)
        };
        self.found = found;
        found
    }

    fn crossing(&mut self, t_s: f64, p_m: [f64; 2]) -> Option<f64> {
        if dist(p_m, self.q0_m) >= PASSING_M {
            self.window.clear();
            return None;
        }
        let a = dot(sub(p_m, self.q0_m), self.direction);
        if a.abs() <= WINDOW_M {
            self.window.push((t_s, a));
            return None;
        }
        if a < 0.0 || self.window.len() < 2 {
            return None;
        }
        // Least squares a = a0 + v·(t − t̄); time zero is where it crosses 0.
        let t0 = zero_crossing_s(&self.window);
        if t0.is_none() {
            self.window.clear();
        }
        t0
    }

    fn leaving(&mut self, t_s: f64, p_m: [f64; 2]) -> Option<f64> {
        let d = dist(p_m, self.q0_m);
        if d <= self.closest_m {
            self.closest_m = d;
            self.rest = Some((t_s, p_m));
            self.since_rest.clear();
        } else if self.rest.is_some_and(|(_, r)| dist(p_m, r) <= FIT_TO_M) {
            self.since_rest.push((t_s, p_m));
        }
        if d <= self.closest_m + AT_REST_M {
            self.at_q0_s = Some(t_s);
        }
        if d > self.closest_m + LEFT_M && self.closest_m < PASSING_M {
            let latest = self.at_q0_s?;
            let (rest_s, rest_m) = self.rest?;
            let departed = self
                .jerk_mps3
                .and_then(|j| departure_s(rest_m, &self.since_rest, j))
                .map_or(latest, |t0| t0.max(rest_s - MAX_BACK_S).min(latest));
            return Some(departed);
        }
        None
    }
}

/// When a vehicle resting at `rest_m` started to move, from the `reports` (time,
/// position) after it: a start from rest at jerk `jerk_mps3` has moved J·τ³/6 in the τ
/// after it, so each report between [`FIT_FROM_M`] and [`FIT_TO_M`] from the rest point
/// says it left (6d/J)^⅓ before; the median of what they say. Past the jerk ramp (a slow
/// target speed) the vehicle has moved less than the cube, which errs late, by under
/// 0.1 s for targets of 0.2 m/s and more. `None` without such a report.
fn departure_s(rest_m: [f64; 2], reports: &[(f64, [f64; 2])], jerk_mps3: f64) -> Option<f64> {
    let mut said: Vec<f64> = reports
        .iter()
        .map(|&(t, p)| (t, dist(p, rest_m)))
        .filter(|&(_, d)| (FIT_FROM_M..=FIT_TO_M).contains(&d))
        .map(|(t, d)| t - (6.0 * d / jerk_mps3).cbrt())
        .collect();
    said.sort_by(f64::total_cmp);
    let n = said.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(said[n / 2]),
        _ => Some(0.5 * (said[n / 2 - 1] + said[n / 2])),
    }
}

/// Where the least-squares line through `points` (time, value) crosses zero, when it
/// rises through it: `None` with fewer than two points or no rise.
fn zero_crossing_s(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let t_mean = points.iter().map(|w| w.0).sum::<f64>() / n;
    let y_mean = points.iter().map(|w| w.1).sum::<f64>() / n;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (t, y) in points {
        sty += (t - t_mean) * (y - y_mean);
        stt += (t - t_mean) * (t - t_mean);
    }
    let rate = sty / stt;
    (rate.is_finite() && rate > 0.0).then(|| t_mean - y_mean / rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passing_moving_is_the_fitted_crossing() {
        // 2 m/s east through q0 = (10, 0) at t = 1 s, jittered ±0.2 m along.
        let mut zero = TimeZero::new([10.0, 0.0], [1.0, 0.0], true);
        let mut found = None;
        for i in 0..20 {
            let t = f64::from(i) * 0.1;
            let jitter = if i % 2 == 0 { 0.2 } else { -0.2 };
            if let Some(t0) = zero.observe(t, [8.0 + 2.0 * t + jitter, 0.3]) {
                assert!(found.is_none(), "once");
                found = Some((t, t0));
            }
        }
        let (at, t0) = found.unwrap();
        assert!((t0 - 1.0).abs() < 0.05, "{t0}");
        assert!(
            at > 1.0 + WINDOW_M / 2.0 - 0.15,
            "known once past the window: {at}"
        );
        // Crossing the line far from q0 is not passing it.
        let mut far = TimeZero::new([10.0, 0.0], [1.0, 0.0], true);
        for i in 0..20 {
            let t = f64::from(i) * 0.1;
            assert_eq!(far.observe(t, [8.0 + 2.0 * t, 8.0]), None);
        }
    }

    #[test]
    fn leaving_from_rest_is_the_last_moment_at_q0() {
        let mut zero = TimeZero::new([0.0, 0.0], [1.0, 0.0], false);
        for (t, x) in [
            (0.0, 0.1),
            (0.1, -0.1),
            (0.2, 0.15),
            (0.3, 0.35),
            (0.4, 0.8),
        ] {
            assert_eq!(zero.observe(t, [x, 0.0]), None, "t = {t}");
        }
        assert_eq!(zero.observe(0.5, [1.4, 0.0]), Some(0.3));
    }

    /// The position `tau` after a start from rest at jerk `j` toward `speed` within
    /// `accel` (constant jerk to the acceleration, then to the speed), by small steps.
    fn jerk_limited_m(j: f64, accel: f64, speed: f64, tau: f64) -> f64 {
        let (mut x, mut v, mut a, dt) = (0.0, 0.0, 0.0, 1e-4);
        let mut t = 0.0;
        while t < tau {
            let easing = speed - v <= a * a / (2.0 * j);
            let a_next = if easing {
                (a - j * dt).max(0.0)
            } else {
                (a + j * dt).min(accel)
            };
            let v_next = (v + 0.5 * (a + a_next) * dt).min(speed);
            x += 0.5 * (v + v_next) * dt;
            (v, a, t) = (v_next, a_next, t + dt);
        }
        x
    }

    #[test]
    fn leaving_from_rest_is_when_a_jerk_limited_start_began() {
        // ArduCopter's AUTO defaults (WPNAV_JERK 1 m/s³, WPNAV_ACCEL 2.5 m/s²) and PX4's
        // (MPC_JERK_AUTO 4, MPC_ACC_HOR 3), toward 0.2, 1 and 5 m/s, reported at 10 Hz at
        // any phase in 1 cm steps, resting 0.2 m off q0: each departure within 0.1 s (the
        // last report within 0.3 m of rest is 0.6–2 s after it).
        for (j, accel) in [(1.0, 2.5), (4.0, 3.0)] {
            for speed in [0.2, 1.0, 5.0] {
                for phase in [0.0, 0.03, 0.06, 0.09] {
                    let departed = 20.0 + phase * 0.37;
                    let mut zero = TimeZero::new([0.0, 0.0], [1.0, 0.0], false);
                    zero.set_jerk(j);
                    let mut found = None;
                    for i in 0..100 {
                        let t = 18.0 + phase + 0.1 * f64::from(i);
                        let x = jerk_limited_m(j, accel, speed, t - departed);
                        let x = (x * 100.0).round() / 100.0;
                        if let Some(t0) = zero.observe(t, [x, 0.2]) {
                            found = Some(t0);
                            break;
                        }
                    }
                    let t0 = found.expect("found");
                    assert!(
                        (t0 - departed).abs() <= 0.1,
                        "J {j}, {speed} m/s, phase {phase}: {t0:.3} against {departed:.3}"
                    );
                }
            }
        }
    }
}
