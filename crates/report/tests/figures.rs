//! The run figure and the report, checked as a reader would: the SVG is well-formed and holds
//! every signal with its legend name, the PNG has the documented size and is not blank, and
//! the report has one row per run.
use powershift_report::figure::{HEIGHT, SERIES, WIDTH};
use powershift_report::report::{RunData, render};
use powershift_report::{FigureInfo, TraceTable, to_png, to_svg};
use powershift_sim::Scenario;
use powershift_sim::recorder::MemoryRecorder;
use std::path::Path;

fn upshift() -> (TraceTable, serde_json::Value) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    let mut rec = MemoryRecorder::default();
    let r = powershift_sim::simulate(&sc, &mut rec).unwrap();
    (
        TraceTable::from_rows(&rec.rows),
        powershift_sim::output::summary_json(&sc, &r),
    )
}

#[test]
fn svg_is_xml_with_one_polyline_per_signal_and_every_legend_name() {
    let (t, s) = upshift();
    let svg = to_svg(&t, &FigureInfo::from_summary(&s)).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    // Data series are the polylines with one point per sample; event markers and legend
    // swatches have two points.
    let long = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| {
            n.attribute("points")
                .is_some_and(|p| p.split_whitespace().count() > 100)
        })
        .count();
    assert_eq!(long, SERIES.len());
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
}

#[test]
fn a_figure_from_the_trace_file_equals_the_one_made_in_memory() {
    let (t, s) = upshift();
    let dir = tempfile::tempdir().unwrap();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    powershift_sim::output::run_to_dir(&sc, dir.path(), false).unwrap();
    let from_file = TraceTable::from_csv(&dir.path().join("trace.csv")).unwrap();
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
    let html = render(&runs).unwrap();
    assert_eq!(html.matches("<tr class=\"run\">").count(), 2);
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
