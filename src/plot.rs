//! Four-panel SVG figures in the layout of the reference paper's Figs. 1-6: Π, μ, θ and
//! T1/T2 against one swept parameter, simulation points with error bars and theory lines
//! (feature `plot`).
//!
//! Drawn with plotters' pure-SVG backend: text is written as SVG `<text>` elements, so no
//! system fonts or libraries are needed and the files are plain, diffable text.

use plotters::prelude::*;

use crate::error::{Error, Result};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A solid line through the points (theory).
    Line,
    /// Open circles with error bars (one simulation route).
    Circle,
    /// Open triangles with error bars (another simulation route).
    Triangle,
    /// Filled squares with error bars.
    Square,
}

/// One curve or set of points: (x, y, standard error of y).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// How it is drawn.
    pub marker: Marker,
    /// Points (x, y, σ_y); σ_y = 0 draws no bar.
    pub points: Vec<(f64, f64, f64)>,
}

/// One panel: a y-axis label and its series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// y-axis label.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

/// A figure of four panels sharing the x quantity.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Title above the panels.
    pub title: String,
    /// x-axis label of every panel.
    pub x_label: String,
    /// Top-left, top-right, bottom-left, bottom-right.
    pub panels: [Panel; 4],
}

const COLORS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(20, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(230, 140, 0),
    RGBColor(130, 50, 170),
    RGBColor(0, 150, 160),
    RGBColor(130, 130, 130),
];

fn plot_error(what: &str, e: impl core::fmt::Display) -> Error {
    Error::NoConvergence {
        what: "SVG figure",
        detail: format!("{what}: {e}"),
    }
}

/// The range of the finite values, padded by 5 % (and made non-empty).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    (lo - 0.05 * span, hi + 0.05 * span)
}

impl Figure {
    /// Renders the figure as an SVG document (width × height pixels).
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| plot_error("background", e))?;
            let root = root
                .titled(&self.title, ("sans-serif", 18))
                .map_err(|e| plot_error("title", e))?;
            for (area, panel) in root.split_evenly((2, 2)).iter().zip(&self.panels) {
                self.draw_panel(area, panel)?;
            }
            root.present().map_err(|e| plot_error("present", e))?;
        }
        Ok(svg)
    }

    /// Writes the SVG to `path`.
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        let svg = self.to_svg(1000, 800)?;
        std::fs::write(path, svg).map_err(|e| plot_error("write", e))
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        panel: &Panel,
    ) -> Result<()> {
        let points = || panel.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = padded_range(points().map(|p| p.0));
        let (y0, y1) = padded_range(points().flat_map(|p| [p.1 - p.2, p.1 + p.2]));
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| plot_error("axes", e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| plot_error("mesh", e))?;
        for (k, series) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let style = ShapeStyle::from(&color).stroke_width(2);
            let pts: Vec<(f64, f64)> = series.points.iter().map(|p| (p.0, p.1)).collect();
            let drawn = match series.marker {
                Marker::Line => chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(|e| plot_error("line", e))?,
                marker => {
                    chart
                        .draw_series(series.points.iter().filter(|p| p.2 > 0.0).map(|p| {
                            ErrorBar::new_vertical(p.0, p.1 - p.2, p.1, p.1 + p.2, style, 6)
                        }))
                        .map_err(|e| plot_error("error bars", e))?;
                    match marker {
                        Marker::Circle => chart
                            .draw_series(pts.into_iter().map(|p| Circle::new(p, 5, style)))
                            .map_err(|e| plot_error("points", e))?,
                        Marker::Triangle => chart
                            .draw_series(pts.into_iter().map(|p| TriangleMarker::new(p, 6, style)))
                            .map_err(|e| plot_error("points", e))?,
                        _ => chart
                            .draw_series(pts.into_iter().map(|p| {
                                EmptyElement::at(p)
                                    + Rectangle::new([(-4, -4), (4, 4)], color.filled())
                            }))
                            .map_err(|e| plot_error("points", e))?,
                    }
                }
            };
            let legend_marker = series.marker;
            drawn
                .label(series.label.as_str())
                .legend(move |(x, y)| match legend_marker {
                    Marker::Line => PathElement::new(vec![(x, y), (x + 20, y)], style).into_dyn(),
                    Marker::Circle => Circle::new((x + 10, y), 5, style).into_dyn(),
                    Marker::Triangle => TriangleMarker::new((x + 10, y), 6, style).into_dyn(),
                    Marker::Square => {
                        Rectangle::new([(x + 6, y - 4), (x + 14, y + 4)], color.filled()).into_dyn()
                    }
                });
        }
        // Put the legend in the upper corner the data leave free: upper left when the
        // first series rises, upper right when it falls.
        let rising = panel.series.first().is_some_and(|s| {
            let first = s.points.iter().find(|p| p.1.is_finite());
            let last = s.points.iter().rev().find(|p| p.1.is_finite());
            matches!((first, last), (Some(a), Some(b)) if (b.1 - a.1) * (b.0 - a.0) > 0.0)
        });
        let position = if rising {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::UpperRight
        };
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| plot_error("legend", e))?;
        Ok(())
    }
}
