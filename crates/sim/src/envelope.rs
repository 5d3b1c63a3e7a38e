//! The envelope study (issue 19): a scenario's shift over a grid of grade × demand × start
//! speed, each point checked against the shift targets ([`Targets::ISSUE_19`]) and against the
//! feasibility of its demand ([`powershift_control::feasibility`]).
//!
//! The grid and what its demand axis means are [`axes`]'s; each point is the scenario with
//! `road.grade_percent`, `demand.drive_torque_nm` and `start.speed_m_s` set, run as a sweep's
//! point is ([`crate::sweep::stream_indexed`]: rows in index order at any thread count, and
//! sharded as a sweep is, [`crate::shard`]). A row ([`row`]) is the point, success, the
//! sweep's metric columns, the samples at which the controller bounded the tracked demand, how
//! far from the targets, and why it failed.

pub mod axes;
pub mod row;
pub mod targets;

pub use axes::{DemandAxis, EnvelopeGrid, EnvelopePoint};
pub use row::{PointRun, Record};
pub use targets::Targets;

use crate::Scenario;
use crate::recorder::NullRecorder;
use powershift_control::feasibility::Manoeuvre;
use powershift_plant::Gear;

/// What is wrong with an envelope study's settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvelopeError {
    /// A range flag that does not parse or leaves its range.
    #[error("{flag} {value:?}: {message}")]
    Axis {
        /// The flag.
        flag: String,
        /// Its value as given.
        value: String,
        /// What is wrong, with the allowed range.
        message: String,
    },
    /// Both demand flags, which exclude each other.
    #[error(
        "--demand {fraction:?} and --demand-nm {nm:?}: give one (relative to the road's resistance and the limit, or in N m)"
    )]
    TwoDemandAxes {
        /// `--demand`'s value.
        fraction: String,
        /// `--demand-nm`'s value.
        nm: String,
    },
    /// The scenario asks for no power shift.
    #[error(
        "scenario {0}: an envelope needs a power shift, the scenario's [shift] from the start gear to the other one"
    )]
    NoShift(String),
}

/// The ranges of a study as its flags give them, `START:STOP:N` each.
#[derive(Debug, Clone, PartialEq)]
pub struct Flags {
    /// `--grade` \[%\].
    pub grade: String,
    /// `--demand`: fractions from the road's resistance to the limit \[-\].
    pub demand: Option<String>,
    /// `--demand-nm`: demands \[N·m\].
    pub demand_nm: Option<String>,
    /// `--speed`: start speeds \[m/s\].
    pub speed: String,
}

impl Flags {
    /// The default grade range: 5 to 30 % in 6.
    pub const GRADE: &'static str = "5:30:6";
    /// The default relative demand range: the road's resistance to the limit in 6.
    pub const DEMAND: &'static str = "0:1:6";
    /// The default start speeds: 0.8 to 2.5 m/s in 3.
    pub const SPEED: &'static str = "0.8:2.5:3";
}

impl EnvelopeGrid {
    /// The grid the flags give for scenario `sc`.
    pub fn new(sc: &Scenario, flags: &Flags) -> Result<EnvelopeGrid, EnvelopeError> {
        let manoeuvre = match (sc.start_gear, sc.shift.map(|s| s.to_gear)) {
            (Gear::First, Some(Gear::Second)) => Manoeuvre::Upshift,
            (Gear::Second, Some(Gear::First)) => Manoeuvre::Downshift,
            _ => return Err(EnvelopeError::NoShift(sc.name.clone())),
        };
        let demand = match (&flags.demand, &flags.demand_nm) {
            (Some(f), Some(n)) => {
                return Err(EnvelopeError::TwoDemandAxes {
                    fraction: f.clone(),
                    nm: n.clone(),
                });
            }
            (None, Some(n)) => {
                DemandAxis::Absolute(axes::parse_axis("--demand-nm", n, axes::DEMAND_NM_RANGE)?)
            }
            (f, None) => DemandAxis::Relative(axes::parse_axis(
                "--demand",
                f.as_deref().unwrap_or(Flags::DEMAND),
                axes::FRACTION_RANGE,
            )?),
        };
        Ok(EnvelopeGrid {
            grades: axes::parse_axis("--grade", &flags.grade, axes::GRADE_RANGE)?,
            demand,
            speeds: axes::parse_axis("--speed", &flags.speed, axes::SPEED_RANGE)?,
            machine: sc.machine,
            rolling_resistance: sc.road.rolling_resistance,
            manoeuvre,
        })
    }
}

/// Runs point `p`: `text` is the scenario, `base` the study's own `--set`s (the point's three
/// come after them, so they win).
pub fn run_point(text: &str, name: &str, base: &[String], p: &EnvelopePoint) -> PointRun {
    let mut sets = base.to_vec();
    sets.extend(EnvelopeGrid::settings(p));
    let outcome = Scenario::from_toml_str(text, name, &sets)
        .map_err(|e| e.to_string())
        .and_then(|sc| crate::run::simulate(&sc, &mut NullRecorder).map_err(|e| e.to_string()))
        .and_then(|r| {
            let bounded = r
                .reasons
                .iter()
                .filter(|e| e.reason == row::BOUNDED_REASON)
                .map(|e| e.samples)
                .sum();
            r.shift
                .map(|m| (m, bounded))
                .ok_or_else(|| "the scenario requests no shift".to_string())
        });
    PointRun { point: *p, outcome }
}

/// What a study's rows add up to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tally {
    /// Points.
    pub points: usize,
    /// Points whose demand was trackable at the request.
    pub feasible: usize,
    /// Feasible points that met the targets.
    pub feasible_success: usize,
    /// Infeasible points that met the targets anyway.
    pub infeasible_success: usize,
    /// Points that did not run (their failure says why).
    pub errors: usize,
    /// The feasible point farthest from the targets ([`Targets::excess`]; the first on a tie),
    /// if any feasible point missed them.
    pub worst: Option<Record>,
}

impl Tally {
    /// Adds one row.
    pub fn add(&mut self, r: &Record) {
        self.points += 1;
        let ok = r.success == Some(true);
        if r.success.is_none() {
            self.errors += 1;
        }
        if r.trackable == Some(true) {
            self.feasible += 1;
            self.feasible_success += usize::from(ok);
            let e = r.excess.unwrap_or(f64::INFINITY);
            let worse = self
                .worst
                .as_ref()
                .is_none_or(|w| e > w.excess.unwrap_or(f64::INFINITY));
            if !ok && worse {
                self.worst = Some(r.clone());
            }
        } else {
            self.infeasible_success += usize::from(ok);
        }
    }
}

/// Joins envelope shards (folder, `shard.toml`, `envelope.csv`) into the `envelope.csv` one
/// unsharded study writes, byte for byte ([`crate::shard::merge_rows`] checks them).
pub fn merge(shards: &[(String, String, String)]) -> Result<String, String> {
    let (header, rows, kind) = crate::shard::merge_rows(shards, "envelope.csv")?;
    if kind != "envelope" {
        return Err(format!("these are {kind} shards, not envelope shards"));
    }
    let mut csv = header.to_string();
    for line in rows {
        csv.push_str(line);
    }
    Ok(csv)
}
