//! Figures as SVG (plotters): the paper's kind of figure (angles against time and the
//! phase portrait, as in its Figures 3-5) and simple line plots. Axis labels carry units.
//!
//! A legend never covers a curve: it goes in the corner of the data area that the
//! curves leave empty, and when every corner has data the vertical range grows by the
//! legend's height, so that the top of the area is empty and the legend sits there.

use crate::error::{CliError, CliResult};
use plotters::prelude::*;

/// One named curve.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates.
    pub y: &'a [f64],
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Pixels of the margin, the axis label areas and the caption around a panel's data
/// area (as [`draw_panel`] builds it).
const MARGIN_PX: f64 = 12.0;
const X_LABEL_PX: f64 = 40.0;
const Y_LABEL_PX: f64 = 60.0;
const CAPTION_PX: f64 = 30.0;

/// The size of the legend box in pixels (plotters' default layout of 13 px labels,
/// with room to spare): rows of 18 px, a 40 px sample and about 7.5 px per character.
fn legend_px(series: &[Series]) -> (f64, f64) {
    let chars = series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    (
        40.0 + 7.5 * chars as f64 + 16.0,
        18.0 * series.len() as f64 + 16.0,
    )
}

/// The corners a legend can take, in the order preferred among equally empty ones.
fn corner(k: usize) -> SeriesLabelPosition {
    match k {
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        3 => SeriesLabelPosition::LowerLeft,
        _ => SeriesLabelPosition::UpperRight,
    }
}

/// Where the legend goes: the corner whose box of `(w, h)` (fractions of the data
/// area) holds the fewest points of the curves (lines sampled between their points
/// too), and the top of the y range: `y.1` when that corner is empty, else raised so
/// that the top `h` of the range lies above every curve, with the legend upper right.
fn legend_place(
    series: &[Series],
    x: (f64, f64),
    y: (f64, f64),
    (w, h): (f64, f64),
    points: bool,
) -> (SeriesLabelPosition, f64) {
    let (w, h) = (w.min(0.9), h.min(0.9));
    let mut counts = [0usize; 4];
    let mut count = |px: f64, py: f64| {
        let u = (px - x.0) / (x.1 - x.0);
        let v = (py - y.0) / (y.1 - y.0);
        let (right, left, top, bottom) = (u > 1.0 - w, u < w, v > 1.0 - h, v < h);
        for (k, inside) in [right && top, left && top, right && bottom, left && bottom]
            .into_iter()
            .enumerate()
        {
            counts[k] += usize::from(inside);
        }
    };
    for s in series {
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .copied()
                .zip(s.y.iter().copied())
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect();
        for (k, &(px, py)) in pts.iter().enumerate() {
            count(px, py);
            if !points {
                if let Some(&(qx, qy)) = pts.get(k + 1) {
                    for j in 1..8 {
                        let f = j as f64 / 8.0;
                        count(px + f * (qx - px), py + f * (qy - py));
                    }
                }
            }
        }
    }
    let best = (0..4).min_by_key(|&k| counts[k]).unwrap_or(0);
    if counts[best] == 0 {
        return (corner(best), y.1);
    }
    (corner(0), y.0 + (y.1 - y.0) / (1.0 - h))
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// An axis tick's text: plotters' own for a real axis (1 to 5 decimals, the fewest
/// that show the value), without the sign of a tick that rounds to zero: a tick
/// computed as -1e-17 reads `0.0`, not `-0.0`.
fn tick_label(v: &f64) -> String {
    let text = plotters::data::float::FloatPrettyPrinter {
        allow_scientific: false,
        min_decimal: 1,
        max_decimal: 5,
    }
    .print(*v);
    crate::render::unsigned_zero(text)
}

fn plot_err<E: std::fmt::Debug>(e: E) -> CliError {
    CliError::failure(format!("cannot draw the figure: {e:?}"))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    points: bool,
) -> CliResult
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = range(series.iter().flat_map(|s| s.x.iter().copied()));
    draw_panel_in(area, caption, x_desc, y_desc, series, points, (x0, x1), &[])
}

/// [`draw_panel`] over the abscissae `(x0, x1)` (a range shared by stacked panels),
/// with `markers` drawn as large points over the curves (events such as heel strikes).
#[allow(clippy::too_many_arguments)]
fn draw_panel_in<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    points: bool,
    (x0, x1): (f64, f64),
    markers: &[Series],
) -> CliResult
where
    DB::ErrorType: 'static,
{
    let all: Vec<Series> = series
        .iter()
        .chain(markers)
        .map(|s| Series {
            label: s.label,
            x: s.x,
            y: s.y,
        })
        .collect();
    let series = &all[..series.len()];
    let (y0, y1) = range(all.iter().flat_map(|s| s.y.iter().copied()));
    let (w_px, h_px) = area.dim_in_pixel();
    let data_w = (w_px as f64 - Y_LABEL_PX - 2.0 * MARGIN_PX).max(1.0);
    let data_h = (h_px as f64 - X_LABEL_PX - CAPTION_PX - 2.0 * MARGIN_PX).max(1.0);
    let (lw, lh) = legend_px(&all);
    let (position, y1) = legend_place(&all, (x0, x1), (y0, y1), (lw / data_w, lh / data_h), points);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    for (k, s) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let data =
            s.x.iter()
                .copied()
                .zip(s.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite());
        if points {
            chart
                .draw_series(data.map(|(x, y)| Circle::new((x, y), 1, colour.filled())))
                .map_err(plot_err)?
                .label(s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(data, colour.stroke_width(1)))
                .map_err(plot_err)?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
    }
    for (k, m) in all[series.len()..].iter().enumerate() {
        let colour = COLOURS[(series.len() + k) % COLOURS.len()];
        let data =
            m.x.iter()
                .copied()
                .zip(m.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite());
        chart
            .draw_series(data.map(|(x, y)| Circle::new((x, y), 5, colour.filled())))
            .map_err(plot_err)?
            .label(m.label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// One segment's curves for [`chain_figure`].
pub struct SegmentCurves<'a> {
    /// The segment's name, e.g. `thigh`.
    pub name: &'a str,
    /// Its angle (rad, or deg when the figure is in degrees).
    pub theta: &'a [f64],
    /// Its angular velocity (rad/s, or deg/s).
    pub omega: &'a [f64],
}

/// The paper's kind of figure for a chain of any number of segments: (a) every
/// segment's angle against time, (b) every segment's phase portrait; axes in degrees
/// when `degrees` (the curves are then given in deg and deg/s). Returns the SVG text.
pub fn chain_figure(
    title: &str,
    t: &[f64],
    segments: &[SegmentCurves],
    degrees: bool,
) -> CliResult<String> {
    let (angle_unit, rate_unit) = if degrees {
        ("deg", "deg/s")
    } else {
        ("rad", "rad/s")
    };
    let angle_labels: Vec<String> = segments
        .iter()
        .enumerate()
        .map(|(i, s)| format!("theta{} ({})", i + 1, s.name))
        .collect();
    let angles: Vec<Series> = segments
        .iter()
        .zip(&angle_labels)
        .map(|(s, label)| Series {
            label,
            x: t,
            y: s.theta,
        })
        .collect();
    let portraits: Vec<Series> = segments
        .iter()
        .map(|s| Series {
            label: s.name,
            x: s.theta,
            y: s.omega,
        })
        .collect();
    side_by_side(
        title,
        (
            "(a) angles against time",
            "t [s]",
            &format!("angle [{angle_unit}]"),
            &angles,
        ),
        (
            "(b) phase portrait",
            &format!("theta [{angle_unit}]"),
            &format!("omega [{rate_unit}]"),
            &portraits,
        ),
    )
}

/// Two panels stacked, sharing the time axis (the same abscissae, drawn one above the
/// other): e.g. the angles of a stride over its torques. Each panel is (caption,
/// y description, series). Returns SVG text.
pub fn stacked(
    title: &str,
    x_desc: &str,
    top: (&str, &str, &[Series]),
    bottom: (&str, &str, &[Series]),
) -> CliResult<String> {
    let x = range(
        top.2
            .iter()
            .chain(bottom.2)
            .flat_map(|s| s.x.iter().copied()),
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let (upper, lower) = root.split_vertically(360);
        draw_panel_in(&upper, top.0, x_desc, top.1, top.2, false, x, &[])?;
        draw_panel_in(&lower, bottom.0, x_desc, bottom.1, bottom.2, false, x, &[])?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// The paper's figure of a run: (a) theta1(t) and theta2(t), (b) the phase portrait
/// theta against omega for both segments (thigh and shank). Returns the SVG text.
pub fn trajectory_figure(
    title: &str,
    t: &[f64],
    theta1: &[f64],
    theta2: &[f64],
    omega1: &[f64],
    omega2: &[f64],
) -> CliResult<String> {
    let segments = [
        SegmentCurves {
            name: "thigh",
            theta: theta1,
            omega: omega1,
        },
        SegmentCurves {
            name: "shank",
            theta: theta2,
            omega: omega2,
        },
    ];
    chain_figure(title, t, &segments, false)
}

/// A single-panel plot of lines (or points, for sections and scatter). Returns SVG text.
pub fn line_plot(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    points: bool,
) -> CliResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        draw_panel(&root, title, x_desc, y_desc, series, points)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// [`side_by_side`] with `markers` drawn as large points in the right panel (e.g. the
/// heel strikes on a phase portrait). Returns SVG text.
pub fn side_by_side_marked(
    title: &str,
    left: (&str, &str, &str, &[Series]),
    right: (&str, &str, &str, &[Series]),
    markers: &[Series],
) -> CliResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let (l, r) = root.split_horizontally(560);
        draw_panel(&l, left.0, left.1, left.2, left.3, false)?;
        let x = range(
            right
                .3
                .iter()
                .chain(markers)
                .flat_map(|s| s.x.iter().copied()),
        );
        draw_panel_in(&r, right.0, right.1, right.2, right.3, false, x, markers)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Two panels side by side sharing a title, each with its own axes (e.g. two
/// quantities of different units against the same variable). Returns SVG text.
pub fn side_by_side(
    title: &str,
    left: (&str, &str, &str, &[Series]),
    right: (&str, &str, &str, &[Series]),
) -> CliResult<String> {
    side_by_side_marked(title, left, right, &[])
}

/// Three panels in a row sharing a title, each with its own axes (e.g. a joint's
/// angle, moment and power against the gait cycle). Returns SVG text, 1500 x 460.
pub fn three_across(title: &str, panels: [(&str, &str, &str, &[Series]); 3]) -> CliResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1500, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        for (area, (caption, x_desc, y_desc, series)) in
            root.split_evenly((1, 3)).iter().zip(panels)
        {
            draw_panel(area, caption, x_desc, y_desc, series, false)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Refuses, before any work, a `flag` path that does not name an .svg file or cannot
/// be written.
pub fn check_svg_path(flag: &str, path: &std::path::Path) -> CliResult {
    if path.extension().and_then(|e| e.to_str()) != Some("svg") {
        return Err(CliError::input(format!(
            "{flag} {} must name an .svg file",
            path.display()
        )));
    }
    crate::output::check_writable(path).map_err(|e| CliError::input(format!("{flag}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_segment_is_drawn_under_its_name() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let names = ["upper_arm", "forearm", "hand"];
        let segments: Vec<SegmentCurves> = names
            .iter()
            .map(|name| SegmentCurves {
                name,
                theta: &a,
                omega: &a,
            })
            .collect();
        let svg = chain_figure("arm", &t, &segments, false).unwrap();
        for label in ["theta1 (upper_arm)", "theta2 (forearm)", "theta3 (hand)"] {
            assert!(svg.contains(label), "missing {label}");
        }
        assert!(!svg.contains("thigh") && !svg.contains("shank"));
    }

    #[test]
    fn a_tick_at_a_rounded_zero_has_no_sign() {
        assert_eq!(tick_label(&-1e-17), "0.0");
        assert_eq!(tick_label(&-0.0), "0.0");
        assert_eq!(tick_label(&-0.25), "-0.25");
        assert_eq!(tick_label(&0.1), "0.1");
    }

    #[test]
    fn figure_is_svg_with_unit_labels() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = t.iter().map(|t| (4.4 * t).cos() * 0.15).collect();
        let w: Vec<f64> = t.iter().map(|t| -(4.4 * t).sin() * 0.66).collect();
        let svg = trajectory_figure("test", &t, &a, &a, &w, &w).unwrap();
        assert!(svg.starts_with("<svg"));
        for label in ["t [s]", "angle [rad]", "omega [rad/s]", "theta1 (thigh)"] {
            assert!(svg.contains(label), "missing {label}");
        }
    }

    fn line(x: &[f64], y: &[f64]) -> Series<'static> {
        Series {
            label: "curve",
            x: Box::leak(x.to_vec().into_boxed_slice()),
            y: Box::leak(y.to_vec().into_boxed_slice()),
        }
    }

    #[test]
    fn the_legend_takes_the_corner_the_curves_leave_empty() {
        // A rising line from lower left to upper right leaves the other two corners.
        let s = [line(&[0.0, 1.0], &[0.0, 1.0])];
        let (corner, top) = legend_place(&s, (0.0, 1.0), (0.0, 1.0), (0.3, 0.2), false);
        assert!(
            matches!(corner, SeriesLabelPosition::UpperLeft),
            "{corner:?}"
        );
        assert_eq!(top, 1.0);
        // A falling one: upper right is free.
        let s = [line(&[0.0, 1.0], &[1.0, 0.0])];
        let (corner, _) = legend_place(&s, (0.0, 1.0), (0.0, 1.0), (0.3, 0.2), false);
        assert!(
            matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
    }

    #[test]
    fn with_every_corner_full_the_range_grows_above_the_curves() {
        // A zigzag through all four corners.
        let s = [line(&[0.0, 0.0, 1.0, 1.0], &[0.0, 1.0, 0.0, 1.0])];
        let (corner, top) = legend_place(&s, (0.0, 1.0), (0.0, 1.0), (0.3, 0.25), false);
        assert!(matches!(corner, SeriesLabelPosition::UpperRight));
        // The top quarter of [0, top] lies above y = 1: top - 0.25 top >= 1.
        assert!((top - 4.0 / 3.0).abs() < 1e-12, "{top}");
        let (corner, grown) = legend_place(&s, (0.0, 1.0), (0.0, top), (0.3, 0.25), false);
        assert!(matches!(
            corner,
            SeriesLabelPosition::UpperRight | SeriesLabelPosition::UpperLeft
        ));
        assert_eq!(grown, top, "the grown range leaves the top corners empty");
    }

    #[test]
    fn a_chain_figure_labels_every_segment_in_its_unit() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let segments: Vec<SegmentCurves> = ["thigh", "shank", "foot"]
            .iter()
            .map(|name| SegmentCurves {
                name,
                theta: &a,
                omega: &a,
            })
            .collect();
        let svg = chain_figure("three", &t, &segments, true).unwrap();
        for label in [
            "theta1 (thigh)",
            "theta2 (shank)",
            "theta3 (foot)",
            "angle [deg]",
            "omega [deg/s]",
        ] {
            assert!(svg.contains(label), "missing {label}");
        }
    }
}
