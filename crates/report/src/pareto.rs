//! The Pareto figure of a sweep: shift duration against |lock-up step| and against tracking
//! RMS, every completed point in grey and the front in red, each front point labelled with its
//! settings. Its data is `pareto.csv` (the fronts) and `sweep.csv` (every point).

use plotters::prelude::*;
use powershift_sim::sweep::{Objectives, fronts};

/// The figure as SVG text.
pub fn pareto_svg(points: &[Objectives]) -> Result<String, Box<dyn std::error::Error>> {
    crate::font::register();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1600, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, 2));
        for ((name, xl, yl, front), area) in fronts(points).into_iter().zip(panels.iter()) {
            let all: Vec<(f64, f64)> = points
                .iter()
                .map(|o| {
                    (
                        o.duration_s,
                        if name == "step" {
                            o.step_abs_nm
                        } else {
                            o.rms_rel
                        },
                    )
                })
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let span = |v: &mut dyn Iterator<Item = f64>| {
                let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
                if lo.is_finite() {
                    (lo - 0.05 * (hi - lo) - 1e-9, hi + 0.05 * (hi - lo) + 1e-9)
                } else {
                    (0.0, 1.0)
                }
            };
            let (x0, x1) = span(&mut all.iter().map(|p| p.0));
            let (y0, y1) = span(&mut all.iter().map(|p| p.1));
            let mut c = ChartBuilder::on(area)
                .margin(15)
                .caption(
                    format!("Pareto front: {xl} against {yl}"),
                    ("sans-serif", 17),
                )
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            c.configure_mesh()
                .x_desc(xl)
                .y_desc(yl)
                .label_style(("sans-serif", 13))
                .draw()?;
            c.draw_series(
                all.iter()
                    .map(|p| Circle::new(*p, 3, RGBColor(150, 150, 150).filled())),
            )?;
            c.draw_series(
                front
                    .iter()
                    .map(|(_, x, y)| Circle::new((*x, *y), 5, RGBColor(200, 0, 0).filled())),
            )?;
            for (i, x, y) in &front {
                let label: Vec<String> = points[*i]
                    .settings
                    .iter()
                    .map(|(k, v)| format!("{}={v:.4}", k.rsplit('.').next().unwrap_or(k)))
                    .collect();
                c.draw_series(std::iter::once(Text::new(
                    format!(" {}", label.join(" ")),
                    (*x, *y),
                    ("sans-serif", 12),
                )))?;
            }
        }
        root.present()?;
    }
    Ok(svg)
}
