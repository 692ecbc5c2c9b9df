//! Keeping time on a mission: the ground speed to command so that the vehicle is where
//! the plan is along its path.
//!
//! Owns the controller: feed-forward from the planned speed, proportional and integral
//! feedback on the along-track error averaged over the reports since the last command (so
//! GPS noise is not commanded; the integral learns a vehicle that flies a fixed factor off
//! the commanded speed), clamped to the vehicle's speed range, at most
//! [`PERIOD_S`] apart. The mission's own speed items reset the speed at every waypoint, so
//! the command is repeated each period even when it has not changed. Must not: know about
//! the link or the clock beyond the vehicle times it is given.

/// Speed commands go out at most this often (2 Hz), seconds of vehicle time.
pub const PERIOD_S: f64 = 0.5;
/// Commanded speeds stay at or above this: autopilots ignore DO_CHANGE_SPEED at 0.
pub const MIN_SPEED_MPS: f64 = 0.2;

/// The controller's gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Speed per metre of along-track error, 1/s.
    pub proportional_per_s: f64,
    /// Speed per metre-second of accumulated error, 1/s².
    pub integral_per_s2: f64,
    /// The integral term's bound, m/s.
    pub integral_limit_mps: f64,
}

impl Default for Gains {
    /// Gains designed against ArduCopter's response to DO_CHANGE_SPEED in AUTO as the
    /// paced field record shows it (docs/fly.md, "Pacing"): the speed follows the command
    /// after a dead time of 1.0–1.4 s and a first-order lag of 1.9–2.5 s, so the loop
    /// from commanded speed to along-track position is `e^(−sτ) / (s (1 + sT))`. At
    /// 0.2 /s and 0.005 /s² it crosses over at 0.18–0.19 rad/s with 47–50° of phase margin
    /// and 11–14 dB of gain margin over the three identifications (ad8b782's 0.6 /s and
    /// 0.08 /s² had −5…4° and −1…1 dB: the limit cycle the record shows). The integral
    /// learns a vehicle that flies 10 % off what it is told in about 40 s.
    fn default() -> Self {
        Self {
            proportional_per_s: 0.2,
            integral_per_s2: 0.005,
            integral_limit_mps: 1.5,
        }
    }
}

/// The pacing controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Pacer {
    gains: Gains,
    max_speed_mps: f64,
    integral_mps: f64,
    last_t_s: Option<f64>,
    last_sent_s: Option<f64>,
    /// Sum and count of the errors since the last command.
    pending: (f64, u32),
}

impl Pacer {
    /// A controller commanding at most `max_speed_mps`.
    pub fn new(gains: Gains, max_speed_mps: f64) -> Self {
        Self {
            gains,
            max_speed_mps,
            integral_mps: 0.0,
            last_t_s: None,
            last_sent_s: None,
            pending: (0.0, 0),
        }
    }

    /// Feeds the along-track error `along_error_m` (the plan ahead of the vehicle:
    /// positive) and the planned speed at plan time `t_s`; returns the speed to command
    /// when a period has passed since the last command.
    pub fn update(&mut self, t_s: f64, along_error_m: f64, planned_mps: f64) -> Option<f64> {
        let dt = self.last_t_s.map_or(0.0, |last| (t_s - last).max(0.0));
        self.last_t_s = Some(t_s);
        let g = &self.gains;
        let unclamped = planned_mps + g.proportional_per_s * along_error_m + self.integral_mps;
        // Integrate only while the command is not at its limits (no wind-up).
        let saturated = (unclamped >= self.max_speed_mps && along_error_m > 0.0)
            || (unclamped <= MIN_SPEED_MPS && along_error_m < 0.0);
        if !saturated {
            self.integral_mps = (self.integral_mps + g.integral_per_s2 * along_error_m * dt)
                .clamp(-g.integral_limit_mps, g.integral_limit_mps);
        }
        self.pending = (self.pending.0 + along_error_m, self.pending.1 + 1);
        let due = self
            .last_sent_s
            .is_none_or(|sent| t_s - sent >= PERIOD_S - 1e-6);
        if !due {
            return None;
        }
        self.last_sent_s = Some(t_s);
        let mean_error_m = self.pending.0 / f64::from(self.pending.1);
        self.pending = (0.0, 0);
        Some(
            (planned_mps + g.proportional_per_s * mean_error_m + self.integral_mps)
                .clamp(MIN_SPEED_MPS, self.max_speed_mps),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_at_two_hz_within_limits_and_learn_a_steady_error() {
        let mut pacer = Pacer::new(Gains::default(), 3.0);
        assert_eq!(pacer.update(0.0, 0.0, 1.0), Some(1.0));
        assert_eq!(pacer.update(0.1, 0.0, 1.0), None, "2 Hz at most");
        assert_eq!(
            pacer.update(0.5, 20.0, 1.0),
            Some(3.0),
            "clamped to the maximum"
        );
        assert_eq!(pacer.update(1.0, -20.0, 1.0), Some(MIN_SPEED_MPS));
        // A steady lag of 0.5 m: the integral grows the command beyond the P term.
        let mut lag = Pacer::new(Gains::default(), 10.0);
        let mut last = 0.0;
        for i in 0..=80 {
            if let Some(v) = lag.update(f64::from(i) * 0.5, 0.5, 1.0) {
                last = v;
            }
        }
        assert!(last > 1.0 + 0.2 * 0.5 + 0.05, "{last}");
    }
}
