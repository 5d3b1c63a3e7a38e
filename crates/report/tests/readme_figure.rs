//! The figures shown in the README and docs are what the shipped command makes today: each is
//! regenerated from its scenario and compared with the committed PNG, pixel for pixel, with no
//! tolerance: a change in any number of the title shows.
//!
//! To refresh them after a change that is meant to change them:
//! `cargo run --release -- run scenarios/upshift.toml --out out/upshift --force` then copy
//! `out/upshift/plot.png` to `docs/figures/upshift.png` (likewise for the downshift; for the
//! load-and-carry cycle, `out/load-and-carry/cycle.png` to `docs/figures/load-and-carry.png`).
use std::path::Path;

fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn check(scenario: &str, committed: &str) {
    check_file(scenario, committed, powershift_report::PNG_FILE);
}

fn check_file(scenario: &str, committed: &str, made: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = powershift_sim::Scenario::load(&root.join(scenario), &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    powershift_sim::output::run_to_dir(&sc, dir.path(), false).unwrap();
    powershift_report::write_figures(dir.path()).unwrap();
    let png = dir.path().join(made);
    let (w0, h0, a) = pixels(&root.join(committed));
    let (w1, h1, b) = pixels(&png);
    assert_eq!((w0, h0), (w1, h1), "{committed}: size");
    let bpp = a.len() / (w0 as usize * h0 as usize);
    let differing = a
        .chunks(bpp)
        .zip(b.chunks(bpp))
        .filter(|(x, y)| x != y)
        .count();
    let allowed = 0;
    assert!(
        differing <= allowed,
        "{committed} is stale: {differing} pixels differ; regenerate it (see this file's header)"
    );
}

#[test]
fn the_committed_upshift_figure_is_current() {
    check("scenarios/upshift.toml", "docs/figures/upshift.png");
}

#[test]
fn the_committed_downshift_figure_is_current() {
    check("scenarios/downshift.toml", "docs/figures/downshift.png");
}

#[test]
fn the_committed_load_and_carry_figure_is_current() {
    check_file(
        "scenarios/load-and-carry.toml",
        "docs/figures/load-and-carry.png",
        powershift_report::cycle::PNG_FILE,
    );
}
