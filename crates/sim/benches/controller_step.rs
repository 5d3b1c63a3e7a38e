//! The cost of one step of the paper's controller, over the whole shipped upshift.
//!
//! The measurements and demands of a real run (the 0.2 s pre-roll and 3 s at 1 kHz, 3201
//! steps) are recorded once; the bench replays them into a fresh controller. Criterion's
//! figure is the time of the whole replay: divide by 3201 for the median step. The worst step
//! is measured apart: each recorded step is replayed 200 times from the controller's state
//! just before it, and the slowest median over all steps is printed. Target: a median of at
//! most 200 ns. `cargo bench -p powershift-sim --bench controller_step`.
use criterion::{Criterion, criterion_group, criterion_main};
use powershift_control::paper::{PaperConfig, PaperController};
use powershift_control::{Command, Controller, Demand, Measurement, Telemetry};
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

struct Recording {
    inner: PaperController,
    steps: Vec<(Measurement, Demand)>,
}

impl Controller for Recording {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        self.steps.push((*m, *d));
        self.inner.step(m, d)
    }
}

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sc = Scenario::load(&p, &[]).unwrap();
    let fresh = PaperConfig {
        ..PaperConfig::new(sc.machine, sc.start_gear, sc.controller.period_s)
    }
    .build()
    .unwrap();
    let mut rec = Recording {
        inner: fresh,
        steps: Vec::new(),
    };
    powershift_sim::simulate_with(&sc, &mut rec, &mut NullRecorder).unwrap();
    let steps = rec.steps;
    eprintln!(
        "controller state: {} bytes; replay of {} steps",
        std::mem::size_of::<PaperController>(),
        steps.len()
    );
    c.bench_function("paper controller, whole upshift replay", |b| {
        b.iter(|| {
            let mut ctl = fresh;
            for (m, d) in &steps {
                black_box(ctl.step(black_box(m), black_box(d)));
            }
        })
    });
    // Worst step: the slowest per-step median.
    let mut ctl = fresh;
    let mut worst = (0.0f64, 0usize);
    for (i, (m, d)) in steps.iter().enumerate() {
        let mut times = [0.0f64; 200];
        for t in times.iter_mut() {
            let mut probe = ctl;
            let start = Instant::now();
            black_box(probe.step(black_box(m), black_box(d)));
            *t = start.elapsed().as_secs_f64();
        }
        times.sort_by(f64::total_cmp);
        if times[100] > worst.0 {
            worst = (times[100], i);
        }
        ctl.step(m, d);
    }
    eprintln!(
        "slowest step (median of 200 replays): {:.0} ns at step {}",
        worst.0 * 1e9,
        worst.1
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
