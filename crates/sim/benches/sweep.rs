//! 10,000 upshift simulations through the sweep engine on 2 threads, no trace written.
//!
//! Target (calibration issue): at least 10,000 shift simulations in at most 30 s on this
//! machine's 2 cores. A 100 × 100 grid over Γ2,1 × Γ2,2 of the shipped `upshift.toml`
//! (3 s each at a 1 kHz controller period) goes through [`run_stream`], the same path as
//! `powershift sweep`, so the parse of each point's scenario is included; each row is checked
//! and dropped, as the command writes and drops it.
//! `cargo bench -p powershift-sim --bench sweep`.
use criterion::{Criterion, criterion_group, criterion_main};
use powershift_sim::sweep::{Axis, Grid, run_stream};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let grid = Grid {
        axes: vec![
            Axis::parse("controller.gamma_21=5:60:100").unwrap(),
            Axis::parse("controller.gamma_22=-5:-60:100").unwrap(),
        ],
    };
    assert_eq!(grid.len(), 10_000);
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(60));
    group.bench_function("10000 upshifts, 2 threads", |b| {
        b.iter(|| {
            let mut completed = 0usize;
            run_stream::<()>(
                black_box(&text),
                "upshift",
                &[],
                &grid,
                &|_| true,
                2,
                &|| {},
                &mut |_, r| {
                    completed += usize::from(matches!(r.outcome, Ok(Some(m)) if m.completed));
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(completed, 10_000);
            completed
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
