//! Histograms of a Monte Carlo study: one panel a metric over the completed shifts, its x axis
//! the metric in words with its unit, the p95 as a dashed red line named in the panel's own
//! legend. Their data is the study's `samples.csv`.

use crate::figure::panel;
use plotters::prelude::*;
use powershift_sim::robust::MetricSummary;

/// Number of bins a panel.
pub const BINS: usize = 30;
/// Size of the figure \[px\].
pub const SIZE: (u32, u32) = (1600, 840);

/// The x axis of a metric of `samples.csv`: what it is, with its unit.
pub fn axis_label(metric: &str) -> Option<&'static str> {
    Some(match metric {
        "shift_duration_s" => "shift duration [s]",
        "tracking_rms_rel" => "tracking RMS, of the mean demand [-]",
        "tracking_max_rel" => "tracking max, of the mean demand [-]",
        "abs_lockup_torque_step_nm" => "|lock-up step| [N m]",
        "friction_energy_j" => "clutch heat in the shift [J]",
        "peak_jerk_m_s3" => "peak jerk [m/s³]",
        "slip_reversals" => "slip reversals [-]",
        _ => return None,
    })
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Draws the histograms onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    summary: &[MetricSummary],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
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
        // Headroom above the bars for the panel's legend.
        let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.3;
        let inner = area.margin(26, 4, 4, 8);
        area.draw(&Text::new(
            format!("{} (n = {})", m.name, m.values.len()),
            (70, 6),
            ("sans-serif", 14).into_font().color(&BLACK),
        ))?;
        let mut c = panel(
            &inner,
            (lo, hi),
            (0.0, top),
            "samples",
            Some(axis_label(m.name).unwrap_or(m.name)),
            None,
        )?;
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
            // The legend, in the headroom at the top, on the half away from the p95 line.
            let (xr, yr) = c.plotting_area().get_pixel_range();
            let text = format!("p95 = {}", crate::layout::tick_text(m.p95, digits(m.p95)));
            let (tw, _) = crate::layout::text_size(&text, &("sans-serif", 13).into_font().into());
            let line_x = c.backend_coord(&(m.p95, 0.0)).0;
            let x = if line_x > (xr.start + xr.end) / 2 {
                xr.start + 8
            } else {
                xr.end - tw - 44
            };
            let y = yr.start + 6;
            root.draw(&PathElement::new(
                vec![(x, y + 8), (x + 12, y + 8)],
                RGBColor(200, 0, 0).stroke_width(2),
            ))?;
            root.draw(&PathElement::new(
                vec![(x + 18, y + 8), (x + 30, y + 8)],
                RGBColor(200, 0, 0).stroke_width(2),
            ))?;
            root.draw(&Text::new(
                text,
                (x + 36, y),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Decimals that show `v` to 4 significant digits.
fn digits(v: f64) -> usize {
    if v == 0.0 || !v.is_finite() {
        return 0;
    }
    (3 - v.abs().log10().floor() as i32).clamp(0, 8) as usize
}

/// The figure as SVG text.
pub fn histograms_svg(summary: &[MetricSummary]) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, summary)?;
    }
    Ok(svg)
}

/// The boxes of every text the figure draws (for the tests: no two may overlap).
pub fn text_boxes(summary: &[MetricSummary]) -> DrawResult<Vec<crate::layout::TextBox>> {
    crate::layout::boxes_of(SIZE, |root| draw(root, summary))
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_metric_of_a_study_has_an_axis_in_words_with_its_unit() {
        for (name, _) in powershift_sim::robust::STUDY_METRICS {
            let label = super::axis_label(name).unwrap_or_else(|| panic!("{name}"));
            assert!(label.ends_with(']'), "{label}");
        }
    }
}
