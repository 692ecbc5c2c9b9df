//! Speed profiles in arc length for the re-timed starts: a trapezoid, or with a jerk
//! limit an S-curve, from and to rest as asked, covering a length in a horizon.
//!
//! Owns: the continuous profile and its distance at any time.
//! Must not: know the path (callers map distance to points) or check C6–C11 (callers do,
//! on the sampled plan, through [`super::baselines::within_limits`]).
//!
//! Sampled on the slot clock, a continuous profile with `|a(t)| ≤ A` and `|a'(t)| ≤ J`
//! that is at rest before 0 (after T) where it starts (ends) at rest gives slot
//! velocities (chord means) with `‖v[n+1] − v[n]‖ ≤ A δ`, `‖v[0]‖ ≤ A δ/2` and
//! `‖v[n+1] − 2v[n] + v[n−1]‖ ≤ J δ²` (padding included): each is a mean over a slot of
//! `v(t+δ) − v(t)`, of `v(t)` with `v(t) ≤ A t`, and of `v(t+δ) − 2v(t) + v(t−δ)`. On a
//! straight path that is C9, C10 and C11 at A = a, J = j; on a curved one turning adds to
//! them, and callers check.

/// A speed profile covering `length_m` in `duration_s`: ramps at acceleration `accel`
/// (jerk `jerk`, when limited) from and to rest as asked, a cruise between.
pub(super) struct Profile {
    accel: f64,
    jerk: Option<f64>,
    cruise_mps: f64,
    duration_s: f64,
    length_m: f64,
    from_rest: bool,
    to_rest: bool,
}

impl Profile {
    /// `None` when the length cannot be flown in the time with these ramps.
    pub(super) fn new(
        length_m: f64,
        duration_s: f64,
        accel: f64,
        jerk: Option<f64>,
        from_rest: bool,
        to_rest: bool,
    ) -> Option<Self> {
        let ramps = f64::from(u8::from(from_rest) + u8::from(to_rest));
        let cruise_mps = match jerk {
            _ if ramps == 0.0 => length_m / duration_s,
            // length = V T − k V²/(2a), k ramps: the smaller root.
            None => {
                let disc = duration_s * duration_s - 2.0 * ramps * length_m / accel;
                if disc < 0.0 {
                    return None;
                }
                (duration_s - disc.sqrt()) * accel / ramps
            }
            // length = V (T − k t_r(V)/2), increasing in V while k t_r(V) ≤ T: bisection.
            Some(j) => {
                let covered = |v: f64| v * (duration_s - ramps * ramp_s(v, accel, j) / 2.0);
                // The fastest cruise whose ramps fit: t_r(V) = V/a + a/j ≤ T/k where the
                // ramp reaches a (V ≥ a²/j), else 2√(V/j) ≤ T/k.
                let per_ramp_s = duration_s / ramps;
                let full = accel * (per_ramp_s - accel / j);
                let hi = if full >= accel * accel / j {
                    full
                } else {
                    j * (per_ramp_s / 2.0).powi(2)
                };
                if covered(hi) < length_m {
                    return None;
                }
                least_covering(hi, covered, length_m)
            }
        };
        Some(Profile {
            accel,
            jerk,
            cruise_mps,
            duration_s,
            length_m,
            from_rest,
            to_rest,
        })
    }

    /// The cruise speed, m/s.
    pub(super) fn cruise_mps(&self) -> f64 {
        self.cruise_mps
    }

    /// The distance flown at time `t`, m.
    pub(super) fn distance_m(&self, t: f64) -> f64 {
        match self.jerk {
            None => self.trapezoid_m(t),
            Some(j) => self.s_curve_m(t, j),
        }
    }

    fn trapezoid_m(&self, t: f64) -> f64 {
        let ramp_s = self.cruise_mps / self.accel;
        let t1 = if self.from_rest { ramp_s } else { 0.0 };
        let t2 = if self.to_rest {
            self.duration_s - ramp_s
        } else {
            self.duration_s
        };
        if t < t1 {
            0.5 * self.accel * t * t
        } else if t <= t2 {
            0.5 * self.cruise_mps * t1 + self.cruise_mps * (t - t1)
        } else {
            let left = self.duration_s - t;
            self.length_m - 0.5 * self.accel * left * left
        }
    }

    fn s_curve_m(&self, t: f64, jerk: f64) -> f64 {
        let v = self.cruise_mps;
        let t_r = ramp_s(v, self.accel, jerk);
        let t1 = if self.from_rest { t_r } else { 0.0 };
        let t2 = if self.to_rest {
            self.duration_s - t_r
        } else {
            self.duration_s
        };
        if t < t1 {
            ramp_m(t, v, self.accel, jerk)
        } else if t <= t2 {
            0.5 * v * t1 + v * (t - t1)
        } else {
            self.length_m - ramp_m(self.duration_s - t, v, self.accel, jerk)
        }
    }
}

/// The least cruise speed in `[0, hi]` whose `covered` distance reaches `length_m`
/// (`covered` increasing), by 200 bisections: the upper end of the last bracket.
pub(super) fn least_covering(hi: f64, covered: impl Fn(f64) -> f64, length_m: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) < length_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The time an S-curve ramp from rest to `v` takes at acceleration ≤ `a`, jerk `j`:
/// `v/A + t1` with `t1 = min(a/j, √(v/j))` the jerk phases and `A = j t1` the peak.
fn ramp_s(v: f64, a: f64, j: f64) -> f64 {
    let t1 = (a / j).min((v / j).sqrt());
    if t1 == 0.0 {
        0.0
    } else {
        v / (j * t1) + t1
    }
}

/// The distance of an S-curve ramp from rest to `v` at time `t` into it, m. Its speed is
/// symmetric about the ramp's middle (`v(t) + v(t_r − t) = v`), so the second half is
/// `s(t) = s(t_r − t) + v (t − t_r/2)` and the whole ramp covers `v t_r / 2`.
fn ramp_m(t: f64, v: f64, a: f64, j: f64) -> f64 {
    let t1 = (a / j).min((v / j).sqrt());
    let t_r = ramp_s(v, a, j);
    let first_half = |t: f64| {
        if t <= t1 {
            j * t.powi(3) / 6.0
        } else {
            let peak = j * t1;
            j * t1.powi(3) / 6.0 + 0.5 * j * t1 * t1 * (t - t1) + 0.5 * peak * (t - t1).powi(2)
        }
    };
    let t = t.clamp(0.0, t_r);
    if t <= 0.5 * t_r {
        first_half(t)
    } else {
        first_half(t_r - t) + v * (t - 0.5 * t_r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The S-curve covers its length, is continuous and monotone, and its sampled slot
    /// velocities meet the acceleration and jerk bounds of the module's notes.
    #[test]
    fn the_s_curve_sampled_meets_its_acceleration_and_jerk() {
        let (a, j, delta) = (2.0, 4.0, 0.25);
        let p = Profile::new(150.0, 40.0, a, Some(j), true, true).expect("fits");
        let n = 160;
        let x: Vec<f64> = (0..=n).map(|i| p.distance_m(i as f64 * delta)).collect();
        assert!(
            (x[n] - 150.0).abs() < 1e-9 && x[0].abs() < 1e-12,
            "{}",
            x[n]
        );
        let mut v: Vec<f64> = vec![0.0];
        v.extend(x.windows(2).map(|w| (w[1] - w[0]) / delta));
        v.push(0.0);
        assert!(v.iter().all(|&s| s >= -1e-12 && s <= p.cruise_mps() + 1e-9));
        for w in v.windows(2) {
            assert!((w[1] - w[0]).abs() <= a * delta * (1.0 + 1e-9));
        }
        for w in v.windows(3) {
            assert!((w[2] - 2.0 * w[1] + w[0]).abs() <= j * delta * delta * (1.0 + 1e-9));
        }
        assert!(v[1] <= a * delta / 2.0 * (1.0 + 1e-9));
    }
}
