//! A run with its trace written: the shipped upshift for 3 s (3001 rows) and for 600 s
//! (600,001 rows, 190 MB of `trace.csv`), through `output::run_to_dir` as `powershift run
//! --no-plot` does (the rows formatted and written on the writer thread).
//!
//! Targets (issue 18, docs/performance.md): the 600 s run in at most 3 s with its trace.
//! `cargo bench -p powershift-sim --bench long_run`.
use criterion::{Criterion, criterion_group, criterion_main};
use powershift_sim::Scenario;
use std::path::Path;
use std::time::Duration;

fn upshift(duration_s: f64) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    Scenario::load(&p, &[format!("sim.duration_s={duration_s}")]).unwrap()
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let short = upshift(3.0);
    c.bench_function("upshift 3 s with its trace", |b| {
        b.iter(|| powershift_sim::output::run_to_dir(&short, dir.path(), true).unwrap())
    });
    let long = upshift(600.0);
    let mut g = c.benchmark_group("long");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("upshift 600 s with its trace", |b| {
        b.iter(|| powershift_sim::output::run_to_dir(&long, dir.path(), true).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
