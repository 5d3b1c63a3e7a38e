//! The Pareto figure of a sweep: shift duration against |lock-up step| and against tracking
//! RMS, every completed point in grey and the front in red, joined in order of duration.
//!
//! A front can hold hundreds of points, whose settings would bury the figure in text. So a
//! few of them are numbered on the figure and listed with their settings in a table beside
//! the panels: both ends of the front (the shortest shift, the smallest y), its knee (the point
//! nearest the ideal corner, both objectives scaled to the front's span), and points spread
//! evenly between, at most [`NUMBERED`] a panel. Every front point, with its settings, is in
//! `pareto.csv`. Its data is `pareto.csv` (the fronts) and `sweep.csv` (every point); optionally
//! the optimum's bound is drawn in blue ([`Bound`], the optimum's `front.csv`).
//!
//! The grey cloud is drawn from a [`Cloud`] raster, one dot an occupied cell, so that the
//! figure of a sweep of 10⁶ points is no larger than that of 10⁴.

use crate::figure::panel;
use crate::layout::Placer;
use plotters::coord::Shift;
use plotters::prelude::*;
use powershift_sim::front::{Cloud, Front, FrontPoint, Fronts};
use powershift_sim::sweep::Objectives;

/// Size of the figure \[px\].
pub const SIZE: (u32, u32) = (1600, 760);
/// Most front points numbered in one panel.
pub const NUMBERED: usize = 9;
const TABLE_X: i32 = 1060;

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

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
    /// Its colour: [`OPTIMUM_RGB`] for the optimum, another for a second sweep's front
    /// (`powershift sweep --compare`).
    pub rgb: (u8, u8, u8),
}

/// The optimum's colour on the figure (blue).
pub const OPTIMUM_RGB: (u8, u8, u8) = (31, 90, 200);
/// A compared sweep's front's colour on the figure (green).
pub const COMPARED_RGB: (u8, u8, u8) = (20, 140, 60);

/// The figure of `points` as SVG text (all points held: for a streamed sweep, see
/// [`pareto_svg_of`]).
pub fn pareto_svg(points: &[Objectives]) -> DrawResult<String> {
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

/// A front point picked for a number: the point, what it is, and how many front points have
/// the same objectives (an axis that does not act on the shift makes ties).
#[derive(Debug, Clone)]
pub struct Picked<'a> {
    /// The point.
    pub point: &'a FrontPoint,
    /// `shortest shift`, `smallest ...`, `knee`, or empty.
    pub role: &'static str,
    /// Front points with the same objectives, this one included.
    pub alike: usize,
}

/// The points of `f` that get a number, in order of duration: the ends, the knee, and points
/// spread evenly between (distinct objectives only).
pub fn picked(f: &Front) -> Vec<Picked<'_>> {
    let mut pts: Vec<&FrontPoint> = f.points.iter().collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    // One point for each distinct pair of objectives, with how many share it.
    let mut distinct: Vec<(&FrontPoint, usize)> = Vec::new();
    for p in pts {
        match distinct.last_mut() {
            Some((q, n)) if q.x == p.x && q.y == p.y => *n += 1,
            _ => distinct.push((p, 1)),
        }
    }
    let n = distinct.len();
    if n == 0 {
        return Vec::new();
    }
    let (x0, x1, y0, y1) = distinct.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |b, (p, _)| (b.0.min(p.x), b.1.max(p.x), b.2.min(p.y), b.3.max(p.y)),
    );
    let scaled = |v: f64, lo: f64, hi: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
    let knee = (0..n)
        .min_by(|&a, &b| {
            let d = |i: usize| {
                let p = distinct[i].0;
                scaled(p.x, x0, x1).hypot(scaled(p.y, y0, y1))
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap_or(0);
    let mut chosen = vec![0, n - 1, knee];
    let between = NUMBERED.saturating_sub(3).min(n.saturating_sub(3));
    for k in 1..=between {
        chosen.push(k * (n - 1) / (between + 1));
    }
    chosen.sort_unstable();
    chosen.dedup();
    let smallest = if f.name == "step" {
        "smallest |step|"
    } else {
        "lowest RMS"
    };
    chosen
        .into_iter()
        .map(|i| Picked {
            point: distinct[i].0,
            role: if i == 0 {
                "shortest shift"
            } else if i == n - 1 {
                smallest
            } else if i == knee {
                "knee"
            } else {
                ""
            },
            alike: distinct[i].1,
        })
        .collect()
}

/// A setting's value as the table shows it: up to 4 decimals, trailing zeros dropped.
fn setting(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Draws the figure of two fronts, each over the grey dots of its cloud, onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fronts: &[Front],
    clouds: &[Cloud],
    bounds: &[Bound],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
    root.fill(&WHITE)?;
    let panel_w = (TABLE_X / 2) as u32;
    let mut table_y = 14;
    for (i, (f, cloud)) in fronts.iter().zip(clouds).enumerate() {
        let area = root
            .clone()
            .shrink((panel_w as i32 * i as i32, 34), (panel_w, SIZE.1 - 34));
        root.draw(&Text::new(
            format!("{} against {}", f.y_label, f.x_label),
            (panel_w as i32 * i as i32 + 90, 10),
            ("sans-serif", 16).into_font().color(&BLACK),
        ))?;
        let span = |lo: f64, hi: f64| {
            if lo.is_finite() && hi.is_finite() {
                let pad = 0.06 * (hi - lo) + 1e-9 * hi.abs().max(1e-9);
                (lo - pad, hi + pad)
            } else {
                (0.0, 1.0)
            }
        };
        let mine: Vec<&Bound> = bounds.iter().filter(|b| b.front == f.name).collect();
        let mut r = f.bounds;
        for (x, y) in mine.iter().flat_map(|b| b.points.iter()) {
            r = (r.0.min(*x), r.1.max(*x), r.2.min(*y), r.3.max(*y));
        }
        let x = span(r.0, r.1);
        let mut y = span(r.2, r.3);
        if !mine.is_empty() {
            // Room at the top for the legend, above every point.
            y.1 += 0.22 * (y.1 - y.0);
        }
        let mut c = panel(&area, x, y, f.y_label, Some(f.x_label), None)?;
        c.draw_series(
            cloud
                .dots()
                .into_iter()
                .map(|p| Circle::new(p, 2, RGBColor(160, 160, 160).filled())),
        )?;
        let mut line: Vec<(f64, f64)> = f.points.iter().map(|p| (p.x, p.y)).collect();
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        let own = c.draw_series(LineSeries::new(
            line.clone(),
            RGBColor(200, 0, 0).stroke_width(1),
        ))?;
        if !mine.is_empty() {
            // Beside other curves the sweep's own front needs its name too.
            own.label("this sweep's front").legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    RGBColor(200, 0, 0).stroke_width(1),
                )
            });
        }
        c.draw_series(
            line.iter()
                .map(|p| Circle::new(*p, 3, RGBColor(200, 0, 0).filled())),
        )?;
        for b in &mine {
            let color = RGBColor(b.rgb.0, b.rgb.1, b.rgb.2);
            c.draw_series(LineSeries::new(
                b.points.iter().copied(),
                color.stroke_width(2),
            ))?
            .label(b.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
            c.draw_series(b.points.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
        }
        if !mine.is_empty() {
            c.configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        // The numbers, beside their points where they meet no other.
        let picks = picked(f);
        let (xr, yr) = c.plotting_area().get_pixel_range();
        let mut free = Placer::new(xr.start, yr.start, xr.end, yr.end);
        let font: TextStyle = ("sans-serif", 14).into_font().into();
        for (k, p) in picks.iter().enumerate() {
            c.draw_series(std::iter::once(Circle::new(
                (p.point.x, p.point.y),
                6,
                RGBColor(120, 0, 0).stroke_width(2),
            )))?;
            let text = format!("{}", k + 1);
            let (w, h) = crate::layout::text_size(&text, &font);
            let (px, py) = c.backend_coord(&(p.point.x, p.point.y));
            // Right of the point, else left, else above.
            for (dx, dy) in [(9, -h / 2), (-9 - w, -h / 2), (-w / 2, -9 - h), (-w / 2, 9)] {
                if free.place(px + dx, py + dy, w, h, 2) {
                    root.draw(&Text::new(text.clone(), (px + dx, py + dy), font.clone()))?;
                    break;
                }
            }
        }
        // The table beside the panels.
        let head = ("sans-serif", 14).into_font().color(&BLACK);
        root.draw(&Text::new(
            format!("{}: numbered front points", f.y_label),
            (TABLE_X + 10, table_y),
            head,
        ))?;
        table_y += 22;
        let small = ("sans-serif", 12).into_font().color(&BLACK);
        for (k, p) in picks.iter().enumerate() {
            let settings: Vec<String> = p
                .point
                .settings
                .iter()
                .map(|(key, v)| {
                    format!("{}={}", key.rsplit('.').next().unwrap_or(key), setting(*v))
                })
                .collect();
            let mut what = format!("{:.3} s, {}", p.point.x, y_text(f, p.point.y));
            if !p.role.is_empty() {
                what = format!("{what} ({})", p.role);
            }
            root.draw(&Text::new(
                format!("{:>2}  {what}", k + 1),
                (TABLE_X + 10, table_y),
                small.clone(),
            ))?;
            let alike = if p.alike > 1 {
                format!(" (and {} alike)", p.alike - 1)
            } else {
                String::new()
            };
            root.draw(&Text::new(
                format!("      {}{alike}", settings.join(" ")),
                (TABLE_X + 10, table_y + 15),
                small.clone(),
            ))?;
            table_y += 34;
        }
        table_y += 12;
    }
    root.draw(&Text::new(
        "all front points: pareto.csv; every point: sweep.csv",
        (TABLE_X + 10, table_y),
        ("sans-serif", 12).into_font().color(&BLACK.mix(0.7)),
    ))?;
    root.present()?;
    Ok(())
}

/// A y objective with its unit, as the table shows it.
fn y_text(f: &Front, y: f64) -> String {
    if f.name == "step" {
        format!("{y:.0} N m")
    } else {
        format!("RMS {:.2} %", 100.0 * y)
    }
}

/// The figure of two fronts, each over the grey dots of its cloud, as SVG text.
pub fn pareto_svg_of(fronts: &[Front], clouds: &[Cloud]) -> DrawResult<String> {
    pareto_svg_bounded(fronts, clouds, &[])
}

/// [`pareto_svg_of`] with `bounds` drawn on their fronts' panels (in blue, with a legend), the
/// axes widened to show them.
pub fn pareto_svg_bounded(
    fronts: &[Front],
    clouds: &[Cloud],
    bounds: &[Bound],
) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, fronts, clouds, bounds)?;
    }
    Ok(svg)
}

/// The figure as a PNG file.
pub fn pareto_png_of(fronts: &[Front], clouds: &[Cloud], path: &std::path::Path) -> DrawResult<()> {
    pareto_png_bounded(fronts, clouds, &[], path)
}

/// [`pareto_svg_bounded`] as a PNG file.
pub fn pareto_png_bounded(
    fronts: &[Front],
    clouds: &[Cloud],
    bounds: &[Bound],
    path: &std::path::Path,
) -> DrawResult<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw(&root, fronts, clouds, bounds)
}

/// The boxes of every text the figure draws (for the tests: no two may overlap).
pub fn text_boxes(fronts: &[Front], clouds: &[Cloud]) -> DrawResult<Vec<crate::layout::TextBox>> {
    crate::layout::boxes_of(SIZE, |root| draw(root, fronts, clouds, &[]))
}
