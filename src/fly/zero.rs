//! The loop's causal time zero: the moment the vehicle passes q0, known as soon as it has
//! happened, from position reports at the vehicle's own times.
//!
//! Owns the two cases of issue 11's definition as a loop can see them: passing q0 moving
//! (after a run-up: the moment it crosses the line through q0 across the path, from a
//! straight-line fit of its progress over the reports within [`WINDOW_M`] of that line,
//! so GPS noise does not make it cross early) and leaving
//! q0 from rest (the last report within 0.3 m of its closest distance, once it is clearly
//! on its way). The record's time zero is recomputed afterwards by the flight figures.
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
    /// Leaving from rest: the closest distance so far and the last time within it.
    closest_m: f64,
    at_q0_s: Option<f64>,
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
            at_q0_s: None,
            found: None,
        }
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
        let n = self.window.len() as f64;
        let t_mean = self.window.iter().map(|w| w.0).sum::<f64>() / n;
        let a_mean = self.window.iter().map(|w| w.1).sum::<f64>() / n;
        let (mut sta, mut stt) = (0.0, 0.0);
        for (t, a) in &self.window {
            sta += (t - t_mean) * (a - a_mean);
            stt += (t - t_mean) * (t - t_mean);
        }
        let v = sta / stt;
        if v.is_nan() || v <= 0.0 {
            self.window.clear();
            return None;
        }
        Some(t_mean - a_mean / v)
    }

    fn leaving(&mut self, t_s: f64, p_m: [f64; 2]) -> Option<f64> {
        let d = dist(p_m, self.q0_m);
        if d < self.closest_m {
            self.closest_m = d;
        }
        if d <= self.closest_m + AT_REST_M {
            self.at_q0_s = Some(t_s);
        }
        if d > self.closest_m + LEFT_M && self.closest_m < PASSING_M {
            return self.at_q0_s;
        }
        None
    }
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
}
