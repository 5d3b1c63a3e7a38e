//! The estimator figure of a run whose controller has an estimator: what the controller
//! believed against what was, and what it read.
//!
//! Three panels over time: the slip of clutch 1 and the slip of clutch 2, each true (the
//! plant's), estimated and measured (the controller's readings, `w_m - R_k w_v` through its
//! pickups, drawn thin on top so that their noise shows) \[rad/s\]; and both slip rates, true and estimated \[rad/s²\], the rates the
//! paper's laws close their loops on. The controller's phases are shaded as in the run figure,
//! an injected fault is a red strip at the foot of each panel. The data it plots is written
//! beside it as `estimate.csv`.

use crate::figure::{FAULT_COLOR, over_white, panel, phase_shades};
use crate::table::TraceTable;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Name of the SVG estimator figure in a run folder.
pub const SVG_FILE: &str = "estimate.svg";
/// Name of the PNG estimator figure.
pub const PNG_FILE: &str = "estimate.png";
/// Name of the CSV of the data the estimator figure plots.
pub const CSV_FILE: &str = "estimate.csv";

/// Width and height \[px\].
pub const SIZE: (u32, u32) = (1600, 1000);
const LEGEND_X: i32 = 1270;
const TITLE_H: i32 = 40;

/// The figure's lines: (legend name, trace column, panel, colour, stroke width).
pub const LINES: [(&str, &str, u8, RGBColor, u32); 10] = [
    ("s_1 true", "slip1_rad_s", 0, RGBColor(0, 0, 0), 2),
    (
        "s_1 estimated",
        "est_slip1_rad_s",
        0,
        RGBColor(31, 119, 180),
        2,
    ),
    (
        "s_1 measured",
        "measured_slip1_rad_s",
        0,
        RGBColor(255, 160, 60),
        1,
    ),
    ("s_2 true", "slip2_rad_s", 1, RGBColor(0, 0, 0), 2),
    (
        "s_2 estimated",
        "est_slip2_rad_s",
        1,
        RGBColor(214, 39, 40),
        2,
    ),
    (
        "s_2 measured",
        "measured_slip2_rad_s",
        1,
        RGBColor(255, 160, 60),
        1,
    ),
    ("ds_1/dt true", "slip1_rate_rad_s2", 2, RGBColor(0, 0, 0), 2),
    (
        "ds_1/dt estimated",
        "est_slip1_rate_rad_s2",
        2,
        RGBColor(31, 119, 180),
        2,
    ),
    (
        "ds_2/dt true",
        "slip2_rate_rad_s2",
        2,
        RGBColor(140, 86, 75),
        2,
    ),
    (
        "ds_2/dt estimated",
        "est_slip2_rate_rad_s2",
        2,
        RGBColor(214, 39, 40),
        2,
    ),
];

/// The trace columns the figure plots, the time first.
pub fn columns() -> Vec<&'static str> {
    std::iter::once("t_s")
        .chain(LINES.iter().map(|l| l.1))
        .collect()
}

/// Whether the run's controller reported estimates (a trace with numbers in its estimate
/// columns).
pub fn has_estimate(t: &TraceTable) -> bool {
    t.col("est_slip1_rad_s")
        .is_some_and(|v| v.iter().any(|x| x.is_finite()))
}

fn values(t: &TraceTable, column: &str) -> Vec<f64> {
    t.col(column)
        .map(<[f64]>::to_vec)
        .unwrap_or_else(|| vec![f64::NAN; t.len()])
}

/// The range of the true and estimated values of a panel (a measured reading that leaves it,
/// a dropout for instance, is cut at the panel's edge rather than flattening the rest).
fn range(t: &TraceTable, p: u8, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in LINES
        .iter()
        .filter(|l| l.2 == p && !l.1.starts_with("measured"))
    {
        for v in values(t, l.1).into_iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (mid - 0.56 * span, mid + 0.56 * span)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Draws the estimator figure onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    title: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
    root.fill(&WHITE)?;
    crate::figure::title(root, title, SIZE.0 as i32 - 32)?;
    let time = t.col("t_s").unwrap_or(&[]);
    let (t0, t1) = t.span();
    let t1 = t1.max(t0 + 1e-9);
    let shades = phase_shades(&t.phases);
    let shade_of = |name: &str| {
        shades
            .iter()
            .find(|(n, _)| n == name)
            .map_or(WHITE, |(_, c)| {
                over_white(*c, if name == "drive" { 0.08 } else { 0.16 })
            })
    };
    let height = (SIZE.1 as i32 - TITLE_H) / 3;
    let mut tops = Vec::new();
    for p in 0..3u8 {
        let top = TITLE_H + i32::from(p) * height;
        let area = root
            .clone()
            .shrink((0, top), (LEGEND_X as u32, height as u32));
        let ((lo, hi), desc) = match p {
            0 => (range(t, 0, 2.0), "slip s_1 [rad/s]"),
            1 => (range(t, 1, 2.0), "slip s_2 [rad/s]"),
            _ => (range(t, 2, 2.0), "slip rate [rad/s²]"),
        };
        let mut c = panel(
            &area,
            (t0, t1),
            (lo, hi),
            desc,
            (p == 2).then_some("time [s]"),
            None,
        )?;
        tops.push(c.plotting_area().get_pixel_range().1.start);
        for b in &t.phases {
            c.draw_series(std::iter::once(Rectangle::new(
                [(b.start_s, lo), (b.end_s, hi)],
                shade_of(&b.name).filled(),
            )))?;
        }
        let yr = c.plotting_area().get_pixel_range().1;
        let strip = (hi - lo) * 8.0 / (yr.end - yr.start).max(1) as f64;
        for f in &t.faults {
            c.draw_series(std::iter::once(Rectangle::new(
                [(f.start_s, lo), (f.end_s, lo + strip)],
                FAULT_COLOR.mix(0.55).filled(),
            )))?;
        }
        for l in LINES.iter().filter(|l| l.2 == p) {
            let pts: Vec<(f64, f64)> = time
                .iter()
                .copied()
                .zip(values(t, l.1))
                .filter(|q| q.1.is_finite())
                .map(|(x, y)| (x, y.clamp(lo, hi)))
                .collect();
            crate::figure::draw_line(&mut c, &pts, l.3.stroke_width(l.4))?;
        }
    }
    legend(root, &tops, &shades)?;
    root.present()?;
    Ok(())
}

/// The legend column: beside each panel its lines.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    tops: &[i32],
    shades: &[(String, RGBColor)],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 15).into_font();
    let x = LEGEND_X + 10;
    for (p, top) in tops.iter().enumerate() {
        let mut y = *top;
        for l in LINES.iter().filter(|l| l.2 as usize == p) {
            root.draw(&PathElement::new(
                vec![(x, y + 8), (x + 28, y + 8)],
                l.3.stroke_width(3),
            ))?;
            root.draw(&Text::new(
                l.0.to_string(),
                (x + 36, y),
                font.clone().color(&BLACK),
            ))?;
            y += 22;
        }
        // The phases' shades under the first panel's lines, as in the run figure.
        if p == 0 {
            y += 6;
            for (name, c) in shades {
                let a = if name == "drive" { 0.08 } else { 0.16 };
                root.draw(&Rectangle::new(
                    [(x, y + 2), (x + 28, y + 14)],
                    over_white(*c, a).filled(),
                ))?;
                root.draw(&Text::new(
                    name.clone(),
                    (x + 36, y),
                    font.clone().color(&BLACK),
                ))?;
                y += 20;
            }
        }
    }
    Ok(())
}

/// The data the estimator figure plots, as CSV: `t_s` and one column per line, with its unit.
pub fn to_csv(t: &TraceTable) -> String {
    let v: Vec<Vec<f64>> = LINES.iter().map(|l| values(t, l.1)).collect();
    let headers: Vec<String> = LINES
        .iter()
        .map(|l| {
            let unit = if l.2 == 2 { "rad/s²" } else { "rad/s" };
            format!("{} [{unit}]", l.0)
        })
        .collect();
    crate::table::plotted_csv(t.col("t_s").unwrap_or(&[]), &headers, &v)
}

/// The title line.
pub fn title(summary: &serde_json::Value) -> String {
    format!(
        "{}: the controller's estimator against the plant (true) and its readings (measured)",
        summary["scenario"]["name"].as_str().unwrap_or("run"),
    )
}

/// The estimator figure as SVG text.
pub fn to_svg(t: &TraceTable, summary: &serde_json::Value) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, t, &title(summary))?;
    }
    Ok(svg)
}

/// The estimator figure as a PNG file.
pub fn to_png(
    t: &TraceTable,
    summary: &serde_json::Value,
    path: &std::path::Path,
) -> DrawResult<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw(&root, t, &title(summary))
}

/// The boxes of every text the figure draws (for the tests: no two may overlap).
pub fn text_boxes(
    t: &TraceTable,
    summary: &serde_json::Value,
) -> DrawResult<Vec<crate::layout::TextBox>> {
    crate::layout::boxes_of(SIZE, |root| draw(root, t, &title(summary)))
}
