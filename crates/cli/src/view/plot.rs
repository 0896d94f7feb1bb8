//! Plots (plotters, bitmap backend, bundled DejaVu Sans so no system fonts are needed).

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static INIT: Once = Once::new();

/// Registers the bundled font as "sans-serif" (once per process).
pub fn init_fonts() {
    INIT.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
        let _ = register_font("sans-serif", FontStyle::Bold, FONT);
    });
}

/// Renders into a PNG whole or not at all: plotters writes a temporary file beside the
/// target, which is renamed once complete.
pub fn png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    init_fonts();
    if let Some(parent) = path.parent() {
        crate::output::ensure_dir(parent)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    let result = (|| -> Result<()> {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        draw(root.clone())?;
        root.present()
            .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
        Ok(())
    })();
    match result {
        Ok(()) => {
            std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// A 2D mesh drawing: polylines of element edges.
pub struct MeshPanel {
    pub title: String,
    pub reference: Vec<Vec<(f64, f64)>>,
    pub deformed: Vec<Vec<(f64, f64)>>,
}

/// Draws panels side by side in a grid, all at the same true scale (equal axes).
pub fn mesh_panels(path: &Path, panels: &[MeshPanel], columns: usize, title: &str) -> Result<()> {
    let rows = panels.len().div_ceil(columns);
    let (w, h) = (440 * columns as u32, 440 * rows as u32 + 50);
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in panels {
        for line in p.reference.iter().chain(&p.deformed) {
            for &(x, y) in line {
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
            }
        }
    }
    let span = (xmax - xmin).max(ymax - ymin) * 1.08;
    let (cx, cy) = ((xmin + xmax) / 2.0, (ymin + ymax) / 2.0);
    png(path, (w, h), |root| {
        let (top, body) = root.split_vertically(50);
        top.titled(title, ("sans-serif", 20))
            .map_err(|e| anyhow!("{e}"))?;
        let areas = body.split_evenly((rows, columns));
        for (p, area) in panels.iter().zip(areas) {
            let mut chart = ChartBuilder::on(&area)
                .caption(&p.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(28)
                .y_label_area_size(36)
                .build_cartesian_2d(
                    cx - span / 2.0..cx + span / 2.0,
                    cy - span / 2.0..cy + span / 2.0,
                )
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x (mm)")
                .y_desc("y (mm)")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
            for line in &p.reference {
                chart
                    .draw_series(LineSeries::new(
                        line.iter().copied(),
                        RGBColor(190, 190, 190),
                    ))
                    .map_err(|e| anyhow!("{e}"))?;
            }
            for line in &p.deformed {
                chart
                    .draw_series(LineSeries::new(line.iter().copied(), RGBColor(20, 70, 170)))
                    .map_err(|e| anyhow!("{e}"))?;
            }
        }
        Ok(())
    })
}

/// One curve of a line plot.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A line plot with a legend.
pub fn lines(path: &Path, title: &str, xlabel: &str, ylabel: &str, curves: &[Curve]) -> Result<()> {
    lines_with(path, title, xlabel, ylabel, curves, false)
}

/// As [`lines`], with one millimetre the same length along both axes (for outlines of the
/// body, such as a profile, whose shape the picture must not distort).
pub fn lines_to_scale(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    curves: &[Curve],
) -> Result<()> {
    lines_with(path, title, xlabel, ylabel, curves, true)
}

fn lines_with(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    curves: &[Curve],
    to_scale: bool,
) -> Result<()> {
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in curves {
        for &(x, y) in &c.points {
            xmin = xmin.min(x);
            xmax = xmax.max(x);
            ymin = ymin.min(y);
            ymax = ymax.max(y);
        }
    }
    if xmin.is_nan() || xmin >= xmax {
        xmax = xmin + 1.0;
    }
    if ymin.is_nan() || ymin >= ymax {
        ymax = ymin + 1.0;
    }
    let pad = 0.05 * (ymax - ymin);
    // Room above the curves for the legend, so it never sits on them.
    let legend_room = if curves.len() > 1 {
        (0.08 + 0.07 * curves.len() as f64) * (ymax - ymin)
    } else {
        0.0
    };
    if to_scale {
        // The plotting area is about 798 x 480 pixels: widen the shorter range about its
        // centre until a unit spans as many pixels along x as along y.
        let (width, height) = (798.0, 480.0);
        let (xr, yr) = (xmax - xmin, ymax - ymin + 2.0 * pad + legend_room);
        let per_px = (xr / width).max(yr / height);
        let (xc, grow_x) = (0.5 * (xmin + xmax), per_px * width - xr);
        xmin = xc - 0.5 * (xr + grow_x);
        xmax = xc + 0.5 * (xr + grow_x);
        let grow_y = 0.5 * (per_px * height - yr);
        ymin -= grow_y;
        ymax += grow_y;
    }
    png(path, (900, 600), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(xmin..xmax, ymin - pad..ymax + pad + legend_room)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        let palette = [
            RGBColor(20, 70, 170),
            RGBColor(200, 60, 30),
            RGBColor(30, 140, 60),
            RGBColor(120, 60, 160),
            RGBColor(0, 0, 0),
        ];
        for (i, c) in curves.iter().enumerate() {
            let color = palette[i % palette.len()];
            chart
                .draw_series(LineSeries::new(
                    c.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(|e| anyhow!("{e}"))?
                .label(c.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        if curves.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    })
}
