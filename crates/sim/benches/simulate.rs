//! One 3 s simulation at a 1 kHz controller period, no trace written.
//!
//! Target (foundation issue): at least 2000 times faster than real time on one core, that is
//! at most 1.5 ms per 3 s run. `cargo bench -p powershift-sim --bench simulate`.
use criterion::{Criterion, criterion_group, criterion_main};
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&p, &[]).unwrap()
}

fn bench(c: &mut Criterion) {
    let hold = load("hold-uphill.toml");
    assert_eq!(hold.duration_s, 3.0);
    assert_eq!(hold.controller.period_s, 1e-3);
    c.bench_function("hold-uphill 3 s at 1 kHz", |b| {
        b.iter(|| powershift_sim::simulate(black_box(&hold), &mut NullRecorder).unwrap())
    });
    let up = load("upshift.toml");
    c.bench_function("upshift (paper controller) 3 s at 1 kHz", |b| {
        b.iter(|| powershift_sim::simulate(black_box(&up), &mut NullRecorder).unwrap())
    });
    let mut start = load("standstill-start.toml");
    start.duration_s = 3.0;
    c.bench_function("standstill-start 3 s at 1 kHz", |b| {
        b.iter(|| powershift_sim::simulate(black_box(&start), &mut NullRecorder).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
