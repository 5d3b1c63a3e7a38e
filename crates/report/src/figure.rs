//! The run figure, after the paper's figure pairs ("Simulation results illustrating the
//! control strategy..." and "Control variables during..."), in three panels over one time
//! axis:
//!
//! * the drive torque at the wheels and its demand \[kN·m\];
//! * the motor torque, both clutch torques and capacities \[N·m\];
//! * the speeds: `w_m`, the output speed of each clutch `R_k w_v`, both slips \[rad/s\].
//!
//! Over all three: the controller's phases as shaded bands, an injected fault as a red strip
//! along the foot of each panel, and lock-up, break-away and the shift request as vertical
//! lines. Their labels sit in rows above the panels, each where it meets no other label (see
//! [`crate::layout::Rows`]); a label with no room is left out, and the legend still names
//! every phase by its shade. The legends sit in their own column to the right, so they never
//! hide data. Ticks are round numbers with only the decimals their step needs.
//!
//! The figure plots the [`TraceTable`] of the run (a long run thinned to each pixel column's
//! extremes, [`crate::table`]) and nothing else; [`to_csv`] writes exactly those points. For
//! a compliant driveline's trace the drive-torque panel also draws [`SHAFT_SERIES`], the
//! torque the shaft delivers to the wheels. Text is drawn with the DejaVu Sans font embedded
//! in the binary ([`crate::font`]).

use crate::layout::{Rows, TickAxis, text_size, ticks};
use crate::table::{Band, TraceTable};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Width of the figure \[px\].
pub const WIDTH: u32 = 1600;
/// Height of the figure \[px\].
pub const HEIGHT: u32 = 1000;
/// Left edge of the legend column \[px\]: the panels are left of it.
pub const LEGEND_X: i32 = 1270;

/// One plotted signal: legend name, and how it is computed from the trace.
#[derive(Debug, Clone, Copy)]
pub struct Series {
    /// Legend name.
    pub name: &'static str,
    /// Panel: 0 torques, 1 drive torques at the wheels, 2 speeds.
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

/// The compliant driveline's shaft torque at the wheels (drive-torque panel), drawn when the
/// trace has numbers in its column (`shaft_torque_nm`, empty for a rigid driveline).
pub const SHAFT_SERIES: Series = Series {
    name: "shaft torque T_s",
    panel: 1,
    column: "shaft_torque_nm",
    gear: 0,
    color: RGBColor(148, 103, 189),
};

/// The series the figure of `t` draws: [`SERIES`], and [`SHAFT_SERIES`] when the trace has
/// the shaft's numbers.
pub fn plotted(t: &TraceTable) -> Vec<&'static Series> {
    let shaft = t
        .col(SHAFT_SERIES.column)
        .is_some_and(|v| v.iter().any(|x| x.is_finite()));
    SERIES
        .iter()
        .chain(shaft.then_some(&SHAFT_SERIES))
        .collect()
}

/// The trace columns the figure plots, the time first.
pub fn columns() -> Vec<&'static str> {
    let mut out = vec!["t_s"];
    for s in SERIES
        .iter()
        .chain([&SHAFT_SERIES])
        .filter(|s| !s.column.is_empty())
    {
        if !out.contains(&s.column) {
            out.push(s.column);
        }
    }
    out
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

/// A fault of a resolved scenario's `faults` list in words: its kind, its settings and when
/// it acts (`sensor-dropout (sensor motor, reading zero) from 1 s to the end`).
pub fn fault_text(f: &serde_json::Value) -> String {
    let mut settings = Vec::new();
    if let Some(m) = f.as_object() {
        for (k, v) in m {
            if matches!(k.as_str(), "kind" | "start_s" | "end_s") || v.is_null() {
                continue;
            }
            let v = v.as_str().map_or_else(|| v.to_string(), str::to_string);
            settings.push(format!("{k} {v}"));
        }
    }
    let until = f["end_s"]
        .as_f64()
        .map_or("the end".to_string(), |e| format!("{e} s"));
    format!(
        "{}{} from {} s to {until}",
        f["kind"].as_str().unwrap_or("fault"),
        if settings.is_empty() {
            String::new()
        } else {
            format!(" ({})", settings.join(", "))
        },
        f["start_s"].as_f64().unwrap_or(0.0)
    )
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
        if let Some(faults) = sc["faults"].as_array().filter(|f| !f.is_empty()) {
            let f: Vec<String> = faults.iter().map(fault_text).collect();
            title.push_str(&format!("; injected: {}", f.join("; ")));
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

/// Values of series `s` at the table's kept samples.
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

/// The range of `values` with 6 % of padding, and at least `min_span`.
fn range(values: impl Iterator<Item = f64>, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(min_span).max(1e-6 * hi.abs().max(1.0));
    let mid = 0.5 * (lo + hi);
    (mid - 0.56 * span, mid + 0.56 * span)
}

/// Shades of the phase bands, given to the phases in the order they first come, so that no
/// two phases of one figure share one; `drive` is grey.
const SHADES: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(227, 119, 194),
    RGBColor(214, 39, 40),
    RGBColor(90, 130, 60),
    RGBColor(70, 70, 200),
    RGBColor(200, 150, 40),
];
/// Opacity of a phase band.
const BAND_ALPHA: f64 = 0.14;

/// Opacity of a band of phase `name`: driving in gear, most of a run, is shaded lightly.
fn alpha(name: &str) -> f64 {
    if name == "drive" {
        BAND_ALPHA / 2.0
    } else {
        BAND_ALPHA
    }
}
/// Colour of an injected fault's strip and label.
pub const FAULT_COLOR: RGBColor = RGBColor(200, 0, 0);

/// Each phase of `bands` with its shade, in the order they first come.
pub fn phase_shades(bands: &[Band]) -> Vec<(String, RGBColor)> {
    let mut out: Vec<(String, RGBColor)> = Vec::new();
    for b in bands {
        if out.iter().all(|(n, _)| n != &b.name) {
            let c = if b.name == "drive" {
                RGBColor(128, 128, 128)
            } else {
                let k = out.iter().filter(|(n, _)| n != "drive").count();
                SHADES[k % SHADES.len()]
            };
            out.push((b.name.clone(), c));
        }
    }
    out
}

/// A band's colour at opacity `a` over white, for a legend's swatch.
pub fn over_white(c: RGBColor, a: f64) -> RGBColor {
    let mix = |x: u8| (f64::from(x) * a + 255.0 * (1.0 - a)).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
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

/// The drive-torque axis: at least 10 % of the torque itself as span, so that a steady torque
/// is not magnified into noise.
fn wheel_range(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let scale = values
        .clone()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    range(values, 0.1 * scale)
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// A panel's chart: round ticks on both axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickAxis, TickAxis>>;

/// Draws the line through `pts` (data coordinates) on `c`, as polylines cut at every turn
/// sharper than 120°: a thick polyline's corner is mitred, and at a spike (up and straight back
/// down, as a lock-up's torque step) the mitre of the bitmap backend reaches far beyond the
/// data, out of the panel. Each piece starts where the one before ended.
pub fn draw_line<DB: DrawingBackend>(
    c: &mut Chart<'_, DB>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let px: Vec<(i32, i32)> = pts.iter().map(|p| c.backend_coord(p)).collect();
    let mut start = 0;
    // The last direction, between distinct pixels.
    let mut last: Option<(f64, f64)> = None;
    let mut from = 0;
    for i in 1..px.len() {
        if px[i] == px[from] {
            continue;
        }
        let d = (
            f64::from(px[i].0 - px[from].0),
            f64::from(px[i].1 - px[from].1),
        );
        let len = d.0.hypot(d.1);
        let d = (d.0 / len, d.1 / len);
        if let Some(l) = last
            && l.0 * d.0 + l.1 * d.1 < -0.5
        {
            c.draw_series(LineSeries::new(pts[start..=from].iter().copied(), style))?;
            start = from;
        }
        last = Some(d);
        from = i;
    }
    if pts.len() > start {
        c.draw_series(LineSeries::new(pts[start..].iter().copied(), style))?;
    }
    Ok(())
}

/// Font size of tick labels \[px\].
pub const TICK_FONT: u32 = 14;

/// A panel on `area` over `x` and `y`, its mesh drawn: the y axis described by `y_desc` with
/// round ticks (or `y_ticks`), the x axis labelled only when it has a description `x_desc`
/// (panels stacked over one time axis share the bottom one's).
pub fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
    y_desc: &str,
    x_desc: Option<&str>,
    y_ticks: Option<Vec<(f64, String)>>,
) -> DrawResult<Chart<'a, DB>>
where
    DB::ErrorType: 'static,
{
    let time_axis = x_desc.is_some();
    let (w, h) = area.dim_in_pixel();
    // About one tick a 90 px of a wide axis, a 70 px of a narrow one.
    let per = if w < 800 { 70 } else { 90 };
    let xt = ticks(x.0, x.1, (w as usize / per).max(4));
    let yt = y_ticks.unwrap_or_else(|| ticks(y.0, y.1, (h as usize / 40).clamp(2, 8)));
    let mut c = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(14)
        .margin_top(6)
        .margin_bottom(if time_axis { 2 } else { 6 })
        .x_label_area_size(if time_axis { 42 } else { 0 })
        .y_label_area_size(80)
        .build_cartesian_2d(TickAxis::new(x.0, x.1, &xt), TickAxis::new(y.0, y.1, &yt))?;
    let text_of = |ts: &[(f64, String)], v: f64| {
        ts.iter()
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|t| t.1.clone())
            .unwrap_or_default()
    };
    let x_text = |v: &f64| {
        if time_axis {
            text_of(&xt, *v)
        } else {
            String::new()
        }
    };
    let y_text = |v: &f64| text_of(&yt, *v);
    c.configure_mesh()
        .x_desc(x_desc.unwrap_or(""))
        .y_desc(y_desc)
        .label_style(("sans-serif", TICK_FONT))
        .axis_desc_style(("sans-serif", 15))
        .bold_line_style(RGBColor(222, 222, 222))
        .x_label_formatter(&x_text)
        .y_label_formatter(&y_text)
        .draw()?;
    Ok(c)
}

/// The vertical layout: the title, the label rows, then the three panels \[px\].
const TITLE_H: i32 = 40;
/// Height of one row of labels \[px\].
pub const LABEL_ROW_H: i32 = 17;
/// Rows of labels above the panels.
pub const LABEL_ROWS: usize = 4;
const PANELS_TOP: i32 = TITLE_H + LABEL_ROW_H * LABEL_ROWS as i32 + 6;
const WHEEL_H: i32 = 210;
const TORQUE_H: i32 = 320;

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
    title(root, &info.title, WIDTH as i32 - 32)?;
    let time = t.col("t_s").unwrap_or(&[]);
    let (t0, t1) = t.span();
    let t1 = t1.max(t0 + 1e-9);
    let series = plotted(t);
    let values: Vec<Vec<f64>> = series.iter().map(|s| series_values(t, s, info)).collect();
    let panel_values = |p: u8| {
        series
            .iter()
            .zip(&values)
            .filter(move |(s, _)| s.panel == p)
            .flat_map(|(_, v)| v.iter().copied())
    };
    let shades = phase_shades(&t.phases);
    let shade = |name: &str| {
        shades
            .iter()
            .find(|(n, _)| n == name)
            .map_or(RGBColor(128, 128, 128), |s| s.1)
    };

    let area = |top: i32, h: i32| root.clone().shrink((0, top), (LEGEND_X as u32, h as u32));
    let wheel_area = area(PANELS_TOP, WHEEL_H);
    let torque_area = area(PANELS_TOP + WHEEL_H, TORQUE_H);
    let speed_area = area(
        PANELS_TOP + WHEEL_H + TORQUE_H,
        HEIGHT as i32 - PANELS_TOP - WHEEL_H - TORQUE_H,
    );
    // Each panel: its area, its series' panel number, its range, its axis.
    let panels = [
        (
            &wheel_area,
            1,
            wheel_range(panel_values(1)),
            "drive torque [kN m]",
        ),
        (&torque_area, 0, range(panel_values(0), 1.0), "torque [N m]"),
        (
            &speed_area,
            2,
            range(panel_values(2), 1.0),
            "speed, slip [rad/s]",
        ),
    ];
    let mut plot_x = (0, LEGEND_X);
    let mut legend_tops = Vec::new();
    for (k, (a, p, (lo, hi), desc)) in panels.into_iter().enumerate() {
        let mut c = panel(
            a,
            (t0, t1),
            (lo, hi),
            desc,
            (k == 2).then_some("time [s]"),
            None,
        )?;
        let (xr, yr) = c.plotting_area().get_pixel_range();
        plot_x = (xr.start, xr.end);
        legend_tops.push(yr.start);
        for b in &t.phases {
            c.draw_series(std::iter::once(Rectangle::new(
                [(b.start_s, lo), (b.end_s, hi)],
                shade(&b.name).mix(alpha(&b.name)).filled(),
            )))?;
        }
        // An injected fault: a strip along the foot of the panel, 8 px high.
        let strip = (hi - lo) * 8.0 / (yr.end - yr.start).max(1) as f64;
        for f in &t.faults {
            c.draw_series(std::iter::once(Rectangle::new(
                [(f.start_s, lo), (f.end_s, lo + strip)],
                FAULT_COLOR.mix(0.55).filled(),
            )))?;
        }
        for (te, label) in &info.events {
            c.draw_series(std::iter::once(PathElement::new(
                vec![(*te, lo), (*te, hi)],
                event_color(label).stroke_width(1),
            )))?;
        }
        // The demand is drawn after the drive torque, thinner, so that both stay visible.
        let order: Vec<usize> = if p == 1 {
            // The shaft's torque (if drawn) first, under the drive torque and its demand.
            (SERIES.len()..series.len()).chain([6, 5]).collect()
        } else {
            (0..SERIES.len()).collect()
        };
        for i in order.into_iter().filter(|&i| series[i].panel == p) {
            let s = series[i];
            let pts: Vec<(f64, f64)> = time
                .iter()
                .copied()
                .zip(values[i].iter().copied())
                .filter(|q| q.1.is_finite())
                .collect();
            let width = if s.column.is_empty() || s.column == "drive_torque_demand_nm" {
                1
            } else {
                2
            };
            draw_line(&mut c, &pts, s.color.stroke_width(width))?;
        }
    }
    labels(root, t, info, plot_x, (t0, t1), &shade)?;
    legends(root, t, info, &legend_tops, &shades)?;
    root.present()?;
    Ok(())
}

/// The title in the top 40 px: one line at 19 px if it fits in `width`, else broken at `; `
/// or spaces into two lines at 15 px (the second cut short with `...` if it must be).
pub fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    width: i32,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let big: TextStyle = ("sans-serif", 19).into_font().color(&BLACK);
    if text_size(text, &big).0 <= width {
        root.draw(&Text::new(text.to_string(), (16, 10), big))?;
        return Ok(());
    }
    let small: TextStyle = ("sans-serif", 15).into_font().color(&BLACK);
    let fits = |s: &str| text_size(s, &small).0 <= width;
    // The longest first line that fits, cut after a `;` if there is one, else at a space.
    let cuts: Vec<usize> = text
        .char_indices()
        .filter(|(_, c)| *c == ' ')
        .map(|(i, _)| i)
        .collect();
    let first = cuts
        .iter()
        .rev()
        .filter(|&&i| text[..i].ends_with(';') && fits(&text[..i]))
        .chain(cuts.iter().rev().filter(|&&i| fits(&text[..i])))
        .next()
        .copied()
        .unwrap_or(text.len());
    let (a, b) = text.split_at(first);
    let mut b = b.trim().to_string();
    while !b.is_empty() && !fits(&b) {
        let mut cut = b.len() - 4;
        while !b.is_char_boundary(cut) {
            cut -= 1;
        }
        b = format!("{}...", b[..cut].trim_end_matches("..."));
    }
    root.draw(&Text::new(a.to_string(), (16, 3), small.clone()))?;
    root.draw(&Text::new(b, (16, 21), small))?;
    Ok(())
}

/// The labels above the panels: the injected faults, the events, then the phases (longest
/// first), each in the first row where it meets no other.
fn labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    info: &FigureInfo,
    plot_x: (i32, i32),
    (t0, t1): (f64, f64),
    shade: &dyn Fn(&str) -> RGBColor,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let px = |ts: f64| {
        plot_x.0 + ((ts - t0) / (t1 - t0) * f64::from(plot_x.1 - plot_x.0)).round() as i32
    };
    let mut rows = Rows::new(plot_x.0, plot_x.1, TITLE_H, LABEL_ROW_H, LABEL_ROWS);
    let font = ("sans-serif", 13).into_font();
    let style: TextStyle = font.clone().into();
    // A label starts where its band or event does; at the right edge it may move left, as
    // long as it still spans its band's end.
    let mut put = |x: i32,
                   end: i32,
                   text: &str,
                   color: RGBColor,
                   swatch: Option<RGBColor>|
     -> DrawResult<()> {
        let (w, _) = text_size(text, &style);
        let lead = if swatch.is_some() { 12 } else { 0 };
        if let Some((x, y)) = rows.place(x, x.min(end - w - lead), w + lead, 3) {
            if let Some(c) = swatch {
                root.draw(&Rectangle::new(
                    [(x, y + 3), (x + 9, y + 12)],
                    c.mix(0.6).filled(),
                ))?;
            }
            root.draw(&Text::new(
                text.to_string(),
                (x + lead, y + 1),
                font.clone().color(&color),
            ))?;
        }
        Ok(())
    };
    for f in &t.faults {
        let text = format!("injected fault: {}", f.name);
        put(px(f.start_s), px(f.end_s), &text, FAULT_COLOR, None)?;
    }
    for (te, label) in &info.events {
        put(px(*te), px(*te), label, event_color(label), None)?;
    }
    // Driving in gear is the shade between the shifts: the legend names it, the labels name
    // the phases of the shifts, longest first.
    let mut phases: Vec<&Band> = t.phases.iter().filter(|b| b.name != "drive").collect();
    phases.sort_by(|a, b| (b.end_s - b.start_s).total_cmp(&(a.end_s - a.start_s)));
    for b in phases {
        let color = RGBColor(40, 40, 40);
        put(
            px(b.start_s),
            px(b.end_s),
            &b.name,
            color,
            Some(shade(&b.name)),
        )?;
    }
    Ok(())
}

/// The legend column: beside each panel its lines; under the drive torques the events and an
/// injected fault; under the speeds the phases' shades, in two columns.
fn legends<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TraceTable,
    info: &FigureInfo,
    tops: &[i32],
    shades: &[(String, RGBColor)],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    const ROW: i32 = 22;
    let font = ("sans-serif", 15).into_font();
    let line = |x: i32, y: i32, color: RGBColor, width: u32, name: &str| -> DrawResult<()> {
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
    let x = LEGEND_X + 10;
    let panels = [1u8, 0, 2];
    let mut bottom = 0;
    for (p, top) in panels.iter().zip(tops) {
        let mut y = *top;
        for s in plotted(t).into_iter().filter(|s| s.panel == *p) {
            line(x, y, s.color, 3, s.name)?;
            y += ROW;
        }
        if *p == 1 {
            y += 6;
            let mut kinds: Vec<&str> = vec!["shift request", "lock-up", "break-away"];
            kinds.retain(|k| info.events.iter().any(|(_, l)| l.starts_with(k)));
            for k in kinds {
                line(x, y, event_color(k), 2, k)?;
                y += ROW;
            }
            if !t.faults.is_empty() {
                root.draw(&Rectangle::new(
                    [(x, y + 4), (x + 28, y + 12)],
                    over_white(FAULT_COLOR, 0.55).filled(),
                ))?;
                root.draw(&Text::new(
                    "injected fault",
                    (x + 36, y),
                    font.clone().color(&BLACK),
                ))?;
            }
        }
        bottom = y;
    }
    // The phases, in two columns of at most half the names each.
    let y0 = bottom + 8;
    root.draw(&Text::new(
        "bands: controller phases",
        (x, y0),
        ("sans-serif", 14).into_font().color(&BLACK.mix(0.75)),
    ))?;
    let per_column = shades.len().div_ceil(2).max(1);
    let small = ("sans-serif", 13).into_font();
    for (i, (name, c)) in shades.iter().enumerate() {
        let cx = x + 160 * (i / per_column) as i32;
        let cy = y0 + 20 + 19 * (i % per_column) as i32;
        root.draw(&Rectangle::new(
            [(cx, cy + 2), (cx + 14, cy + 14)],
            over_white(*c, 3.0 * alpha(name)).filled(),
        ))?;
        root.draw(&Text::new(
            name.clone(),
            (cx + 20, cy),
            small.clone().color(&BLACK),
        ))?;
    }
    Ok(())
}

/// The data the figure plots, as CSV: `t_s`, then one column per series, named after its
/// legend with its unit, at the table's kept samples. It is written beside the figure as
/// `plot.csv`.
pub fn to_csv(t: &TraceTable, info: &FigureInfo) -> String {
    let series: Vec<&Series> = plotted(t)
        .into_iter()
        .filter(|s| !s.column.is_empty())
        .collect();
    let values: Vec<Vec<f64>> = series.iter().map(|s| series_values(t, s, info)).collect();
    let headers: Vec<String> = series
        .iter()
        .map(|s| {
            let unit = match s.panel {
                0 => "N m",
                1 => "kN m",
                _ => "rad/s",
            };
            format!("{} [{unit}]", s.name)
        })
        .collect();
    crate::table::plotted_csv(t.col("t_s").unwrap_or(&[]), &headers, &values)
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

/// The boxes of every text the figure draws (for the tests: no two may overlap).
pub fn text_boxes(t: &TraceTable, info: &FigureInfo) -> DrawResult<Vec<crate::layout::TextBox>> {
    crate::layout::boxes_of((WIDTH, HEIGHT), |root| draw(root, t, info))
}
