//! The run figure, laid out like the paper's figure pairs ("Simulation results illustrating
//! the control strategy..." and "Control variables during..."):
//!
//! * top panel, torques: motor torque, both clutch torques and capacities on the left axis
//!   \[N·m\]; the drive-torque demand and the actual drive torque at the wheels on the right axis
//!   \[kN·m\];
//! * bottom panel, speeds: `w_m`, the output speed of each clutch `R_k w_v`, both slips
//!   \[rad/s\];
//! * over both: the controller's phases as shaded, labelled bands, and lock-up and break-away
//!   events as vertical lines;
//! * a title line with the scenario, the controller and the key shift metrics.
//!
//! The legends sit in their own column to the right of the panels, so they never hide data.
//! Text is drawn with the DejaVu Sans font embedded in the binary ([`crate::font`]): no system
//! font or fontconfig is needed. The figure plots the run's `trace.csv` columns named in
//! [`SERIES`] and nothing else, and, for a compliant driveline's trace, [`SHAFT_SERIES`]: the
//! torque the shaft delivers to the wheels, beside the drive torque.

use crate::table::TraceTable;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Width of the figure \[px\].
pub const WIDTH: u32 = 1600;
/// Height of the figure \[px\].
pub const HEIGHT: u32 = 1000;

/// One plotted signal: legend name, and how it is computed from the trace.
#[derive(Debug, Clone, Copy)]
pub struct Series {
    /// Legend name.
    pub name: &'static str,
    /// Panel: 0 torques (left axis), 1 wheel torques (right axis), 2 speeds.
    pub panel: u8,
    /// The trace column, or the product `column × ratio of gear k` for clutch output speeds.
    pub column: &'static str,
    /// For a clutch output speed: the gear (1 or 2) whose total ratio multiplies `omega_v`.
    pub gear: u8,
    /// Colour.
    pub color: RGBColor,
}

/// Every series of the figure, in legend order. Each has its own colour, so that a reader (and
/// the tests) can tell every line apart.
pub const SERIES: [Series; 13] = [
    Series {
        name: "motor torque T_m",
        panel: 0,
        column: "motor_torque_nm",
        gear: 0,
        color: RGBColor(0, 0, 0),
    },
    Series {
        name: "clutch 1 torque T_c1",
        panel: 0,
        column: "clutch1_torque_nm",
        gear: 0,
        color: RGBColor(31, 119, 180),
    },
    Series {
        name: "clutch 2 torque T_c2",
        panel: 0,
        column: "clutch2_torque_nm",
        gear: 0,
        color: RGBColor(214, 39, 40),
    },
    Series {
        name: "clutch 1 capacity c_1",
        panel: 0,
        column: "clutch1_capacity_nm",
        gear: 0,
        color: RGBColor(140, 190, 230),
    },
    Series {
        name: "clutch 2 capacity c_2",
        panel: 0,
        column: "clutch2_capacity_nm",
        gear: 0,
        color: RGBColor(240, 150, 150),
    },
    Series {
        name: "drive torque demand T_d*",
        panel: 1,
        column: "drive_torque_demand_nm",
        gear: 0,
        color: RGBColor(255, 127, 14),
    },
    Series {
        name: "drive torque T_d",
        panel: 1,
        column: "drive_torque_nm",
        gear: 0,
        color: RGBColor(44, 160, 44),
    },
    Series {
        name: "motor speed w_m",
        panel: 2,
        column: "omega_m_rad_s",
        gear: 0,
        color: RGBColor(70, 70, 70),
    },
    Series {
        name: "clutch 1 output R_1 w_v",
        panel: 2,
        column: "omega_v_rad_s",
        gear: 1,
        color: RGBColor(0, 70, 150),
    },
    Series {
        name: "clutch 2 output R_2 w_v",
        panel: 2,
        column: "omega_v_rad_s",
        gear: 2,
        color: RGBColor(160, 20, 30),
    },
    Series {
        name: "slip s_1",
        panel: 2,
        column: "slip1_rad_s",
        gear: 0,
        color: RGBColor(23, 190, 207),
    },
    Series {
        name: "slip s_2",
        panel: 2,
        column: "slip2_rad_s",
        gear: 0,
        color: RGBColor(227, 119, 194),
    },
    Series {
        name: "zero",
        panel: 2,
        column: "",
        gear: 0,
        color: RGBColor(160, 160, 160),
    },
];

/// The compliant driveline's shaft torque at the wheels (right axis), drawn when the trace has
/// its column (`shaft_torque_nm`, compliant runs only).
pub const SHAFT_SERIES: Series = Series {
    name: "shaft torque T_s",
    panel: 1,
    column: "shaft_torque_nm",
    gear: 0,
    color: RGBColor(148, 103, 189),
};

/// The series the trace `t` has data for: [`SERIES`], and [`SHAFT_SERIES`] when it has the
/// shaft's column.
fn shaft_series(t: &TraceTable) -> Option<&'static Series> {
    t.col(SHAFT_SERIES.column).map(|_| &SHAFT_SERIES)
}

/// What the figure needs besides the trace.
#[derive(Debug, Clone, Default)]
pub struct FigureInfo {
    /// Title line.
    pub title: String,
    /// Total ratios `R_1, R_2`.
    pub ratio: [f64; 2],
    /// Events to mark: time and label (`lock-up clutch 2`, ...).
    pub events: Vec<(f64, String)>,
}

impl FigureInfo {
    /// The figure information from a run's `summary.json`.
    pub fn from_summary(summary: &serde_json::Value) -> Self {
        let sc = &summary["scenario"];
        let m = &sc["machine"];
        let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
        let i_f = num(&m["i_final"]);
        let mut title = format!(
            "{}: controller {} at {} ms",
            sc["name"].as_str().unwrap_or("run"),
            sc["controller"]["kind"].as_str().unwrap_or("?"),
            num(&sc["controller"]["period_s"]) * 1e3
        );
        let sh = &summary["shift"];
        if sh.is_object() {
            if sh["completed"].as_bool() == Some(true) {
                title.push_str(&format!(
                    "; {} {}->{}: duration {:.3} s, tracking RMS {:.2} %, lock-up step {:.0} N m",
                    sh["direction"].as_str().unwrap_or(""),
                    sh["from_gear"],
                    sh["to_gear"],
                    num(&sh["shift_duration_s"]),
                    100.0 * num(&sh["tracking_rms_rel"]),
                    num(&sh["lockup_torque_step_nm"])
                ));
            } else {
                title.push_str(&format!(
                    "; {} {}->{} NOT completed: {}",
                    sh["direction"].as_str().unwrap_or(""),
                    sh["from_gear"],
                    sh["to_gear"],
                    sh["incomplete_reason"].as_str().unwrap_or("")
                ));
            }
        }
        let mut events: Vec<(f64, String)> = summary["events"]
            .as_array()
            .map(|evs| {
                evs.iter()
                    .filter(|e| matches!(e["change"].as_str(), Some("lock-up" | "break-away")))
                    .map(|e| {
                        let contact = e["contact"]
                            .as_str()
                            .unwrap_or("")
                            .replace("clutch", "clutch ");
                        (
                            num(&e["t_s"]),
                            format!("{} {}", e["change"].as_str().unwrap_or(""), contact),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        if sh.is_object() {
            events.insert(0, (num(&sh["shift_start_s"]), "shift request".to_string()));
        }
        Self {
            title,
            ratio: [num(&m["i_1"]) * i_f, num(&m["i_2"]) * i_f],
            events,
        }
    }
}

/// Values of series `s` in the trace.
pub fn series_values(t: &TraceTable, s: &Series, info: &FigureInfo) -> Vec<f64> {
    if s.column.is_empty() {
        return vec![0.0; t.len()];
    }
    let col = t.col(s.column).unwrap_or(&[]);
    match (s.gear, s.panel) {
        (1 | 2, _) => col
            .iter()
            .map(|w| w * info.ratio[s.gear as usize - 1])
            .collect(),
        (_, 1) => col.iter().map(|v| v / 1e3).collect(),
        _ => col.to_vec(),
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-6 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Phase bands: (start, end, name).
pub fn phase_bands(t: &TraceTable) -> Vec<(f64, f64, String)> {
    let time = t.col("t_s").unwrap_or(&[]);
    let mut out: Vec<(f64, f64, String)> = Vec::new();
    for (i, p) in t.phase.iter().enumerate() {
        let ti = time.get(i).copied().unwrap_or(0.0);
        match out.last_mut() {
            Some(last) if &last.2 == p => last.1 = ti,
            _ => {
                if let Some(last) = out.last_mut() {
                    last.1 = ti;
                }
                out.push((ti, ti, p.clone()));
            }
        }
    }
    out
}

/// Shade of a phase band: a fixed colour per phase name, so that the same phase looks the same
/// wherever it comes.
fn band_color(name: &str) -> RGBAColor {
    const C: [(u8, u8, u8); 7] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (148, 103, 189),
        (140, 86, 75),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let h = name
        .bytes()
        .fold(7u32, |h, b| h.wrapping_mul(31).wrapping_add(b as u32));
    let (r, g, b) = if name == "drive" {
        (128, 128, 128)
    } else {
        C[h as usize % C.len()]
    };
    RGBColor(r, g, b).mix(0.10)
}

/// Colour of the vertical line of an event (none is used by a series).
fn event_color(label: &str) -> RGBColor {
    if label.starts_with("lock-up") {
        RGBColor(120, 0, 160)
    } else if label.starts_with("break-away") {
        RGBColor(160, 90, 0)
    } else {
        RGBColor(90, 90, 90)
    }
}

/// The right axis: the wheel torques with a quarter of the span of headroom above them (for
/// the phase labels), and at least 10 % of the torque itself as span, so that a steady torque
/// is not magnified into noise.
fn wheel_range(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let (lo, hi) = range(values.clone());
    let scale = values
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let span = (hi - lo).max(0.1 * scale).max(1e-6);
    let mid = 0.5 * (lo + hi);
    (mid - 0.6 * span, mid + 0.5 * span + 0.35 * span)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Draws the figure onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    info: &FigureInfo,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(50);
    title_area.draw(&Text::new(
        info.title.clone(),
        (20, 15),
        ("sans-serif", 20).into_font().color(&BLACK),
    ))?;
    let (charts, legend) = body.split_horizontally(WIDTH - 330);
    let (top, bottom) = charts.split_vertically((HEIGHT - 50) / 2);
    let time = t.col("t_s").unwrap_or(&[]);
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0).max(1e-9),
    );
    let values: Vec<Vec<f64>> = SERIES.iter().map(|s| series_values(t, s, info)).collect();
    let panel_values = |p: u8| {
        SERIES
            .iter()
            .zip(&values)
            .filter(move |(s, _)| s.panel == p)
            .flat_map(|(_, v)| v.iter().copied())
    };
    let bands = phase_bands(t);

    // Top: torques, with the wheel torques on the right axis, in the upper part of the panel
    // so that they stay clear of the clutch capacities at their clamp.
    let (lo0, hi0) = {
        let (lo, hi) = range(panel_values(0));
        (lo, hi + 0.35 * (hi - lo))
    };
    let shaft = shaft_series(t).map(|s| (s, series_values(t, s, info)));
    let (lo1, hi1) = wheel_range(
        panel_values(1)
            .chain(shaft.iter().flat_map(|(_, v)| v.iter().copied()))
            .collect::<Vec<_>>()
            .into_iter(),
    );
    let mut c = ChartBuilder::on(&top)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .right_y_label_area_size(85)
        .caption("torques", ("sans-serif", 18))
        .build_cartesian_2d(t0..t1, lo0..hi0)?
        .set_secondary_coord(t0..t1, lo1..hi1);
    c.configure_mesh()
        .x_desc("time [s]")
        .y_desc("motor and clutch torque [N m]")
        .label_style(("sans-serif", 14))
        .draw()?;
    c.configure_secondary_axes()
        .y_desc("drive torque at the wheels [kN m]")
        .y_label_formatter(&|v| format!("{v:.2}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (i, (a, b, name)) in bands.iter().enumerate() {
        c.draw_series(std::iter::once(Rectangle::new(
            [(*a, lo0), (*b, hi0)],
            band_color(name).filled(),
        )))?;
        // Labels in three staggered rows in the headroom above the data.
        let y = hi0 - (hi0 - lo0) * (0.035 + 0.06 * (i % 3) as f64);
        c.draw_series(std::iter::once(Text::new(
            name.clone(),
            (*a, y),
            ("sans-serif", 13).into_font().color(&BLACK.mix(0.8)),
        )))?;
    }
    // The demand is drawn after the drive torque, thinner, so that both stay visible.
    for (s, v) in SERIES
        .iter()
        .zip(&values)
        .filter(|(s, _)| s.panel < 2)
        .rev()
    {
        let pts = time
            .iter()
            .copied()
            .zip(v.iter().copied())
            .filter(|p| p.1.is_finite());
        let width = if s.column == "drive_torque_demand_nm" {
            1
        } else {
            2
        };
        if s.panel == 0 {
            c.draw_series(LineSeries::new(pts, s.color.stroke_width(width)))?;
        } else {
            c.draw_secondary_series(LineSeries::new(pts, s.color.stroke_width(width)))?;
        }
    }
    if let Some((s, v)) = &shaft {
        let pts = time
            .iter()
            .copied()
            .zip(v.iter().copied())
            .filter(|p| p.1.is_finite());
        c.draw_secondary_series(LineSeries::new(pts, s.color.stroke_width(2)))?;
    }
    for (k, (te, label)) in info.events.iter().enumerate() {
        let color = event_color(label);
        c.draw_series(std::iter::once(PathElement::new(
            vec![(*te, lo0), (*te, hi0)],
            color.stroke_width(1),
        )))?;
        let y = lo0 + (0.03 + 0.06 * (k % 3) as f64) * (hi0 - lo0);
        c.draw_series(std::iter::once(Text::new(
            format!(" {label}"),
            (*te, y),
            ("sans-serif", 13).into_font().color(&color),
        )))?;
    }

    // Bottom: speeds.
    let (lo2, hi2) = range(panel_values(2));
    let mut c2 = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .right_y_label_area_size(85)
        .caption("speeds", ("sans-serif", 18))
        .build_cartesian_2d(t0..t1, lo2..hi2)?;
    c2.configure_mesh()
        .x_desc("time [s]")
        .y_desc("speed and slip [rad/s]")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (a, b, name) in &bands {
        c2.draw_series(std::iter::once(Rectangle::new(
            [(*a, lo2), (*b, hi2)],
            band_color(name).filled(),
        )))?;
    }
    for (s, v) in SERIES.iter().zip(&values).filter(|(s, _)| s.panel == 2) {
        let pts = time
            .iter()
            .copied()
            .zip(v.iter().copied())
            .filter(|p| p.1.is_finite());
        let width = if s.column.is_empty() { 1 } else { 2 };
        c2.draw_series(LineSeries::new(pts, s.color.stroke_width(width)))?;
    }
    for (te, label) in &info.events {
        c2.draw_series(std::iter::once(PathElement::new(
            vec![(*te, lo2), (*te, hi2)],
            event_color(label).stroke_width(1),
        )))?;
    }

    // Legends, in their own column beside each panel.
    let (leg_top, leg_bottom) = legend.split_vertically((HEIGHT - 50) / 2);
    let entry =
        |area: &DrawingArea<DB, Shift>, row: i32, color: RGBColor, name: &str| -> DrawResult<()> {
            let y = 40 + 24 * row;
            area.draw(&PathElement::new(
                vec![(10, y), (40, y)],
                color.stroke_width(3),
            ))?;
            area.draw(&Text::new(
                name.to_string(),
                (48, y - 9),
                ("sans-serif", 17).into_font().color(&BLACK),
            ))?;
            Ok(())
        };
    let mut row = 0;
    for s in SERIES.iter().filter(|s| s.panel < 2) {
        let name = if s.panel == 1 {
            format!("{} (right axis)", s.name)
        } else {
            s.name.to_string()
        };
        entry(&leg_top, row, s.color, &name)?;
        row += 1;
    }
    if let Some(s) = shaft_series(t) {
        entry(&leg_top, row, s.color, &format!("{} (right axis)", s.name))?;
        row += 1;
    }
    for (label, color) in [
        ("shift request", event_color("")),
        ("lock-up", event_color("lock-up")),
        ("break-away", event_color("break-away")),
    ] {
        entry(&leg_top, row, color, label)?;
        row += 1;
    }
    leg_top.draw(&Text::new(
        "bands: controller phases",
        (10, 40 + 24 * row - 8),
        ("sans-serif", 14).into_font().color(&BLACK.mix(0.7)),
    ))?;
    for (row, s) in SERIES.iter().filter(|s| s.panel == 2).enumerate() {
        entry(&leg_bottom, row as i32, s.color, s.name)?;
    }
    root.present()?;
    Ok(())
}

/// The data the figure plots, as CSV: `t_s`, then one column per series, named after its
/// legend with its unit. It is written beside the figure as `plot.csv`.
pub fn to_csv(t: &TraceTable, info: &FigureInfo) -> String {
    let time = t.col("t_s").unwrap_or(&[]);
    let plotted: Vec<&Series> = SERIES.iter().chain(shaft_series(t)).collect();
    let values: Vec<Vec<f64>> = plotted.iter().map(|s| series_values(t, s, info)).collect();
    let mut out = String::from("t_s");
    for s in plotted.iter().filter(|s| !s.column.is_empty()) {
        let unit = match s.panel {
            0 => "N m",
            1 => "kN m",
            _ => "rad/s",
        };
        out.push_str(&format!(",{} [{unit}]", s.name));
    }
    out.push('\n');
    for (i, ti) in time.iter().enumerate() {
        out.push_str(&powershift_sim::recorder::fmt_f64(*ti));
        for (s, v) in plotted
            .iter()
            .zip(&values)
            .filter(|(s, _)| !s.column.is_empty())
        {
            let _ = s;
            out.push(',');
            out.push_str(&powershift_sim::recorder::fmt_f64(
                v.get(i).copied().unwrap_or(f64::NAN),
            ));
        }
        out.push('\n');
    }
    out
}

/// Writes the figure as SVG text.
pub fn to_svg(t: &TraceTable, info: &FigureInfo) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, t, info)?;
    }
    Ok(svg)
}

/// Writes the figure as a PNG file.
pub fn to_png(t: &TraceTable, info: &FigureInfo, path: &std::path::Path) -> DrawResult<()> {
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    draw(&root, t, info)
}
