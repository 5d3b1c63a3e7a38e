//! The HTML report: one self-contained file (no network, no script) that compares runs.
//!
//! It holds, in order: a table of each run's shift and energy metrics with the best value of
//! each column marked; an overlay figure of the drive torque against its demand for all runs;
//! each run's figure (its `plot.svg`, inline), and for a run with shift management its cycle
//! figure and shift log (where and why each shift happened); and the resolved parameters of
//! every run, with the rows where runs differ highlighted. Every figure names the data it was
//! drawn from by a path relative to the report, so that a reader can re-plot it. The figures
//! scale to the page's width. Only results are ranked: the energy balance error (a check of
//! the integration) and eq. TorqueDrop's prediction are shown but never marked best.

use crate::figure::{FigureInfo, to_svg};
use crate::table::TraceTable;
use crate::{ReportError, read_summary, read_table};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// One run folder as the report sees it.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The folder.
    pub dir: PathBuf,
    /// Its label in the report: `name [controller]`.
    pub label: String,
    /// Its `summary.json`.
    pub summary: serde_json::Value,
    /// Its trace, as the figures draw it.
    pub trace: TraceTable,
}

impl RunData {
    /// Reads a run folder written by `powershift run`.
    pub fn read(dir: &Path) -> Result<Self, ReportError> {
        let summary = read_summary(dir)?;
        let trace = read_table(dir, &summary)?;
        let sc = &summary["scenario"];
        // The folder name tells apart runs of one scenario with different settings.
        let folder = dir
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let label = format!(
            "{} [{}] ({folder})",
            sc["name"].as_str().unwrap_or("run"),
            sc["controller"]["kind"].as_str().unwrap_or("?")
        );
        Ok(Self {
            dir: dir.to_path_buf(),
            label,
            summary,
            trace,
        })
    }
}

/// A metric column: heading, how to read it, whether lower is better.
struct Metric {
    heading: &'static str,
    read: fn(&serde_json::Value) -> Option<f64>,
    digits: usize,
    /// A shift metric (only completed shifts compete for best), or a whole-run one.
    shift: bool,
    /// Whether it is a result to rank (lower is better); a check or a prediction is not.
    rank: bool,
}

fn f(v: &serde_json::Value) -> Option<f64> {
    v.as_f64()
}

const METRICS: [Metric; 16] = [
    Metric {
        heading: "shift duration [s]",
        read: |s| f(&s["shift"]["shift_duration_s"]),
        digits: 3,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "tracking RMS [%]",
        read: |s| f(&s["shift"]["tracking_rms_rel"]).map(|v| 100.0 * v),
        digits: 3,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "tracking max [%]",
        read: |s| f(&s["shift"]["tracking_max_rel"]).map(|v| 100.0 * v),
        digits: 2,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "ISE [N² m² s]",
        read: |s| f(&s["shift"]["tracking_ise_n2m2s"]),
        digits: 0,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "|lock-up step| [N m]",
        read: |s| f(&s["shift"]["lockup_torque_step_nm"]).map(f64::abs),
        digits: 1,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "|eq. TorqueDrop| [N m]",
        read: |s| f(&s["shift"]["lockup_torque_step_predicted_nm"]).map(f64::abs),
        digits: 1,
        shift: true,
        rank: false,
    },
    Metric {
        heading: "clutch heat, shift [J]",
        read: |s| f(&s["shift"]["friction_energy_j"]),
        digits: 0,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "peak jerk [m/s³]",
        read: |s| f(&s["shift"]["peak_jerk_m_s3"]),
        digits: 2,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "shaft oscillation p-p after lock-up [% of T_d*]",
        read: |s| f(&s["shift"]["driveline"]["oscillation_pp_rel"]).map(|v| 100.0 * v),
        digits: 2,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "shaft settling [s]",
        read: |s| f(&s["shift"]["driveline"]["settling_s"]),
        digits: 3,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "peak |a| [m/s²]",
        read: |s| f(&s["shift"]["driveline"]["peak_accel_m_s2"]),
        digits: 2,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "VDV, ISO 2631-1 Wd [m/s^1.75]",
        read: |s| f(&s["shift"]["driveline"]["vdv_m_s175"]),
        digits: 3,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "lock transitions",
        read: |s| {
            let lt = &s["shift"]["lock_transitions"];
            Some(f(&lt["clutch1"])? + f(&lt["clutch2"])?)
        },
        digits: 0,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "slip reversals",
        read: |s| f(&s["shift"]["slip_reversals"]),
        digits: 0,
        shift: true,
        rank: true,
    },
    Metric {
        heading: "clutch heat, run [J]",
        read: |s| f(&s["friction_energy_j"]),
        digits: 0,
        shift: false,
        rank: true,
    },
    Metric {
        heading: "energy balance error",
        read: |s| f(&s["energy_balance_rel_error"]),
        digits: 2,
        shift: false,
        rank: false,
    },
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Every scalar of a JSON value under dotted keys, in document order.
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// The overlay figure: drive torque and its demand of every run, as SVG.
pub fn overlay_svg(runs: &[RunData]) -> Result<String, Box<dyn std::error::Error>> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, OVERLAY_SIZE).into_drawing_area();
        overlay(&root, runs)?;
    }
    Ok(svg)
}

/// Size of the overlay figure \[px\].
pub const OVERLAY_SIZE: (u32, u32) = (1600, 560);

/// The boxes of every text the overlay draws (for the tests: no two may overlap).
pub fn overlay_text_boxes(
    runs: &[RunData],
) -> Result<Vec<crate::layout::TextBox>, Box<dyn std::error::Error>> {
    crate::layout::boxes_of(OVERLAY_SIZE, |root| overlay(root, runs))
}

/// Draws the overlay onto `root`.
fn overlay<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[RunData],
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    crate::font::register();
    {
        root.fill(&WHITE)?;
        let (chart_area, legend) = root.split_horizontally(1060);
        let mut t1 = 1e-9f64;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in runs {
            let t = r.trace.col("t_s").unwrap_or(&[]);
            t1 = t1.max(t.last().copied().unwrap_or(0.0));
            for c in ["drive_torque_nm", "drive_torque_demand_nm"] {
                for v in r
                    .trace
                    .col(c)
                    .unwrap_or(&[])
                    .iter()
                    .filter(|v| v.is_finite())
                {
                    lo = lo.min(*v / 1e3);
                    hi = hi.max(*v / 1e3);
                }
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-3);
        root.draw(&Text::new(
            "drive torque at the wheels against its demand, all runs",
            (90, 8),
            ("sans-serif", 17).into_font().color(&BLACK),
        ))?;
        let area = chart_area.margin(30, 0, 0, 0);
        let mut c = crate::figure::panel(
            &area,
            (0.0, t1),
            (lo - pad, hi + pad),
            "drive torque [kN m]",
            Some("time [s]"),
            None,
        )?;
        for (i, r) in runs.iter().enumerate() {
            const C: [RGBColor; 6] = [
                RGBColor(31, 119, 180),
                RGBColor(214, 39, 40),
                RGBColor(44, 160, 44),
                RGBColor(148, 103, 189),
                RGBColor(255, 127, 14),
                RGBColor(0, 0, 0),
            ];
            let color = C[i % C.len()];
            let t = r.trace.col("t_s").unwrap_or(&[]);
            for (col, w) in [("drive_torque_demand_nm", 1), ("drive_torque_nm", 2)] {
                let v = r.trace.col(col).unwrap_or(&[]);
                let pts: Vec<(f64, f64)> = t
                    .iter()
                    .copied()
                    .zip(v.iter().map(|x| x / 1e3))
                    .filter(|p| p.1.is_finite())
                    .collect();
                crate::figure::draw_line(&mut c, &pts, color.stroke_width(w))?;
            }
            let y = 40 + 48 * i as i32;
            legend.draw(&PathElement::new(
                vec![(10, y), (40, y)],
                color.stroke_width(3),
            ))?;
            legend.draw(&Text::new(
                format!("{}: T_d", r.label),
                (48, y - 9),
                ("sans-serif", 15),
            ))?;
            legend.draw(&PathElement::new(
                vec![(10, y + 20), (40, y + 20)],
                color.stroke_width(1),
            ))?;
            legend.draw(&Text::new(
                "  demand T_d*",
                (48, y + 11),
                ("sans-serif", 15),
            ))?;
        }
        root.present()?;
    }
    Ok(())
}

/// A number as the parameter table shows it: at most 6 significant digits (the exact value in
/// the cell's tooltip).
fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return powershift_sim::recorder::fmt_f64(v);
    }
    let digits = 6 - 1 - v.abs().log10().floor() as i32;
    if (0..=12).contains(&digits) {
        let s = format!("{v:.*}", digits as usize);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else if digits < 0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.5e}")
    }
}

/// `path` relative to the folder `base`, with `/` between its parts: how a link in a file in
/// `base` reaches it. Both are made absolute first; a path on another root stays absolute.
pub fn relative_to(base: &Path, path: &Path) -> String {
    let abs = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            std::env::current_dir()
                .map(|d| d.join(p))
                .unwrap_or_else(|_| p.to_path_buf())
        })
    };
    // The file need not exist yet (the report): its folder does.
    let (b, p) = (abs(base), abs(path));
    let bc: Vec<Component> = b.components().collect();
    let pc: Vec<Component> = p.components().collect();
    let common = bc.iter().zip(&pc).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return p.display().to_string();
    }
    let mut parts: Vec<String> = vec!["..".to_string(); bc.len() - common];
    parts.extend(
        pc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.is_empty() {
        ".".to_string()
    } else {
        parts.join("/")
    }
}

/// The report of `runs` as HTML text, for a report file in the folder `base` (its links to
/// the runs' data are relative to it).
pub fn render(runs: &[RunData], base: &Path) -> Result<String, ReportError> {
    let draw_err = |e: Box<dyn std::error::Error>| ReportError::Draw {
        path: PathBuf::from("report"),
        message: e.to_string(),
    };
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>powershift report</title>\n<style>\n\
         body{{font-family:'DejaVu Sans',sans-serif;margin:24px;color:#222}} table{{border-collapse:collapse;margin:12px 0}}\n\
         td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}} th{{background:#f0f0f0}} td.name{{text-align:left}}\n\
         td.best{{background:#d8f5d0;font-weight:bold}} tr.diff td{{background:#fff3c4}} .fig svg{{width:100%;max-width:1600px;height:auto;display:block}}\n\
         code{{background:#f4f4f4;padding:0 3px}}\n</style></head><body>\n<h1>powershift report</h1>\n\
         <p>{} runs, made by powershift {}. Best value of each result column in bold on green (lowest; for the lock-up step, \
         the smallest magnitude; only completed shifts compete at the shift's figures). The energy balance error checks the \
         integration and eq. TorqueDrop predicts the step: they are shown, not ranked. Paths are relative to this report.</p>\n",
        runs.len(),
        env!("CARGO_PKG_VERSION")
    );
    // Metrics table.
    h.push_str("<h2>Metrics</h2>\n<table id=\"metrics\"><thead><tr><th>run</th><th>completed</th>");
    for m in &METRICS {
        let _ = write!(h, "<th>{}</th>", esc(m.heading));
    }
    h.push_str("</tr></thead><tbody>\n");
    let values: Vec<Vec<Option<f64>>> = runs
        .iter()
        .map(|r| METRICS.iter().map(|m| (m.read)(&r.summary)).collect())
        .collect();
    // Only a completed shift can be best at a shift metric; the whole-run columns compare
    // every run.
    let completed: Vec<bool> = runs
        .iter()
        .map(|r| r.summary["shift"]["completed"].as_bool() == Some(true))
        .collect();
    let best: Vec<Option<f64>> = (0..METRICS.len())
        .map(|j| {
            values
                .iter()
                .zip(&completed)
                .filter(|_| METRICS[j].rank)
                .filter(|(_, done)| **done || !METRICS[j].shift)
                .filter_map(|(row, _)| row[j])
                .filter(|v| v.is_finite())
                .reduce(f64::min)
        })
        .collect();
    for (r, row) in runs.iter().zip(&values) {
        let cycle_note = r.summary["cycle"]["shifts"]["total"]
            .as_u64()
            .map(|n| format!("cycle: {n} shifts (below)"));
        let completed = match (r.summary["shift"]["completed"].as_bool(), &cycle_note) {
            (Some(true), _) => "yes",
            (Some(false), _) => "NO",
            (None, Some(note)) => note.as_str(),
            (None, None) => "no shift",
        };
        let _ = write!(
            h,
            "<tr class=\"run\"><td class=\"name\">{}</td><td>{completed}</td>",
            esc(&r.label)
        );
        for (j, v) in row.iter().enumerate() {
            match v {
                Some(x) => {
                    let cls = if best[j] == Some(*x) && runs.len() > 1 {
                        " class=\"best\""
                    } else {
                        ""
                    };
                    let text = if METRICS[j].heading.starts_with("energy") {
                        format!("{x:.2e}")
                    } else {
                        format!("{:.*}", METRICS[j].digits, x)
                    };
                    let _ = write!(h, "<td{cls}>{text}</td>");
                }
                None => h.push_str("<td>-</td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
    // Overlay.
    h.push_str("<h2>Drive torque against demand</h2>\n<div class=\"fig\">");
    h.push_str(&overlay_svg(runs).map_err(draw_err)?);
    h.push_str("</div>\n<p>Data: the <code>t_s</code>, <code>drive_torque_nm</code> and <code>drive_torque_demand_nm</code> columns of ");
    let traces: Vec<String> = runs
        .iter()
        .map(|r| {
            format!(
                "<code>{}</code>",
                esc(&relative_to(base, &r.dir.join("trace.csv")))
            )
        })
        .collect();
    h.push_str(&traces.join(", "));
    h.push_str(".</p>\n");
    // Each run's figure.
    for r in runs {
        let _ = write!(h, "<h2>{}</h2>\n<div class=\"fig\">", esc(&r.label));
        let info = FigureInfo::from_summary(&r.summary);
        h.push_str(&to_svg(&r.trace, &info).map_err(draw_err)?);
        let csv = r.dir.join(crate::PLOT_CSV_FILE);
        let data = if csv.exists() {
            format!(
                "<code>{}</code> (exactly the plotted series, one column each, named as in the legend)",
                esc(&relative_to(base, &csv))
            )
        } else {
            format!(
                "the trace <code>{}</code> (the figure's series are computed from its columns as `crates/report/src/figure.rs` lists them)",
                esc(&relative_to(base, &r.dir.join("trace.csv")))
            )
        };
        let _ = writeln!(h, "</div>\n<p>Data: {data}.</p>");
        if crate::cycle::has_cycle(&r.summary) {
            cycle_section(&mut h, r, base).map_err(draw_err)?;
        }
    }
    // Parameters.
    h.push_str("<h2>Resolved parameters</h2>\n<p>Rows where the runs differ are highlighted.</p>\n<table id=\"params\"><thead><tr><th>key</th>");
    for r in runs {
        let _ = write!(h, "<th>{}</th>", esc(&r.label));
    }
    h.push_str("</tr></thead><tbody>\n");
    let flat: Vec<Vec<(String, String)>> = runs
        .iter()
        .map(|r| {
            let mut v = Vec::new();
            flatten("", &r.summary["scenario"], &mut v);
            v
        })
        .collect();
    let mut keys: Vec<String> = Vec::new();
    for f in &flat {
        for (k, _) in f {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    for k in &keys {
        let vals: Vec<String> = flat
            .iter()
            .map(|f| {
                f.iter()
                    .find(|(kk, _)| kk == k)
                    .map(|(_, v)| v.clone())
                    .unwrap_or_else(|| "-".into())
            })
            .collect();
        let differ = vals.iter().any(|v| v != &vals[0]);
        let _ = write!(
            h,
            "<tr{}><td class=\"name\">{}</td>",
            if differ { " class=\"diff\"" } else { "" },
            esc(k)
        );
        for v in vals {
            let v = v.trim_matches('"');
            match v.parse::<f64>() {
                Ok(x) if short_number(x) != v => {
                    let _ = write!(h, "<td title=\"{}\">{}</td>", esc(v), short_number(x));
                }
                _ => {
                    let _ = write!(h, "<td>{}</td>", esc(v));
                }
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n</body></html>\n");
    Ok(h)
}

/// A run's shifts: the cycle figure and the shift log, where and why each shift happened.
fn cycle_section(
    h: &mut String,
    r: &RunData,
    base: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let _ = write!(h, "<h3>{}: shifts</h3>\n<div class=\"fig\">", esc(&r.label));
    h.push_str(&crate::cycle::to_svg(&r.trace, &r.summary)?);
    h.push_str("</div>\n<table class=\"shifts\"><thead><tr>");
    for c in [
        "start [s]",
        "distance [m]",
        "speed [m/s]",
        "grade [%]",
        "estimated grade [%]",
        "shift",
        "kind",
        "why (decision)",
        "why (kind)",
        "duration [s]",
        "clutch heat [J]",
        "traction interrupted [s]",
        "lost impulse [N m s]",
        "lowest speed [m/s]",
    ] {
        let _ = write!(h, "<th>{c}</th>");
    }
    h.push_str("</tr></thead><tbody>\n");
    let num = |v: &serde_json::Value, d: usize| {
        v.as_f64()
            .map_or_else(|| "-".to_string(), |x| format!("{x:.d$}"))
    };
    for x in r.summary["cycle"]["shift_log"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let text = |k: &str| esc(x[k].as_str().unwrap_or(""));
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"name\">{} {} -> {}</td><td class=\"name\">{}</td><td class=\"name\">{}</td><td class=\"name\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(&x["start_s"], 3),
            num(&x["distance_m"], 1),
            num(&x["speed_m_s"], 2),
            num(&x["grade_percent"], 1),
            num(&x["resistance_grade_est_percent"], 1),
            text("direction"),
            x["from_gear"],
            x["to_gear"],
            text("kind"),
            text("decision"),
            text("kind_reason"),
            num(&x["duration_s"], 3),
            num(&x["friction_energy_j"], 0),
            num(&x["traction_interruption_s"], 3),
            num(&x["lost_impulse_nms"], 0),
            num(&x["min_speed_m_s"], 2),
        );
    }
    h.push_str("</tbody></table>\n");
    let c = &r.summary["cycle"];
    let _ = writeln!(
        h,
        "<p>Over the run: clutch heat {} J (clutch 1) and {} J (clutch 2), motor work {} J, traction interrupted {} s, lost impulse {} N m s, tracking RMS {} of the demand ({} of what the gear could deliver), {} refused shift requests, {} samples with both clutches stuck while moving. Data: <code>{}</code>.</p>",
        num(&c["clutch1_friction_j"], 0),
        num(&c["clutch2_friction_j"], 0),
        num(&c["motor_energy_j"], 0),
        num(&c["traction_interruption_s"], 2),
        num(&c["lost_impulse_nms"], 0),
        num(&c["tracking_rms_rel"], 3),
        num(&c["tracking_rms_tracked_rel"], 3),
        c["refusals"].as_array().map_or(0, |a| a
            .iter()
            .filter_map(|r| r["count"].as_u64())
            .sum::<u64>()),
        c["tie_up_moving_samples"],
        esc(&relative_to(base, &r.dir.join(crate::cycle::CSV_FILE)))
    );
    Ok(())
}

/// Writes the report of the run folders `dirs` to `out` (through a temporary file); an
/// existing `out` is kept unless `force`.
pub fn write(dirs: &[PathBuf], out: &Path, force: bool) -> Result<(), ReportError> {
    if out.exists() && !force {
        return Err(crate::io_err(out, "exists; pass --force to overwrite it"));
    }
    let runs = dirs
        .iter()
        .map(|d| RunData::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| crate::io_words(parent, &e))?;
    let html = render(&runs, parent)?;
    let tmp = out.with_extension("html.tmp");
    std::fs::write(&tmp, html).map_err(|e| crate::io_words(&tmp, &e))?;
    std::fs::rename(&tmp, out).map_err(|e| crate::io_words(out, &e))?;
    Ok(())
}
