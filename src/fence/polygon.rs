//! Simple polygons: the checks a zone's `vertices_m` must pass, orientation, convexity and
//! the split of a non-convex polygon into convex pieces (triangles by ear clipping).
//!
//! Pure geometry on `[east, north]` metres. Must not: know about scenarios or margins.

use crate::plane::{dot, sub, Point};

/// Why a vertex list is not a usable simple polygon.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolygonError {
    /// Fewer than 3 vertices.
    #[error("{0} vertices, expected at least 3 (listed open, without repeating the first)")]
    TooFew(usize),
    /// A coordinate that is not finite.
    #[error("vertex {0} is not finite")]
    NotFinite(usize),
    /// Two consecutive vertices coincide (a repeated first vertex included).
    #[error("degenerate: vertices {0} and {1} coincide (list the vertices open, each once)")]
    Repeated(usize, usize),
    /// No area: every vertex on one line.
    #[error("degenerate: the vertices enclose no area")]
    NoArea,
    /// Two edges cross or touch (or one edge folds back on the next).
    #[error("self-intersecting: edge {0} (vertices {0}–{2}) meets edge {1}")]
    SelfIntersecting(usize, usize, usize),
}

fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Twice the signed area (positive counter-clockwise).
fn doubled_area(v: &[Point]) -> f64 {
    (0..v.len())
        .map(|i| cross(v[i], v[(i + 1) % v.len()]))
        .sum()
}

/// Whether segments `a`–`b` and `c`–`d` meet (touching included).
pub(crate) fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o = |p: Point, q: Point, r: Point| cross(sub(q, p), sub(r, p));
    let on = |p: Point, q: Point, r: Point| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Checks `vertices` (listed open) as a simple polygon and returns them counter-clockwise,
/// with vertices on a straight edge dropped.
///
/// Errors: fewer than 3 vertices, a non-finite one, two consecutive ones equal, no area,
/// or two edges that meet anywhere but at their shared vertex.
pub fn simple(vertices: &[Point]) -> Result<Vec<Point>, PolygonError> {
    let n = vertices.len();
    if n < 3 {
        return Err(PolygonError::TooFew(n));
    }
    if let Some(i) = vertices
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(PolygonError::NotFinite(i));
    }
    if let Some(i) = (0..n).find(|&i| vertices[i] == vertices[(i + 1) % n]) {
        return Err(PolygonError::Repeated(i, (i + 1) % n));
    }
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        // An edge folding back onto the next overlaps it.
        let c = vertices[(i + 2) % n];
        if cross(sub(b, a), sub(c, b)) == 0.0 && dot(sub(b, a), sub(c, b)) < 0.0 {
            return Err(PolygonError::SelfIntersecting(i, (i + 1) % n, (i + 1) % n));
        }
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through vertex 0
            }
            if segments_meet(a, b, vertices[j], vertices[(j + 1) % n]) {
                return Err(PolygonError::SelfIntersecting(i, j, (i + 1) % n));
            }
        }
    }
    let area = doubled_area(vertices);
    let scale = vertices
        .iter()
        .flat_map(|p| p.iter().map(|c| c.abs()))
        .fold(1.0, f64::max);
    if area.abs() <= 1e-12 * scale * scale {
        return Err(PolygonError::NoArea);
    }
    let mut v = vertices.to_vec();
    if area < 0.0 {
        v.reverse();
    }
    // Drop vertices in the middle of a straight edge (the edge checks above exclude folds).
    let keep: Vec<Point> = (0..v.len())
        .filter(|&i| {
            let (p, q, r) = (v[(i + v.len() - 1) % v.len()], v[i], v[(i + 1) % v.len()]);
            cross(sub(q, p), sub(r, q)) != 0.0
        })
        .map(|i| v[i])
        .collect();
    Ok(keep)
}

/// Whether a counter-clockwise simple polygon is convex.
pub fn is_convex(ccw: &[Point]) -> bool {
    let n = ccw.len();
    (0..n).all(|i| {
        let (p, q, r) = (ccw[i], ccw[(i + 1) % n], ccw[(i + 2) % n]);
        cross(sub(q, p), sub(r, q)) >= 0.0
    })
}

/// Convex pieces whose union is the counter-clockwise simple polygon `ccw`: itself when
/// convex, else the triangles of an ear clipping (n − 2 of them).
pub fn convex_pieces(ccw: &[Point]) -> Vec<Vec<Point>> {
    if is_convex(ccw) {
        return vec![ccw.to_vec()];
    }
    let mut rest: Vec<Point> = ccw.to_vec();
    let mut pieces = Vec::new();
    while rest.len() > 3 {
        let n = rest.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (rest[(i + n - 1) % n], rest[i], rest[(i + 1) % n]);
            cross(sub(b, a), sub(c, b)) > 0.0
                && rest
                    .iter()
                    .all(|&p| p == a || p == b || p == c || !inside_triangle(p, a, b, c))
        });
        // A simple polygon with more than 3 vertices always has an ear (two, in fact);
        // rounding can hide it only for a nearly degenerate one: clip the sharpest turn.
        let i = ear.unwrap_or(0);
        pieces.push(vec![rest[(i + n - 1) % n], rest[i], rest[(i + 1) % n]]);
        rest.remove(i);
    }
    pieces.push(rest);
    pieces
}

/// Whether `p` is inside or on the counter-clockwise triangle `a b c`.
fn inside_triangle(p: Point, a: Point, b: Point, c: Point) -> bool {
    cross(sub(b, a), sub(p, a)) >= 0.0
        && cross(sub(c, b), sub(p, b)) >= 0.0
        && cross(sub(a, c), sub(p, c)) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_polygons_are_named() {
        assert_eq!(
            simple(&[[0.0, 0.0], [1.0, 0.0]]),
            Err(PolygonError::TooFew(2))
        );
        let repeated = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]];
        assert_eq!(simple(&repeated), Err(PolygonError::Repeated(3, 0)));
        let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(matches!(
            simple(&line),
            Err(PolygonError::SelfIntersecting(..))
        ));
        let bowtie = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            simple(&bowtie),
            Err(PolygonError::SelfIntersecting(0, 2, 1))
        );
        let nan = [[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]];
        assert_eq!(simple(&nan), Err(PolygonError::NotFinite(1)));
    }

    #[test]
    fn clockwise_becomes_counter_clockwise_and_an_l_splits_into_triangles() {
        let cw = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]];
        let ccw = simple(&cw).expect("a square");
        assert!(doubled_area(&ccw) > 0.0);
        assert!(is_convex(&ccw));
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let ccw = simple(&l).expect("an L");
        assert!(!is_convex(&ccw));
        let pieces = convex_pieces(&ccw);
        assert_eq!(pieces.len(), 4);
        let area: f64 = pieces.iter().map(|p| doubled_area(p)).sum();
        assert!((area - 6.0).abs() < 1e-12, "{area}");
    }
}
