//! The planned path as the flight measures against it: where the plan is at a time,
//! how far along its polyline that is, and where a vehicle position projects onto it.
//!
//! Owns the along-track/cross-track split of a position (the pacing loop's error) and the
//! plan's arc length at a time. Must not: know about the vehicle or the link.

use crate::convert::deviation::planned_at;
use crate::plane::{dist, dot, norm, sub};
use crate::system::Timed;

/// How far ahead of its last projection a position is looked for on the path, metres: a
/// vehicle cannot move further between two reports, and a path that comes back near
/// itself later is not mistaken for the part being flown.
pub const LOOK_AHEAD_M: f64 = 30.0;

/// Where a position lies against the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the closest point, metres from q0 (negative before q0, on the first
    /// segment's extension).
    pub along_m: f64,
    /// Signed distance from the path, metres (positive left of the direction of travel).
    pub cross_m: f64,
}

/// The plan's polyline with its arc length and clock.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPath {
    points_m: Vec<[f64; 2]>,
    slot_s: f64,
    /// Arc length at each point.
    length_m: Vec<f64>,
    /// The segment the last projection fell on.
    hint: usize,
}

impl PlannedPath {
    /// The path of `plan` (at least two points, δ > 0: the plan's own checks hold).
    pub fn new(plan: Timed<'_>) -> Self {
        let mut length_m = Vec::with_capacity(plan.points_m.len());
        let mut s = 0.0;
        for (i, p) in plan.points_m.iter().enumerate() {
            if i > 0 {
                s += dist(plan.points_m[i - 1], *p);
            }
            length_m.push(s);
        }
        Self {
            points_m: plan.points_m.to_vec(),
            slot_s: plan.slot_s,
            length_m,
            hint: 0,
        }
    }

    /// The plan on its clock.
    pub fn timed(&self) -> Timed<'_> {
        Timed {
            points_m: &self.points_m,
            slot_s: self.slot_s,
        }
    }

    /// q0.
    pub fn start_m(&self) -> [f64; 2] {
        self.points_m[0]
    }

    /// qF.
    pub fn end_m(&self) -> [f64; 2] {
        self.points_m[self.points_m.len() - 1]
    }

    /// T, the plan's duration.
    pub fn duration_s(&self) -> f64 {
        self.timed().end_s()
    }

    /// The slot `t_s` falls in (the last one from T on, the first before 0).
    fn slot(&self, t_s: f64) -> usize {
        let last = self.points_m.len() - 2;
        if t_s <= 0.0 {
            0
        } else {
            ((t_s / self.slot_s) as usize).min(last)
        }
    }

    /// Where the plan is at `t_s` (q0 before 0, qF from T on).
    pub fn position_at(&self, t_s: f64) -> [f64; 2] {
        let mut hint = self.slot(t_s).saturating_sub(1);
        planned_at(self.timed(), t_s, &mut hint)
    }

    /// The plan's velocity at `t_s` (east, north), zero outside [0, T).
    pub fn velocity_at(&self, t_s: f64) -> [f64; 2] {
        if t_s < 0.0 || t_s >= self.duration_s() {
            return [0.0, 0.0];
        }
        self.timed().velocity_mps(self.slot(t_s))
    }

    /// The plan's speed at `t_s`, zero outside [0, T).
    pub fn speed_at(&self, t_s: f64) -> f64 {
        norm(self.velocity_at(t_s))
    }

    /// How far along the path the plan is at `t_s`, metres.
    pub fn along_at(&self, t_s: f64) -> f64 {
        if t_s <= 0.0 {
            return 0.0;
        }
        if t_s >= self.duration_s() {
            return self.length_m[self.length_m.len() - 1];
        }
        let i = self.slot(t_s);
        let w = (t_s - i as f64 * self.slot_s) / self.slot_s;
        self.length_m[i] + w * (self.length_m[i + 1] - self.length_m[i])
    }

    /// Projects `p` onto the path near the last projection (from up to one segment back
    /// to [`LOOK_AHEAD_M`] ahead), so the vehicle's progress is followed along the path.
    pub fn project(&mut self, p: [f64; 2]) -> Projection {
        let last = self.points_m.len() - 2;
        let from = self.hint.saturating_sub(1);
        let reach = self.length_m[self.hint] + LOOK_AHEAD_M;
        let mut best: Option<(f64, usize, Projection)> = None;
        for i in from..=last {
            if i > self.hint && self.length_m[i] > reach {
                break;
            }
            let (a, b) = (self.points_m[i], self.points_m[i + 1]);
            let d = sub(b, a);
            let len = norm(d);
            if len < 1e-9 {
                continue;
            }
            let u = [d[0] / len, d[1] / len];
            let rel = sub(p, a);
            // Before q0 and past qF the path goes on straight.
            let lo = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let hi = if i == last { f64::INFINITY } else { len };
            let k = dot(rel, u).clamp(lo, hi);
            let closest = [a[0] + k * u[0], a[1] + k * u[1]];
            let distance = dist(p, closest);
            let side = u[0] * rel[1] - u[1] * rel[0];
            let projection = Projection {
                along_m: self.length_m[i] + k,
                cross_m: if side < 0.0 { -distance } else { distance },
            };
            if best.is_none_or(|(d, _, _)| distance < d - 1e-9) {
                best = Some((distance, i, projection));
            }
        }
        match best {
            Some((_, i, projection)) => {
                self.hint = i;
                projection
            }
            // Every segment is a point: the plan never moves.
            None => Projection {
                along_m: 0.0,
                cross_m: dist(p, self.start_m()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_splits_along_and_cross_and_follows_progress() {
        // An L: east 10 m in 10 s, then north 10 m in 10 s.
        let points = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let mut path = PlannedPath::new(Timed {
            points_m: &points,
            slot_s: 10.0,
        });
        assert_eq!(path.along_at(15.0), 15.0);
        assert_eq!(path.position_at(15.0), [10.0, 5.0]);
        assert_eq!(path.speed_at(5.0), 1.0);
        let before = path.project([-2.0, 0.5]);
        assert!((before.along_m + 2.0).abs() < 1e-12 && (before.cross_m - 0.5).abs() < 1e-12);
        let first = path.project([4.0, -1.0]);
        assert!((first.along_m - 4.0).abs() < 1e-12 && (first.cross_m + 1.0).abs() < 1e-12);
        let second = path.project([9.0, 6.0]);
        assert!((second.along_m - 16.0).abs() < 1e-12, "{second:?}");
        assert!(
            (second.cross_m - 1.0).abs() < 1e-12,
            "left of north is west: {second:?}"
        );
    }
}
