//! Line plots of time histories, sweeps and spectra (SVG or PNG by file extension), with units
//! in the axis labels.

use plotters::prelude::*;
use std::path::Path;

/// One curve of a plot.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a line.
    pub markers: bool,
}

/// A panel: title, axis labels (with units) and curves.
pub struct Panel<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label with unit.
    pub x_label: &'a str,
    /// y-axis label with unit.
    pub y_label: &'a str,
    /// Logarithmic y axis (spectra).
    pub log_y: bool,
    /// Curves.
    pub series: Vec<Series<'a>>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

fn range(panel: &Panel) -> (f64, f64, f64, f64) {
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let pts: Vec<_> = if panel.log_y {
        pts.filter(|p| p.1 > 0.0).collect()
    } else {
        pts.collect()
    };
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if pts.is_empty() {
        return (0.0, 1.0, if panel.log_y { 1e-3 } else { 0.0 }, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + y0.abs().max(1e-9);
    }
    if !panel.log_y {
        let pad = 0.05 * (y1 - y0);
        y0 -= pad;
        y1 += pad;
    }
    (x0, x1, y0, y1)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let (x0, x1, y0, y1) = range(panel);
        let mut b = ChartBuilder::on(area);
        b.caption(panel.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(panel.x_label)
                    .y_desc(panel.y_label)
                    .draw()
                    .map_err(|e| e.to_string())?;
                for (k, s) in panel.series.iter().enumerate() {
                    let c = COLORS[k % COLORS.len()];
                    let pts = s.points.iter().copied().filter(|p| {
                        p.0.is_finite() && p.1.is_finite() && (!panel.log_y || p.1 > 0.0)
                    });
                    if s.markers {
                        chart
                            .draw_series(pts.map(|p| Circle::new(p, 3, c.filled())))
                            .map_err(|e| e.to_string())?
                            .label(s.label)
                            .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, c.stroke_width(1)))
                            .map_err(|e| e.to_string())?
                            .label(s.label)
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                    }
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| e.to_string())?;
            }};
        }
        if panel.log_y {
            body!(b
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| e.to_string())?);
        } else {
            body!(b
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?);
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Write stacked panels to `path` (`.svg` or `.png`).
pub fn write(path: &Path, panels: &[Panel]) -> Result<(), String> {
    let h = 300 * panels.len() as u32;
    if path.extension().is_some_and(|e| e == "png") {
        draw(
            BitMapBackend::new(path, (1000, h)).into_drawing_area(),
            panels,
        )
    } else {
        draw(SVGBackend::new(path, (1000, h)).into_drawing_area(), panels)
    }
    .map_err(|e| format!("plot {}: {e}", path.display()))
}
