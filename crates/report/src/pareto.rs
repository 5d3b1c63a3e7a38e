//! The Pareto figure of a sweep: shift duration against |lock-up step| and against tracking
//! RMS, every completed point in grey and the front in red, each front point labelled with its
//! settings; optionally the optimum's bound in blue ([`Bound`]). Its data is `pareto.csv` (the
//! fronts) and `sweep.csv` (every point), and the optimum's `front.csv`.
//!
//! The grey cloud is drawn from a [`Cloud`] raster, one dot an occupied cell, so that the
//! figure of a sweep of 10⁶ points is no larger than that of 10⁴.

use plotters::prelude::*;
use powershift_sim::front::{Cloud, Front, Fronts};
use powershift_sim::sweep::Objectives;

/// The figure of `points` as SVG text (all points held: for a streamed sweep, see
/// [`pareto_svg_of`]).
pub fn pareto_svg(points: &[Objectives]) -> Result<String, Box<dyn std::error::Error>> {
    let fronts = powershift_sim::sweep::fronts(points);
    let clouds = clouds(&fronts, points.iter());
    pareto_svg_of(&fronts.fronts(), &clouds)
}

/// The clouds of both fronts' panels: `points` marked on rasters over the fronts' bounds.
pub fn clouds<'a>(fronts: &Fronts, points: impl Iterator<Item = &'a Objectives>) -> Vec<Cloud> {
    let fs = fronts.fronts();
    let mut clouds: Vec<Cloud> = fs.iter().map(|f| Cloud::new(f.bounds)).collect();
    for o in points {
        for (c, f) in clouds.iter_mut().zip(&fs) {
            c.add(o.duration_s, f.y_of(o));
        }
    }
    clouds
}

/// A curve drawn over a front's panel besides its points: the optimum's bound, the minimum
/// shift duration at each bound on the panel's other objective (`powershift optimal --front`).
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The front whose panel it goes on: `step` or `rms` ([`Front::name`]).
    pub front: String,
    /// Its legend text.
    pub label: String,
    /// `(shift duration, bound)` points, in order.
    pub points: Vec<(f64, f64)>,
}

/// The figure of two fronts, each over the grey dots of its cloud, as SVG text.
pub fn pareto_svg_of(
    fronts: &[Front],
    clouds: &[Cloud],
) -> Result<String, Box<dyn std::error::Error>> {
    pareto_svg_bounded(fronts, clouds, &[])
}

/// [`pareto_svg_of`] with `bounds` drawn on their fronts' panels (in blue, with a legend), the
/// axes widened to show them.
pub fn pareto_svg_bounded(
    fronts: &[Front],
    clouds: &[Cloud],
    bounds: &[Bound],
) -> Result<String, Box<dyn std::error::Error>> {
    crate::font::register();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1600, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, 2));
        for ((f, cloud), area) in fronts.iter().zip(clouds).zip(panels.iter()) {
            let span = |lo: f64, hi: f64| {
                if lo.is_finite() && hi.is_finite() {
                    (lo - 0.05 * (hi - lo) - 1e-9, hi + 0.05 * (hi - lo) + 1e-9)
                } else {
                    (0.0, 1.0)
                }
            };
            let mine: Vec<&Bound> = bounds.iter().filter(|b| b.front == f.name).collect();
            let mut r = f.bounds;
            for (x, y) in mine.iter().flat_map(|b| b.points.iter()) {
                r = (r.0.min(*x), r.1.max(*x), r.2.min(*y), r.3.max(*y));
            }
            let (x0, x1) = span(r.0, r.1);
            let (y0, y1) = span(r.2, r.3);
            let mut c = ChartBuilder::on(area)
                .margin(15)
                .caption(
                    format!("Pareto front: {} against {}", f.x_label, f.y_label),
                    ("sans-serif", 17),
                )
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            c.configure_mesh()
                .x_desc(f.x_label)
                .y_desc(f.y_label)
                .label_style(("sans-serif", 13))
                .draw()?;
            c.draw_series(
                cloud
                    .dots()
                    .into_iter()
                    .map(|p| Circle::new(p, 3, RGBColor(150, 150, 150).filled())),
            )?;
            c.draw_series(
                f.points
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), 5, RGBColor(200, 0, 0).filled())),
            )?;
            let blue = RGBColor(31, 90, 200);
            for b in &mine {
                c.draw_series(LineSeries::new(
                    b.points.iter().copied(),
                    blue.stroke_width(2),
                ))?
                .label(b.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
                });
                c.draw_series(b.points.iter().map(|p| Circle::new(*p, 4, blue.filled())))?;
            }
            if !mine.is_empty() {
                c.configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 13))
                    .position(SeriesLabelPosition::LowerMiddle)
                    .draw()?;
            }
            // Points with the same objectives (an axis that does not act on this shift) are all
            // on the front; they get one label, with their number.
            let mut alike = std::collections::HashMap::<(u64, u64), usize>::new();
            for p in &f.points {
                *alike.entry((p.x.to_bits(), p.y.to_bits())).or_default() += 1;
            }
            for p in &f.points {
                let Some(same) = alike.remove(&(p.x.to_bits(), p.y.to_bits())) else {
                    continue;
                };
                let mut label: Vec<String> = p
                    .settings
                    .iter()
                    .map(|(k, v)| format!("{}={v:.4}", k.rsplit('.').next().unwrap_or(k)))
                    .collect();
                if same > 1 {
                    label.push(format!("(and {} more alike)", same - 1));
                }
                c.draw_series(std::iter::once(Text::new(
                    format!(" {}", label.join(" ")),
                    (p.x, p.y),
                    ("sans-serif", 12),
                )))?;
            }
        }
        root.present()?;
    }
    Ok(svg)
}
