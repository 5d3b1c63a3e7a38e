//! `powershift robust`: a Monte Carlo study of the nominal controller against drawn machines.
use anyhow::{Context, Result};
use powershift_sim::robust::{self as mc, Limits, MetricSummary, SensorsSpec, Spread};
use powershift_sim::shard::{Manifest, Shard, fingerprint};
use std::path::{Path, PathBuf};

/// The arguments of `powershift robust`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML); its machine is the controller's nominal model.
    pub scenario: PathBuf,
    /// Number of samples.
    #[arg(long, default_value_t = 200)]
    pub samples: u64,
    /// Shifts of each drawn machine, one after the other, each a power-up with the friction
    /// gains the last one adapted (what a TCU keeps in non-volatile memory); the success rate
    /// is reported by shift.
    #[arg(long, default_value_t = 1)]
    pub shifts_per_machine: u32,
    /// Seed of the study (each sample's own seed is derived from it).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only shard K of N of the samples (index i with i % N == K-1); join with `merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Rerun only the sample with this seed (from samples.csv or summary.csv) and print it.
    #[arg(long, value_name = "SAMPLE_SEED")]
    pub rerun: Option<u64>,
    /// Output folder (not needed with --rerun; with it, the rerun's trace.csv, summary.json
    /// and figures, plot.png and estimate.png, go there).
    #[arg(long, required_unless_present = "rerun")]
    pub out: Option<PathBuf>,
    /// With --rerun and --out: also write the rerun's trace.mf4 (ASAM MDF 4).
    #[arg(long, requires = "rerun")]
    pub mdf: bool,
    /// Threads [default: all cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Relative half-width of J_m and J_v.
    #[arg(long, default_value_t = 0.2)]
    pub inertia_rel: f64,
    /// Relative half-width of the actuator time constants.
    #[arg(long, default_value_t = 0.3)]
    pub theta_rel: f64,
    /// Relative half-width of eta.
    #[arg(long, default_value_t = 0.05)]
    pub eta_rel: f64,
    /// Relative half-width of the clutch friction gains.
    #[arg(long, default_value_t = 0.15)]
    pub clutch_gain_rel: f64,
    /// Half-width of the road grade [%].
    #[arg(long, default_value_t = 3.0)]
    pub grade_percent: f64,
    /// Half-width of the rolling resistance coefficient.
    #[arg(long, default_value_t = 0.01)]
    pub rolling: f64,
    /// Relative half-width of a compliant driveline's shaft stiffness (drawn only when the
    /// scenario's driveline is compliant).
    #[arg(long, default_value_t = 0.3)]
    pub shaft_stiffness_rel: f64,
    /// The speed pickups: `scenario` (its `[sensors]`; the realistic preset if it has none),
    /// `realistic` or `ideal`. Change one setting with --set sensors.motor.noise_rad_s=0.3.
    #[arg(long, default_value = "scenario", value_parser = ["scenario", "realistic", "ideal"])]
    pub sensors: String,
    /// Latency each real pickup adds, unknown to the controller: uniform up to this [s].
    #[arg(long, default_value_t = 0.001)]
    pub latency_s: f64,
    /// The task's jitter: each command acts late by up to this fraction of the period.
    #[arg(long, default_value_t = 0.2)]
    pub jitter_rel: f64,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// What the command was asked, typed.
pub struct Study<'a> {
    pub scenario: &'a Path,
    pub sets: &'a [String],
    pub samples: u64,
    pub shifts: u32,
    pub seed: u64,
    pub shard: Option<&'a str>,
    pub rerun: Option<u64>,
    pub out: Option<&'a Path>,
    pub jobs: Option<usize>,
    pub spread: Spread,
    pub sensors: &'a str,
    pub force: bool,
    pub mdf: bool,
}

/// Runs the study, or reruns one sample, as asked.
pub fn run(a: &Args) -> Result<()> {
    study(&Study {
        scenario: &a.scenario,
        sets: &a.sets,
        samples: a.samples,
        shifts: a.shifts_per_machine,
        seed: a.seed,
        shard: a.shard.as_deref(),
        rerun: a.rerun,
        out: a.out.as_deref(),
        jobs: a.jobs,
        spread: Spread {
            inertia_rel: a.inertia_rel,
            theta_rel: a.theta_rel,
            eta_rel: a.eta_rel,
            clutch_gain_rel: a.clutch_gain_rel,
            grade_percent: a.grade_percent,
            rolling: a.rolling,
            shaft_stiffness_rel: a.shaft_stiffness_rel,
            latency_s: a.latency_s,
            jitter_rel: a.jitter_rel,
        },
        sensors: &a.sensors,
        force: a.force,
        mdf: a.mdf,
    })
}

/// Runs the study `st` and writes its files, or reruns its one sample and prints it.
fn study(st: &Study) -> Result<()> {
    use std::io::IsTerminal;
    // The spreads' and the sensors' fields are the flags' names.
    let flag = |e: powershift_plant::RangeError| {
        anyhow::anyhow!("{e} (flag --{})", e.field.replace('_', "-"))
    };
    st.spread.check().map_err(flag)?;
    anyhow::ensure!(
        (1..=1000).contains(&st.shifts),
        "--shifts-per-machine = {} is outside the allowed range [1, 1000]",
        st.shifts
    );
    anyhow::ensure!(
        (1..=10_000_000).contains(&st.samples),
        "--samples = {} is outside the allowed range [1, 10000000]",
        st.samples
    );
    let nominal = crate::files::load(st.scenario, st.sets)?;
    let sensors = match st.sensors {
        "ideal" => SensorsSpec::IDEAL,
        "realistic" => SensorsSpec::REALISTIC,
        _ if nominal.sensors.is_ideal() => SensorsSpec::REALISTIC,
        _ => nominal.sensors,
    };
    anyhow::ensure!(
        nominal.shift.is_some(),
        "{}: the scenario requests no shift, so there is nothing to measure",
        st.scenario.display()
    );
    let eta_max = nominal.machine.eta * (1.0 + st.spread.eta_rel);
    anyhow::ensure!(
        eta_max <= 1.0,
        "--eta-rel = {} would draw eta up to {eta_max} from the nominal {}, above its maximum 1; \
         the allowed range here is [0, {}]",
        st.spread.eta_rel,
        nominal.machine.eta,
        1.0 / nominal.machine.eta - 1.0
    );
    let limits = Limits::default();
    if let Some(seed) = st.rerun {
        // A sample's seed comes from the study's seed and its index: find the index again.
        let index = (0..st.samples).find(|&i| mc::sample_seed(st.seed, i) == seed);
        if index.is_none() {
            eprintln!(
                "note: seed {seed} is no sample of --seed {} --samples {}; its row shows sample 0",
                st.seed, st.samples
            );
        }
        let s = mc::run_sample(&nominal, &st.spread, &sensors, index.unwrap_or(0), seed);
        say_raw!("{}", mc::samples_csv(std::slice::from_ref(&s), &limits));
        if let Some(dir) = st.out {
            // The same sample again, its rows to the traces: the drawn machine is the
            // summary's scenario.
            let opts = powershift_sim::output::RunOptions {
                force: st.force,
                mdf: st.mdf,
                ..Default::default()
            };
            let files = powershift_sim::output::write_run(
                &s.truth,
                dir,
                &opts,
                &mut powershift_sim::recorder::NullRecorder,
                &mut |rec| {
                    mc::sample_run(&nominal, &st.spread, &sensors, seed, rec)
                        .1
                        .map_err(powershift_sim::output::OutputError::Failed)
                },
            )?;
            say!(
                "  wrote {} ({} rows){}",
                files.trace.display(),
                files.trace_rows,
                files
                    .mdf
                    .as_ref()
                    .map_or(String::new(), |m| format!(", {}", m.display()))
            );
            say!("        {}", files.summary.display());
            // Its figures, as `powershift run` draws them, so that a failure can be looked at.
            let (svg, png) = powershift_report::write_figures(dir)?;
            crate::run::say_figures(dir, &svg, &png);
        }
        return Ok(());
    }
    let Some(out) = st.out else {
        anyhow::bail!("--out is required (except with --rerun)");
    };
    let shard = st
        .shard
        .map(Shard::parse)
        .transpose()
        .map_err(|e| anyhow::anyhow!(e))?;
    let files: &[&str] = if shard.is_some() {
        &["samples.csv", "shard.toml"]
    } else {
        &["samples.csv", "summary.csv", "histograms.svg"]
    };
    crate::files::refuse_overwrite(out, files, st.force)?;
    crate::files::create_folder(out)?;
    let threads = st.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let sh = shard.unwrap_or(Shard::ALL);
    let idx: Vec<u64> = (0..st.samples).filter(|i| sh.owns(*i as usize)).collect();
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(idx.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let tick = || bar.inc(1);
    let samples = mc::run_study(
        &nominal, &st.spread, &sensors, st.seed, &idx, st.shifts, threads, &tick,
    );
    bar.finish_and_clear();
    if let Some(s) = shard {
        crate::files::write_atomic(out, "samples.csv", mc::samples_csv(&samples, &limits))?;
        let text = std::fs::read_to_string(st.scenario)
            .with_context(|| format!("reading {}", st.scenario.display()))?;
        let settings = vec![format!(
            "samples={} seed={} {:?} {:?} shifts={}",
            st.samples, st.seed, st.spread, sensors, st.shifts
        )];
        let m = Manifest {
            kind: "robust".into(),
            shard: format!("{}/{}", s.k, s.n),
            points: st.samples as usize,
            fingerprint: fingerprint(&text, &settings, st.sets),
        };
        crate::files::write_atomic(out, "shard.toml", crate::files::toml_string(&m)?)?;
        say!(
            "powershift robust: {} (shard {}/{}: {} of {} samples); join with powershift merge",
            nominal.name,
            s.k,
            s.n,
            idx.len(),
            st.samples
        );
        for f in files {
            say!("  wrote {}", out.join(f).display());
        }
        return Ok(());
    }
    let rows: Vec<mc::StudyRow> = samples.iter().map(mc::StudyRow::of).collect();
    let summary = mc::summarize(&rows);
    let verdicts: Vec<Option<String>> = samples.iter().map(|s| limits.verdict(s)).collect();
    let ok = verdicts.iter().filter(|v| v.is_none()).count();
    crate::files::write_atomic(out, "samples.csv", mc::samples_csv(&samples, &limits))?;
    write_summary(out, &summary)?;
    say!(
        "powershift robust: {} ({} samples, seed {}, {threads} threads)",
        nominal.name,
        st.samples,
        st.seed
    );
    say!(
        "  success rate {:.1} % ({ok} of {}; limits: shift <= {} s, RMS <= {}, max <= {}, |step| <= {} N m, no slip reversal)",
        100.0 * ok as f64 / samples.len() as f64,
        samples.len(),
        limits.shift_duration_s,
        limits.tracking_rms_rel,
        limits.tracking_max_rel,
        limits.lockup_step_nm
    );
    if st.shifts > 1 {
        for k in 1..=st.shifts {
            let of_k: Vec<bool> = samples
                .iter()
                .zip(&verdicts)
                .filter(|(s, _)| s.shift == k)
                .map(|(_, v)| v.is_none())
                .collect();
            let ok_k = of_k.iter().filter(|&&v| v).count();
            println!(
                "  shift {k} of each machine: success rate {:.1} % ({ok_k} of {})",
                100.0 * ok_k as f64 / of_k.len().max(1) as f64,
                of_k.len()
            );
        }
    }
    let completed = rows.iter().filter(|r| r.values.is_some()).count();
    say!("  percentiles over the {completed} completed shifts:");
    say!(
        "  {:<28} {:>12} {:>12} {:>12} {:>12}  worst seed",
        "metric",
        "p50",
        "p95",
        "p99",
        "worst"
    );
    for m in &summary {
        say!(
            "  {:<28} {:>12.5} {:>12.5} {:>12.5} {:>12.5}  {}",
            m.name,
            m.p50,
            m.p95,
            m.p99,
            m.worst,
            m.worst_seed
        );
    }
    if let Some((s, why)) = samples
        .iter()
        .zip(&verdicts)
        .find_map(|(s, v)| v.as_ref().map(|w| (s, w)))
    {
        say!(
            "  first failure: sample {} (seed {}): {why}",
            s.index,
            s.seed
        );
        say!(
            "  rerun it alone: powershift robust {} --seed {} --samples {} --rerun {} (with the same spread, sensors and --set flags)",
            st.scenario.display(),
            st.seed,
            st.samples,
            s.seed
        );
    }
    for f in files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}

fn write_summary(out: &Path, summary: &[MetricSummary]) -> Result<()> {
    crate::files::write_atomic(out, "summary.csv", mc::summary_csv(summary))?;
    crate::files::write_atomic(
        out,
        "histograms.svg",
        powershift_report::histogram::histograms_svg(summary)
            .map_err(|e| anyhow::anyhow!("drawing histograms.svg: {e}"))?,
    )
}

/// `powershift merge` of Monte Carlo shards.
pub fn merge(shards: &[(String, String, String)], out: &Path, force: bool) -> Result<()> {
    let (csv, rows) = powershift_sim::shard::merge_study(shards).map_err(|e| anyhow::anyhow!(e))?;
    let files = ["samples.csv", "summary.csv", "histograms.svg"];
    crate::files::refuse_overwrite(out, &files, force)?;
    crate::files::create_folder(out)?;
    crate::files::write_atomic(out, "samples.csv", csv)?;
    write_summary(out, &mc::summarize(&rows))?;
    let ok = rows.len();
    say!(
        "powershift merge: {} robust shards, {ok} samples",
        shards.len()
    );
    for f in files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}
