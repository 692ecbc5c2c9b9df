//! The converter against keep-out zones: legs that would cut a zone's margin get the
//! plan's own points back, the item limit never trades the margin away, and a take-off
//! point inside a margin is refused, named.

use mavplan::convert::{convert, ConvertError, Input, Options};
use mavplan::fence::{Fence, KeepOutFile};
use mavplan::geo::Geodetic;
use mavplan::system::Timed;

const ORIGIN: Geodetic = Geodetic {
    lat_deg: 51.0,
    lon_deg: 0.0,
    alt_m: 10.0,
};

fn circle(name: &str, c: [f64; 2], r: f64) -> KeepOutFile {
    KeepOutFile {
        name: Some(name.into()),
        center_m: Some(c),
        radius_m: Some(r),
        vertices_m: None,
    }
}

/// A plan that hugs a pole of radius 10 at 15.05 m from its centre (5.05 m clear, a
/// 5 m margin) over 60 one-second slots.
fn hugging() -> Vec<[f64; 2]> {
    (0..=60)
        .map(|i| {
            let t = std::f64::consts::PI * (1.0 - i as f64 / 60.0);
            [50.0 + 15.05 * t.cos(), 15.05 * t.sin()]
        })
        .collect()
}

fn input<'a>(points: &'a [[f64; 2]], fence: Option<&'a Fence>) -> Input<'a> {
    Input {
        trajectory: Timed {
            points_m: points,
            slot_s: 1.0,
        },
        altitude_m: 10.0,
        origin: ORIGIN,
        fence,
    }
}

#[test]
fn legs_keep_the_margin_and_the_item_limit_never_trades_it() {
    let points = hugging();
    let fence = Fence::new(5.0, None, &[circle("pole", [50.0, 0.0], 10.0)]).unwrap();
    let free = convert(&input(&points, None), &Options::default()).unwrap();
    let fenced = convert(&input(&points, Some(&fence)), &Options::default()).unwrap();
    // Without the fence the 0.5 m chords cut the margin; with it the plan's own points
    // come back as waypoints (and the final check of every decoded leg passes).
    assert!(
        fenced.report.waypoints > free.report.waypoints,
        "{} vs {}",
        fenced.report.waypoints,
        free.report.waypoints
    );
    let tight = Options {
        max_items: 20,
        ..Options::default()
    };
    assert!(convert(&input(&points, None), &tight).is_ok());
    let e = convert(&input(&points, Some(&fence)), &tight).unwrap_err();
    assert!(
        matches!(e, ConvertError::FenceItems { max_items: 20, .. }),
        "{e}"
    );
}

#[test]
fn a_take_off_point_inside_a_margin_is_refused_and_named() {
    let points = hugging();
    // The run-up starts 6.3 m or so below q0 = (34.95, 0): a post there.
    let fence = Fence::new(
        5.0,
        None,
        &[
            circle("pole", [50.0, 0.0], 10.0),
            circle("post", [34.95, -8.0], 1.0),
        ],
    )
    .unwrap();
    let e = convert(&input(&points, Some(&fence)), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("keep_out 'post'") && (e.contains("take-off") || e.contains("run-up")),
        "{e}"
    );
}
