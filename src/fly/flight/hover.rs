//! Whether the vehicle hovers at the take-off point: the last second of position reports
//! at the take-off altitude, over the take-off point, and still. PX4 climbs in OFFBOARD on
//! the take-off point's setpoint and drifts off it while it climbs (0.6 m on SIH, still
//! moving at 0.2 m/s when it reached 19 m); a run-up started from there begins late.
//!
//! Must not: decide what the flight does when the vehicle never settles
//! ([`super::start`]).

use std::collections::VecDeque;

use crate::plane::dist;

/// The reports this far back (vehicle time) tell whether the vehicle is still, seconds.
pub(super) const WINDOW_S: f64 = 1.0;
/// Settled: within this of the take-off altitude, metres …
pub(super) const ALT_M: f64 = 0.3;
/// … within this of the take-off point, metres …
pub(super) const OVER_M: f64 = 0.5;
/// … and moved no more than this, each way, over [`WINDOW_S`], metres.
pub(super) const STILL_M: f64 = 0.15;

/// The last reports: vehicle time, position (plan frame), altitude above home.
#[derive(Debug, Clone, Default)]
pub(super) struct Hover {
    recent: VecDeque<(f64, [f64; 2], f64)>,
}

impl Hover {
    /// Takes a position report.
    pub(super) fn push(&mut self, t_s: f64, p: [f64; 2], alt_m: f64) {
        self.recent.push_back((t_s, p, alt_m));
        while self
            .recent
            .front()
            .is_some_and(|&(t, _, _)| t < t_s - WINDOW_S - 0.5)
        {
            self.recent.pop_front();
        }
    }

    /// True when every report of the last [`WINDOW_S`] is within [`ALT_M`] of `alt_m`,
    /// [`OVER_M`] of `at_m`, and [`STILL_M`] of the newest one each way.
    pub(super) fn settled(&self, at_m: [f64; 2], alt_m: f64) -> bool {
        let Some(&(t1, p1, z1)) = self.recent.back() else {
            return false;
        };
        let covered = self
            .recent
            .front()
            .is_some_and(|&(t, _, _)| t <= t1 - WINDOW_S);
        covered
            && self
                .recent
                .iter()
                .filter(|&&(t, _, _)| t >= t1 - WINDOW_S)
                .all(|&(_, p, z)| {
                    (z - alt_m).abs() <= ALT_M
                        && dist(p, at_m) <= OVER_M
                        && dist(p, p1) <= STILL_M
                        && (z - z1).abs() <= STILL_M
                })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reports at 10 Hz from `t0` for `secs`, at `p(t)` and `z(t)`.
    fn fed(t0: f64, secs: f64, p: impl Fn(f64) -> [f64; 2], z: impl Fn(f64) -> f64) -> Hover {
        let mut h = Hover::default();
        let n = (secs * 10.0).round() as i32;
        for k in 0..=n {
            let t = t0 + f64::from(k) / 10.0;
            h.push(t, p(t), z(t));
        }
        h
    }

    #[test]
    fn a_hover_over_the_point_at_altitude_for_a_second_is_settled() {
        let at = [-5.9, -2.0];
        assert!(fed(30.0, 1.0, |_| at, |_| 20.1).settled(at, 20.0));
        // Less than a second of reports says nothing yet.
        assert!(!fed(30.0, 0.9, |_| at, |_| 20.0).settled(at, 20.0));
    }

    #[test]
    fn climbing_drifting_or_off_the_point_is_not_settled() {
        let at = [0.0, 0.0];
        // Still climbing the last 0.5 m at 0.3 m/s.
        let climbing = fed(30.0, 2.0, |_| at, |t| 19.0 + 0.3 * (t - 30.0));
        assert!(!climbing.settled(at, 20.0));
        // Drifting back to the point at 0.2 m/s (SIH after its climb).
        let drifting = fed(30.0, 2.0, |t| [0.6 - 0.2 * (t - 30.0), 0.0], |_| 20.0);
        assert!(!drifting.settled(at, 20.0));
        // Still, but 0.6 m off the point.
        assert!(!fed(30.0, 2.0, |_| [0.6, 0.0], |_| 20.0).settled(at, 20.0));
        // Old reports do not count: still for the last second after a drift.
        let after = fed(
            30.0,
            3.0,
            |t| [(0.4 - 0.2 * (t - 30.0)).max(0.0), 0.0],
            |_| 20.0,
        );
        assert!(after.settled(at, 20.0));
    }
}
