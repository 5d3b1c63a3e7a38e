//! `powershift fmu`: packs an FMI 2.0 co-simulation FMU.
//!
//! The archive holds `modelDescription.xml` (made from the variable table of
//! `powershift-fmi` and the scenario's values), `binaries/linux64/<modelIdentifier>.so` (the
//! `powershift-fmu` library, the same file for both variants) and `resources/scenario.toml`,
//! the resolved scenario whose values the instance starts from. Entries are stored in a fixed
//! order with a fixed timestamp, so the same inputs give the same bytes.
use anyhow::{Context, Result};
use powershift_fmi::{Instance, Variant};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The shipped upshift, the default scenario of an FMU.
const UPSHIFT: &str = include_str!("../../../scenarios/upshift.toml");

/// The arguments of `powershift fmu`.
#[derive(clap::Args)]
pub struct Args {
    /// The FMU file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// The controller alone (inputs: measured speeds, demand, target gear; outputs:
    /// commands and phase) instead of drivetrain and controller.
    #[arg(long)]
    pub controller_only: bool,
    /// Scenario whose machine, calibration, period and start give the parameters' start
    /// values (default: the shipped upshift).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// The FMU's shared library (default: libpowershift_fmu.so beside this executable,
    /// built by `cargo build --release -p powershift-fmu`).
    #[arg(long)]
    pub lib: Option<PathBuf>,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// What the command was asked, typed.
pub struct Build<'a> {
    pub out: &'a Path,
    pub controller_only: bool,
    pub scenario: Option<&'a Path>,
    pub sets: &'a [String],
    pub lib: Option<&'a Path>,
    pub force: bool,
}

fn default_lib() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    // Beside the executable, or one level up when it runs from target/*/deps (tests).
    [dir.to_path_buf(), dir.parent()?.to_path_buf()]
        .into_iter()
        .map(|d| d.join("libpowershift_fmu.so"))
        .find(|p| p.exists())
}

/// Builds the FMU asked for.
pub fn run(a: &Args) -> Result<()> {
    build(&Build {
        out: &a.out,
        controller_only: a.controller_only,
        scenario: a.scenario.as_deref(),
        sets: &a.sets,
        lib: a.lib.as_deref(),
        force: a.force,
    })
}

/// Writes the FMU.
fn build(b: &Build) -> Result<()> {
    anyhow::ensure!(
        b.force || !b.out.exists(),
        "{} exists; pass --force to overwrite it",
        b.out.display()
    );
    let variant = if b.controller_only {
        Variant::ControllerOnly
    } else {
        Variant::ClosedLoop
    };
    let (text, name) = match b.scenario {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            p.file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned()),
        ),
        None => (UPSHIFT.to_string(), "upshift".to_string()),
    };
    // The scenario as resolved (with --set applied), so that the FMU's resource is one file
    // that loads on its own.
    let sc = powershift_sim::Scenario::from_toml_str(&text, &name, b.sets)?;
    let resolved = powershift_sim::Scenario::resolved_text(&text, &name, b.sets)?;
    let source = b.scenario.map_or("the shipped upshift".to_string(), |p| {
        p.display().to_string()
    });
    let inst =
        Instance::from_source(variant, &resolved, &source).map_err(|e| anyhow::anyhow!(e.0))?;
    let xml = powershift_fmi::xml::model_description(&inst, sc.duration_s)
        .map_err(|e| anyhow::anyhow!(e))?;
    let lib = match b.lib {
        Some(p) => p.to_path_buf(),
        None => default_lib().context(
            "libpowershift_fmu.so is not beside this executable: build it with \
             `cargo build --release -p powershift-fmu`, or pass --lib PATH",
        )?,
    };
    let so = std::fs::read(&lib).with_context(|| format!("reading {}", lib.display()))?;
    anyhow::ensure!(
        so.starts_with(b"\x7fELF"),
        "{} is not an ELF shared library",
        lib.display()
    );

    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut buf);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644);
        let entries: [(String, &[u8]); 3] = [
            ("modelDescription.xml".into(), xml.as_bytes()),
            (
                format!("binaries/linux64/{}.so", variant.model_identifier()),
                &so,
            ),
            ("resources/scenario.toml".into(), resolved.as_bytes()),
        ];
        for (path, body) in entries {
            zip.start_file(path.as_str(), opts)?;
            zip.write_all(body)?;
        }
        zip.finish()?;
    }
    if let Some(dir) = b.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = b.out.with_extension("fmu.tmp");
    std::fs::write(&tmp, buf.into_inner()).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, b.out).with_context(|| format!("writing {}", b.out.display()))?;
    say!(
        "powershift fmu: {} ({}, scenario {}, {} variables)",
        b.out.display(),
        variant.model_identifier(),
        sc.name,
        inst.vars().len()
    );
    Ok(())
}
