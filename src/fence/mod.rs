//! No-fly geometry: the operating area (a convex inclusion polygon) and keep-out zones
//! (circles and simple polygons), every one kept at `fence_margin_m` from the path.
//!
//! Owns the scenario's `[area]` and `[[keep_out]]` tables as written, their checks, the
//! split of a zone into convex pieces (the inflated union of the pieces is the inflated
//! zone), the clearance of a segment from a piece (with the closest points' normal and
//! the support function the planner's half-planes use), and
//! [`visibility`], the shortest path around the inflated zones.
//! Must not: know about time, energies or solvers.

pub mod polygon;
pub mod visibility;

use serde::{Deserialize, Serialize};

use crate::plane::{dist, dot, sub, unit, Point};
use polygon::PolygonError;

/// The margin kept from every zone and from the area's edges when a scenario gives none, m.
pub const DEFAULT_MARGIN_M: f64 = 5.0;

/// `[area]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaFile {
    /// A convex polygon, listed open, either orientation, metres.
    pub vertices_m: Vec<[f64; 2]>,
}

/// One `[[keep_out]]` table as written: a circle or a simple polygon.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeepOutFile {
    /// Optional name; errors call an unnamed zone `keep_out[i]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A circle's centre, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 2]>,
    /// A circle's radius, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// A simple polygon (convex or not), listed open, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices_m: Option<Vec<[f64; 2]>>,
}

/// A convex piece of a zone.
#[derive(Debug, Clone, PartialEq)]
pub enum Piece {
    /// A disk.
    Circle {
        /// Centre, m.
        center_m: Point,
        /// Radius, m.
        radius_m: f64,
    },
    /// A convex polygon, counter-clockwise.
    Convex(Vec<Point>),
}

/// A keep-out zone: its label, its outline and its convex pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    /// How messages name it: `keep_out 'NAME'`, or `keep_out[i]` when unnamed.
    pub label: String,
    /// Its outline: the circle (one piece) or the polygon, counter-clockwise.
    pub outline: Piece,
    /// Convex pieces whose union is the zone.
    pub pieces: Vec<Piece>,
}

/// The area and the zones of a scenario, with the margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Fence {
    /// d_f, metres: kept from every zone and inside every area edge.
    pub margin_m: f64,
    /// The inclusion polygon, convex, counter-clockwise.
    pub area: Option<Vec<Point>>,
    /// The keep-out zones.
    pub zones: Vec<Zone>,
}

/// An `[area]` or `[[keep_out]]` table that cannot be used, naming it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FenceError {
    /// `fence_margin_m` out of range.
    #[error("`fence_margin_m` = {0}: expected a margin > 0 m")]
    Margin(f64),
    /// A polygon that is not simple.
    #[error("`{key}` of {zone}: {problem}")]
    Polygon {
        /// The key, e.g. `keep_out[1].vertices_m`.
        key: String,
        /// The zone's label (or "the area").
        zone: String,
        /// What is wrong.
        problem: PolygonError,
    },
    /// The area is not convex.
    #[error("`area.vertices_m`: the area must be a convex polygon; this one is not (split the problem with keep-out zones instead)")]
    AreaNotConvex,
    /// A zone that is neither one circle nor one polygon, or a bad radius or centre.
    #[error("`keep_out[{index}]` ({zone}): {expected}")]
    Shape {
        /// Its index.
        index: usize,
        /// Its label.
        zone: String,
        /// What was expected.
        expected: &'static str,
    },
    /// Two zones share a name.
    #[error("`keep_out[{index}].name` = {name:?}: duplicate of keep_out[{first}]; zone names must be unique")]
    DuplicateName {
        /// The second.
        index: usize,
        /// The first.
        first: usize,
        /// The name.
        name: String,
    },
    /// q0 or qF closer to a zone than the margin.
    #[error("`{key}` = {point:?} is {clearance_m:.3} m from {zone}, inside its margin `fence_margin_m` = {margin_m} m")]
    InsideZone {
        /// The point's key: `start_m`, `end_m`, `rally[i].position_m`, …
        key: String,
        /// The point.
        point: Point,
        /// The zone's label.
        zone: String,
        /// Its distance from the zone (0 inside), m.
        clearance_m: f64,
        /// d_f.
        margin_m: f64,
    },
    /// q0 or qF outside the area less the margin.
    #[error("`{key}` = {point:?} is {inside_m:.3} m inside the area's edges (negative: outside), less than `fence_margin_m` = {margin_m} m")]
    OutsideArea {
        /// The point's key: `start_m`, `end_m`, `rally[i].position_m`, …
        key: String,
        /// The point.
        point: Point,
        /// Its signed distance inside the nearest edge, m.
        inside_m: f64,
        /// d_f.
        margin_m: f64,
    },
}

impl Fence {
    /// Checks and resolves the tables; `margin_m` is `fence_margin_m` (or the default).
    ///
    /// Errors: a margin ≤ 0, a polygon that is not simple (fewer than 3 vertices,
    /// repeated or non-finite vertices, no area, crossing edges), a non-convex area, a
    /// zone with both or neither shape or a bad radius, or two zones of one name.
    pub fn new(
        margin_m: f64,
        area: Option<&AreaFile>,
        keep_out: &[KeepOutFile],
    ) -> Result<Fence, FenceError> {
        if !(margin_m.is_finite() && margin_m > 0.0) {
            return Err(FenceError::Margin(margin_m));
        }
        let polygon = |key: String, zone: &str, v: &[[f64; 2]]| {
            polygon::simple(v).map_err(|problem| FenceError::Polygon {
                key,
                zone: zone.into(),
                problem,
            })
        };
        let area = match area {
            Some(a) => {
                let ccw = polygon("area.vertices_m".into(), "the area", &a.vertices_m)?;
                if !polygon::is_convex(&ccw) {
                    return Err(FenceError::AreaNotConvex);
                }
                Some(ccw)
            }
            None => None,
        };
        let mut zones = Vec::with_capacity(keep_out.len());
        for (index, z) in keep_out.iter().enumerate() {
            let label = match &z.name {
                Some(name) => format!("keep_out '{name}'"),
                None => format!("keep_out[{index}]"),
            };
            if let Some(name) = &z.name {
                if let Some(first) = keep_out[..index]
                    .iter()
                    .position(|o| o.name.as_ref() == Some(name))
                {
                    return Err(FenceError::DuplicateName {
                        index,
                        first,
                        name: name.clone(),
                    });
                }
            }
            let shape = |expected| FenceError::Shape {
                index,
                zone: label.clone(),
                expected,
            };
            let (outline, pieces) = match (z.center_m, z.radius_m, &z.vertices_m) {
                (Some(c), Some(r), None) => {
                    if !c.iter().all(|x| x.is_finite()) {
                        return Err(shape("`center_m` must be finite [east, north] metres"));
                    }
                    if !(r.is_finite() && r > 0.0) {
                        return Err(shape("`radius_m` must be a length > 0 m"));
                    }
                    let circle = Piece::Circle {
                        center_m: c,
                        radius_m: r,
                    };
                    (circle.clone(), vec![circle])
                }
                (None, None, Some(v)) => {
                    let ccw = polygon(format!("keep_out[{index}].vertices_m"), &label, v)?;
                    let pieces = polygon::convex_pieces(&ccw)
                        .into_iter()
                        .map(Piece::Convex)
                        .collect();
                    (Piece::Convex(ccw), pieces)
                }
                _ => {
                    return Err(shape(
                        "expected a circle (`center_m` and `radius_m`) or a polygon (`vertices_m`), not both or neither",
                    ))
                }
            };
            zones.push(Zone {
                label,
                outline,
                pieces,
            });
        }
        Ok(Fence {
            margin_m,
            area,
            zones,
        })
    }

    /// Whether there is anything to keep out of or inside of.
    pub fn is_empty(&self) -> bool {
        self.area.is_none() && self.zones.is_empty()
    }

    /// Checks that `point` (the scenario's `key`) keeps the margin from every zone and
    /// inside the area.
    ///
    /// Errors: [`FenceError::InsideZone`] or [`FenceError::OutsideArea`] naming the point.
    pub fn check_end(&self, key: &str, point: Point) -> Result<(), FenceError> {
        let margin_m = self.margin_m;
        if let Some((zone, clearance_m)) = self.nearest_zone(point, point) {
            if clearance_m < margin_m {
                return Err(FenceError::InsideZone {
                    key: key.to_string(),
                    point,
                    zone: zone.label.clone(),
                    clearance_m,
                    margin_m,
                });
            }
        }
        let inside_m = self.inside_area_m(point);
        if inside_m < margin_m {
            return Err(FenceError::OutsideArea {
                key: key.to_string(),
                point,
                inside_m,
                margin_m,
            });
        }
        Ok(())
    }

    /// The zone nearest the segment `a`–`b` and its clearance (0 where they meet), m.
    pub fn nearest_zone(&self, a: Point, b: Point) -> Option<(&Zone, f64)> {
        self.zones
            .iter()
            .map(|z| (z, z.clearance_m(a, b)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    }

    /// How far `p` is inside the area's nearest edge line (negative outside; infinite
    /// without an area), m. A convex area holds a segment when it holds both ends.
    pub fn inside_area_m(&self, p: Point) -> f64 {
        self.area.as_ref().map_or(f64::INFINITY, |v| {
            edges(v)
                .map(|(o, b)| b - dot(o, p))
                .fold(f64::INFINITY, f64::min)
        })
    }

    /// The area's edges moved inward by the margin, as `(outward unit normal o, offset b)`
    /// with `oᵀq ≤ b` inside (C13).
    pub fn area_half_planes(&self) -> Vec<(Point, f64)> {
        self.area.as_ref().map_or_else(Vec::new, |v| {
            edges(v).map(|(o, b)| (o, b - self.margin_m)).collect()
        })
    }

    /// Every convex piece of every zone, with the zone's index.
    pub fn pieces(&self) -> impl Iterator<Item = (usize, &Piece)> {
        self.zones
            .iter()
            .enumerate()
            .flat_map(|(i, z)| z.pieces.iter().map(move |p| (i, p)))
    }
}

/// The edges of a counter-clockwise convex polygon as `(outward unit normal, offset)`.
fn edges(v: &[Point]) -> impl Iterator<Item = (Point, f64)> + '_ {
    (0..v.len()).map(move |i| {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let d = unit(sub(b, a));
        let o = [d[1], -d[0]];
        (o, dot(o, a))
    })
}

impl Zone {
    /// The distance of the segment `a`–`b` from the zone (0 where they meet), m.
    pub fn clearance_m(&self, a: Point, b: Point) -> f64 {
        self.pieces
            .iter()
            .map(|p| p.separation(a, b).distance_m)
            .fold(f64::INFINITY, f64::min)
    }
}

/// How a segment and a convex piece are apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Their distance (0 where they meet), m.
    pub distance_m: f64,
    /// The unit normal from the piece's closest point to the segment's (any unit vector
    /// where they meet).
    pub normal: Point,
    /// The support function `h(a) = max_{z ∈ piece} aᵀz` at that normal, m.
    pub support_m: f64,
}

impl Piece {
    /// `max_{z ∈ piece} aᵀz` for a unit `a`.
    pub fn support_m(&self, a: Point) -> f64 {
        match self {
            Piece::Circle { center_m, radius_m } => dot(a, *center_m) + radius_m,
            Piece::Convex(v) => v.iter().map(|&p| dot(a, p)).fold(f64::MIN, f64::max),
        }
    }

    /// The segment `a`–`b` against the piece: distance, the closest points' normal and
    /// the support there. With both ends of any segment on the far side of
    /// `aᵀq ≥ h(a) + d` the whole segment is at least `d` from the piece.
    pub fn separation(&self, a: Point, b: Point) -> Separation {
        let (distance_m, from, to) = match self {
            Piece::Circle { center_m, radius_m } => {
                let p = closest_on_segment(*center_m, a, b);
                (dist(p, *center_m) - radius_m, *center_m, p)
            }
            Piece::Convex(v) => {
                if crosses(v, a, b) {
                    (0.0, a, b)
                } else {
                    // Apart: the closest pair has a vertex of one at one end.
                    let n = v.len();
                    let mut best = (f64::INFINITY, a, b);
                    for i in 0..n {
                        let (p, q) = (v[i], v[(i + 1) % n]);
                        for end in [a, b] {
                            let z = closest_on_segment(end, p, q);
                            let d = dist(z, end);
                            if d < best.0 {
                                best = (d, z, end);
                            }
                        }
                        let s = closest_on_segment(p, a, b);
                        let d = dist(s, p);
                        if d < best.0 {
                            best = (d, p, s);
                        }
                    }
                    best
                }
            }
        };
        let normal = unit(sub(to, from));
        Separation {
            distance_m: distance_m.max(0.0),
            normal,
            support_m: self.support_m(normal),
        }
    }

    /// The piece inflated by `margin_m`, drawn as a convex polygon around it (so never
    /// inside it): a circle as a regular polygon of [`visibility::SIDES`] sides whose edges
    /// touch the inflated circle, a polygon's rounded corners the same way.
    pub fn inflated_outline(&self, margin_m: f64) -> Vec<Point> {
        let step = 2.0 * std::f64::consts::PI / visibility::SIDES as f64;
        let ring = |c: Point, r: f64, from: f64, turn: f64| -> Vec<Point> {
            let k = (turn / step).ceil().max(1.0) as usize;
            let d = turn / k as f64;
            let out = r / (d / 2.0).cos();
            (0..k)
                .map(|j| {
                    let t = from + (j as f64 + 0.5) * d;
                    [c[0] + out * t.cos(), c[1] + out * t.sin()]
                })
                .collect()
        };
        match self {
            Piece::Circle { center_m, radius_m } => ring(
                *center_m,
                radius_m + margin_m,
                0.0,
                2.0 * std::f64::consts::PI,
            ),
            Piece::Convex(v) => {
                let n = v.len();
                let normal = |i: usize| {
                    let d = unit(sub(v[(i + 1) % n], v[i]));
                    d[1].atan2(d[0]) - std::f64::consts::FRAC_PI_2
                };
                (0..n)
                    .flat_map(|i| {
                        let from = normal((i + n - 1) % n);
                        let turn = (normal(i) - from).rem_euclid(2.0 * std::f64::consts::PI);
                        ring(v[i], margin_m, from, turn)
                    })
                    .collect()
            }
        }
    }
}

/// The point of segment `a`–`b` closest to `p`.
pub fn closest_on_segment(p: Point, a: Point, b: Point) -> Point {
    let d = sub(b, a);
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return a;
    }
    let w = (dot(sub(p, a), d) / len2).clamp(0.0, 1.0);
    [a[0] + w * d[0], a[1] + w * d[1]]
}

/// Whether the segment `a`–`b` meets the counter-clockwise convex polygon `v` (its
/// boundary included): the segment clipped to every edge's inner half-plane keeps a point.
pub fn crosses(v: &[Point], a: Point, b: Point) -> bool {
    clipped(v, a, b, 0.0).is_some()
}

/// The parameter interval `[t0, t1]` of `a + t (b − a)` inside the polygon `v` shrunk by
/// `shrink_m` (its edges moved inward), or `None` when empty.
pub(crate) fn clipped(v: &[Point], a: Point, b: Point, shrink_m: f64) -> Option<(f64, f64)> {
    let d = sub(b, a);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (o, off) in edges(v) {
        // oᵀ(a + t d) ≤ off − shrink
        let num = off - shrink_m - dot(o, a);
        let den = dot(o, d);
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else if den > 0.0 {
            t1 = t1.min(num / den);
        } else {
            t0 = t0.max(num / den);
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// Whether `p` is strictly inside the polygon `v` shrunk by `shrink_m`.
pub(crate) fn strictly_inside(v: &[Point], p: Point, shrink_m: f64) -> bool {
    edges(v).all(|(o, off)| dot(o, p) < off - shrink_m)
}

/// The length of a polyline, m.
pub fn polyline_m(path: &[Point]) -> f64 {
    path.windows(2).map(|w| dist(w[0], w[1])).sum()
}
