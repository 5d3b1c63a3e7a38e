//! `powershift envelope`: a scenario's shift over grade × demand × start speed
//! ([`powershift_sim::envelope`]), its rows streamed to `envelope.csv`, its maps drawn from that
//! file, and a short summary printed.
use anyhow::{Context, Result};
use powershift_report::envelope::{Metric, map_png, map_svg};
use powershift_sim::envelope::{self, EnvelopeGrid, Flags, Record, Tally, Targets};
use powershift_sim::shard::{Manifest, Shard, fingerprint};
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

/// The arguments of `powershift envelope`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML) with a power shift; its own grade, demand and start speed are
    /// replaced at each point.
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Grades [%], START:STOP:N (a downhill range starts with a minus: `--grade -10:0:3`).
    #[arg(long, value_name = "START:STOP:N", default_value = Flags::GRADE, allow_hyphen_values = true)]
    pub grade: String,
    /// Demands relative to each point's road: 0 is the road's resistance at the grade and start
    /// speed, 1 the shift's static limit (the least of η R_k T_max and the clutches'
    /// capacities), START:STOP:N [default: 0:1:6].
    #[arg(long, value_name = "START:STOP:N", allow_hyphen_values = true)]
    pub demand: Option<String>,
    /// Demands in N m instead, the same at every grade, START:STOP:N.
    #[arg(
        long = "demand-nm",
        value_name = "START:STOP:N",
        allow_hyphen_values = true
    )]
    pub demand_nm: Option<String>,
    /// Start speeds [m/s], START:STOP:N.
    #[arg(long, value_name = "START:STOP:N", default_value = Flags::SPEED, allow_hyphen_values = true)]
    pub speed: String,
    /// Threads [default: all cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a scenario key at every point (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Run only shard K of N (points i with i % N == K-1); join shards with `powershift merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// What the study was: `envelope.toml`, in every folder it writes, so that a merge draws the
/// maps with the same title.
const INFO: &str = "envelope.toml";

/// The maps' files.
fn map_files() -> Vec<String> {
    Metric::ALL
        .iter()
        .flat_map(|m| [format!("{}.svg", m.stem()), format!("{}.png", m.stem())])
        .collect()
}

/// Runs the study and writes its files.
pub fn run(a: &Args) -> Result<()> {
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(|e| anyhow::anyhow!(e))?;
    let base = crate::files::load(&a.scenario, &a.sets)?;
    let text = std::fs::read_to_string(&a.scenario)
        .with_context(|| format!("reading {}", a.scenario.display()))?;
    let flags = Flags {
        grade: a.grade.clone(),
        demand: a.demand.clone(),
        demand_nm: a.demand_nm.clone(),
        speed: a.speed.clone(),
    };
    let grid = EnvelopeGrid::new(&base, &flags)?;
    let maps = map_files();
    let mut files: Vec<&str> = vec!["envelope.csv", INFO];
    if shard.is_some() {
        files.push("shard.toml");
    } else {
        files.extend(maps.iter().map(String::as_str));
    }
    let out = a.out.as_path();
    crate::files::refuse_overwrite(out, &files, a.force)?;
    crate::files::create_folder(out)?;
    let s = shard.unwrap_or(Shard::ALL);
    let owned = (0..grid.len()).filter(|&i| s.owns(i)).count();
    let threads = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(owned as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let targets = Targets::ISSUE_19;
    // Rows go to a temporary file renamed into place at the end: an interrupted study leaves
    // no half-written envelope.csv.
    let tmp = out.join(".envelope.csv.tmp");
    let file = std::fs::File::create(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
    let mut w = BufWriter::new(file);
    let streamed = w
        .write_all(envelope::row::header().as_bytes())
        .and_then(|()| {
            powershift_sim::sweep::stream_indexed(
                grid.len(),
                &|i| s.owns(i),
                threads,
                &|i| {
                    let r = envelope::run_point(&text, &base.name, &a.sets, &grid.point(i));
                    bar.inc(1);
                    r
                },
                &mut |i, r| w.write_all(r.csv_line(i, &targets).as_bytes()),
            )
        })
        .and_then(|()| w.flush());
    bar.finish_and_clear();
    drop(w);
    if let Err(e) = streamed {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", tmp.display()));
    }
    std::fs::rename(&tmp, out.join("envelope.csv"))
        .with_context(|| format!("writing {}", out.join("envelope.csv").display()))?;
    let shift = grid.shift_name();
    let title = if base.name == shift {
        base.name.clone()
    } else {
        format!("{} ({shift})", base.name)
    };
    crate::files::write_atomic(out, INFO, info_text(&title, a))?;
    if let Some(s) = shard {
        let m = Manifest {
            kind: "envelope".into(),
            shard: format!("{}/{}", s.k, s.n),
            points: grid.len(),
            fingerprint: fingerprint(
                &text,
                &[a.grade.clone(), demand_spec(a), a.speed.clone()],
                &a.sets,
            ),
        };
        crate::files::write_atomic(out, "shard.toml", crate::files::toml_string(&m)?)?;
        say!(
            "powershift envelope: {title}, shard {}/{} ({owned} of {} points on {threads} threads)",
            s.k,
            s.n,
            grid.len()
        );
        for f in &files {
            say!("  wrote {}", out.join(f).display());
        }
        return Ok(());
    }
    let tally = write_maps(out, &title)?;
    say!(
        "powershift envelope: {title}, {} points on {threads} threads",
        grid.len()
    );
    print_tally(&tally, &a.scenario, &a.sets);
    for f in &files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}

/// The demand flag as given, for the fingerprint.
fn demand_spec(a: &Args) -> String {
    match (&a.demand, &a.demand_nm) {
        (_, Some(n)) => format!("nm:{n}"),
        (Some(f), None) => f.clone(),
        (None, None) => Flags::DEMAND.to_string(),
    }
}

/// `envelope.toml`: the title, and the settings that made the study.
fn info_text(title: &str, a: &Args) -> String {
    let q = |s: &str| serde_json::to_string(s).unwrap_or_default();
    let sets: Vec<String> = a.sets.iter().map(|s| q(s)).collect();
    format!(
        "title = {}\nscenario = {}\ngrade = {}\ndemand = {}\nspeed = {}\nsets = [{}]\n",
        q(title),
        q(&a.scenario.display().to_string()),
        q(&a.grade),
        q(&demand_spec(a)),
        q(&a.speed),
        sets.join(", ")
    )
}

/// The title of a folder's `envelope.toml`.
fn title_of(dir: &Path) -> Result<String> {
    let p = dir.join(INFO);
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    text.lines()
        .find_map(|l| l.strip_prefix("title = "))
        .and_then(|t| serde_json::from_str::<String>(t).ok())
        .with_context(|| format!("{}: no title line", p.display()))
}

/// Reads `out/envelope.csv` back, draws the maps, and adds its rows up.
pub fn write_maps(out: &Path, title: &str) -> Result<Tally> {
    let csv = out.join("envelope.csv");
    let text =
        std::fs::read_to_string(&csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut records = Vec::new();
    let mut tally = Tally::default();
    for (n, line) in text.lines().enumerate().skip(1) {
        let r = Record::parse(line).with_context(|| {
            format!(
                "{} line {}: a row that does not parse",
                csv.display(),
                n + 1
            )
        })?;
        tally.add(&r);
        records.push(r);
    }
    for m in Metric::ALL {
        let svg = map_svg(&records, m, title)
            .map_err(|e| anyhow::anyhow!("drawing {}.svg: {e}", m.stem()))?;
        crate::files::write_atomic(out, &format!("{}.svg", m.stem()), svg)?;
        // The bitmap backend picks its encoder from the file name: the temporary keeps `.png`.
        let tmp = out.join(format!(".{}.tmp.png", m.stem()));
        map_png(&records, m, title, &tmp)
            .map_err(|e| anyhow::anyhow!("drawing {}.png: {e}", m.stem()))?;
        let png = out.join(format!("{}.png", m.stem()));
        std::fs::rename(&tmp, &png).with_context(|| format!("writing {}", png.display()))?;
    }
    Ok(tally)
}

/// The summary lines: points, feasible, success among them, the worst with its rerun.
fn print_tally(t: &Tally, scenario: &Path, sets: &[String]) {
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "-".to_string()
        } else {
            format!("{:.1} %", 100.0 * a as f64 / b as f64)
        }
    };
    say!(
        "  {} points, {} feasible at the request; {} of the feasible meet the targets ({})",
        t.points,
        t.feasible,
        t.feasible_success,
        pct(t.feasible_success, t.feasible)
    );
    say!(
        "  {} infeasible points meet them anyway; {} points did not run",
        t.infeasible_success,
        t.errors
    );
    if let Some(w) = &t.worst {
        let mut cmd = format!("powershift run {}", scenario.display());
        for s in sets {
            cmd.push_str(&format!(" --set '{s}'"));
        }
        cmd.push_str(&format!(
            " --set road.grade_percent={:?} --set demand.drive_torque_nm={:?} --set start.speed_m_s={:?}",
            w.grade_percent, w.demand_nm, w.speed_m_s
        ));
        say!(
            "  worst feasible point: {} % grade, {:.0} N m, {} m/s: {}",
            w.grade_percent,
            w.demand_nm,
            w.speed_m_s,
            w.failure
        );
        say!("  rerun it: {cmd} --out worst");
    }
}

/// `powershift merge` of envelope shards: `envelope.csv` joined, `envelope.toml` copied, the
/// maps drawn, as one unsharded study writes them.
pub fn merge(
    shards: &[(String, String, String)],
    first: &Path,
    out: &Path,
    force: bool,
) -> Result<()> {
    let csv = envelope::merge(shards).map_err(|e| anyhow::anyhow!(e))?;
    let maps = map_files();
    let mut files: Vec<&str> = vec!["envelope.csv", INFO];
    files.extend(maps.iter().map(String::as_str));
    crate::files::refuse_overwrite(out, &files, force)?;
    crate::files::create_folder(out)?;
    let title = title_of(first)?;
    let info = std::fs::read_to_string(first.join(INFO))
        .with_context(|| format!("reading {}", first.join(INFO).display()))?;
    crate::files::write_atomic(out, "envelope.csv", csv)?;
    crate::files::write_atomic(out, INFO, info)?;
    let t = write_maps(out, &title)?;
    say!(
        "powershift merge: {} envelope shards, {} points",
        shards.len(),
        t.points
    );
    for f in &files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}
