//! Soak: one hour of repeated load-and-carry cycles, the trace checked as it streams and never
//! kept. Ignored by default; `scripts/test` runs it with `--ignored` (it takes seconds).
//!
//! It checks what a long run could let drift: the energy books stay closed, a stuck clutch's
//! slip stays exactly zero (the lock constraint), the lock transitions per shift stay bounded,
//! the invariants hold, and the peak heap does not grow with the run's length beyond its
//! summaries (the event list and the shift log).

mod common;

use powershift_sim::Scenario;

use powershift_sim::recorder::{Recorder, TraceRow};

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// One cycle of the shipped load-and-carry, its targets repeated `n` times, with the grade
/// against time as one cycle of the shipped run drives it (so that each repetition drives the
/// same road).
fn repeated(n: usize) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let one = Scenario::load(&dir.join("load-and-carry.toml"), &[]).unwrap();
    let period = one.duration_s;
    let mut rec = powershift_sim::recorder::MemoryRecorder::default();
    powershift_sim::simulate(&one, &mut rec).unwrap();
    let grade: Vec<(f64, f64)> = rec
        .rows
        .iter()
        .step_by(100)
        .map(|r| (r.t_s, r.grade_percent))
        .collect();
    drop(rec);
    let target = match &one.driver.as_ref().unwrap().target_speed.signal {
        powershift_sim::signal::Signal::Table(p) => p.clone(),
        _ => unreachable!(),
    };
    let tile = |pts: &[(f64, f64)]| -> String {
        let mut out = Vec::new();
        for k in 0..n {
            for (i, (t, v)) in pts.iter().enumerate() {
                // The last point of a cycle and the first of the next share a time: skip it.
                if k > 0 && i == 0 {
                    continue;
                }
                out.push(format!("[{}, {}]", k as f64 * period + t, v));
            }
        }
        format!("[{}]", out.join(", "))
    };
    let sets = vec![
        format!("road.grade_percent={}", tile(&grade)),
        "road.grade_against=time".to_string(),
        format!("driver.target_speed_m_s={}", tile(&target)),
        format!("sim.duration_s={}", n as f64 * period),
    ];
    let text = std::fs::read_to_string(dir.join("load-and-carry.toml")).unwrap();
    Scenario::from_toml_str(&text, "soak", &sets).unwrap()
}

/// Checks each row as it comes and keeps nothing; samples the live heap every 1000 rows (dhat's
/// own peak cannot be reset, and building the long scenario's tables would set it).
#[derive(Default)]
struct Checker {
    rows: u64,
    worst_locked_slip: f64,
    heap_max: usize,
}

impl Recorder for Checker {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.rows += 1;
        if self.rows.is_multiple_of(1000) {
            self.heap_max = self.heap_max.max(dhat::HeapStats::get().curr_bytes);
        }
        for k in 0..2 {
            if row.locked[k] {
                self.worst_locked_slip = self.worst_locked_slip.max(row.slip_rad_s[k].abs());
            }
        }
        Ok(())
    }
}

/// Runs `n` cycles; returns the summary, the checks and the largest live heap the run itself
/// added, sampled every 1000 samples (the scenario built before it left out).
fn soak(n: usize) -> (powershift_sim::metrics::RunSummary, Checker, usize) {
    let sc = repeated(n);
    let before = dhat::HeapStats::get().curr_bytes;
    let mut c = Checker::default();
    let r = powershift_sim::simulate(&sc, &mut c).unwrap();
    let peak = c.heap_max;
    (r, c, peak.saturating_sub(before))
}

#[test]
#[ignore = "one hour of simulated cycles; scripts/test runs it"]
fn an_hour_of_load_and_carry_cycles_drifts_nowhere() {
    let _profiler = dhat::Profiler::builder().testing().build();
    let (short, _, peak_short) = soak(2);
    let cycles = 68; // 68 x 53 s = 1 h 0 min 4 s
    let (r, c, peak_long) = soak(cycles);
    let cy = r.cycle.as_ref().unwrap();
    println!(
        "soak: {} samples, {} shifts, energy balance error {:.2e}, worst locked slip {:.1e} rad/s, lock transitions {:?}, peak heap {} B (2 cycles: {} B)",
        c.rows,
        cy.shifts.total,
        r.energy_balance_rel_error,
        c.worst_locked_slip,
        r.lock_transitions,
        peak_long,
        peak_short
    );
    assert!(r.final_time_s >= 3600.0, "{}", r.final_time_s);
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    assert!(
        r.energy_balance_rel_error < 1e-9,
        "{}",
        r.energy_balance_rel_error
    );
    // A stuck clutch's slip is held at zero by the 1-DOF dynamics, not integrated toward it.
    assert!(c.worst_locked_slip < 1e-9, "{}", c.worst_locked_slip);
    // The cycle repeats: every repetition shifts as the first did.
    let per_cycle = short.cycle.as_ref().unwrap().shifts.total as usize / 2;
    assert_eq!(
        cy.shifts.total as usize,
        per_cycle * cycles,
        "{:?}",
        cy.shifts
    );
    assert_eq!(cy.shifts.aborted + cy.shifts.unfinished, 0);
    // Each shift locks and unlocks each clutch a bounded number of times.
    let lt = (r.lock_transitions.clutch1 + r.lock_transitions.clutch2) as usize;
    assert!(
        lt <= 4 * cy.shifts.total as usize + 4,
        "{lt} transitions for {} shifts",
        cy.shifts.total
    );
    // Memory: the trace is never kept; only the summaries grow with the run (every mode event,
    // every shift), by less than a thousandth of what keeping the cycle's trace would take.
    let growth_per_cycle = peak_long.saturating_sub(peak_short) / (cycles - 2);
    let trace_per_cycle = (short.samples / 2) * std::mem::size_of::<TraceRow>();
    println!(
        "peak heap growth: {growth_per_cycle} B per cycle, against {trace_per_cycle} B for a kept trace"
    );
    assert!(
        growth_per_cycle * 1000 < trace_per_cycle,
        "{growth_per_cycle} B per cycle"
    );
}
