//! The shortest path from q0 to qF around the inflated zones, inside the area.
//!
//! A stated conservative approximation of the exact tangent graph over circles and
//! rounded corners: each convex piece inflated by the margin is drawn as a convex polygon
//! *around* it ([`super::Piece::inflated_outline`], edges touching the rounded outline,
//! [`SIDES`] to a full turn), and the shortest path is found on the visibility graph of
//! those polygons' vertices (Dijkstra). Every such path keeps the margin from every zone,
//! so its length is never below the true shortest one, and exceeds it by at most the
//! factor `1/cos(π/SIDES)` − 1 = 0.12% on the arcs it wraps. Nodes outside the area less
//! the margin are dropped, so a passage between a zone and the area's edge counts only
//! where a polygon vertex fits in it (conservative again).
//!
//! The planner's starts use the same graph with a *wall*: a ray from a zone's middle out
//! to one side of the line q0→qF that no edge may cross, so that the path passes the zone
//! on the other side.
//! Must not: know about time or the planner.

use super::polygon::segments_meet;
use super::{clipped, polyline_m, strictly_inside, Fence};
use crate::plane::{dist, sub, unit, Point};

/// Sides of the polygon drawn around an inflated circle (and per full turn of a rounded
/// corner).
pub const SIDES: usize = 64;

/// Slack of the geometric tests, m: a path along an outline's edge or through its vertex
/// does not cross it.
const SLACK_M: f64 = 1e-6;

/// A path around the zones and the side it passes them on.
#[derive(Debug, Clone, PartialEq)]
pub struct Detour {
    /// What it is: "shortest", or "left of keep_out 'NAME'" / "right of …".
    pub label: String,
    /// Its vertices from q0 to qF.
    pub path: Vec<Point>,
}

impl Detour {
    /// Its length, m.
    pub fn length_m(&self) -> f64 {
        polyline_m(&self.path)
    }
}

/// The graph's obstacles: every piece inflated by the margin plus `extra_m`.
fn obstacles(fence: &Fence, extra_m: f64) -> Vec<Vec<Point>> {
    fence
        .pieces()
        .map(|(_, p)| p.inflated_outline(fence.margin_m + extra_m))
        .collect()
}

/// Whether the segment `a`–`b` is free: through no obstacle's interior, across no wall.
fn free(obstacles: &[Vec<Point>], walls: &[(Point, Point)], a: Point, b: Point) -> bool {
    let length = dist(a, b);
    obstacles
        .iter()
        .all(|o| clipped(o, a, b, SLACK_M).is_none_or(|(t0, t1)| (t1 - t0) * length <= SLACK_M))
        && walls.iter().all(|&(c, d)| !segments_meet(a, b, c, d))
}

/// The shortest free polyline from `from` to `to` around the zones inflated by the margin
/// plus `extra_m`, inside the area less the margin plus `extra_m`, crossing no wall; `None`
/// when there is none.
pub fn shortest(
    fence: &Fence,
    from: Point,
    to: Point,
    extra_m: f64,
    walls: &[(Point, Point)],
) -> Option<Vec<Point>> {
    let obstacles = obstacles(fence, extra_m);
    let inner = fence.margin_m + extra_m;
    let mut nodes = vec![from, to];
    for (i, o) in obstacles.iter().enumerate() {
        for &p in o {
            let buried = obstacles
                .iter()
                .enumerate()
                .any(|(j, other)| j != i && strictly_inside(other, p, SLACK_M));
            if !buried && fence.inside_area_m(p) >= inner {
                nodes.push(p);
            }
        }
    }
    // Dijkstra on the complete visibility graph, edges tested as they are relaxed.
    let n = nodes.len();
    let mut best = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut done = vec![false; n];
    best[0] = 0.0;
    loop {
        let u = (0..n)
            .filter(|&i| !done[i] && best[i].is_finite())
            .min_by(|&i, &j| best[i].total_cmp(&best[j]))?;
        if u == 1 {
            break;
        }
        done[u] = true;
        for v in 0..n {
            let through = best[u] + dist(nodes[u], nodes[v]);
            if !done[v] && through < best[v] && free(&obstacles, walls, nodes[u], nodes[v]) {
                best[v] = through;
                prev[v] = u;
            }
        }
    }
    let mut path = vec![to];
    let mut at = 1;
    while at != 0 {
        at = prev[at];
        path.push(nodes[at]);
    }
    path.reverse();
    Some(path)
}

/// The zones whose margin the straight line `from`–`to` enters, by index.
pub fn blocking(fence: &Fence, from: Point, to: Point) -> Vec<usize> {
    (0..fence.zones.len())
        .filter(|&i| fence.zones[i].clearance_m(from, to) < fence.margin_m)
        .collect()
}

/// The detours the planner starts from: for each zone the line q0→qF enters, the shortest
/// path passing it on the left and the one passing it on the right (a wall from its middle
/// out the other way), each that exists, without repeats; the shortest first.
pub fn detours(fence: &Fence, from: Point, to: Point, extra_m: f64) -> Vec<Detour> {
    let along = unit(sub(to, from));
    let left = [-along[1], along[0]];
    // Far enough to cut every path: beyond every obstacle and both ends.
    let reach = obstacles(fence, extra_m)
        .iter()
        .flatten()
        .chain([&from, &to])
        .map(|&p| dist(p, from))
        .fold(0.0, f64::max)
        * 4.0
        + 1.0;
    let mut out: Vec<Detour> = Vec::new();
    for i in blocking(fence, from, to) {
        let zone = &fence.zones[i];
        let middle = zone_middle(zone);
        for (side, sign) in [("left", 1.0), ("right", -1.0)] {
            // The wall runs out on the other side.
            let end = [
                middle[0] - sign * reach * left[0],
                middle[1] - sign * reach * left[1],
            ];
            let Some(path) = shortest(fence, from, to, extra_m, &[(middle, end)]) else {
                continue;
            };
            if out.iter().all(|d| d.path != path) {
                out.push(Detour {
                    label: format!("{side} of {}", zone.label),
                    path,
                });
            }
        }
    }
    out.sort_by(|a, b| a.length_m().total_cmp(&b.length_m()));
    out
}

/// A point inside the zone: its outline's vertex mean (a circle's centre).
fn zone_middle(zone: &super::Zone) -> Point {
    match &zone.outline {
        super::Piece::Circle { center_m, .. } => *center_m,
        super::Piece::Convex(v) => {
            // The mean of a triangle's vertices is inside it, and the triangle inside the
            // zone: take the first piece's.
            let piece = match &zone.pieces[0] {
                super::Piece::Convex(p) => p,
                super::Piece::Circle { .. } => v,
            };
            let k = piece.len() as f64;
            piece
                .iter()
                .fold([0.0, 0.0], |m, p| [m[0] + p[0] / k, m[1] + p[1] / k])
        }
    }
}

/// The point at arc length fraction `w` ∈ [0, 1] along `path`.
pub fn along_polyline(path: &[Point], w: f64) -> Point {
    let total = polyline_m(path);
    let mut left = w.clamp(0.0, 1.0) * total;
    for seg in path.windows(2) {
        let l = dist(seg[0], seg[1]);
        if left <= l && l > 0.0 {
            let d = sub(seg[1], seg[0]);
            let k = left / l;
            return [seg[0][0] + k * d[0], seg[0][1] + k * d[1]];
        }
        left -= l;
    }
    path[path.len() - 1]
}

#[cfg(test)]
mod tests {
    use super::super::{AreaFile, KeepOutFile};
    use super::*;
    use crate::plane::dot;

    /// Which side of the line `from`→`to` `p` is on (positive left).
    fn side_of(from: Point, to: Point, p: Point) -> f64 {
        let along = unit(sub(to, from));
        dot([-along[1], along[0]], sub(p, from))
    }

    fn circle(x: f64, y: f64, r: f64) -> KeepOutFile {
        KeepOutFile {
            name: Some("c".into()),
            center_m: Some([x, y]),
            radius_m: Some(r),
            vertices_m: None,
        }
    }

    #[test]
    fn the_shortest_path_wraps_a_circle_near_its_true_length() {
        // A circle of radius 10 (15 with the margin) on the line from (−30, 0) to (30, 0).
        let fence = Fence::new(5.0, None, &[circle(0.0, 0.0, 10.0)]).expect("valid");
        let path = shortest(&fence, [-30.0, 0.0], [30.0, 0.0], 0.0, &[]).expect("a path");
        // Exact: two tangents of √(30² − 15²) and the arc between the tangent points.
        let r: f64 = 15.0;
        let t = (30.0f64 * 30.0 - r * r).sqrt();
        let exact = 2.0 * t + r * (std::f64::consts::PI - 2.0 * (r / 30.0).acos());
        let l = polyline_m(&path);
        assert!(l >= exact * (1.0 - 1e-9), "{l} < {exact}");
        assert!(l <= exact * (1.0 + 2e-3), "{l} vs {exact}");
        for w in path.windows(2) {
            assert!(fence.zones[0].clearance_m(w[0], w[1]) >= 5.0 - 1e-6);
        }
        // Both sides are offered, the two mirror images.
        let d = detours(&fence, [-30.0, 0.0], [30.0, 0.0], 0.0);
        assert_eq!(d.len(), 2);
        let sides: Vec<f64> = d
            .iter()
            .map(|d| side_of([-30.0, 0.0], [30.0, 0.0], d.path[d.path.len() / 2]))
            .collect();
        assert!(sides[0] * sides[1] < 0.0, "{sides:?}");
        assert!((d[0].length_m() - d[1].length_m()).abs() < 1e-6);
    }

    #[test]
    fn a_zone_across_the_whole_area_leaves_no_path() {
        let area = AreaFile {
            vertices_m: vec![[-50.0, -20.0], [50.0, -20.0], [50.0, 20.0], [-50.0, 20.0]],
        };
        let wall = KeepOutFile {
            vertices_m: Some(vec![[-2.0, -30.0], [2.0, -30.0], [2.0, 30.0], [-2.0, 30.0]]),
            ..KeepOutFile::default()
        };
        let fence = Fence::new(5.0, Some(&area), &[wall]).expect("valid");
        assert!(shortest(&fence, [-30.0, 0.0], [30.0, 0.0], 0.0, &[]).is_none());
    }
}
