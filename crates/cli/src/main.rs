//! `powershift`: run HST + DCT power-shift scenarios from the command line.
//!
//! One module per command, with its arguments and what it does; `files.rs` holds what they
//! share: loading a scenario, output folders, writing a file all or nothing.
//!
//! What the commands print goes through [`say!`]: a reader that goes away (`powershift run
//! ... | head -1`) does not stop the command, which finishes its files and exits quietly, as
//! Unix tools do.

/// Prints a line to standard output, ignoring a closed pipe (the command's work goes on).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Prints to standard output without a newline, ignoring a closed pipe.
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod check;
mod columns;
mod compare;
mod envelope;
mod files;
mod fmu;
mod merge;
mod optimal;
mod params;
mod presets;
mod report;
mod robust;
mod run;
mod sweep;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "powershift",
    version,
    about = "Simulate power shifts of hydrostatic-mechanical machines with a dual-clutch transmission"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write DIR/trace.csv, DIR/summary.json, DIR/plot.svg and DIR/plot.png.
    Run(run::Args),
    /// Run scenarios side by side and print their shift metrics (no files are written).
    Compare(compare::Args),
    /// Sweep scenario keys over a grid, in parallel: DIR/sweep.csv, DIR/pareto.csv, DIR/pareto.svg
    /// and DIR/pareto.png.
    Sweep(sweep::Args),
    /// A shift over grade x demand x start speed: DIR/envelope.csv, DIR/envelope.toml and a map
    /// a metric (DIR/map-success, map-rms, map-step, map-duration; .svg and .png).
    Envelope(envelope::Args),
    /// Monte Carlo: the nominal controller against machines drawn around its model, with noisy,
    /// quantized sensors: DIR/samples.csv, DIR/summary.csv, DIR/histograms.svg.
    Robust(robust::Args),
    /// Join the shard folders of one sweep into the files one unsharded run writes.
    Merge(merge::Args),
    /// Write one self-contained HTML report comparing run folders written by `run`.
    Report(report::Args),
    /// The optimal-control reference of a scenario's shift: the minimum-ISE or minimum-time
    /// shift on the plant's rigid model, written as a run (DIR/trace.csv, DIR/summary.json,
    /// its figure), or with --front the minimum time against the step and RMS bounds.
    Optimal(optimal::Args),
    /// Check a scenario and print every value it resolves to, as JSON.
    Check(check::Args),
    /// List the machine presets with their key figures.
    Presets,
    /// List the machine parameters with units, ranges and descriptions.
    Params,
    /// List the trace's columns (trace.csv, trace.mf4) with units and descriptions.
    Columns {
        /// Tab-separated, with a header line (for scripts).
        #[arg(long)]
        tsv: bool,
    },
    /// Build an FMI 2.0 co-simulation FMU (Linux x86-64): the closed loop, or the controller
    /// alone with --controller-only.
    Fmu(fmu::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Each error's text already carries its cause; print a cause only when it adds
            // something.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                // An operating system's error in words, as the messages above it say it.
                let c = match cause.downcast_ref::<std::io::Error>() {
                    Some(io) => powershift_sim::error::os_words(io),
                    None => cause.to_string(),
                };
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Envelope(a) => envelope::run(&a),
        Command::Robust(a) => robust::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Optimal(a) => optimal::run(&a),
        Command::Check(a) => check::run(&a),
        Command::Presets => presets::run(),
        Command::Params => params::run(),
        Command::Columns { tsv } => columns::run(tsv),
        Command::Fmu(a) => fmu::run(&a),
    }
}
