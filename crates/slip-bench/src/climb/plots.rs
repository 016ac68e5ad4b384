//! SVG figures of a climbing run (plotters, SVG backend, no system fonts): Figure 8's slip
//! speeds with the phases shaded, Figure 6's estimates against the truth, Figure 7's weights
//! and reaction forces against the friction limit.

use std::path::Path;

use plotters::prelude::*;

/// Series colours (tab10).
pub const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

/// One line of a plot: contiguous runs of `(t, y)` (a gap breaks the line).
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed line.
    pub dashed: bool,
    /// The runs.
    pub runs: Vec<Vec<(f64, f64)>>,
}

/// One panel of a figure.
pub struct Subplot {
    /// Panel title.
    pub title: String,
    /// Y axis label.
    pub y_desc: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Time intervals shaded grey (the swing phases).
    pub shade: Vec<(f64, f64)>,
}

/// Contiguous runs of `(t, value)` where `value` is `Some` and finite.
pub fn runs(points: impl Iterator<Item = (f64, Option<f64>)>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for (t, v) in points {
        match v {
            Some(y) if y.is_finite() => {
                if !open {
                    out.push(Vec::new());
                    open = true;
                }
                if let Some(r) = out.last_mut() {
                    r.push((t, y));
                }
            }
            _ => open = false,
        }
    }
    out
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e:?}")
}

/// Draws `subplots` stacked vertically over the time range `t0..t1` into an SVG file.
///
/// # Errors
/// File system or drawing errors.
pub fn draw(
    path: &Path,
    title: &str,
    t0: f64,
    t1: f64,
    subplots: &[Subplot],
) -> anyhow::Result<()> {
    let rows = subplots.len().max(1);
    let root = SVGBackend::new(path, (1000, 60 + 300 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
    let areas = root.split_evenly((rows, 1));
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    for (area, sp) in areas.iter().zip(subplots) {
        let mut lo = 0.0f64;
        let mut hi = f64::NEG_INFINITY;
        for s in &sp.series {
            for r in &s.runs {
                for &(_, y) in r {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
        if !hi.is_finite() || hi <= lo {
            hi = lo + 1.0;
        }
        let pad = (hi - lo) * 0.06;
        let (lo, hi) = (lo - pad, hi + pad);
        let mut chart = ChartBuilder::on(area)
            .caption(&sp.title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(sp.y_desc.as_str())
            .max_light_lines(0)
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(sp.shade.iter().map(|&(a, b)| {
                Rectangle::new(
                    [(a, lo), (b, hi)],
                    RGBColor(200, 200, 200).mix(0.35).filled(),
                )
            }))
            .map_err(plot_err)?;
        for s in &sp.series {
            let color = s.color;
            let mut first = true;
            for r in &s.runs {
                let drawn = if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            r.iter().copied(),
                            6,
                            4,
                            color.stroke_width(1),
                        ))
                        .map_err(plot_err)?
                } else {
                    chart
                        .draw_series(LineSeries::new(r.iter().copied(), color.stroke_width(2)))
                        .map_err(plot_err)?
                };
                if first {
                    drawn.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                    first = false;
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
