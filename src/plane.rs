//! Plane geometry on the local frame's `[east, north]` metres, for every module.
//!
//! Owns the handful of vector operations the model, the planner and the converter share.
//! Points are `[f64; 2]`, the form every trajectory, scenario and file stores, so no
//! conversion stands between a stored point and the arithmetic on it.
//! Must not: know about time, scenarios or geodesy.

/// A horizontal point or direction, metres east and north.
pub type Point = [f64; 2];

/// `b − a`.
pub fn sub(b: Point, a: Point) -> Point {
    [b[0] - a[0], b[1] - a[1]]
}

/// `a + b`.
pub fn add(a: Point, b: Point) -> Point {
    [a[0] + b[0], a[1] + b[1]]
}

/// `k·a`.
pub fn scale(a: Point, k: f64) -> Point {
    [a[0] * k, a[1] * k]
}

/// `a`, shortened to `max` if longer.
pub fn limit_length(a: Point, max: f64) -> Point {
    let n = norm(a);
    if n > max && n > 0.0 {
        scale(a, max / n)
    } else {
        a
    }
}

/// `p + k·d`: the point `k` lengths of `d` along it from `p`.
pub fn along(p: Point, d: Point, k: f64) -> Point {
    [p[0] + k * d[0], p[1] + k * d[1]]
}

/// `a + w·(b − a)`: the point a fraction `w` of the way from `a` to `b`.
pub fn lerp(a: Point, b: Point, w: f64) -> Point {
    along(a, sub(b, a), w)
}

/// Euclidean length `‖d‖` (by `hypot`: no overflow or underflow on the way).
pub fn norm(d: Point) -> f64 {
    d[0].hypot(d[1])
}

/// Euclidean distance `‖a − b‖`.
pub fn dist(a: Point, b: Point) -> f64 {
    norm(sub(a, b))
}

/// Dot product.
pub fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// `d / ‖d‖`, or east for a zero vector (a direction is needed even where there is none).
pub fn unit(d: Point) -> Point {
    let n = norm(d);
    if n > 0.0 {
        [d[0] / n, d[1] / n]
    } else {
        [1.0, 0.0]
    }
}

/// Turn angle (0..π) from direction `u` to direction `w`, and its sign (+1 left).
pub fn turn(u: Point, w: Point) -> (f64, f64) {
    let cross = u[0] * w[1] - u[1] * w[0];
    (
        cross.atan2(dot(u, w)).abs(),
        if cross >= 0.0 { 1.0 } else { -1.0 },
    )
}

/// Distance of `p` from the segment `a`–`b`.
pub fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let d = sub(b, a);
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return dist(p, a);
    }
    let w = (dot(sub(p, a), d) / len2).clamp(0.0, 1.0);
    dist(p, along(a, d, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_directions() {
        assert_eq!(dist([0.0, 0.0], [3.0, 4.0]), 5.0);
        assert_eq!(sub([3.0, 4.0], [1.0, 1.0]), [2.0, 3.0]);
        assert_eq!(along([1.0, 1.0], [2.0, 0.0], 0.5), [2.0, 1.0]);
        assert_eq!(lerp([0.0, 0.0], [2.0, 4.0], 0.5), [1.0, 2.0]);
        assert_eq!(unit([0.0, 2.0]), [0.0, 1.0]);
        assert_eq!(unit([0.0, 0.0]), [1.0, 0.0]);
    }

    #[test]
    fn turns_are_signed_left_positive() {
        let (angle, sign) = turn([1.0, 0.0], [0.0, 1.0]);
        assert!((angle - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(sign, 1.0);
        assert_eq!(turn([1.0, 0.0], [0.0, -1.0]).1, -1.0);
        assert_eq!(turn([1.0, 0.0], [1.0, 0.0]).0, 0.0);
    }

    #[test]
    fn segment_distance_clamps_to_the_ends() {
        assert_eq!(segment_distance([1.0, 1.0], [0.0, 0.0], [2.0, 0.0]), 1.0);
        assert_eq!(segment_distance([3.0, 0.0], [0.0, 0.0], [2.0, 0.0]), 1.0);
        assert_eq!(segment_distance([0.0, 1.0], [0.0, 0.0], [0.0, 0.0]), 1.0);
    }
}
