//! SVG figures (the paper's Figs. 2–4) drawn with plotters and an embedded DejaVu font,
//! so no system fonts are needed. Pure: data in, SVG text out.

use std::borrow::Cow;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// One named line of a chart.
pub struct Series<'a> {
    pub name: Cow<'a, str>,
    pub points: Vec<(f64, f64)>,
}

/// A labelled marker (a user and its bits, say).
pub struct Marker {
    pub label: String,
    pub at: (f64, f64),
}

/// A closed outline (a keep-out zone, filled; the area, not), with its label.
pub struct Outline {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub filled: bool,
}

/// What to draw: title, axis labels, lines, markers and outlines.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    pub markers: Vec<Marker>,
    /// Zones and the area, drawn under the lines (maps with a fence only).
    pub outlines: Vec<Outline>,
    /// Same metres per pixel on both axes (maps).
    pub equal_axes: bool,
}

/// The plot's own size; the legend is a column to its right, outside the plot area, so
/// it never covers a line.
const SIZE: (u32, u32) = (900, 640);
const LEGEND_W: u32 = 240;

/// Distinct, dark enough to read on white: the first series (the chosen plan) in red.
const COLORS: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

fn register() {
    // The embedded font is valid TTF; registering twice only replaces the entry.
    let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
}

/// Axis range covering `values` with a 5% margin (a unit span when they are all equal).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// Draws `chart` as an SVG document.
///
/// Fails when plotters cannot lay the chart out (for example, a font it cannot load).
pub fn render(chart: &Chart) -> anyhow::Result<String> {
    register();
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(chart.markers.iter().map(|m| m.at.0))
        .chain(
            chart
                .outlines
                .iter()
                .flat_map(|o| o.points.iter().map(|p| p.0)),
        );
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(chart.markers.iter().map(|m| m.at.1))
        .chain(
            chart
                .outlines
                .iter()
                .flat_map(|o| o.points.iter().map(|p| p.1)),
        );
    let (mut x, mut y) = (span(xs), span(ys));
    if chart.equal_axes {
        // Widen the narrower range so one metre is the same length on both axes.
        let ratio = f64::from(SIZE.0 - 120) / f64::from(SIZE.1 - 110);
        let (w, h) = (x.1 - x.0, y.1 - y.0);
        if w / h < ratio {
            let extra = (h * ratio - w) / 2.0;
            x = (x.0 - extra, x.1 + extra);
        } else {
            let extra = (w / ratio - h) / 2.0;
            y = (y.0 - extra, y.1 + extra);
        }
    }
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (SIZE.0 + LEGEND_W, SIZE.1)).into_drawing_area();
        root.fill(&WHITE)?;
        let (plot, side) = root.split_horizontally(SIZE.0);
        let mut c = ChartBuilder::on(&plot)
            .caption(chart.title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
        c.configure_mesh()
            .x_desc(chart.x_label)
            .y_desc(chart.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        // Zones (grey, filled) and the area (an outline) under everything else.
        for o in &chart.outlines {
            let grey = RGBColor(120, 120, 120);
            if o.filled {
                c.draw_series(std::iter::once(Polygon::new(
                    o.points.clone(),
                    grey.mix(0.3).filled(),
                )))?;
            }
            let mut ring = o.points.clone();
            ring.extend(o.points.first().copied());
            c.draw_series(std::iter::once(PathElement::new(
                ring,
                grey.stroke_width(1),
            )))?;
            if let Some(&top) = o.points.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
                c.draw_series(std::iter::once(
                    EmptyElement::at(top)
                        + Text::new(o.label.clone(), (4, -16), ("sans-serif", 13)),
                ))?;
            }
        }
        // The first series is drawn last, on top, so a plan close to a baseline shows.
        for (i, s) in chart.series.iter().enumerate().rev() {
            let color = COLORS[i % COLORS.len()];
            let width = if i == 0 { 3 } else { 2 };
            c.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(width),
            ))?;
            if s.points.len() <= 60 {
                c.draw_series(s.points.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
            }
        }
        for m in &chart.markers {
            c.draw_series(std::iter::once(TriangleMarker::new(
                m.at,
                7,
                BLACK.filled(),
            )))?;
            c.draw_series(std::iter::once(
                EmptyElement::at(m.at) + Text::new(m.label.clone(), (8, -18), ("sans-serif", 14)),
            ))?;
        }
        // The legend, in series order, level with the top of the plot area.
        for (i, s) in chart.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let width = if i == 0 { 3 } else { 2 };
            let y = 70 + 24 * i as i32;
            side.draw(&PathElement::new(
                vec![(5, y), (30, y)],
                color.stroke_width(width),
            ))?;
            side.draw(&Text::new(s.name.as_ref(), (38, y - 8), ("sans-serif", 14)))?;
        }
        root.present()?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_lines_markers_and_text() {
        let svg = render(&Chart {
            title: "Fig. 2",
            x_label: "east (m)",
            y_label: "north (m)",
            series: vec![Series {
                name: "joint".into(),
                points: vec![(0.0, 0.0), (5.0, 0.1), (10.0, 0.0)],
            }],
            markers: vec![Marker {
                label: "user3 6 Mbit".into(),
                at: (10.0, 10.0),
            }],
            outlines: Vec::new(),
            equal_axes: true,
        })
        .unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("user3 6 Mbit") && svg.contains("joint"));
        assert!(svg.contains("<polyline") || svg.contains("<path"));
    }
}
