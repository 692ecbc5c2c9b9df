//! The stream's own position loop (`--pull`): each target moved on by a share of the
//! vehicle's last reported error from the plan, which raises the autopilot's position gain
//! by that share without setting a parameter.
//!
//! Why: PX4's OFFBOARD holds the estimate's velocity, not the plan's position, against a
//! slowly wandering estimate (SIH's noisy IMU and GPS), and corrects the position error it
//! leaves only at MPC_XY_P (0.95 /s); the error at the plan's pace is that wander over the
//! gain. Bounded by [`MAX_NUDGE_M`], so a vehicle far off is not yanked.
//!
//! Owns the nudge. Must not: know the link, the vehicle's modes or the clock.

use crate::plane::{limit_length, scale};

/// The most a target is moved, metres.
pub const MAX_NUDGE_M: f64 = 2.0;

/// The share of the reported error added to each target (0: none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pull {
    pub share: f64,
}

impl Pull {
    /// How far to move the next target, given the plan less the reported position.
    pub fn nudge(&self, error_m: [f64; 2]) -> [f64; 2] {
        limit_length(scale(error_m, self.share), MAX_NUDGE_M)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::norm;

    #[test]
    fn the_nudge_is_the_share_of_the_error_within_its_bound() {
        let pull = Pull { share: 0.5 };
        assert_eq!(pull.nudge([1.0, -0.4]), [0.5, -0.2]);
        assert_eq!(Pull::default().nudge([1.0, -0.4]), [0.0, 0.0]);
        let far = pull.nudge([30.0, 40.0]);
        assert!((norm(far) - MAX_NUDGE_M).abs() < 1e-12, "{far:?}");
        assert!((far[0] / far[1] - 0.75).abs() < 1e-12, "{far:?}");
    }
}
