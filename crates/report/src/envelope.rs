//! The envelope maps of a study (`powershift envelope`): one figure a metric, one panel a start
//! speed, each point a cell over grade (x) and demand (y, kN·m). A cell spans half the way to
//! its neighbours, so a column of relative demands runs from the road's resistance at its grade
//! to the shift's limit. Infeasible points (the demand not trackable at the request) are
//! hatched, points where the controller bounded the tracked demand carry a dot. Its data is the
//! study's `envelope.csv` ([`Record`]).

use crate::figure::panel;
use plotters::coord::Shift;
use plotters::prelude::*;
use powershift_sim::envelope::Record;

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Height of the figure \[px\]; its width grows with the number of panels ([`size`]).
pub const HEIGHT: u32 = 640;
const PANEL_W: u32 = 470;
const BAR_W: u32 = 190;
const TITLE_H: u32 = 44;
const LEGEND_H: u32 = 56;

/// What a map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Whether the point met the targets.
    Success,
    /// Tracking RMS, % of the mean demand.
    TrackingRms,
    /// |Lock-up step|, % of the demand.
    LockupStep,
    /// Shift duration, s.
    Duration,
}

impl Metric {
    /// Every map, in file order.
    pub const ALL: [Metric; 4] = [
        Metric::Success,
        Metric::TrackingRms,
        Metric::LockupStep,
        Metric::Duration,
    ];

    /// The file stem: `map-success` and so on.
    pub fn stem(self) -> &'static str {
        match self {
            Metric::Success => "map-success",
            Metric::TrackingRms => "map-rms",
            Metric::LockupStep => "map-step",
            Metric::Duration => "map-duration",
        }
    }

    /// The metric in words, with its unit.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Success => "shift targets met",
            Metric::TrackingRms => "tracking RMS [% of the mean demand]",
            Metric::LockupStep => "|lock-up step| [% of the demand]",
            Metric::Duration => "shift duration [s]",
        }
    }

    /// The colour bar's unit.
    fn unit(self) -> &'static str {
        match self {
            Metric::Duration => "[s]",
            _ => "[%]",
        }
    }

    /// The target (the colour bar's middle mark), for the continuous metrics.
    fn target(self) -> f64 {
        match self {
            Metric::Success => 1.0,
            Metric::TrackingRms => 1.5,
            Metric::LockupStep => 3.0,
            Metric::Duration => 1.5,
        }
    }

    /// The value of record `r`, in the map's unit; `None` when it has none.
    pub fn value(self, r: &Record) -> Option<f64> {
        match self {
            Metric::Success => r.success.map(|s| f64::from(u8::from(s))),
            Metric::TrackingRms => r.tracking_rms_rel.map(|v| 100.0 * v),
            Metric::LockupStep => r
                .lockup_step_nm
                .map(|v| 100.0 * v.abs() / r.demand_nm.abs()),
            Metric::Duration => r.shift_duration_s,
        }
    }
}

/// The figure's size for `records` \[px\].
pub fn size(records: &[Record]) -> (u32, u32) {
    let n = speeds(records).len().max(1) as u32;
    (60 + n * PANEL_W + BAR_W, HEIGHT)
}

/// The start speeds, in order.
fn speeds(records: &[Record]) -> Vec<f64> {
    let mut v: Vec<f64> = records.iter().map(|r| r.speed_m_s).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Colour of `v` on the map's scale: 0 to three times the target, over the viridis ramp.
fn colour(metric: Metric, v: Option<f64>) -> RGBColor {
    let Some(v) = v else {
        return RGBColor(190, 190, 190);
    };
    if metric == Metric::Success {
        return if v > 0.5 {
            RGBColor(70, 165, 90)
        } else {
            RGBColor(215, 70, 55)
        };
    }
    const RAMP: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let t = (v / (3.0 * metric.target())).clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let i = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The cell of each record of one speed: `[(grade0, kN·m0), (grade1, kN·m1)]`, spanning half
/// the way to the neighbours in its column (the same grade) and along the grades.
fn cells(records: &[&Record]) -> Vec<[(f64, f64); 2]> {
    let mut grades: Vec<f64> = records.iter().map(|r| r.grade_percent).collect();
    grades.sort_by(f64::total_cmp);
    grades.dedup();
    let dg = grades
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let dg = if dg.is_finite() { dg } else { 2.0 };
    records
        .iter()
        .map(|r| {
            let mut col: Vec<f64> = records
                .iter()
                .filter(|o| o.grade_percent == r.grade_percent)
                .map(|o| o.demand_nm / 1000.0)
                .collect();
            col.sort_by(f64::total_cmp);
            col.dedup();
            let y = r.demand_nm / 1000.0;
            let i = col.iter().position(|&c| c == y).unwrap_or(0);
            let below = if i > 0 { Some(col[i - 1]) } else { None };
            let above = col.get(i + 1).copied();
            let half = |o: Option<f64>, other: Option<f64>| match (o, other) {
                (Some(o), _) => 0.5 * (y - o).abs(),
                (None, Some(p)) => 0.5 * (p - y).abs(),
                (None, None) => 0.05 * y.abs().max(1.0),
            };
            [
                (r.grade_percent - 0.5 * dg, y - half(below, above)),
                (r.grade_percent + 0.5 * dg, y + half(above, below)),
            ]
        })
        .collect()
}

/// Every panel's cells, one start speed a panel: the axes' range is theirs. (Pooled over the
/// speeds, a column held each demand level's few N·m apart, the air drag's share of the road's
/// resistance, and the range left the panels' bottom and top cells half outside.)
fn panel_cells(records: &[Record], speeds: &[f64]) -> Vec<[(f64, f64); 2]> {
    speeds
        .iter()
        .flat_map(|v| {
            let rows: Vec<&Record> = records.iter().filter(|r| r.speed_m_s == *v).collect();
            cells(&rows)
        })
        .collect()
}

/// Draws the map of `metric` onto `root`; `title` names the study.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    records: &[Record],
    metric: Metric,
    title: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
    root.fill(&WHITE)?;
    let (w, h) = root.dim_in_pixel();
    root.draw(&Text::new(
        format!("{title}: {}", metric.label()),
        (16, 12),
        ("sans-serif", 20).into_font().color(&BLACK),
    ))?;
    let speeds = speeds(records);
    let all_cells = panel_cells(records, &speeds);
    let fold = |f: fn(&[(f64, f64); 2]) -> f64, min: bool| {
        all_cells.iter().map(f).fold(
            if min {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, b| if min { a.min(b) } else { a.max(b) },
        )
    };
    let mut x = (fold(|c| c[0].0, true), fold(|c| c[1].0, false));
    let mut y = (fold(|c| c[0].1, true), fold(|c| c[1].1, false));
    // An empty or one-point span (or no finite cell) gets a unit range.
    if x.0.partial_cmp(&x.1) != Some(std::cmp::Ordering::Less) {
        x = (0.0, 1.0);
    }
    if y.0.partial_cmp(&y.1) != Some(std::cmp::Ordering::Less) {
        y = (0.0, 1.0);
    }
    let body = root.margin(TITLE_H, LEGEND_H, 8, 0);
    let (maps, bar) = body.split_horizontally(w.saturating_sub(BAR_W));
    let panels = maps.split_evenly((1, speeds.len().max(1)));
    for (v, area) in speeds.iter().zip(panels.iter()) {
        let rows: Vec<&Record> = records.iter().filter(|r| r.speed_m_s == *v).collect();
        area.draw(&Text::new(
            format!("start speed {v:.2} m/s"),
            (96, 0),
            ("sans-serif", 15).into_font().color(&BLACK),
        ))?;
        let inner = area.margin(22, 0, 0, 0);
        let mut c = panel(
            &inner,
            x,
            y,
            "drive-torque demand [kN m]",
            Some("grade [%]"),
            None,
        )?;
        let cs = cells(&rows);
        c.draw_series(
            rows.iter()
                .zip(&cs)
                .map(|(r, cell)| Rectangle::new(*cell, colour(metric, metric.value(r)).filled())),
        )?;
        c.draw_series(
            cs.iter()
                .map(|cell| Rectangle::new(*cell, RGBColor(255, 255, 255).stroke_width(1))),
        )?;
        for (r, cell) in rows.iter().zip(&cs) {
            let a = c.backend_coord(&(cell[0].0, cell[1].1));
            let b = c.backend_coord(&(cell[1].0, cell[0].1));
            if r.trackable != Some(true) {
                hatch(root, a, b)?;
            }
            if r.bounded() {
                let centre = ((a.0 + b.0) / 2, (a.1 + b.1) / 2);
                root.draw(&Circle::new(centre, 4, BLACK.filled()))?;
                root.draw(&Circle::new(centre, 4, WHITE.stroke_width(1)))?;
            }
        }
    }
    legend(root, metric, h as i32 - LEGEND_H as i32 + 10)?;
    colour_bar(&bar, metric)?;
    root.present()?;
    Ok(())
}

/// Diagonal hatching over the pixel rectangle from `a` (top left) to `b` (bottom right).
fn hatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: (i32, i32),
    b: (i32, i32),
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    // Lines x + y = k every 8 px, black with a white one beside each, so that the hatching
    // shows on any colour of the scale; each cut to the rectangle.
    let mut k = a.0 + a.1;
    while k <= b.0 + b.1 {
        for (dk, colour) in [(0, RGBColor(20, 20, 20)), (2, RGBColor(255, 255, 255))] {
            let kk = k + dk;
            let x0 = a.0.max(kk - b.1);
            let x1 = b.0.min(kk - a.1);
            if x0 < x1 {
                root.draw(&PathElement::new(
                    vec![(x0, kk - x0), (x1, kk - x1)],
                    colour.stroke_width(1),
                ))?;
            }
        }
        k += 8;
    }
    Ok(())
}

/// The legend along the bottom: the hatching, the dot, and the success map's colours.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    metric: Metric,
    y: i32,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    let mut x = 70;
    let swatch = |x: i32, c: RGBColor| Rectangle::new([(x, y), (x + 26, y + 18)], c.filled());
    root.draw(&swatch(x, RGBColor(235, 235, 235)))?;
    hatch(root, (x, y), (x + 26, y + 18))?;
    root.draw(&Text::new(
        "infeasible: demand not trackable at the request",
        (x + 34, y + 2),
        font.clone(),
    ))?;
    x += 400;
    root.draw(&Circle::new((x + 13, y + 9), 4, BLACK.filled()))?;
    root.draw(&Text::new(
        "controller bounded the tracked demand",
        (x + 34, y + 2),
        font.clone(),
    ))?;
    x += 330;
    let items: Vec<(RGBColor, &str)> = if metric == Metric::Success {
        vec![
            (colour(metric, Some(1.0)), "targets met"),
            (colour(metric, Some(0.0)), "missed"),
            (colour(metric, None), "did not run"),
        ]
    } else {
        vec![(colour(metric, None), "no value (did not run or complete)")]
    };
    for (c, text) in items {
        root.draw(&swatch(x, c))?;
        root.draw(&Text::new(text, (x + 34, y + 2), font.clone()))?;
        x += 60 + 8 * text.len() as i32;
    }
    Ok(())
}

/// The colour bar of a continuous metric: 0 to three times the target, the target marked.
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, metric: Metric) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    if metric == Metric::Success {
        return Ok(());
    }
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (50, h as i32 - 60);
    let (x0, x1) = (24, 50);
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    let span = 3.0 * metric.target();
    let steps = 60;
    for i in 0..steps {
        let v0 = span * f64::from(i) / f64::from(steps);
        let ya = bottom - (bottom - top) * i / steps;
        let yb = bottom - (bottom - top) * (i + 1) / steps;
        area.draw(&Rectangle::new(
            [(x0, yb), (x1, ya)],
            colour(metric, Some(v0 + 0.5 * span / f64::from(steps))).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))?;
    for (k, text) in [
        (0.0, "0".to_string()),
        (1.0, format!("{} target", metric.target())),
        (2.0, format!("{}", 2.0 * metric.target())),
        (3.0, format!(">= {}", span)),
    ] {
        let yk = bottom - ((bottom - top) as f64 * k / 3.0).round() as i32;
        area.draw(&PathElement::new(
            vec![(x0 - 4, yk), (x1 + 4, yk)],
            BLACK.stroke_width(if k == 1.0 { 3 } else { 1 }),
        ))?;
        area.draw(&Text::new(text, (x1 + 8, yk - 8), font.clone()))?;
    }
    area.draw(&Text::new(metric.unit(), (x0 - 4, top - 30), font))?;
    Ok(())
}

/// The map as SVG text.
pub fn map_svg(records: &[Record], metric: Metric, title: &str) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size(records)).into_drawing_area();
        draw(&root, records, metric, title)?;
    }
    Ok(svg)
}

/// The map as a PNG file at `path`.
pub fn map_png(
    records: &[Record],
    metric: Metric,
    title: &str,
    path: &std::path::Path,
) -> DrawResult<()> {
    let (w, h) = size(records);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, records, metric, title)?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    encode_png(file, w, h, &rgb)
}

/// Encodes an RGB image as PNG: with a palette when it has at most 256 colours (a map's flat
/// cells and lines make it a few times smaller than RGB), else as RGB.
fn encode_png<W: std::io::Write>(out: W, w: u32, h: u32, rgb: &[u8]) -> DrawResult<()> {
    let mut palette: Vec<[u8; 3]> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut indexed = Vec::with_capacity(rgb.len() / 3);
    for px in rgb.chunks_exact(3) {
        let c = [px[0], px[1], px[2]];
        let i = *index.entry(c).or_insert_with(|| {
            palette.push(c);
            palette.len() - 1
        });
        if i > 255 {
            break;
        }
        indexed.push(i as u8);
    }
    let mut e = png::Encoder::new(out, w, h);
    e.set_depth(png::BitDepth::Eight);
    e.set_compression(png::Compression::High);
    if palette.len() <= 256 {
        e.set_color(png::ColorType::Indexed);
        e.set_palette(palette.concat());
        e.write_header()?.write_image_data(&indexed)?;
    } else {
        e.set_color(png::ColorType::Rgb);
        e.write_header()?.write_image_data(rgb)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(grade: f64, demand_nm: f64) -> Record {
        let line = format!(
            "0,{grade},,{demand_nm},1,0,0,1,1,1,0.01,0.02,1,-100,-100,1,1,0,,,,,1,none,20000,0,0.5,\"\""
        );
        Record::parse(&line).unwrap()
    }

    #[test]
    fn a_column_s_cells_tile_it_without_gap_or_overlap_and_centre_on_their_points() {
        let rs: Vec<Record> = [4000.0, 8000.0, 16000.0]
            .iter()
            .flat_map(|&d| [record(10.0, d), record(20.0, d)])
            .collect();
        let refs: Vec<&Record> = rs.iter().collect();
        let cs = cells(&refs);
        for (r, c) in refs.iter().zip(&cs) {
            // Each cell spans its grade's ±5 % (half the 10 % step) and contains its demand.
            assert_eq!(
                (c[0].0, c[1].0),
                (r.grade_percent - 5.0, r.grade_percent + 5.0)
            );
            assert!(c[0].1 < r.demand_nm / 1000.0 && r.demand_nm / 1000.0 < c[1].1);
        }
        // At one grade, each cell's top is the next one's bottom, half-way between demands.
        let col: Vec<&[(f64, f64); 2]> = refs
            .iter()
            .zip(&cs)
            .filter(|(r, _)| r.grade_percent == 10.0)
            .map(|(_, c)| c)
            .collect();
        assert_eq!(col[0][1].1, 6.0);
        assert_eq!(col[1][0].1, 6.0);
        assert_eq!(col[1][1].1, 12.0);
        assert_eq!(col[2][0].1, 12.0);
    }

    #[test]
    fn the_axes_hold_every_panel_s_cells_whole() {
        // Two speeds whose demands differ by a few N·m (the air drag): each panel's bottom
        // cell reaches half its step below its lowest demand, and the range must hold it.
        let mut rs = Vec::new();
        for (v, extra) in [(1.0, 0.0), (2.0, 3.0)] {
            for d in [4000.0, 8000.0, 12000.0] {
                let mut r = record(10.0, d + extra);
                r.speed_m_s = v;
                rs.push(r);
            }
        }
        let speeds = speeds(&rs);
        let all = panel_cells(&rs, &speeds);
        let lo = all.iter().map(|c| c[0].1).fold(f64::INFINITY, f64::min);
        let hi = all.iter().map(|c| c[1].1).fold(f64::NEG_INFINITY, f64::max);
        // Half of the 4 kN·m step below the lowest demand and above the highest.
        assert!((lo - 2.0).abs() < 1e-9, "{lo}");
        assert!((hi - 14.003).abs() < 1e-9, "{hi}");
    }

    #[test]
    fn the_colour_scale_runs_from_zero_to_three_targets_and_saturates_above() {
        let m = Metric::TrackingRms;
        assert_eq!(colour(m, Some(0.0)), RGBColor(68, 1, 84));
        assert_eq!(colour(m, Some(4.5)), RGBColor(253, 231, 37));
        assert_eq!(colour(m, Some(40.0)), colour(m, Some(4.5)));
        assert_ne!(colour(m, Some(1.0)), colour(m, Some(2.0)));
        assert_eq!(colour(m, None), RGBColor(190, 190, 190));
    }
}
