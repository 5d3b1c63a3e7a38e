//! The dense fault matrix (issue 16): every fault class of the fault matrix
//! (`fault_matrix.rs`, 17 classes) and four pairs of simultaneous faults on both speed sensors,
//! each starting at the start, the middle and the end of every phase of three shifts: the
//! paper's power upshift (`upshift.toml`) and downshift (`downshift.toml`) and the automatic
//! controller's interrupted upshift (the first shift of `load-and-carry.toml`), in gear before
//! the shift and in the first 0.5 s in gear after it. The points are taken from the fault-free
//! run's own trace (its `phase` column), so they follow the controller when its timing
//! changes. Each case runs 15 s, as in the fault matrix.
//!
//! Release only, in parallel (`scripts/test` runs it):
//! `cargo test --release -p powershift-sim --test fault_matrix_dense`. Asserted: the strict
//! invariants (no tie-up, no overspeed, no NaN, the drive torque within the clutches' bound) in
//! every case but the sensor pairs' known gaps ([`KNOWN_STRICT`]); the phases are the ones the
//! controllers document; the results do not depend on the number of threads; docs/faults.md's
//! dense matrix is the one this test makes (`POWERSHIFT_BLESS=1` rewrites it). The targets of
//! issue 16 are one test each, ignored while the controller misses them; the scoreboard,
//! `... --test fault_matrix_dense scoreboard -- --nocapture`, prints how many cases miss each,
//! by shift and fault class, with the worst.

mod common;

use common::fault_classes::{BASES, Base, faults, section, sensor_pairs};
use powershift_sim::Scenario;
use powershift_sim::invariants::drive::{DriveChecks, SURGE_FRACTION, SURGE_MIN_S};
use powershift_sim::invariants::fault::{
    FaultFreeComparison, FaultResponse, MOVED_MIN_S, is_fault,
};
use powershift_sim::recorder::{Recorder, TraceRow};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;

/// How long each case runs \[s\].
const DURATION_S: f64 = 15.0;
/// Target: the peak |acceleration| of a reaction at most the nominal shift's plus this
/// \[m/s²\].
const ACCEL_ALLOWANCE_M_S2: f64 = 1.0;
/// Target (issue 16, detection): a fault that moves the drive torque is named within this of
/// the moved stretch's start \[s\].
const NAMED_WITHIN_S: f64 = 0.3;
/// The docs' markers around the generated part.
const MARK: (&str, &str) = ("<!-- dense-matrix -->\n", "<!-- /dense-matrix -->");

/// Where in a phase a fault starts.
#[derive(Clone, Copy, Debug, PartialEq)]
enum At {
    Start,
    Middle,
    End,
}

const AT: [At; 3] = [At::Start, At::Middle, At::End];

/// A phase of the fault-free run: its name (the trace's, or "in gear before" / "in gear
/// after"), and the sample times of its start, middle and end.
#[derive(Clone, Debug)]
struct Segment {
    name: String,
    /// Before the shift: the engaged clutch is the one a clutch fault hits.
    before: bool,
    t_s: [f64; 3],
    /// Their sample indices.
    k: [usize; 3],
}

/// The fault-free run of a base.
struct Nominal {
    base: Base,
    text: String,
    segments: Vec<Segment>,
    drive_torque_nm: Vec<f64>,
    /// Peak |acceleration| over the shift: from its first phase to 0.5 s after its last \[m/s²\].
    shift_peak_accel_m_s2: f64,
    /// Peak |acceleration| from each sample to the end \[m/s²\].
    peak_accel_from_m_s2: Vec<f64>,
    /// The road's resistance alone as a deceleration at each sample, `T_v r / J_v` \[m/s²\].
    road_decel_m_s2: Vec<f64>,
}

/// The phases of a fault-free run: in gear before the shift, every phase of the shift (the
/// first stretch of samples out of `drive`), and the first 0.5 s in gear after it.
fn segments(rows: &[TraceRow]) -> (Vec<Segment>, (usize, usize)) {
    let first = rows.iter().position(|r| r.phase.name() != "drive").unwrap();
    let last = first
        + rows[first..]
            .iter()
            .position(|r| r.phase.name() == "drive")
            .unwrap()
        - 1;
    let after_end = rows
        .iter()
        .rposition(|r| r.t_s <= rows[last].t_s + powershift_sim::shift::AFTER_LOCKUP_S + 1e-9)
        .unwrap();
    let seg = |name: String, before: bool, i0: usize, i1: usize| {
        let k = [i0, (i0 + i1) / 2, i1];
        Segment {
            name,
            before,
            t_s: k.map(|i| rows[i].t_s),
            k,
        }
    };
    let mut out = vec![seg("in gear before".into(), true, 0, first - 1)];
    let mut i0 = first;
    for i in first..=last {
        if i == last || rows[i + 1].phase != rows[i].phase {
            let mut name = rows[i].phase.name().to_string();
            let seen = out.iter().filter(|s| s.name.starts_with(&name)).count();
            if seen > 0 {
                name = format!("{name} ({})", seen + 1);
            }
            out.push(seg(name, false, i0, i));
            i0 = i + 1;
        }
    }
    out.push(seg("in gear after".into(), false, last + 1, after_end));
    (out, (first, after_end))
}

fn nominal(base: Base) -> Nominal {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(base.file());
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::from_toml_str(&text, base.file(), &sets()).unwrap();
    let (r, rows) = common::run(&sc);
    assert!(r.invariants.hold(), "{}: {:?}", base.name(), r.invariants);
    let (segments, (s0, s1)) = segments(&rows);
    let accel: Vec<f64> = rows.iter().map(|r| r.vehicle_accel_m_s2.abs()).collect();
    let mut peak_from = accel.clone();
    for k in (0..peak_from.len() - 1).rev() {
        peak_from[k] = peak_from[k].max(peak_from[k + 1]);
    }
    let p = &sc.machine;
    let j_v = p.j_v_kg_m2();
    Nominal {
        base,
        text,
        segments,
        drive_torque_nm: rows.iter().map(|r| r.drive_torque_nm).collect(),
        shift_peak_accel_m_s2: accel[s0..=s1].iter().copied().fold(0.0, f64::max),
        peak_accel_from_m_s2: peak_from,
        road_decel_m_s2: rows
            .iter()
            .map(|r| r.resistance_torque_nm.abs() * p.wheel_radius_m / j_v)
            .collect(),
    }
}

fn sets() -> Vec<String> {
    vec![format!("sim.duration_s={DURATION_S}")]
}

/// A fault class: its name and its `[[faults]]` entries (two for the sensor pairs).
#[derive(Clone, Debug)]
struct Class {
    name: &'static str,
    entries: Vec<String>,
}

fn classes(base: Base) -> Vec<Class> {
    let mut v: Vec<Class> = faults(base != Base::Down)
        .into_iter()
        .map(|(name, e)| Class {
            name,
            entries: vec![e],
        })
        .collect();
    v.extend(sensor_pairs().into_iter().map(|(name, e)| Class {
        name,
        entries: e.iter().map(|s| s.to_string()).collect(),
    }));
    v
}

/// What a case whose run panicked breaks (the controller's crash: a reset of the TCU).
const PANIC: &str = "panic";

/// The strict invariants `inv` breaks, by name.
fn broken(inv: &powershift_sim::metrics::Invariants) -> Vec<&'static str> {
    [
        (inv.tie_up_moving_samples, "tie-up"),
        (
            inv.both_commanded_closed_moving_samples,
            "both commanded closed",
        ),
        (inv.overspeed_samples, "overspeed"),
        (inv.non_finite_samples, "non-finite"),
        (inv.drive_torque_out_of_bound_samples, "out of bound"),
    ]
    .iter()
    .filter(|(n, _)| *n > 0)
    .map(|(_, name)| *name)
    .collect()
}

/// One case's outcome.
#[derive(Clone, Debug, PartialEq)]
struct Case {
    base: Base,
    class: &'static str,
    segment: usize,
    at: At,
    t_s: f64,
    /// The strict invariants broken, by name ([`broken`]), and how (`None`: all held).
    strict_broken: Vec<&'static str>,
    strict_detail: Option<String>,
    drive: DriveChecks,
    fault: FaultResponse,
    /// The controller's phase at the detection.
    reaction: Option<&'static str>,
    /// The reaction's acceleration bound: the nominal shift's peak, or the fault-free run's
    /// from the fault's start on if larger, plus [`ACCEL_ALLOWANCE_M_S2`] \[m/s²\].
    accel_bound_m_s2: f64,
    /// The road's deceleration alone at the fault's start \[m/s²\].
    road_decel_m_s2: f64,
}

impl Case {
    fn surges(&self) -> bool {
        self.drive.surge.episodes.count > 0
    }

    fn accel_over(&self) -> bool {
        self.fault.peak_accel_brake_aside_m_s2 > self.accel_bound_m_s2
    }

    fn untracked(&self) -> bool {
        self.drive.unexplained_tracking_loss.count > 0
    }

    /// The fault moved the drive torque and was not named within [`NAMED_WITHIN_S`] of the
    /// longest moved stretch's start.
    fn moved_unnamed(&self) -> bool {
        let Some(m) = self.fault.drive_torque_moved else {
            return false;
        };
        m.count > 0
            && self.fault.detected_s.is_none_or(|d| {
                d > m.longest_from_s.unwrap_or(f64::INFINITY) + NAMED_WITHIN_S + 1e-9
            })
    }

    fn label(&self, m: &Matrix) -> String {
        let seg = &m.nominal(self.base).segments[self.segment];
        format!(
            "{} / {} from {:.3} s ({} {:?})",
            self.base.name(),
            self.class,
            self.t_s,
            seg.name,
            self.at
        )
    }
}

/// Keeps the controller's phase at the first sample that names a fault: its reaction.
#[derive(Default)]
struct Reaction {
    phase: Option<&'static str>,
}

impl Recorder for Reaction {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        if self.phase.is_none() && is_fault(row.reason) {
            self.phase = Some(row.phase.name());
        }
        Ok(())
    }
}

fn run_case(n: &Nominal, class: &Class, segment: usize, at: At) -> Case {
    let seg = &n.segments[segment];
    let i = AT.iter().position(|a| *a == at).unwrap();
    let t_s = seg.t_s[i];
    let (engaged, oncoming) = n.base.clutches();
    let on = if seg.before { engaged } else { oncoming };
    let mut text = n.text.clone();
    for e in &class.entries {
        text.push_str(&section(e, t_s, on));
    }
    let sc = Scenario::from_toml_str(&text, n.base.file(), &sets())
        .unwrap_or_else(|e| panic!("{}: {e}", class.name));
    let mut rec = Reaction::default();
    let mut compare = FaultFreeComparison::new(n.drive_torque_nm.clone(), &mut rec);
    let mut ctrl = powershift_sim::run::build_controller(&sc).unwrap();
    // A panic is a crash of the controller (a reset of the TCU): the case records it.
    let run = quietly(|| powershift_sim::simulate_with(&sc, &mut ctrl, &mut compare));
    let r = match run {
        Ok(r) => r.unwrap(),
        Err(why) => return Case::crashed(n, class, segment, at, t_s, why),
    };
    let moved = compare.episodes();
    let mut fault = r.fault_response.unwrap();
    fault.drive_torque_moved = Some(moved);
    drop(compare);
    let reaction = rec.phase;
    assert_eq!(reaction.is_some(), fault.detected_s.is_some());
    let k = seg.k[i];
    Case {
        base: n.base,
        class: class.name,
        segment,
        at,
        t_s,
        strict_broken: broken(&r.invariants),
        strict_detail: (!r.invariants.strict_hold()).then(|| format!("{:?}", r.invariants)),
        drive: r.drive_checks,
        fault,
        reaction,
        accel_bound_m_s2: n.shift_peak_accel_m_s2.max(n.peak_accel_from_m_s2[k])
            + ACCEL_ALLOWANCE_M_S2,
        road_decel_m_s2: n.road_decel_m_s2[k],
    }
}

impl Case {
    /// A case whose run panicked at `why`.
    fn crashed(n: &Nominal, class: &Class, segment: usize, at: At, t_s: f64, why: String) -> Case {
        let none = powershift_sim::invariants::drive::Episodes {
            count: 0,
            longest_s: 0.0,
            longest_from_s: None,
        };
        Case {
            base: n.base,
            class: class.name,
            segment,
            at,
            t_s,
            strict_broken: vec![PANIC],
            strict_detail: Some(format!("the run panicked: {why}")),
            drive: DriveChecks {
                surge: powershift_sim::invariants::drive::Surge {
                    episodes: none,
                    worst_ratio: None,
                    worst_excess_nm: None,
                },
                peak_accel_m_s2: 0.0,
                peak_jerk_m_s3: 0.0,
                unexplained_tracking_loss: none,
            },
            fault: FaultResponse {
                kind: "",
                start_s: t_s,
                detected_as: None,
                detected_s: None,
                detection_latency_s: None,
                peak_accel_m_s2: 0.0,
                peak_accel_brake_aside_m_s2: 0.0,
                drive_torque_moved: None,
            },
            reaction: None,
            accel_bound_m_s2: f64::INFINITY,
            road_decel_m_s2: 0.0,
        }
    }
}

thread_local! {
    /// Set while a case runs on this thread: its panic is recorded, not printed.
    static IN_CASE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f`, returning its panic's message instead of unwinding (and without printing it).
fn quietly<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CASE.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    IN_CASE.with(|c| c.set(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    IN_CASE.with(|c| c.set(false));
    r.map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

struct Matrix {
    nominal: Vec<Nominal>,
    cases: Vec<Case>,
    seconds: f64,
}

impl Matrix {
    fn nominal(&self, base: Base) -> &Nominal {
        self.nominal.iter().find(|n| n.base == base).unwrap()
    }
}

/// Every case's inputs, in the table's order: base, class, phase, start/middle/end.
fn plan(nominal: &[Nominal]) -> Vec<(usize, Class, usize, At)> {
    let mut v = Vec::new();
    for (b, n) in nominal.iter().enumerate() {
        for class in classes(n.base) {
            for s in 0..n.segments.len() {
                for at in AT {
                    v.push((b, class.clone(), s, at));
                }
            }
        }
    }
    v
}

fn matrix() -> &'static Matrix {
    static M: OnceLock<Matrix> = OnceLock::new();
    M.get_or_init(|| {
        let start = std::time::Instant::now();
        let nominal: Vec<Nominal> = BASES.par_iter().map(|b| nominal(*b)).collect();
        let cases = plan(&nominal)
            .par_iter()
            .map(|(b, class, s, at)| run_case(&nominal[*b], class, *s, *at))
            .collect();
        Matrix {
            nominal,
            cases,
            seconds: start.elapsed().as_secs_f64(),
        }
    })
}

/// The cases that miss a target, with the worst first by `key`.
fn missing(m: &Matrix, miss: impl Fn(&Case) -> bool, key: impl Fn(&Case) -> f64) -> Vec<&Case> {
    let mut v: Vec<&Case> = m.cases.iter().filter(|c| miss(c)).collect();
    v.sort_by(|a, b| key(b).total_cmp(&key(a)));
    v
}

fn surge_key(c: &Case) -> f64 {
    c.drive.surge.worst_ratio.unwrap_or(0.0) * c.drive.surge.episodes.longest_s
}

/// The scoreboard: how many cases miss each target, with the worst.
fn scoreboard_text(m: &Matrix, worst: usize) -> String {
    let n = m.cases.len();
    let mut s = String::new();
    let line = |s: &mut String, title: &str, v: Vec<&Case>, show: &dyn Fn(&Case) -> String| {
        writeln!(s, "{title}: {} of {n} cases", v.len()).unwrap();
        let mut by: Vec<(String, usize)> = Vec::new();
        for c in &v {
            let key = format!("{} / {}", c.base.name(), c.class);
            match by.iter_mut().find(|b| b.0 == key) {
                Some(b) => b.1 += 1,
                None => by.push((key, 1)),
            }
        }
        by.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        if !by.is_empty() {
            let list: Vec<String> = by.iter().map(|(k, c)| format!("{k} {c}")).collect();
            writeln!(s, "  by shift and fault: {}", list.join(", ")).unwrap();
        }
        for c in v.iter().take(worst) {
            writeln!(s, "    {}: {}", c.label(m), show(c)).unwrap();
        }
    };
    line(
        &mut s,
        "strict invariants broken (tie-up, overspeed, NaN, drive torque out of bound)",
        missing(m, |c| !c.strict_broken.is_empty(), |_| 0.0),
        &|c| c.strict_detail.clone().unwrap_or_default(),
    );
    line(
        &mut s,
        &format!(
            "surges > {:.0} % for > {:.0} ms",
            100.0 * SURGE_FRACTION,
            1e3 * SURGE_MIN_S
        ),
        missing(m, Case::surges, surge_key),
        &|c| {
            format!(
                "{} surge(s), longest {:.0} ms, T_d/T_d* up to {:.2}",
                c.drive.surge.episodes.count,
                1e3 * c.drive.surge.episodes.longest_s,
                c.drive.surge.worst_ratio.unwrap_or(f64::NAN)
            )
        },
    );
    line(
        &mut s,
        &format!(
            "peak |acceleration| (service brake aside) above the nominal shift's + {ACCEL_ALLOWANCE_M_S2} m/s²"
        ),
        missing(m, Case::accel_over, |c| {
            c.fault.peak_accel_brake_aside_m_s2 - c.accel_bound_m_s2
        }),
        &|c| {
            format!(
                "{:.2} m/s² against {:.2} (with the brake {:.2}; the road alone {:.2})",
                c.fault.peak_accel_brake_aside_m_s2,
                c.accel_bound_m_s2,
                c.fault.peak_accel_m_s2,
                c.road_decel_m_s2
            )
        },
    );
    let road = m
        .cases
        .iter()
        .filter(|c| c.accel_over() && c.road_decel_m_s2 > c.accel_bound_m_s2)
        .count();
    writeln!(
        s,
        "    (of these, {road} start where the road alone decelerates the machine beyond the bound: \
         a reaction that takes the drive away cannot meet it there)"
    )
    .unwrap();
    let with_brake = m
        .cases
        .iter()
        .filter(|c| c.fault.peak_accel_m_s2 > c.accel_bound_m_s2)
        .count();
    writeln!(
        s,
        "    (with the service brake's deceleration: {with_brake} of {n})"
    )
    .unwrap();
    line(
        &mut s,
        &format!(
            "undetected losses of tracking > 20 % for > {:.1} s",
            powershift_sim::invariants::drive::TRACKING_LOSS_MIN_S
        ),
        missing(m, Case::untracked, |c| {
            c.drive.unexplained_tracking_loss.longest_s
        }),
        &|c| {
            format!(
                "longest {:.2} s from {:.3} s",
                c.drive.unexplained_tracking_loss.longest_s,
                c.drive
                    .unexplained_tracking_loss
                    .longest_from_s
                    .unwrap_or(f64::NAN)
            )
        },
    );
    line(
        &mut s,
        &format!(
            "drive torque moved > 20 % for > {MOVED_MIN_S} s and not named within {NAMED_WITHIN_S} s"
        ),
        missing(m, Case::moved_unnamed, |c| {
            c.fault.drive_torque_moved.map_or(0.0, |e| e.longest_s)
        }),
        &|c| {
            let e = c.fault.drive_torque_moved.unwrap();
            format!(
                "moved {:.2} s from {:.3} s; {}",
                e.longest_s,
                e.longest_from_s.unwrap_or(f64::NAN),
                match (c.fault.detected_as, c.fault.detected_s) {
                    (Some(r), Some(t)) => format!("named {r} at {t:.3} s"),
                    _ => "never named".into(),
                }
            )
        },
    );
    s
}

/// A reaction's short name: the fault phase without its prefix.
fn short(phase: &str) -> &str {
    phase.strip_prefix("fault-").unwrap_or(phase)
}

/// One case in a table cell.
fn cell(c: &Case) -> String {
    let mut s = match (c.reaction, c.fault.detection_latency_s) {
        (Some(r), Some(l)) => format!("{} {:.0}", short(r), 1e3 * l),
        _ => "-".to_string(),
    };
    if !c.strict_broken.is_empty() {
        s.push_str(" !");
    }
    if c.surges() {
        write!(
            s,
            " S{:.1}×{:.0}",
            c.drive.surge.worst_ratio.unwrap_or(f64::NAN),
            1e3 * c.drive.surge.episodes.longest_s
        )
        .unwrap();
    }
    if c.accel_over() {
        write!(s, " A{:.1}", c.fault.peak_accel_brake_aside_m_s2).unwrap();
    }
    if c.untracked() {
        write!(s, " U{:.1}", c.drive.unexplained_tracking_loss.longest_s).unwrap();
    }
    if c.moved_unnamed() {
        s.push_str(" M");
    }
    s
}

/// The part of docs/faults.md between the markers.
fn docs_section(m: &Matrix) -> String {
    let mut s = String::new();
    let n = m.cases.len();
    let points: usize = m.nominal.iter().map(|x| 3 * x.segments.len()).sum();
    writeln!(
        s,
        "{n} cases: {} classes (the matrix's 17 and {} sensor pairs) at {points} start points \
         ({}). How many miss each target today:\n",
        classes(Base::Up).len(),
        sensor_pairs().len(),
        m.nominal
            .iter()
            .map(|x| format!("{} {}", x.base.name(), 3 * x.segments.len()))
            .collect::<Vec<_>>()
            .join(", ")
    )
    .unwrap();
    let count = |f: &dyn Fn(&Case) -> bool| m.cases.iter().filter(|c| f(c)).count();
    writeln!(s, "| target | cases that miss it |\n|---|---|").unwrap();
    for (t, k) in [
        (
            "strict invariants (no tie-up, no overspeed, no NaN, the drive torque within the clutches' bound)",
            count(&|c| !c.strict_broken.is_empty()),
        ),
        (
            "no drive torque more than 10 % above the demand for more than 20 ms",
            count(&Case::surges),
        ),
        (
            "peak \\|acceleration\\| from the fault on (service brake aside) at most the nominal shift's + 1 m/s²",
            count(&Case::accel_over),
        ),
        (
            "no undetected fault that leaves the tracking more than 20 % off for more than 0.5 s",
            count(&Case::untracked),
        ),
        (
            "a fault that moves the drive torque by more than 20 % for more than 0.5 s is named within 0.3 s",
            count(&Case::moved_unnamed),
        ),
    ] {
        writeln!(s, "| {t} | {k} |").unwrap();
    }
    // The compact view: by reaction, then shift.
    writeln!(
        s,
        "\nBy reaction (the controller's phase when it names the fault; \"-\": never named):\n\n\
         | reaction | shift | cases | found as | latency [ms] | surges | worst T_d/T_d* | acceleration over | untracked | moved, not named |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    )
    .unwrap();
    let mut reactions: Vec<&str> = m.cases.iter().map(|c| c.reaction.unwrap_or("-")).collect();
    reactions.sort_unstable();
    reactions.dedup();
    for r in reactions {
        for b in BASES {
            let v: Vec<&Case> = m
                .cases
                .iter()
                .filter(|c| c.base == b && c.reaction.unwrap_or("-") == r)
                .collect();
            if v.is_empty() {
                continue;
            }
            let mut found: Vec<&str> = v.iter().filter_map(|c| c.fault.detected_as).collect();
            found.sort_unstable();
            found.dedup();
            let lat: Vec<f64> = v
                .iter()
                .filter_map(|c| c.fault.detection_latency_s)
                .collect();
            let latency = if lat.is_empty() {
                "-".to_string()
            } else {
                format!(
                    "{:.0} to {:.0}",
                    1e3 * lat.iter().copied().fold(f64::INFINITY, f64::min),
                    1e3 * lat.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                )
            };
            let worst = v
                .iter()
                .filter_map(|c| c.drive.surge.worst_ratio)
                .fold(None, |w: Option<f64>, x| Some(w.map_or(x, |w| w.max(x))));
            let k = |f: fn(&Case) -> bool| v.iter().filter(|c| f(c)).count();
            writeln!(
                s,
                "| {r} | {} | {} | {} | {latency} | {} | {} | {} | {} | {} |",
                b.name(),
                v.len(),
                if found.is_empty() {
                    "-".to_string()
                } else {
                    found.join(", ")
                },
                k(Case::surges),
                worst.map_or("-".to_string(), |w| format!("{w:.2}")),
                k(Case::accel_over),
                k(Case::untracked),
                k(Case::moved_unnamed),
            )
            .unwrap();
        }
    }
    // The full table: one row per shift, class and phase, its three points side by side.
    writeln!(
        s,
        "\n<details><summary>Every case ({n}): the reaction and its latency in ms, then what it \
         misses</summary>\n\n\
         A cell reads `reaction latency` (`-`: never named), then `S` ratio `×` ms: a surge \
         (the worst `T_d/T_d*`, the longest); `A` m/s²: the peak acceleration over its bound; \
         `U` s: the longest undetected loss of tracking; `M`: the drive torque moved and the \
         fault not named within 0.3 s; `!`: a strict invariant broken.\n\n\
         | shift | fault | phase | start | middle | end |\n|---|---|---|---|---|---|"
    )
    .unwrap();
    let mut i = 0;
    while i < m.cases.len() {
        let c = &m.cases[i];
        let seg = &m.nominal(c.base).segments[c.segment];
        let cells: Vec<String> = m.cases[i..i + 3].iter().map(cell).collect();
        writeln!(
            s,
            "| {} | {} | {} ({:.3}–{:.3} s) | {} | {} | {} |",
            c.base.name(),
            c.class,
            seg.name,
            seg.t_s[0],
            seg.t_s[2],
            cells[0],
            cells[1],
            cells[2]
        )
        .unwrap();
        i += 3;
    }
    s.push_str("\n</details>\n");
    s
}

/// The cases that break a strict invariant today, by shift and fault class, with what they
/// break: two faults at once on both speed sensors leave the controller blind (issue 16). The
/// test fails if a listed class no longer breaks all of it (so that the list stays true), or
/// breaks more.
///
/// * Both readings frozen, or both read 0, or the motor's frozen and the output's 0, from rest
///   at the start of the run before the interrupted shift (the automatic controller's first
///   gear on the flat): both read zero, as at rest, so no check sees a fault; the driver's
///   speed loop, which sees a machine that does not move, raises its demand to the motor's
///   limit, and the motor runs over its speed limit in gear 1. (Once moving, two readings
///   frozen together in gear are found against the model's motion; a reading left after one
///   sensor's fault is checked the same way, and in the upshift's torque slip the motor's.)
///
/// * The downshift's off-going clutch lost (its capacity gone) at the end of P0 and the start of
///   P1: for one sample both clutches are commanded closed while moving. The lost clutch
///   transmits nothing, so no tie-up follows (the tie-up invariant holds), but the command
///   breaks the rule; found when the estimator and the gentle limps met (open in issue 16).
const KNOWN_STRICT: &[(&str, &str, &[&str])] = &[
    ("down", "off-going clutch lost", &["both commanded closed"]),
    ("interrupted up", "both sensors stuck", &["overspeed"]),
    ("interrupted up", "both sensors read 0", &["overspeed"]),
    (
        "interrupted up",
        "motor stuck, output reads 0",
        &["overspeed"],
    ),
];

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (some 1500 runs of 15 s): cargo test --release -p powershift-sim --test fault_matrix_dense"
)]
fn the_strict_invariants_hold_in_every_case_of_the_dense_matrix_but_the_known_gaps() {
    let m = matrix();
    let mut failures = Vec::new();
    for c in &m.cases {
        let known = KNOWN_STRICT
            .iter()
            .find(|k| k.0 == c.base.name() && k.1 == c.class)
            .map_or(&[][..], |k| k.2);
        if c.strict_broken.iter().any(|b| !known.contains(b)) {
            failures.push(format!(
                "{}: {}",
                c.label(m),
                c.strict_detail.clone().unwrap_or_default()
            ));
        }
    }
    for (base, class, what) in KNOWN_STRICT {
        for w in *what {
            let still = m.cases.iter().any(|c| {
                c.base.name() == *base && c.class == *class && c.strict_broken.contains(w)
            });
            if !still {
                failures.push(format!(
                    "{base} / {class}: listed as breaking {w}, but holds"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[ignore = "issue 16: both speed sensors reading 0 from rest before the interrupted shift leave the automatic controller blind: the motor overspeeds (KNOWN_STRICT)"]
fn target_the_strict_invariants_hold_in_every_case_of_the_dense_matrix() {
    assert_target(|c| !c.strict_broken.is_empty(), "strict invariants broken");
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (some 1500 runs of 15 s): cargo test --release -p powershift-sim --test fault_matrix_dense"
)]
fn the_dense_matrix_covers_every_phase_of_the_three_shifts() {
    let m = matrix();
    let names = |b: Base| -> Vec<&str> {
        m.nominal(b)
            .segments
            .iter()
            .map(|s| s.name.as_str())
            .collect()
    };
    // The phases the controllers document for each shift, in order.
    assert_eq!(
        names(Base::Up),
        [
            "in gear before",
            "torque-release",
            "torque-slip",
            "torque-handover",
            "inertia-fast",
            "inertia-smooth",
            "inertia-forced",
            "lockup-clamp",
            "in gear after"
        ]
    );
    assert_eq!(
        names(Base::Down),
        [
            "in gear before",
            "p0-first-fast",
            "p1-first-smooth",
            "p2-second-fast",
            "p3-second-smooth",
            "p4-forced",
            "lockup-clamp",
            "in gear after"
        ]
    );
    assert_eq!(
        names(Base::Interrupted),
        [
            "in gear before",
            "int-ramp-down",
            "int-open",
            "int-sync",
            "int-engage",
            "int-ramp-up",
            "in gear after"
        ]
    );
    // Start, middle and end are distinct samples of each phase, in order.
    for n in &m.nominal {
        for s in &n.segments {
            assert!(
                s.k[0] < s.k[1] && s.k[1] < s.k[2],
                "{}: {s:?}",
                n.base.name()
            );
        }
    }
    let per_base = |b: Base| 3 * m.nominal(b).segments.len() * classes(b).len();
    assert_eq!(
        m.cases.len(),
        BASES.iter().map(|b| per_base(*b)).sum::<usize>()
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (some 1500 runs of 15 s): cargo test --release -p powershift-sim --test fault_matrix_dense"
)]
fn the_results_do_not_depend_on_the_number_of_threads() {
    let m = matrix();
    let plan = plan(&m.nominal);
    let every = 47;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            plan.par_iter()
                .step_by(every)
                .map(|(b, class, s, at)| run_case(&m.nominal[*b], class, *s, *at))
                .collect::<Vec<_>>()
        });
    let all: Vec<&Case> = m.cases.iter().step_by(every).collect();
    assert_eq!(one.len(), all.len());
    for (a, b) in one.iter().zip(all) {
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (some 1500 runs of 15 s): cargo test --release -p powershift-sim --test fault_matrix_dense"
)]
fn docs_faults_md_shows_this_dense_matrix() {
    let m = matrix();
    let table = docs_section(m);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/faults.md");
    let docs = std::fs::read_to_string(&path).unwrap();
    let start = docs
        .find(MARK.0)
        .expect("docs/faults.md has the dense-matrix marker")
        + MARK.0.len();
    let end = docs[start..].find(MARK.1).expect("... and its end marker") + start;
    if docs[start..end] == table {
        return;
    }
    if std::env::var("POWERSHIFT_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, format!("{}{table}{}", &docs[..start], &docs[end..])).unwrap();
        return;
    }
    let out = std::env::temp_dir().join("fault-matrix-dense.md");
    std::fs::write(&out, &table).unwrap();
    panic!(
        "docs/faults.md's dense matrix is stale (the current one is in {}); rewrite it with \
         POWERSHIFT_BLESS=1 cargo test --release -p powershift-sim --test fault_matrix_dense",
        out.display()
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (some 1500 runs of 15 s): cargo test --release -p powershift-sim --test fault_matrix_dense"
)]
fn scoreboard() {
    let m = matrix();
    println!(
        "dense fault matrix: {} cases in {:.1} s on {} threads",
        m.cases.len(),
        m.seconds,
        rayon::current_num_threads()
    );
    print!("{}", scoreboard_text(m, 5));
}

/// Asserts that no case misses the target `miss`.
fn assert_target(miss: fn(&Case) -> bool, what: &str) {
    let m = matrix();
    let v: Vec<String> = m
        .cases
        .iter()
        .filter(|c| miss(c))
        .map(|c| format!("{}: {}", c.label(m), cell(c)))
        .collect();
    assert!(
        v.is_empty(),
        "{what}: {} of {} cases\n{}",
        v.len(),
        m.cases.len(),
        v.join("\n")
    );
}

#[test]
#[ignore = "issue 16: fault reactions give the wheels more than the demand (the limp clamps a slipping clutch; slow or stuck clutches and a slow motor push past it)"]
fn target_no_drive_torque_10_percent_above_the_demand_for_more_than_20_ms() {
    assert_target(Case::surges, "surges");
}

#[test]
#[ignore = "issue 16: fault reactions still jolt the machine, and taking the drive away on a grade decelerates it beyond the bound"]
fn target_peak_acceleration_of_a_reaction_within_the_nominal_shifts_plus_1_m_s2() {
    assert_target(Case::accel_over, "acceleration over its bound");
}

#[test]
#[ignore = "issue 16: faults that leave the drive short go unnamed (a motor derated to 20 % or ten times slower, an off-going clutch ten times slower)"]
fn target_no_undetected_fault_leaves_the_tracking_20_percent_off_for_more_than_half_a_second() {
    assert_target(Case::untracked, "undetected losses of tracking");
}

#[test]
#[ignore = "issue 16: faults that move the drive torque are named late or not at all (derated or slow motors, slow or stuck clutches)"]
fn target_a_fault_that_moves_the_drive_torque_is_named_within_0_3_s() {
    assert_target(Case::moved_unnamed, "moved, not named in time");
}
