//! 10,000 upshift simulations through the sweep engine on 2 threads, no trace written.
//!
//! Target (calibration issue): at least 10,000 shift simulations in at most 30 s on this
//! machine's 2 cores. A 100 × 100 grid over Γ2,1 × Γ2,2 of the shipped `upshift.toml`
//! (3 s each at a 1 kHz controller period) goes through [`run_all`], the same path as
//! `powershift sweep`, so the parse of each point's scenario is included.
//! `cargo bench -p powershift-sim --bench sweep`.
use criterion::{Criterion, criterion_group, criterion_main};
use powershift_sim::sweep::{Axis, points, run_all};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let axes = [
        Axis::parse("controller.gamma_21=5:60:100").unwrap(),
        Axis::parse("controller.gamma_22=-5:-60:100").unwrap(),
    ];
    let grid = points(&axes);
    assert_eq!(grid.len(), 10_000);
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(60));
    group.bench_function("10000 upshifts, 2 threads", |b| {
        b.iter(|| {
            let rows = run_all(black_box(&text), "upshift", &[], &grid, 2, &|| {});
            assert!(rows.iter().all(|r| r.outcome.is_ok()));
            rows
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
