//! Rally points and the fence's return point: the scenario's `[[rally]]` tables and
//! `[fence] return_m`, as written and checked.
//!
//! Owns their keys, their checks (finite, named uniquely, outside every keep-out zone's
//! margin and inside the area less it, as q0 and qF) and the rule that the fence's return
//! point is `[fence] return_m`, else the first rally point. Must not: know about the
//! Earth (the converter places them) or the wire.

use serde::{Deserialize, Serialize};

use crate::fence::{Fence, FenceError};
use crate::plane::Point;

/// One `[[rally]]` table as written: where the vehicle may return to instead of home.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RallyFile {
    /// Optional name; messages call an unnamed point `rally[i]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `[east, north]`, metres.
    pub position_m: [f64; 2],
    /// Altitude above home, metres.
    pub alt_m: f64,
}

/// The `[fence]` table as written.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceTableFile {
    /// The fence's return point `[east, north]`, metres (default: the first rally point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_m: Option<[f64; 2]>,
}

/// A checked rally point.
#[derive(Debug, Clone, PartialEq)]
pub struct Rally {
    /// How files and messages name it: its name, or `rally[i]`.
    pub label: String,
    /// Its name as written, if any.
    pub name: Option<String>,
    /// `[east, north]`, metres.
    pub position_m: Point,
    /// Altitude above home, metres.
    pub alt_m: f64,
}

/// A `[[rally]]` table or `[fence] return_m` that cannot be used, naming the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RallyError {
    /// A value outside its range.
    #[error("`{key}` = {value}: expected {expected}")]
    Range {
        /// The key, e.g. `rally[1].alt_m`.
        key: String,
        /// The value as written.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// Two rally points share a name.
    #[error("`rally[{index}].name` = {name:?}: duplicate of rally[{first}]; rally point names must be unique")]
    DuplicateName {
        /// The second.
        index: usize,
        /// The first.
        first: usize,
        /// The name.
        name: String,
    },
    /// A point inside a keep-out zone's margin or outside the area less it (as q0 and
    /// qF are checked).
    #[error("{0}: the vehicle could not return there")]
    Place(FenceError),
}

fn range(key: String, value: String, expected: &'static str) -> RallyError {
    RallyError::Range {
        key,
        value,
        expected,
    }
}

/// Checks a point against the zones and the area as q0 and qF are.
fn check_place(fence: &Fence, key: String, point: Point) -> Result<(), RallyError> {
    if !point.iter().all(|c| c.is_finite()) {
        return Err(range(
            key,
            format!("{point:?}"),
            "finite [east, north] metres",
        ));
    }
    fence.check_end(&key, point).map_err(RallyError::Place)?;
    Ok(())
}

/// Checks the `[[rally]]` tables against `fence` and resolves them.
///
/// Fails on a non-finite position, an altitude not > 0, an empty or repeated name, or a
/// point inside a zone's margin or outside the area less it.
pub fn resolve_rally(fence: &Fence, rally: &[RallyFile]) -> Result<Vec<Rally>, RallyError> {
    let mut out = Vec::with_capacity(rally.len());
    for (i, r) in rally.iter().enumerate() {
        if let Some(name) = &r.name {
            if name.trim().is_empty() {
                return Err(range(
                    format!("rally[{i}].name"),
                    format!("{name:?}"),
                    "a non-empty name",
                ));
            }
            if let Some(first) = rally[..i]
                .iter()
                .position(|o| o.name.as_ref() == Some(name))
            {
                return Err(RallyError::DuplicateName {
                    index: i,
                    first,
                    name: name.clone(),
                });
            }
        }
        check_place(fence, format!("rally[{i}].position_m"), r.position_m)?;
        if !(r.alt_m.is_finite() && r.alt_m > 0.0) {
            return Err(range(
                format!("rally[{i}].alt_m"),
                r.alt_m.to_string(),
                "an altitude above home > 0 m",
            ));
        }
        out.push(Rally {
            label: r
                .name
                .as_ref()
                .map_or_else(|| format!("rally[{i}]"), |n| format!("rally '{n}'")),
            name: r.name.clone(),
            position_m: r.position_m,
            alt_m: r.alt_m,
        });
    }
    Ok(out)
}

/// The fence's return point: `[fence] return_m` (checked as a rally point is), else the
/// first rally point's position, else none.
///
/// Fails when `return_m` is not finite, inside a zone's margin or outside the area less it.
pub fn resolve_return(
    fence: &Fence,
    table: Option<&FenceTableFile>,
    rally: &[Rally],
) -> Result<Option<Point>, RallyError> {
    match table.and_then(|t| t.return_m) {
        Some(p) => check_place(fence, "fence.return_m".into(), p).map(|()| Some(p)),
        None => Ok(rally.first().map(|r| r.position_m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fence::{AreaFile, KeepOutFile};

    fn fence() -> Fence {
        let area = AreaFile {
            vertices_m: vec![[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]],
        };
        let mast = KeepOutFile {
            name: Some("mast".into()),
            center_m: Some([50.0, 50.0]),
            radius_m: Some(10.0),
            vertices_m: None,
        };
        Fence::new(5.0, Some(&area), &[mast]).unwrap()
    }

    fn rally(name: Option<&str>, position_m: [f64; 2], alt_m: f64) -> RallyFile {
        RallyFile {
            name: name.map(str::to_string),
            position_m,
            alt_m,
        }
    }

    #[test]
    fn rally_points_resolve_and_the_first_is_the_return_point() {
        let f = fence();
        let points = [
            rally(Some("gate"), [10.0, 10.0], 15.0),
            rally(None, [90.0, 90.0], 20.0),
        ];
        let r = resolve_rally(&f, &points).unwrap();
        assert_eq!(r[0].label, "rally 'gate'");
        assert_eq!(r[1].label, "rally[1]");
        assert_eq!(resolve_return(&f, None, &r).unwrap(), Some([10.0, 10.0]));
        let table = FenceTableFile {
            return_m: Some([20.0, 80.0]),
        };
        assert_eq!(
            resolve_return(&f, Some(&table), &r).unwrap(),
            Some([20.0, 80.0])
        );
        assert_eq!(resolve_return(&f, None, &[]).unwrap(), None);
    }

    #[test]
    fn bad_rally_values_name_the_key() {
        let f = fence();
        let cases = [
            (rally(None, [10.0, 10.0], 0.0), "rally[0].alt_m"),
            (rally(None, [10.0, f64::NAN], 10.0), "rally[0].position_m"),
            (rally(Some(" "), [10.0, 10.0], 10.0), "rally[0].name"),
            (rally(None, [52.0, 52.0], 10.0), "mast"),
            (rally(None, [2.0, 50.0], 10.0), "area"),
        ];
        for (r, key) in cases {
            let err = resolve_rally(&f, &[r]).unwrap_err().to_string();
            assert!(err.contains(key), "{err}");
        }
        let twice = [
            rally(Some("a"), [10.0, 10.0], 10.0),
            rally(Some("a"), [20.0, 10.0], 10.0),
        ];
        let err = resolve_rally(&f, &twice).unwrap_err().to_string();
        assert!(
            err.contains("rally[1].name") && err.contains("duplicate"),
            "{err}"
        );
        let table = FenceTableFile {
            return_m: Some([50.0, 45.0]),
        };
        let err = resolve_return(&f, Some(&table), &[])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("fence.return_m") && err.contains("mast"),
            "{err}"
        );
    }

    #[test]
    fn the_scenario_reads_rally_and_fence_tables_and_names_unknown_keys() {
        use crate::scenario::{Scenario, PAPER_TOML};
        let tables = "[fence]\nreturn_m = [1.0, 2.0]\n\n[[rally]]\nname = \"gate\"\nposition_m = [5.0, 5.0]\nalt_m = 10.0\n";
        let s = Scenario::from_toml(&format!("{PAPER_TOML}\n{tables}")).unwrap();
        assert_eq!(s.return_m, Some([1.0, 2.0]));
        assert_eq!(
            (s.rally[0].label.as_str(), s.rally[0].alt_m),
            ("rally 'gate'", 10.0)
        );
        let bad = format!("{PAPER_TOML}\n[fence]\nreturn_point = [1.0, 2.0]\n");
        let err = Scenario::from_toml(&bad).unwrap_err().to_string();
        assert!(err.contains("return_point"), "{err}");
        let bad = format!("{PAPER_TOML}\n[[rally]]\nposition_m = [5.0, 5.0]\nalt_m = -1.0\n");
        let err = Scenario::from_toml(&bad).unwrap_err().to_string();
        assert!(err.contains("rally[0].alt_m"), "{err}");
    }
}
