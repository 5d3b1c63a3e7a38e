//! The run figure and the report, checked as a reader would: the SVG is well-formed and holds
//! every signal with its legend name, the PNG has the documented size and is not blank, and
//! the report has one row per run.
use powershift_report::figure::{HEIGHT, SERIES, WIDTH};
use powershift_report::report::{RunData, render};
use powershift_report::{FigureInfo, TraceTable, to_png, to_svg};
use powershift_sim::Scenario;
use std::path::Path;

fn upshift() -> (TraceTable, serde_json::Value) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    let mut rec = powershift_report::table_recorder(&sc);
    let r = powershift_sim::simulate(&sc, &mut rec).unwrap();
    (rec.finish(), powershift_sim::output::summary_json(&sc, &r))
}

#[test]
fn svg_is_xml_with_one_polyline_per_signal_and_every_legend_name() {
    let (t, s) = upshift();
    let svg = to_svg(&t, &FigureInfo::from_summary(&s)).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    // Data series are the polylines with one point per sample; event markers and legend
    // swatches have two points.
    let long: std::collections::BTreeSet<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| {
            n.attribute("points")
                .is_some_and(|p| p.split_whitespace().count() > 100)
        })
        .filter_map(|n| n.attribute("stroke").map(str::to_ascii_uppercase))
        .collect();
    assert_eq!(
        long.len(),
        SERIES.len(),
        "one colour of long lines per series"
    );
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(|t| t.trim().to_string())
        .collect();
    for s in SERIES {
        assert!(
            texts.iter().any(|t| t.starts_with(s.name)),
            "legend {}",
            s.name
        );
    }
    // Each series is drawn from its own data: its polylines in the panels (found by their
    // colour; a line is cut at its sharp turns, each piece starting where the last ended) have
    // one point per kept sample, and their pixel heights are a linear image of the values
    // (correlation -1, the y axis pointing down).
    let info = FigureInfo::from_summary(&s);
    for series in SERIES.iter().filter(|x| !x.column.is_empty()) {
        let colour = format!(
            "#{:02X}{:02X}{:02X}",
            series.color.0, series.color.1, series.color.2
        );
        // Series lines are 2 px wide (the demand 1 px); the axes are black lines of 1 px.
        let width = if series.column == "drive_torque_demand_nm" {
            "1"
        } else {
            "2"
        };
        let mut ys: Vec<f64> = Vec::new();
        for line in doc.descendants().filter(|n| {
            n.has_tag_name("polyline")
                && n.attribute("stroke")
                    .is_some_and(|c| c.eq_ignore_ascii_case(&colour))
                && n.attribute("stroke-width") == Some(width)
        }) {
            let pts: Vec<(f64, f64)> = line
                .attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let mut xy = p.split(',').map(|v| v.parse::<f64>().unwrap());
                    (xy.next().unwrap(), xy.next().unwrap())
                })
                .collect();
            // The legend's swatches are right of the panels.
            if pts
                .iter()
                .any(|p| p.0 >= f64::from(powershift_report::figure::LEGEND_X))
            {
                continue;
            }
            let skip = usize::from(!ys.is_empty());
            ys.extend(pts.iter().skip(skip).map(|p| p.1));
        }
        assert!(ys.len() > 100, "no polyline for {}", series.name);
        let vals = powershift_report::figure::series_values(&t, series, &info);
        assert_eq!(ys.len(), vals.len(), "{}", series.name);
        let n = ys.len() as f64;
        let (my, mv) = (ys.iter().sum::<f64>() / n, vals.iter().sum::<f64>() / n);
        let cov: f64 = ys.iter().zip(&vals).map(|(y, v)| (y - my) * (v - mv)).sum();
        let sy = ys.iter().map(|y| (y - my).powi(2)).sum::<f64>().sqrt();
        let sv = vals.iter().map(|v| (v - mv).powi(2)).sum::<f64>().sqrt();
        if sv > 0.0 && sy > 0.0 {
            // Pixel rounding keeps it from -1 exactly.
            assert!(
                cov / (sy * sv) < -0.98,
                "{}: correlation {}",
                series.name,
                cov / (sy * sv)
            );
        }
    }
    for phase in [
        "torque-release",
        "torque-handover",
        "inertia-smooth",
        "lockup-clamp",
    ] {
        assert!(texts.iter().any(|t| t == phase), "phase band {phase}");
    }
    assert!(
        texts.iter().any(|t| t == "lock-up clutch 2"),
        "lock-up marker"
    );
    assert!(texts.iter().any(|t| t.contains("time [s]")));
}

#[test]
fn png_has_the_documented_size_and_is_not_blank() {
    let (t, s) = upshift();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.png");
    to_png(&t, &FigureInfo::from_summary(&s), &path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
    let bpp = info.color_type.samples();
    let px = |x: u32, y: u32| {
        let i = (y as usize * info.width as usize + x as usize) * bpp;
        (buf[i], buf[i + 1], buf[i + 2])
    };
    let mut colours = std::collections::BTreeSet::new();
    for y in (0..HEIGHT).step_by(3) {
        for x in (0..WIDTH).step_by(3) {
            colours.insert(px(x, y));
        }
    }
    assert!(colours.len() >= 10, "{} colours", colours.len());
    // Inside the top panel's plot area the pixels vary.
    let area: std::collections::BTreeSet<_> = (100..900)
        .step_by(7)
        .flat_map(|x| (120..430).step_by(7).map(move |y| (x, y)))
        .map(|(x, y)| px(x, y))
        .collect();
    assert!(area.len() > 5, "plot area is uniform");
    // Every series is drawn: its exact colour covers many pixels of the panels (the legend
    // column, right of x = 1270, is left out).
    for s in SERIES.iter().filter(|s| !s.column.is_empty()) {
        let c = (s.color.0, s.color.1, s.color.2);
        let n = (0..HEIGHT)
            .flat_map(|y| (0..1270).map(move |x| (x, y)))
            .filter(|(x, y)| px(*x, *y) == c)
            .count();
        assert!(n > 300, "{} covers {n} pixels", s.name);
    }
}

#[test]
fn a_figure_from_the_trace_file_equals_the_one_made_in_memory() {
    let (t, s) = upshift();
    let dir = tempfile::tempdir().unwrap();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    powershift_sim::output::run_to_dir(&sc, dir.path(), false).unwrap();
    let from_file = powershift_report::read_table(dir.path(), &s).unwrap();
    let info = FigureInfo::from_summary(&s);
    assert_eq!(
        to_svg(&t, &info).unwrap(),
        to_svg(&from_file, &info).unwrap()
    );
}

#[test]
fn the_report_has_one_metrics_row_per_run_and_no_external_resource() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (i, name) in ["upshift.toml", "downshift.toml"].iter().enumerate() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name);
        let sc = Scenario::load(&p, &[]).unwrap();
        let d = dir.path().join(format!("r{i}"));
        powershift_sim::output::run_to_dir(&sc, &d, false).unwrap();
        runs.push(RunData::read(&d).unwrap());
    }
    let html = render(&runs, dir.path()).unwrap();
    assert_eq!(html.matches("<tr class=\"run\">").count(), 2);
    assert!(
        html.contains("(r0)") && html.contains("(r1)"),
        "runs labelled by their folders"
    );
    assert!(html.contains("class=\"best\""));
    assert!(
        html.contains("<tr class=\"diff\">"),
        "differing parameters highlighted"
    );
    // Self-contained: no script, no stylesheet link, nothing fetched (the SVG namespace URI
    // names a namespace, it is not fetched).
    for banned in [
        "<script",
        "<link",
        "src=\"http",
        "href=\"http",
        "url(http",
        "<img src=\"http",
    ] {
        assert!(!html.contains(banned), "{banned}");
    }
}

#[test]
fn a_shift_that_did_not_complete_is_never_marked_best_at_a_shift_metric() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let good = Scenario::load(&root.join("downshift.toml"), &[]).unwrap();
    let sets = vec![
        "start.speed_m_s=7".to_string(),
        "road.grade_percent=0".to_string(),
    ];
    let refused = Scenario::load(&root.join("downshift.toml"), &sets).unwrap();
    powershift_sim::output::run_to_dir(&good, &dir.path().join("good"), false).unwrap();
    powershift_sim::output::run_to_dir(&refused, &dir.path().join("refused"), false).unwrap();
    let runs = vec![
        RunData::read(&dir.path().join("good")).unwrap(),
        RunData::read(&dir.path().join("refused")).unwrap(),
    ];
    let html = render(&runs, dir.path()).unwrap();
    let row = |name: &str| {
        html.lines()
            .find(|l| l.contains(name) && l.contains("<tr class=\"run\">"))
            .unwrap()
            .to_string()
    };
    // Only the two whole-run columns may be best for the refused run.
    assert!(
        row("(refused)").matches("class=\"best\"").count() <= 2,
        "{}",
        row("(refused)")
    );
    assert!(
        row("(good)").matches("class=\"best\"").count() >= 9,
        "{}",
        row("(good)")
    );
}

#[test]
fn each_legend_name_plots_the_trace_column_it_names() {
    // The figure's contract with the trace: which column (and which gear ratio) each legend
    // entry is drawn from.
    let expected = [
        ("motor torque T_m", "motor_torque_nm", 0),
        ("clutch 1 torque T_c1", "clutch1_torque_nm", 0),
        ("clutch 2 torque T_c2", "clutch2_torque_nm", 0),
        ("clutch 1 capacity c_1", "clutch1_capacity_nm", 0),
        ("clutch 2 capacity c_2", "clutch2_capacity_nm", 0),
        ("drive torque demand T_d*", "drive_torque_demand_nm", 0),
        ("drive torque T_d", "drive_torque_nm", 0),
        ("motor speed w_m", "omega_m_rad_s", 0),
        ("clutch 1 output R_1 w_v", "omega_v_rad_s", 1),
        ("clutch 2 output R_2 w_v", "omega_v_rad_s", 2),
        ("slip s_1", "slip1_rad_s", 0),
        ("slip s_2", "slip2_rad_s", 0),
        ("zero", "", 0),
    ];
    let actual: Vec<_> = SERIES.iter().map(|s| (s.name, s.column, s.gear)).collect();
    assert_eq!(actual, expected);
}

/// Every text box of a figure lies on it, and no two overlap; the message names them.
fn assert_readable(what: &str, size: (u32, u32), boxes: &[powershift_report::layout::TextBox]) {
    assert!(boxes.len() > 10, "{what}: only {} texts", boxes.len());
    for b in boxes {
        assert!(
            b.x0 >= 0 && b.y0 >= 0 && b.x1 <= size.0 as i32 && b.y1 <= size.1 as i32,
            "{what}: {:?} runs off the {}x{} figure",
            b,
            size.0,
            size.1
        );
    }
    let clashes = powershift_report::layout::overlaps(boxes);
    assert!(
        clashes.is_empty(),
        "{what}: {} pairs of texts overlap, first {:?}",
        clashes.len(),
        clashes.first()
    );
}

/// The figures' table and summary of a scenario file with overrides.
fn run(file: &Path, sets: &[String]) -> (TraceTable, serde_json::Value) {
    let sc = Scenario::load(file, sets).unwrap();
    let mut rec = powershift_report::table_recorder(&sc);
    let r = powershift_sim::simulate(&sc, &mut rec).unwrap();
    (rec.finish(), powershift_sim::output::summary_json(&sc, &r))
}

#[test]
fn no_two_texts_overlap_on_the_figures_of_any_shipped_scenario() {
    // The boxes are those the figure code draws (a backend that keeps every text's box), on
    // every shipped scenario's run figure and, for a cycle, its cycle figure; and on a run ten
    // times longer than the shipped upshift.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "{files:?}");
    let mut cases: Vec<(String, Vec<String>)> = files
        .iter()
        .map(|f| (f.display().to_string(), Vec::new()))
        .collect();
    cases.push((
        dir.join("upshift.toml").display().to_string(),
        vec!["sim.duration_s=30".to_string()],
    ));
    for (file, sets) in cases {
        let (t, s) = run(Path::new(&file), &sets);
        let what = format!("{file} {sets:?}");
        let boxes =
            powershift_report::figure::text_boxes(&t, &FigureInfo::from_summary(&s)).unwrap();
        assert_readable(&format!("{what}: plot"), (WIDTH, HEIGHT), &boxes);
        if powershift_report::cycle::has_cycle(&s) {
            let boxes = powershift_report::cycle::text_boxes(&t, &s).unwrap();
            assert_readable(
                &format!("{what}: cycle"),
                powershift_report::cycle::SIZE,
                &boxes,
            );
        }
    }
}

#[test]
fn no_two_texts_overlap_on_a_sweep_s_pareto_figure_or_a_study_s_histograms() {
    use powershift_sim::sweep::{Axis, Objectives, points, run_all};
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/downshift.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let axes = [
        Axis::parse("controller.gamma_22=-5:-60:8").unwrap(),
        Axis::parse("controller.gamma_21=5:60:8").unwrap(),
    ];
    let pts = points(&axes);
    let rows = run_all(&text, "downshift", &[], &pts, 2, &|| {});
    let objectives: Vec<Objectives> = rows.iter().map(Objectives::of).collect();
    let fronts = powershift_sim::sweep::fronts(&objectives);
    let clouds = powershift_report::pareto::clouds(&fronts, objectives.iter());
    let fs = fronts.fronts();
    assert!(
        fs.iter().all(|f| f.points.len() >= 5),
        "fronts too small to test"
    );
    let boxes = powershift_report::pareto::text_boxes(&fs, &clouds).unwrap();
    assert_readable("pareto", powershift_report::pareto::SIZE, &boxes);
    // Some front points are numbered, and the table lists the same numbers.
    let numbered = boxes
        .iter()
        .filter(|b| b.text.trim().parse::<usize>().is_ok())
        .count();
    assert!(numbered >= 6, "{numbered} numbered points");

    let sc = Scenario::load(&file, &[]).unwrap();
    let spread = powershift_sim::robust::Spread::default();
    let sensors = powershift_sim::robust::SensorsSpec::REALISTIC;
    let samples: Vec<_> = (0..24)
        .map(|i| powershift_sim::robust::run_sample(&sc, &spread, &sensors, i, 100 + i))
        .collect();
    let study: Vec<_> = samples
        .iter()
        .map(powershift_sim::robust::StudyRow::of)
        .collect();
    let summary = powershift_sim::robust::summarize(&study);
    let boxes = powershift_report::histogram::text_boxes(&summary).unwrap();
    assert_readable("histograms", powershift_report::histogram::SIZE, &boxes);
    for (name, _) in powershift_sim::robust::STUDY_METRICS {
        let label = powershift_report::histogram::axis_label(name).unwrap();
        assert!(boxes.iter().any(|b| b.text == label), "x axis of {name}");
    }
    assert!(
        boxes.iter().any(|b| b.text.starts_with("p95 = ")),
        "p95 legend"
    );
}

#[test]
fn the_report_s_figures_scale_to_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    powershift_sim::output::run_to_dir(&sc, &dir.path().join("r"), false).unwrap();
    let runs = vec![RunData::read(&dir.path().join("r")).unwrap()];
    let html = render(&runs, dir.path()).unwrap();
    // Every inline SVG has a viewBox (plotters writes one) and the page's style sizes it to
    // the width of the page, never wider than it.
    assert!(html.contains(".fig svg{width:100%;max-width:1600px;height:auto"));
    assert!(!html.contains("overflow-x"));
    let svgs = html.matches("<svg ").count();
    assert_eq!(svgs, html.matches("viewBox=").count());
    let boxes = powershift_report::report::overlay_text_boxes(&runs).unwrap();
    assert_readable("overlay", powershift_report::report::OVERLAY_SIZE, &boxes);
    // Paths to the data are relative to the report.
    assert!(html.contains("<code>r/trace.csv</code>"), "relative path");
    assert!(
        !html.contains(&dir.path().display().to_string()),
        "no absolute path"
    );
}

#[test]
fn no_line_leaves_its_panel_even_at_a_spike() {
    // The fault scenario's drive torque spikes when clutch 1 locks again: a thick line's mitre
    // at such a turn once reached out of the panel, up through the labels to the title.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sensor-dropout.toml");
    let (t, s) = run(&file, &[]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.png");
    to_png(&t, &FigureInfo::from_summary(&s), &path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bpp = info.color_type.samples();
    let green = SERIES
        .iter()
        .find(|s| s.column == "drive_torque_nm")
        .unwrap()
        .color;
    // Above the first panel: the title and the label rows.
    let top = 40 + 17 * 4;
    let stray = (0..top as u32)
        .flat_map(|y| (0..1270u32).map(move |x| (x, y)))
        .filter(|(x, y)| {
            let i = (*y as usize * info.width as usize + *x as usize) * bpp;
            (buf[i], buf[i + 1], buf[i + 2]) == (green.0, green.1, green.2)
        })
        .count();
    assert_eq!(stray, 0, "the drive torque's line reaches above its panel");
}
