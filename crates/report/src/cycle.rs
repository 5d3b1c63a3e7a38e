//! The cycle figure of a run with shift management: where and why each shift happened.
//!
//! Three panels over time, sharing the shifts as shaded spans (power shifts orange,
//! interrupted shifts blue), each labelled with its direction, kind and the manager's
//! decision:
//!
//! * speed: the vehicle speed and the driver's target \[m/s\] (left), the road grade \[%\]
//!   (right);
//! * drive torque: delivered and demanded \[kN·m\];
//! * gear: the gear whose clutch carries the drive.
//!
//! The spans come from `summary.json` (`cycle.shift_log`), the lines from `trace.csv`. The data
//! the figure plots is written beside it as `cycle.csv`.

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
    (
        "grade (right axis)",
        "grade_percent",
        1,
        RGBColor(140, 86, 75),
        1.0,
    ),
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
    let (title_area, body) = root.split_vertically(50);
    title_area.draw(&Text::new(
        title.to_string(),
        (20, 15),
        ("sans-serif", 20).into_font().color(&BLACK),
    ))?;
    let (charts, legend) = body.split_horizontally(SIZE.0 - 300);
    let h = (SIZE.1 - 50) as i32;
    let (speed_area, rest) = charts.split_vertically(h * 2 / 5);
    let (torque_area, gear_area) = rest.split_vertically(h * 2 / 5);
    let time = t.col("t_s").unwrap_or(&[]);
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0).max(1e-9),
    );
    let v: Vec<Vec<f64>> = LINES.iter().map(|l| values(t, l.1, l.4)).collect();
    let panel = |p: u8| {
        LINES
            .iter()
            .zip(&v)
            .filter(move |(l, _)| l.2 == p)
            .flat_map(|(_, x)| x.iter().copied())
    };
    let line = |i: usize| {
        time.iter()
            .copied()
            .zip(v[i].iter().copied())
            .filter(|p| p.1.is_finite())
            .collect::<Vec<_>>()
    };
    let color_of = |s: &ShiftSpan| {
        if s.kind == "power" {
            POWER
        } else {
            INTERRUPTED
        }
    };

    // Speed, with the grade on the right axis.
    let (lo, hi) = range(panel(0), 1.0);
    let hi = hi + 0.25 * (hi - lo);
    let (glo, ghi) = range(panel(1), 2.0);
    let mut c = ChartBuilder::on(&speed_area)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .caption("speed and grade", ("sans-serif", 18))
        .build_cartesian_2d(t0..t1, lo..hi)?
        .set_secondary_coord(t0..t1, glo..ghi);
    c.configure_mesh()
        .y_desc("speed [m/s]")
        .label_style(("sans-serif", 14))
        .draw()?;
    c.configure_secondary_axes()
        .y_desc("grade [%]")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, s) in shifts.iter().enumerate() {
        c.draw_series(std::iter::once(Rectangle::new(
            [(s.span_s.0, lo), (s.span_s.1, hi)],
            color_of(s).mix(0.25).filled(),
        )))?;
        let y = hi - (hi - lo) * (0.05 + 0.09 * (k % 2) as f64);
        c.draw_series(std::iter::once(Text::new(
            format!("{} {}", s.kind, s.direction),
            (s.span_s.0, y),
            ("sans-serif", 13).into_font().color(&BLACK),
        )))?;
    }
    for i in [0, 1] {
        c.draw_series(LineSeries::new(line(i), LINES[i].3.stroke_width(2)))?;
    }
    c.draw_secondary_series(LineSeries::new(line(2), LINES[2].3.stroke_width(1)))?;

    // Drive torque.
    let (lo, hi) = range(panel(2), 1.0);
    let mut c = ChartBuilder::on(&torque_area)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .caption("drive torque at the wheels", ("sans-serif", 18))
        .build_cartesian_2d(t0..t1, lo..hi)?;
    c.configure_mesh()
        .y_desc("torque [kN m]")
        .label_style(("sans-serif", 14))
        .draw()?;
    for s in shifts {
        c.draw_series(std::iter::once(Rectangle::new(
            [(s.span_s.0, lo), (s.span_s.1, hi)],
            color_of(s).mix(0.25).filled(),
        )))?;
    }
    for i in [4, 3] {
        c.draw_series(LineSeries::new(line(i), LINES[i].3.stroke_width(2)))?;
    }

    // Gear, with each shift's reason.
    let mut c = ChartBuilder::on(&gear_area)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .caption("gear, and why each shift", ("sans-serif", 18))
        .build_cartesian_2d(t0..t1, 0.5f64..3.2f64)?;
    c.configure_mesh()
        .x_desc("time [s]")
        .y_desc("gear")
        .y_labels(3)
        .y_label_formatter(&|g| format!("{g:.0}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, s) in shifts.iter().enumerate() {
        c.draw_series(std::iter::once(Rectangle::new(
            [(s.span_s.0, 0.5), (s.span_s.1, 3.2)],
            color_of(s).mix(0.25).filled(),
        )))?;
        c.draw_series(std::iter::once(Text::new(
            s.why.clone(),
            (s.span_s.0, 2.95 - 0.3 * (k % 2) as f64),
            ("sans-serif", 12).into_font().color(&BLACK),
        )))?;
    }
    c.draw_series(LineSeries::new(line(5), LINES[5].3.stroke_width(2)))?;

    // Legend.
    let entry = |row: i32, color: RGBColor, name: &str, width: u32| -> DrawResult<()> {
        let y = 40 + 26 * row;
        legend.draw(&PathElement::new(
            vec![(10, y), (40, y)],
            color.stroke_width(width),
        ))?;
        legend.draw(&Text::new(
            name.to_string(),
            (48, y - 9),
            ("sans-serif", 17).into_font().color(&BLACK),
        ))?;
        Ok(())
    };
    for (row, l) in LINES.iter().enumerate() {
        entry(row as i32, l.3, l.0, 3)?;
    }
    entry(
        LINES.len() as i32,
        over_white(POWER, 0.25),
        "power shift",
        12,
    )?;
    entry(
        LINES.len() as i32 + 1,
        over_white(INTERRUPTED, 0.25),
        "interrupted shift",
        12,
    )?;
    root.present()?;
    Ok(())
}

/// A band's colour at opacity `a` over white, for the legend's swatch.
fn over_white(c: RGBColor, a: f64) -> RGBColor {
    let mix = |x: u8| (f64::from(x) * a + 255.0 * (1.0 - a)).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// The data the cycle figure plots, as CSV: `t_s` and one column per line, with its unit.
pub fn to_csv(t: &TraceTable) -> String {
    let time = t.col("t_s").unwrap_or(&[]);
    let v: Vec<Vec<f64>> = LINES.iter().map(|l| values(t, l.1, l.4)).collect();
    let mut out = String::from("t_s");
    for l in &LINES {
        let unit = match l.2 {
            0 => "m/s",
            1 => "%",
            2 => "kN m",
            _ => "-",
        };
        out.push_str(&format!(
            ",{} [{unit}]",
            l.0.trim_end_matches(" (right axis)")
        ));
    }
    out.push('\n');
    for (i, ti) in time.iter().enumerate() {
        out.push_str(&powershift_sim::recorder::fmt_f64(*ti));
        for x in &v {
            out.push(',');
            let y = x.get(i).copied().unwrap_or(f64::NAN);
            if y.is_finite() {
                out.push_str(&powershift_sim::recorder::fmt_f64(y));
            }
        }
        out.push('\n');
    }
    out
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
