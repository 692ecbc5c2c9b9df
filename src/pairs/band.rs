//! The pacing loop against the mock's ArduCopter AUTO (its S-curves, `wpnav.rs`): ad8b782's
//! gains, which the paced record was flown with, against the designed ones.

use super::flying::{faults, fly, Flown, Run};
use crate::fly::flight::How;
use crate::fly::pace::Gains;

/// ad8b782's pacing gains, which the paced records were flown with.
pub(super) const AD8B782: Gains = Gains {
    proportional_per_s: 0.6,
    integral_per_s2: 0.08,
    integral_limit_mps: 1.5,
};

/// The largest peak-to-peak along-track error in any 20 s window from plan time 10 s.
pub(super) fn peak_to_peak_m(flown: &Flown) -> f64 {
    let after: Vec<(f64, f64)> = flown
        .along
        .iter()
        .filter(|a| a.0 >= 10.0)
        .copied()
        .collect();
    let mut worst: f64 = 0.0;
    for (i, &(t, _)) in after.iter().enumerate() {
        let window = after[i..].iter().take_while(|a| a.0 <= t + 20.0);
        let (lo, hi) = window.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a.1), hi.max(a.1))
        });
        worst = worst.max(hi - lo);
    }
    worst
}

/// No limit cycle on the mock's ArduCopter S-curves, on a vehicle flying what it is told
/// and one flying 0.9× of it: ad8b782's gains (0.6 /s, 0.08 /s², a few degrees of phase
/// margin against the identified response) swing the along-track error by more than 1 m
/// peak to peak within 20 s; the designed gains hold it within 1 m from plan time 10 s
/// on, and the flight within 1 m of the plan.
#[test]
fn the_designed_loop_has_no_limit_cycle_where_ad8b782s_had_one() {
    for scale in [1.0, 0.9] {
        let old = fly(Run {
            gains: AD8B782,
            ..Run::new(How::Pace, faults(scale, 0.0))
        });
        let swing = peak_to_peak_m(&old);
        assert!(swing > 1.0, "ad8b782, ×{scale}: {swing:.2} m");
        let new = fly(Run::new(How::Pace, faults(scale, 0.0)));
        assert_eq!(new.outcome, Ok(()), "{:?}", new.said);
        let swing = peak_to_peak_m(&new);
        assert!(swing <= 1.0, "designed, ×{scale}: {swing:.2} m");
        let f = new.truth.unwrap();
        assert!(f.max_deviation_m <= 1.0, "×{scale}: {f:?}");
        assert!(f.arrival_error_s.unwrap().abs() <= 0.3, "×{scale}: {f:?}");
    }
}
