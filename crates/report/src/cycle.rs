//! The cycle figure of a run with shift management: where and why each shift happened.
//!
//! Four panels over time, sharing the shifts as shaded spans (power shifts orange,
//! interrupted shifts blue): the vehicle speed and the driver's target \[m/s\], the road
//! grade \[%\], the drive torque delivered and demanded \[kN·m\], and the gear whose clutch
//! carries the drive. Above them, each shift's label, its kind and direction, and when there
//! is room the manager's decision and the kind's reason, placed in rows where it meets no
//! other (a label with no room is shortened, then left out; `summary.json`'s
//! `cycle.shift_log` and the HTML report list every shift). An injected fault is a red strip
//! at the foot of each panel.
//!
//! The spans come from `summary.json` (`cycle.shift_log`), the lines from the run's
//! [`TraceTable`]. The data the figure plots is written beside it as `cycle.csv`.

use crate::figure::{FAULT_COLOR, LABEL_ROW_H, LABEL_ROWS, over_white, panel};
use crate::layout::{Rows, text_size};
use crate::table::TraceTable;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Name of the SVG cycle figure in a run folder.
pub const SVG_FILE: &str = "cycle.svg";
/// Name of the PNG cycle figure.
pub const PNG_FILE: &str = "cycle.png";
/// Name of the CSV of the data the cycle figure plots.
pub const CSV_FILE: &str = "cycle.csv";

/// Width and height \[px\].
pub const SIZE: (u32, u32) = (1600, 1000);
const LEGEND_X: i32 = 1270;

/// One shift of the log, as the figure marks it.
#[derive(Debug, Clone, PartialEq)]
pub struct ShiftSpan {
    /// Start and end \[s\].
    pub span_s: (f64, f64),
    /// `upshift`, `downshift` or `aborted`.
    pub direction: String,
    /// `power` or `interrupted`.
    pub kind: String,
    /// The manager's decision and the kind's reason.
    pub why: String,
}

/// The figure's lines: (name, trace column, panel, colour, scale).
const LINES: [(&str, &str, u8, RGBColor, f64); 6] = [
    (
        "vehicle speed",
        "vehicle_speed_m_s",
        0,
        RGBColor(0, 0, 0),
        1.0,
    ),
    (
        "target speed",
        "target_speed_m_s",
        0,
        RGBColor(255, 127, 14),
        1.0,
    ),
    ("grade", "grade_percent", 1, RGBColor(140, 86, 75), 1.0),
    (
        "drive torque T_d",
        "drive_torque_nm",
        2,
        RGBColor(44, 160, 44),
        1e-3,
    ),
    (
        "demand T_d*",
        "drive_torque_demand_nm",
        2,
        RGBColor(214, 39, 40),
        1e-3,
    ),
    ("gear", "gear", 3, RGBColor(31, 119, 180), 1.0),
];

/// The trace columns the figure plots, the time first.
pub fn columns() -> Vec<&'static str> {
    std::iter::once("t_s")
        .chain(LINES.iter().map(|l| l.1))
        .collect()
}

const POWER: RGBColor = RGBColor(255, 160, 60);
const INTERRUPTED: RGBColor = RGBColor(80, 140, 230);

/// The shifts of a run's `summary.json`; empty without shift management.
pub fn spans(summary: &serde_json::Value) -> Vec<ShiftSpan> {
    let s = |v: &serde_json::Value| v.as_str().unwrap_or("").to_string();
    summary["cycle"]["shift_log"]
        .as_array()
        .map(|log| {
            log.iter()
                .map(|r| ShiftSpan {
                    span_s: (
                        r["start_s"].as_f64().unwrap_or(0.0),
                        r["end_s"].as_f64().unwrap_or(0.0),
                    ),
                    direction: s(&r["direction"]),
                    kind: s(&r["kind"]),
                    why: format!("{}, {}", s(&r["decision"]), s(&r["kind_reason"])),
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Whether a run has a cycle to draw.
pub fn has_cycle(summary: &serde_json::Value) -> bool {
    summary["cycle"].is_object()
}

fn values(t: &TraceTable, column: &str, scale: f64) -> Vec<f64> {
    t.col(column)
        .map(|c| c.iter().map(|v| v * scale).collect())
        .unwrap_or_else(|| vec![f64::NAN; t.len()])
}

fn range(vs: impl Iterator<Item = f64>, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vs.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (mid - 0.56 * span, mid + 0.56 * span)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

const TITLE_H: i32 = 40;
const PANELS_TOP: i32 = TITLE_H + LABEL_ROW_H * LABEL_ROWS as i32 + 6;
/// Heights of the speed, grade, drive-torque and gear panels \[px\] (the last takes the rest).
const HEIGHTS: [i32; 3] = [270, 150, 270];

/// Draws the cycle figure onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    title: &str,
    shifts: &[ShiftSpan],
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
    let v: Vec<Vec<f64>> = LINES.iter().map(|l| values(t, l.1, l.4)).collect();
    let panel_values = |p: u8| {
        LINES
            .iter()
            .zip(&v)
            .filter(move |(l, _)| l.2 == p)
            .flat_map(|(_, x)| x.iter().copied())
    };
    let color_of = |s: &ShiftSpan| {
        if s.kind == "power" {
            POWER
        } else {
            INTERRUPTED
        }
    };
    let mut tops = Vec::new();
    let mut top = PANELS_TOP;
    let mut plot_x = (0, LEGEND_X);
    for p in 0..4u8 {
        let h = HEIGHTS
            .get(p as usize)
            .copied()
            .unwrap_or(SIZE.1 as i32 - top);
        let area = root.clone().shrink((0, top), (LEGEND_X as u32, h as u32));
        top += h;
        let ((lo, hi), desc) = match p {
            0 => (range(panel_values(0), 1.0), "speed [m/s]"),
            1 => (range(panel_values(1), 2.0), "grade [%]"),
            2 => (range(panel_values(2), 1.0), "drive torque [kN m]"),
            _ => ((0.6, 2.4), "gear"),
        };
        let gear_ticks = vec![(1.0, "1".to_string()), (2.0, "2".to_string())];
        let mut c = panel(
            &area,
            (t0, t1),
            (lo, hi),
            desc,
            (p == 3).then_some("time [s]"),
            (p == 3).then_some(gear_ticks),
        )?;
        let (xr, yr) = c.plotting_area().get_pixel_range();
        plot_x = (xr.start, xr.end);
        tops.push(yr.start);
        for s in shifts {
            c.draw_series(std::iter::once(Rectangle::new(
                [(s.span_s.0, lo), (s.span_s.1, hi)],
                color_of(s).mix(0.25).filled(),
            )))?;
        }
        let strip = (hi - lo) * 8.0 / (yr.end - yr.start).max(1) as f64;
        for f in &t.faults {
            c.draw_series(std::iter::once(Rectangle::new(
                [(f.start_s, lo), (f.end_s, lo + strip)],
                FAULT_COLOR.mix(0.55).filled(),
            )))?;
        }
        // The demand under the delivered torque, so that a gap in traction shows.
        let order: &[usize] = match p {
            0 => &[1, 0],
            1 => &[2],
            2 => &[4, 3],
            _ => &[5],
        };
        for &i in order {
            let pts: Vec<(f64, f64)> = time
                .iter()
                .copied()
                .zip(v[i].iter().copied())
                .filter(|q| q.1.is_finite())
                .collect();
            crate::figure::draw_line(&mut c, &pts, LINES[i].3.stroke_width(2))?;
        }
    }
    labels(root, t, shifts, plot_x, (t0, t1))?;
    legend(root, t, &tops)?;
    root.present()?;
    Ok(())
}

/// Each shift's label above the panels: kind, direction and why; or kind and direction; or
/// nothing, whichever fits first.
fn labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    shifts: &[ShiftSpan],
    plot_x: (i32, i32),
    (t0, t1): (f64, f64),
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let px = |ts: f64| {
        plot_x.0 + ((ts - t0) / (t1 - t0) * f64::from(plot_x.1 - plot_x.0)).round() as i32
    };
    let mut rows = Rows::new(plot_x.0, plot_x.1, TITLE_H, LABEL_ROW_H, LABEL_ROWS);
    let style: TextStyle = ("sans-serif", 13).into_font().into();
    for f in &t.faults {
        let text = format!("injected fault: {}", f.name);
        let (w, _) = text_size(&text, &style);
        let x = px(f.start_s);
        if let Some((x, y)) = rows.place(x, x.min(px(f.end_s) - w), w, 3) {
            root.draw(&Text::new(
                text,
                (x, y + 1),
                style.clone().color(&FAULT_COLOR),
            ))?;
        }
    }
    // A label starts where its shift does; at the right edge it may move left, as long as it
    // still spans the shift's end.
    for s in shifts {
        let (x, end) = (px(s.span_s.0), px(s.span_s.1));
        for text in [
            format!("{} {}: {}", s.kind, s.direction, s.why),
            format!("{} {}", s.kind, s.direction),
        ] {
            let (w, _) = text_size(&text, &style);
            if let Some((x, y)) = rows.place(x, x.min(end - w), w, 3) {
                root.draw(&Text::new(text, (x, y + 1), style.clone().color(&BLACK)))?;
                break;
            }
        }
    }
    Ok(())
}

/// The legend column: beside each panel its lines; under the speed the shifts' shades and an
/// injected fault.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    tops: &[i32],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 15).into_font();
    let x = LEGEND_X + 10;
    let entry = |y: i32, color: RGBColor, name: &str, width: u32| -> DrawResult<()> {
        root.draw(&PathElement::new(
            vec![(x, y + 8), (x + 28, y + 8)],
            color.stroke_width(width),
        ))?;
        root.draw(&Text::new(
            name.to_string(),
            (x + 36, y),
            font.clone().color(&BLACK),
        ))?;
        Ok(())
    };
    for (p, top) in tops.iter().enumerate() {
        let mut y = *top;
        for l in LINES.iter().filter(|l| l.2 as usize == p) {
            entry(y, l.3, l.0, 3)?;
            y += 22;
        }
        if p == 0 {
            y += 6;
            entry(y, over_white(POWER, 0.25), "power shift", 12)?;
            entry(
                y + 22,
                over_white(INTERRUPTED, 0.25),
                "interrupted shift",
                12,
            )?;
            if !t.faults.is_empty() {
                entry(y + 44, over_white(FAULT_COLOR, 0.55), "injected fault", 8)?;
            }
        }
    }
    Ok(())
}

/// The data the cycle figure plots, as CSV: `t_s` and one column per line, with its unit.
pub fn to_csv(t: &TraceTable) -> String {
    let v: Vec<Vec<f64>> = LINES.iter().map(|l| values(t, l.1, l.4)).collect();
    let headers: Vec<String> = LINES
        .iter()
        .map(|l| {
            let unit = match l.2 {
                0 => "m/s",
                1 => "%",
                2 => "kN m",
                _ => "-",
            };
            format!("{} [{unit}]", l.0)
        })
        .collect();
    crate::table::plotted_csv(t.col("t_s").unwrap_or(&[]), &headers, &v)
}

/// The title line: the scenario and the shift counts.
pub fn title(summary: &serde_json::Value) -> String {
    let c = &summary["cycle"]["shifts"];
    let n = |k: &str| c[k].as_u64().unwrap_or(0);
    format!(
        "{}: {} shifts (power up {}, down {}; interrupted up {}, down {}), traction interrupted {:.2} s",
        summary["scenario"]["name"].as_str().unwrap_or("run"),
        n("total"),
        n("power_upshifts"),
        n("power_downshifts"),
        n("interrupted_upshifts"),
        n("interrupted_downshifts"),
        summary["cycle"]["traction_interruption_s"]
            .as_f64()
            .unwrap_or(0.0)
    )
}

/// The cycle figure as SVG text.
pub fn to_svg(t: &TraceTable, summary: &serde_json::Value) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, t, &title(summary), &spans(summary))?;
    }
    Ok(svg)
}

/// The cycle figure as a PNG file.
pub fn to_png(
    t: &TraceTable,
    summary: &serde_json::Value,
    path: &std::path::Path,
) -> DrawResult<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw(&root, t, &title(summary), &spans(summary))
}

/// The boxes of every text the figure draws (for the tests: no two may overlap).
pub fn text_boxes(
    t: &TraceTable,
    summary: &serde_json::Value,
) -> DrawResult<Vec<crate::layout::TextBox>> {
    crate::layout::boxes_of(SIZE, |root| draw(root, t, &title(summary), &spans(summary)))
}
