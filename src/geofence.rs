//! Geofences and rally points on the Earth: the polygons and circles a vehicle must stay
//! inside or outside, the breach return point, and the rally points, in degE7 as
//! MISSION_ITEM_INT carries them.
//!
//! Owns [`Zones`], their spelling as FENCE and RALLY mission items
//! (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION/EXCLUSION 5001/5002 with param1 the vertex
//! count, MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION/EXCLUSION 5003/5004 with param1 the radius,
//! MAV_CMD_NAV_FENCE_RETURN_POINT 5000, MAV_CMD_NAV_RALLY_POINT 5100), reading them back,
//! and their comparison by meaning. Polygons are listed open (no repeated first vertex).
//! Must not: know about files, the protocol or the local frame.

use mavlink::dialects::common::{MavCmd, MavFrame, MavMissionType};

use crate::mission::{Mission, MissionError, MissionItem, FRAME_RELATIVE_ALT_INT};

/// A horizontal position, degE7.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LatLon {
    /// Latitude, degE7.
    pub lat_e7: i32,
    /// Longitude, degE7.
    pub lon_e7: i32,
}

/// A fence polygon: inside it the vehicle must stay (`inclusion`), or outside.
#[derive(Debug, Clone, PartialEq)]
pub struct FencePolygon {
    /// Inclusion (stay inside) or exclusion (stay outside).
    pub inclusion: bool,
    /// Its vertices, listed open, at least 3.
    pub vertices: Vec<LatLon>,
    /// Its name where the file carries one (GeoJSON, the scenario); not on the wire.
    pub name: Option<String>,
}

/// A fence circle.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceCircle {
    /// Inclusion (stay inside) or exclusion (stay outside).
    pub inclusion: bool,
    /// Its centre.
    pub center: LatLon,
    /// Its radius, metres.
    pub radius_m: f32,
    /// Its name where the file carries one.
    pub name: Option<String>,
}

/// A point at an altitude above home: the breach return point or a rally point.
#[derive(Debug, Clone, PartialEq)]
pub struct Spot {
    /// Where.
    pub at: LatLon,
    /// Altitude above home, metres.
    pub alt_m: f32,
    /// Its name where the file carries one.
    pub name: Option<String>,
}

/// The geofence: polygons, then circles (the order of QGroundControl's `.plan` and of
/// MAVSDK's items), then the return point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Geofence {
    /// Polygons, in order.
    pub polygons: Vec<FencePolygon>,
    /// Circles, in order.
    pub circles: Vec<FenceCircle>,
    /// Where the vehicle returns on a breach, where it has one.
    pub return_point: Option<Spot>,
}

/// What a mission file or a vehicle holds beside the mission: the fence and rally points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Zones {
    /// The geofence.
    pub fence: Geofence,
    /// Rally points, in order.
    pub rally: Vec<Spot>,
}

/// What kind of limit a breach crossed (FENCE_STATUS's FENCE_BREACH).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreachKind {
    /// A polygon or circle (FENCE_BREACH_BOUNDARY).
    Boundary,
    /// The altitude ceiling (FENCE_BREACH_MAXALT).
    MaxAltitude,
    /// The altitude floor (FENCE_BREACH_MINALT).
    MinAltitude,
}

impl BreachKind {
    /// Its name in flight.json.
    pub fn name(self) -> &'static str {
        match self {
            BreachKind::Boundary => "boundary",
            BreachKind::MaxAltitude => "max_altitude",
            BreachKind::MinAltitude => "min_altitude",
        }
    }
}

/// FENCE or RALLY items that do not spell a fence or rally points, or zones that cannot be
/// spelled as items.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZonesError {
    /// A command that is not a fence (or rally) command.
    #[error("item {seq}: command {command:?} is not a {what} command")]
    Command {
        /// The item.
        seq: u16,
        /// Its command.
        command: MavCmd,
        /// "fence" or "rally".
        what: &'static str,
    },
    /// A polygon's vertex count (param1) that is not a whole number ≥ 3, or a polygon cut
    /// short by the end or by another command.
    #[error("item {seq}: polygon vertex count (param1) {count} {problem}")]
    VertexCount {
        /// The item.
        seq: u16,
        /// param1 as sent.
        count: f32,
        /// What is wrong.
        problem: &'static str,
    },
    /// A circle's radius (param1) that is not finite and > 0.
    #[error("item {seq}: circle radius (param1) {radius} m, expected > 0")]
    Radius {
        /// The item.
        seq: u16,
        /// param1.
        radius: f32,
    },
    /// A rally point or return point in a frame this reader does not take.
    #[error("item {seq}: frame {frame:?}, expected an altitude above home (frame 3 or 6)")]
    Frame {
        /// The item.
        seq: u16,
        /// Its frame.
        frame: MavFrame,
    },
    /// A polygon with fewer than 3 vertices or a circle that is not > 0, in a file.
    #[error("{what}: {problem}")]
    Shape {
        /// Which polygon or circle.
        what: String,
        /// What is wrong.
        problem: String,
    },
    /// The items break the mission invariants (cannot happen for zones that passed
    /// [`Zones::check`]).
    #[error(transparent)]
    Mission(#[from] MissionError),
}

/// A relative-altitude frame: 3 or 6.
#[allow(deprecated)]
fn is_relative_frame(frame: MavFrame) -> bool {
    matches!(
        frame,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    )
}

fn item(
    mission_type: MavMissionType,
    command: MavCmd,
    frame: MavFrame,
    p1: f32,
    at: LatLon,
    z: f32,
) -> MissionItem {
    MissionItem {
        mission_type,
        ..MissionItem::mission(
            command,
            frame,
            [p1, 0.0, 0.0, 0.0],
            (at.lat_e7, at.lon_e7, z),
        )
    }
}

fn numbered(items: Vec<MissionItem>) -> Result<Mission, ZonesError> {
    Ok(Mission::new(
        items
            .into_iter()
            .zip(0u16..)
            .map(|(mut i, seq)| {
                i.seq = seq;
                i
            })
            .collect(),
    )?)
}

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

impl Geofence {
    /// True when it has no polygon, circle or return point.
    pub fn is_empty(&self) -> bool {
        self.polygons.is_empty() && self.circles.is_empty() && self.return_point.is_none()
    }

    /// The FENCE items: each polygon's vertices (frame 0, param1 the count), each circle
    /// (frame 0, param1 the radius), then the return point (frame 6, z its altitude).
    ///
    /// Fails only when the items break the mission invariants (more than 65535 of them).
    pub fn to_mission(&self) -> Result<Mission, ZonesError> {
        let mut items = Vec::new();
        for p in &self.polygons {
            let command = if p.inclusion {
                MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            } else {
                MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
            };
            let n = p.vertices.len() as f32;
            items.extend(
                p.vertices
                    .iter()
                    .map(|v| item(FENCE, command, MavFrame::MAV_FRAME_GLOBAL, n, *v, 0.0)),
            );
        }
        for c in &self.circles {
            let command = if c.inclusion {
                MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
            } else {
                MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
            };
            items.push(item(
                FENCE,
                command,
                MavFrame::MAV_FRAME_GLOBAL,
                c.radius_m,
                c.center,
                0.0,
            ));
        }
        if let Some(r) = &self.return_point {
            items.push(item(
                FENCE,
                MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT,
                FRAME_RELATIVE_ALT_INT,
                0.0,
                r.at,
                r.alt_m,
            ));
        }
        numbered(items)
    }

    /// Reads FENCE items back: runs of polygon vertices (param1 the count), circles, the
    /// return point, in any order; frames, params 2–4 and the vertices' altitude are not
    /// read (ArduPilot zeroes them). Polygons come back in their order, circles in theirs.
    ///
    /// Fails on a command that is not a fence command, a vertex count that is not a
    /// whole number ≥ 3 or that the run of vertices does not match, or a bad radius.
    pub fn from_items(items: &[MissionItem]) -> Result<Self, ZonesError> {
        let mut fence = Geofence::default();
        let mut i = 0;
        while i < items.len() {
            let it = &items[i];
            let at = LatLon {
                lat_e7: it.x,
                lon_e7: it.y,
            };
            match it.command {
                MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
                | MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => {
                    let count = it.param1;
                    let bad = |problem| ZonesError::VertexCount {
                        seq: it.seq,
                        count,
                        problem,
                    };
                    if !(count.fract() == 0.0 && count >= 3.0) {
                        return Err(bad("is not a whole number >= 3"));
                    }
                    // Checked whole and >= 3 just above.
                    let n = count as usize;
                    let run = items.get(i..i + n).ok_or(bad("runs past the last item"))?;
                    if run
                        .iter()
                        .any(|v| v.command != it.command || v.param1 != count)
                    {
                        return Err(bad("does not match the run of vertices that follows"));
                    }
                    fence.polygons.push(FencePolygon {
                        inclusion: it.command == MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                        vertices: run
                            .iter()
                            .map(|v| LatLon {
                                lat_e7: v.x,
                                lon_e7: v.y,
                            })
                            .collect(),
                        name: None,
                    });
                    i += n;
                    continue;
                }
                MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
                | MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => {
                    if !(it.param1.is_finite() && it.param1 > 0.0) {
                        return Err(ZonesError::Radius {
                            seq: it.seq,
                            radius: it.param1,
                        });
                    }
                    fence.circles.push(FenceCircle {
                        inclusion: it.command == MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                        center: at,
                        radius_m: it.param1,
                        name: None,
                    });
                }
                MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT => {
                    fence.return_point = Some(Spot {
                        at,
                        alt_m: it.z,
                        name: None,
                    });
                }
                command => {
                    return Err(ZonesError::Command {
                        seq: it.seq,
                        command,
                        what: "fence",
                    })
                }
            }
            i += 1;
        }
        Ok(fence)
    }
}

/// The RALLY items of `points`: MAV_CMD_NAV_RALLY_POINT in frame 6, z the altitude.
pub fn rally_mission(points: &[Spot]) -> Result<Mission, ZonesError> {
    numbered(
        points
            .iter()
            .map(|p| {
                item(
                    RALLY,
                    MavCmd::MAV_CMD_NAV_RALLY_POINT,
                    FRAME_RELATIVE_ALT_INT,
                    0.0,
                    p.at,
                    p.alt_m,
                )
            })
            .collect(),
    )
}

/// Rally points from RALLY items.
///
/// Fails on another command or a frame whose altitude is not above home.
pub fn rally_from_items(items: &[MissionItem]) -> Result<Vec<Spot>, ZonesError> {
    items
        .iter()
        .map(|it| {
            if it.command != MavCmd::MAV_CMD_NAV_RALLY_POINT {
                return Err(ZonesError::Command {
                    seq: it.seq,
                    command: it.command,
                    what: "rally",
                });
            }
            if !is_relative_frame(it.frame) {
                return Err(ZonesError::Frame {
                    seq: it.seq,
                    frame: it.frame,
                });
            }
            Ok(Spot {
                at: LatLon {
                    lat_e7: it.x,
                    lon_e7: it.y,
                },
                alt_m: it.z,
                name: None,
            })
        })
        .collect()
}

impl Zones {
    /// True when there is neither a fence nor a rally point.
    pub fn is_empty(&self) -> bool {
        self.fence.is_empty() && self.rally.is_empty()
    }

    /// Checks what a file may say wrong: polygons of fewer than 3 vertices, radii not > 0,
    /// latitudes and longitudes off the Earth, altitudes not finite.
    ///
    /// Fails naming the polygon, circle or point.
    pub fn check(&self) -> Result<(), ZonesError> {
        let shape = |what: String, problem: String| Err(ZonesError::Shape { what, problem });
        let on_earth = |p: &LatLon| {
            (-900_000_000..=900_000_000).contains(&p.lat_e7)
                && (-1_800_000_000..=1_800_000_000).contains(&p.lon_e7)
        };
        for (i, p) in self.fence.polygons.iter().enumerate() {
            if p.vertices.len() < 3 {
                return shape(
                    format!("polygon {i}"),
                    format!("{} vertices, expected at least 3", p.vertices.len()),
                );
            }
            if let Some(v) = p.vertices.iter().find(|v| !on_earth(v)) {
                return shape(
                    format!("polygon {i}"),
                    format!("vertex {v:?} is off the Earth"),
                );
            }
        }
        for (i, c) in self.fence.circles.iter().enumerate() {
            if !(c.radius_m.is_finite() && c.radius_m > 0.0 && on_earth(&c.center)) {
                return shape(
                    format!("circle {i}"),
                    format!(
                        "radius {} m at {:?}, expected > 0 m on the Earth",
                        c.radius_m, c.center
                    ),
                );
            }
        }
        let spots = self
            .fence
            .return_point
            .iter()
            .map(|r| ("the return point".to_string(), r));
        let rally = self
            .rally
            .iter()
            .enumerate()
            .map(|(i, r)| (format!("rally point {i}"), r));
        for (what, s) in spots.chain(rally) {
            if !s.alt_m.is_finite() || !on_earth(&s.at) {
                return shape(
                    what,
                    format!(
                        "{:?} at {} m, expected a place on the Earth at a finite altitude",
                        s.at, s.alt_m
                    ),
                );
            }
        }
        Ok(())
    }
}

/// What differs in meaning between the zones sent and those a vehicle or file holds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", .0.join("; "))]
pub struct ZonesMismatch(pub Vec<String>);

/// Compares `got` with `sent` by meaning: the same polygons (kind and every vertex, in
/// order), circles (kind, centre, radius within 1 cm), return point (position; its
/// altitude is not compared, ArduPilot keeps none) and rally points (position, altitude
/// within 1 m: ArduPilot keeps whole metres, truncated, as ArduCopter 4.7 SITL showed). Names are not compared.
///
/// Fails listing every difference.
pub fn compare(sent: &Zones, got: &Zones) -> Result<(), ZonesMismatch> {
    let mut d = Vec::new();
    let (a, b) = (&sent.fence, &got.fence);
    if a.polygons.len() != b.polygons.len() {
        d.push(format!(
            "{} fence polygons sent, {} held",
            a.polygons.len(),
            b.polygons.len()
        ));
    }
    for (i, (p, q)) in a.polygons.iter().zip(&b.polygons).enumerate() {
        if p.inclusion != q.inclusion {
            d.push(format!(
                "polygon {i}: inclusion {} vs {}",
                p.inclusion, q.inclusion
            ));
        }
        if p.vertices != q.vertices {
            d.push(format!(
                "polygon {i}: vertices {:?} vs {:?}",
                p.vertices, q.vertices
            ));
        }
    }
    if a.circles.len() != b.circles.len() {
        d.push(format!(
            "{} fence circles sent, {} held",
            a.circles.len(),
            b.circles.len()
        ));
    }
    for (i, (p, q)) in a.circles.iter().zip(&b.circles).enumerate() {
        if p.inclusion != q.inclusion
            || p.center != q.center
            || (p.radius_m - q.radius_m).abs() > 0.01
        {
            d.push(format!(
                "circle {i}: {} {:?} r {} m vs {} {:?} r {} m",
                p.inclusion, p.center, p.radius_m, q.inclusion, q.center, q.radius_m
            ));
        }
    }
    match (&a.return_point, &b.return_point) {
        (Some(p), Some(q)) if p.at != q.at => {
            d.push(format!("return point {:?} vs {:?}", p.at, q.at))
        }
        (Some(_), None) => d.push("the return point is missing".into()),
        (None, Some(q)) => d.push(format!("a return point {:?} that was not sent", q.at)),
        _ => {}
    }
    if sent.rally.len() != got.rally.len() {
        d.push(format!(
            "{} rally points sent, {} held",
            sent.rally.len(),
            got.rally.len()
        ));
    }
    for (i, (p, q)) in sent.rally.iter().zip(&got.rally).enumerate() {
        if p.at != q.at || (p.alt_m - q.alt_m).abs() >= 1.0 {
            d.push(format!(
                "rally point {i}: {:?} at {} m vs {:?} at {} m",
                p.at, p.alt_m, q.at, q.alt_m
            ));
        }
    }
    if d.is_empty() {
        Ok(())
    } else {
        Err(ZonesMismatch(d))
    }
}

#[cfg(test)]
pub(crate) mod tests;
