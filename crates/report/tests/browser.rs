//! The HTML report in a real headless browser (Debian's chromium): it renders without console
//! errors, its metrics table has one row per run, and a screenshot is not blank.
//!
//! `scripts/test` installs chromium when it is absent and sets `POWERSHIFT_REQUIRE_BROWSER=1`,
//! so in CI a missing browser fails this test. A plain `cargo test` on a machine without
//! chromium says it skipped the check.
use powershift_report::report::{RunData, render};
use powershift_sim::Scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("POWERSHIFT_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n)))
        .find(|p| p.is_file())
}

fn browser(bin: &Path, profile: &Path, args: &[&str]) -> std::process::Output {
    // The flags keep a headless chromium off the network (the machine has none) and quiet.
    let mut c = Command::new("timeout");
    c.arg("120").arg(bin).args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ]);
    c.arg(format!("--user-data-dir={}", profile.display()));
    c.args(args).output().expect("chromium starts")
}

#[test]
fn the_report_renders_in_chromium_without_errors_one_row_per_run_and_not_blank() {
    let Some(bin) = chromium() else {
        if std::env::var("POWERSHIFT_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("chromium is required (POWERSHIFT_REQUIRE_BROWSER=1) but was not found");
        }
        eprintln!("browser check skipped: no chromium here (scripts/test installs it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (i, name) in ["upshift.toml", "downshift.toml"].iter().enumerate() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name);
        let sc = Scenario::load(&p, &[]).unwrap();
        let d = dir.path().join(format!("run{i}"));
        powershift_sim::output::run_to_dir(&sc, &d, false).unwrap();
        runs.push(RunData::read(&d).unwrap());
    }
    let html = dir.path().join("report.html");
    std::fs::write(&html, render(&runs, dir.path()).unwrap()).unwrap();
    let url = format!("file://{}", html.display());

    let out = browser(&bin, &dir.path().join("profile-dom"), &["--dump-dom", &url]);
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The report has no script: any console message at all (chromium logs console.error at
    // INFO level) is a fault, and so is any failed load.
    let console: Vec<&str> = stderr
        .lines()
        .filter(|l| {
            l.contains(":CONSOLE")
                || l.contains("Failed to load")
                || l.contains("ERR_FILE_NOT_FOUND")
        })
        .collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    assert_eq!(
        dom.matches("<tr class=\"run\">").count(),
        runs.len(),
        "one metrics row per run"
    );

    let shot = dir.path().join("shot.png");
    let out = browser(
        &bin,
        &dir.path().join("profile-shot"),
        &[
            "--window-size=1400,1600",
            "--hide-scrollbars",
            &format!("--screenshot={}", shot.display()),
            &url,
        ],
    );
    assert!(
        out.status.success() && shot.exists(),
        "screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bpp = info.color_type.samples();
    let colours: std::collections::BTreeSet<(u8, u8, u8)> = buf[..info.buffer_size()]
        .chunks(bpp)
        .step_by(37)
        .map(|p| (p[0], p[1], p[2]))
        .collect();
    assert!(
        colours.len() >= 10,
        "the screenshot is blank ({} colours)",
        colours.len()
    );
    // The metrics table's best cells (their green background) are on screen.
    let has = |c: (u8, u8, u8)| {
        buf[..info.buffer_size()]
            .chunks(bpp)
            .any(|p| (p[0], p[1], p[2]) == c)
    };
    assert!(has((0xd8, 0xf5, 0xd0)), "no best-value cell rendered");
}
