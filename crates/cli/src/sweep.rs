//! `powershift sweep`: a grid of points run in parallel, its rows streamed to `sweep.csv` as
//! they come, so that memory stays flat however many points the grid has.
use anyhow::{Context, Result};
use powershift_sim::front::Fronts;
use powershift_sim::shard::{Manifest, Shard, fingerprint};
use powershift_sim::sweep::{self, Grid, Objectives};
use std::io::{BufRead, BufReader, BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

/// The arguments of `powershift sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// A grid axis KEY=START:STOP:N, e.g. controller.gamma_22=-5:-60:12 (repeatable).
    #[arg(long = "grid", value_name = "KEY=START:STOP:N", required = true)]
    pub grid: Vec<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Threads [default: all cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a scenario key at every point (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Run only shard K of N (points i with i % N == K-1): DIR/sweep.csv holds its rows and
    /// DIR/shard.toml says what it was cut from; join shards with `powershift merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
    /// Draw the optimum's minimum time against the step and RMS bounds on DIR/pareto.svg: a
    /// front.csv written by `powershift optimal --objective time --front`.
    #[arg(long, value_name = "FRONT_CSV")]
    pub optimum: Option<PathBuf>,
    /// Draw another sweep's fronts beside this one's on DIR/pareto.svg: LABEL=PARETO_CSV, the
    /// pareto.csv of that sweep (e.g. the paper's engagement beside the landing's).
    #[arg(long = "compare", value_name = "LABEL=PARETO_CSV")]
    pub compare: Vec<String>,
}

/// Runs the sweep and writes its files.
pub fn run(a: &Args) -> Result<()> {
    let mut bounds = match &a.optimum {
        None => Vec::new(),
        Some(p) => optimum_bounds(p)?,
    };
    for c in &a.compare {
        bounds.extend(compared_fronts(c)?);
    }
    sweep_into(
        &a.scenario,
        &a.grid,
        &a.out,
        a.jobs,
        &a.sets,
        a.shard.as_deref(),
        a.force,
        &bounds,
    )
}

/// The two curves of an optimum's `front.csv`, for the Pareto figure.
fn optimum_bounds(path: &Path) -> Result<Vec<powershift_report::pareto::Bound>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("--optimum {}", path.display()))?;
    let points = powershift_optimal::front::parse_csv(&text)
        .map_err(|e| anyhow::anyhow!("--optimum {}: {e}", path.display()))?;
    let mut out = Vec::new();
    for (front, what) in [("step", "RMS"), ("rms", "|step|")] {
        let pts: Vec<_> = points.iter().filter(|p| p.curve == front).collect();
        let drawn: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| {
                let y = if front == "step" {
                    p.step_bound_nm
                } else {
                    p.rms_bound_rel
                };
                p.min_time_s.map(|t| (t, y))
            })
            .collect();
        if drawn.is_empty() {
            continue;
        }
        let at = if front == "step" {
            format!("{:.2} %", 100.0 * pts[0].rms_bound_rel)
        } else {
            format!("{:.0} N m", pts[0].step_bound_nm)
        };
        out.push(powershift_report::pareto::Bound {
            front: front.to_string(),
            label: format!("optimum: minimum time, {what} <= {at}"),
            points: drawn,
            rgb: powershift_report::pareto::OPTIMUM_RGB,
        });
    }
    Ok(out)
}

/// The fronts of another sweep's `pareto.csv` (`--compare LABEL=PARETO_CSV`), one curve a
/// panel, in order of duration.
fn compared_fronts(arg: &str) -> Result<Vec<powershift_report::pareto::Bound>> {
    let (label, path) = arg
        .split_once('=')
        .filter(|(l, p)| !l.is_empty() && !p.is_empty())
        .ok_or_else(|| anyhow::anyhow!("--compare {arg:?}: expected LABEL=PARETO_CSV"))?;
    let text = std::fs::read_to_string(path).with_context(|| format!("--compare {path}"))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let (Some(f), Some(x), Some(y)) = (col("front"), col("shift_duration_s"), col("y")) else {
        anyhow::bail!("--compare {path}: not a pareto.csv (columns front, shift_duration_s, y)");
    };
    let mut out: Vec<powershift_report::pareto::Bound> = Vec::new();
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let num = |i: usize| -> Result<f64> {
            let v: f64 = cells
                .get(i)
                .and_then(|c| c.parse().ok())
                .ok_or_else(|| anyhow::anyhow!("--compare {path} line {}: a bad number", n + 2))?;
            if !v.is_finite() {
                anyhow::bail!("--compare {path} line {}: a non-finite number", n + 2);
            }
            Ok(v)
        };
        let front = cells.get(f).copied().unwrap_or("").to_string();
        let point = (num(x)?, num(y)?);
        match out.iter_mut().find(|b| b.front == front) {
            Some(b) => b.points.push(point),
            None => out.push(powershift_report::pareto::Bound {
                label: format!("{label}: front"),
                front,
                points: vec![point],
                rgb: powershift_report::pareto::COMPARED_RGB,
            }),
        }
    }
    for b in &mut out {
        b.points.sort_by(|p, q| p.0.total_cmp(&q.0));
    }
    Ok(out)
}

/// Runs the sweep of the scenario at `path` over `grid` and writes its files into `out`.
fn sweep_into(
    path: &Path,
    grid: &[String],
    out: &Path,
    jobs: Option<usize>,
    sets: &[String],
    shard: Option<&str>,
    force: bool,
    bounds: &[powershift_report::pareto::Bound],
) -> Result<()> {
    let axes = grid
        .iter()
        .map(|g| sweep::Axis::parse(g))
        .collect::<Result<Vec<_>, _>>()?;
    let shard = shard
        .map(Shard::parse)
        .transpose()
        .map_err(|e| anyhow::anyhow!(e))?;
    // The base scenario must load on its own, so that a typo fails at once and not per point.
    let base = crate::files::load(path, sets)?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let g = Grid { axes };
    // Every grid key must be a scenario key: a typo fails at once, not as rows of errors.
    if !g.is_empty() {
        let mut with: Vec<String> = sets.to_vec();
        with.extend(g.point(0).iter().map(|(k, v)| format!("{k}={v:?}")));
        // Other errors (a value out of range at this point) are rows of their own.
        if let Err(e @ powershift_sim::scenario::ScenarioError::UnknownKey { .. }) =
            powershift_sim::Scenario::from_toml_str(&text, &base.name, &with)
        {
            anyhow::bail!("--grid: {e}");
        }
    }
    let files: &[&str] = if shard.is_some() {
        &["sweep.csv", "shard.toml"]
    } else {
        &["sweep.csv", "pareto.csv", "pareto.svg", "pareto.png"]
    };
    crate::files::refuse_overwrite(out, files, force)?;
    crate::files::create_folder(out)?;
    let s = shard.unwrap_or(Shard::ALL);
    let owned = (0..g.len()).filter(|&i| s.owns(i)).count();
    let threads = jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(owned as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let tick = || bar.inc(1);

    // Rows go to a temporary file and are renamed into place at the end: an interrupted sweep
    // leaves no half-written sweep.csv.
    let tmp = out.join(".sweep.csv.tmp");
    let file = std::fs::File::create(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
    let mut w = BufWriter::new(file);
    let mut fronts = Fronts::default();
    let (mut rows, mut failed, mut completed) = (0usize, 0usize, 0usize);
    let streamed = w
        .write_all(sweep::sweep_header(&g.axes).as_bytes())
        .and_then(|()| {
            sweep::run_stream(
                &text,
                &base.name,
                sets,
                &g,
                &|i| s.owns(i),
                threads,
                &tick,
                &mut |i, r| {
                    rows += 1;
                    failed += usize::from(r.outcome.is_err());
                    completed += usize::from(matches!(&r.outcome, Ok(Some(m)) if m.completed));
                    fronts.add(i, &Objectives::of(&r));
                    w.write_all(sweep::sweep_row(i, &r).as_bytes())
                },
            )
        })
        .and_then(|()| w.flush());
    bar.finish_and_clear();
    drop(w);
    if let Err(e) = streamed {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", tmp.display()));
    }
    std::fs::rename(&tmp, out.join("sweep.csv"))
        .with_context(|| format!("writing {}", out.join("sweep.csv").display()))?;

    if let Some(s) = shard {
        let m = Manifest {
            kind: "sweep".into(),
            shard: format!("{}/{}", s.k, s.n),
            points: g.len(),
            fingerprint: fingerprint(&text, grid, sets),
        };
        crate::files::write_atomic(out, "shard.toml", crate::files::toml_string(&m)?)?;
    } else {
        let keys: Vec<String> = g.axes.iter().map(|a| a.key.clone()).collect();
        write_fronts_bounded(out, &keys, &fronts, bounds)?;
    }
    let of = shard.map_or(String::new(), |s| {
        format!(", shard {}/{} of {}", s.k, s.n, g.len())
    });
    say!(
        "powershift sweep: {} ({rows} points on {threads} threads{of})",
        base.name
    );
    say!("  {completed} shifts completed, {failed} points failed (their rows say why)");
    for f in files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}

/// `pareto.csv` from the fronts, and `pareto.svg` and `pareto.png` with their grey cloud read back row by row from
/// the `sweep.csv` just written, so that no point is held for the figure either.
pub fn write_fronts_streamed(out: &Path, keys: &[String], fronts: &Fronts) -> Result<()> {
    write_fronts_bounded(out, keys, fronts, &[])
}

/// [`write_fronts_streamed`] with the optimum's `bounds` drawn on the figure.
fn write_fronts_bounded(
    out: &Path,
    keys: &[String],
    fronts: &Fronts,
    bounds: &[powershift_report::pareto::Bound],
) -> Result<()> {
    crate::files::write_atomic(out, "pareto.csv", fronts.csv(keys))?;
    let csv = out.join("sweep.csv");
    let reader = BufReader::new(
        std::fs::File::open(&csv).with_context(|| format!("reading {}", csv.display()))?,
    );
    let fs = fronts.fronts();
    let mut clouds: Vec<_> = fs
        .iter()
        .map(|f| powershift_sim::front::Cloud::new(f.bounds))
        .collect();
    for (n, line) in reader.lines().enumerate().skip(1) {
        let line = line.with_context(|| format!("reading {}", csv.display()))?;
        let o = Objectives::parse_row(keys, &line).with_context(|| {
            format!(
                "{} line {}: a row that does not parse",
                csv.display(),
                n + 1
            )
        })?;
        for (c, f) in clouds.iter_mut().zip(&fs) {
            c.add(o.duration_s, f.y_of(&o));
        }
    }
    crate::files::write_atomic(
        out,
        "pareto.svg",
        powershift_report::pareto::pareto_svg_bounded(&fs, &clouds, bounds)
            .map_err(|e| anyhow::anyhow!("drawing pareto.svg: {e}"))?,
    )?;
    // The bitmap backend picks its encoder from the file name: the temporary keeps `.png`.
    let tmp = out.join(".pareto.tmp.png");
    powershift_report::pareto::pareto_png_bounded(&fs, &clouds, bounds, &tmp)
        .map_err(|e| anyhow::anyhow!("drawing pareto.png: {e}"))?;
    std::fs::rename(&tmp, out.join("pareto.png"))
        .with_context(|| format!("writing {}", out.join("pareto.png").display()))
}
