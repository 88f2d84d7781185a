//! Figures as SVG (plotters): the paper's kind of figure (angles against time and the
//! phase portrait, as in its Figures 3-5) and simple line plots. Axis labels carry units.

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

/// One segment's motion, for [`segments_figure`].
pub struct SegmentMotion<'a> {
    /// The segment's name, as the model declares it.
    pub name: &'a str,
    /// Its absolute angle theta(t) (rad).
    pub theta: &'a [f64],
    /// Its angular velocity omega(t) (rad/s).
    pub omega: &'a [f64],
}

/// Six colours, one per segment of the longest chain a model may declare.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];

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
    let (y0, y1) = range(series.iter().flat_map(|s| s.y.iter().copied()));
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
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// The paper's figure of a run: (a) theta1(t) and theta2(t), (b) the phase portrait
/// theta against omega for both segments. Returns the SVG text.
pub fn trajectory_figure(
    title: &str,
    t: &[f64],
    theta1: &[f64],
    theta2: &[f64],
    omega1: &[f64],
    omega2: &[f64],
) -> CliResult<String> {
    segments_figure(
        title,
        t,
        &[
            SegmentMotion {
                name: "thigh",
                theta: theta1,
                omega: omega1,
            },
            SegmentMotion {
                name: "shank",
                theta: theta2,
                omega: omega2,
            },
        ],
    )
}

/// The figure of [`trajectory_figure`] for a chain of any length: every segment's
/// theta_i(t), legend `theta<i> (<name>)`, and its phase portrait, legend `<name>`.
pub fn segments_figure(title: &str, t: &[f64], segments: &[SegmentMotion]) -> CliResult<String> {
    let legends: Vec<String> = segments
        .iter()
        .enumerate()
        .map(|(i, s)| format!("theta{} ({})", i + 1, s.name))
        .collect();
    let angles: Vec<Series> = segments
        .iter()
        .zip(&legends)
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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let (left, right) = root.split_horizontally(560);
        draw_panel(
            &left,
            "(a) angles against time",
            "t [s]",
            "angle [rad]",
            &angles,
            false,
        )?;
        draw_panel(
            &right,
            "(b) phase portrait",
            "theta [rad]",
            "omega [rad/s]",
            &portraits,
            false,
        )?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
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

/// Two panels side by side sharing a title, each with its own axes (e.g. two
/// quantities of different units against the same variable). Returns SVG text.
pub fn side_by_side(
    title: &str,
    left: (&str, &str, &str, &[Series]),
    right: (&str, &str, &str, &[Series]),
) -> CliResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let (l, r) = root.split_horizontally(560);
        draw_panel(&l, left.0, left.1, left.2, left.3, false)?;
        draw_panel(&r, right.0, right.1, right.2, right.3, false)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_segment_is_drawn_under_its_name() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let names = ["upper_arm", "forearm", "hand"];
        let segments: Vec<SegmentMotion> = names
            .iter()
            .map(|name| SegmentMotion {
                name,
                theta: &a,
                omega: &a,
            })
            .collect();
        let svg = segments_figure("arm", &t, &segments).unwrap();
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
}
