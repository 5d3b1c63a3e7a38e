//! Histograms of a Monte Carlo study: one panel a metric over the completed shifts, the p95 as
//! a dashed red line. Their data is the study's `samples.csv`.

use plotters::prelude::*;
use powershift_sim::robust::MetricSummary;

/// Number of bins a panel.
pub const BINS: usize = 30;

/// The figure as SVG text.
pub fn histograms_svg(summary: &[MetricSummary]) -> Result<String, Box<dyn std::error::Error>> {
    crate::font::register();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1600, 800)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((2, 4));
        for (m, area) in summary.iter().zip(panels.iter()) {
            let (lo, hi) = m
                .values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let (lo, hi) = if lo.is_finite() {
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo - 0.5, lo + 0.5)
                }
            } else {
                (0.0, 1.0)
            };
            let w = (hi - lo) / BINS as f64;
            let mut counts = [0usize; BINS];
            for &v in &m.values {
                counts[(((v - lo) / w) as usize).min(BINS - 1)] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
            let mut c = ChartBuilder::on(area)
                .margin(12)
                .caption(
                    format!("{} (n = {})", m.name, m.values.len()),
                    ("sans-serif", 15),
                )
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(lo..hi, 0.0..top)?;
            c.configure_mesh()
                .y_desc("samples")
                .label_style(("sans-serif", 11))
                .x_labels(5)
                .draw()?;
            c.draw_series(counts.iter().enumerate().map(|(i, &n)| {
                let x0 = lo + i as f64 * w;
                Rectangle::new(
                    [(x0, 0.0), (x0 + w, n as f64)],
                    RGBColor(70, 110, 170).filled(),
                )
            }))?;
            if m.p95.is_finite() {
                c.draw_series(DashedLineSeries::new(
                    [(m.p95, 0.0), (m.p95, top)],
                    6,
                    4,
                    RGBColor(200, 0, 0).stroke_width(2),
                ))?;
            }
        }
        root.present()?;
    }
    Ok(svg)
}
