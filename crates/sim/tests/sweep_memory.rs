//! A sweep streams: the heap it holds does not grow with the number of points.
//!
//! The failure this guards against: a sweep that collects every point's result (or every row's
//! text) before writing grows by about 2 kB a point, and a study of 10⁶ points then needs
//! gigabytes. A heap profiler measures the peak of live heap bytes during
//! [`run_stream`] (dhat, in its testing mode) over a grid ten times larger than another; the streamed sweep holds one chunk
//! of results, so the two peaks are within a chunk's worth of each other.
use powershift_sim::sweep::{Axis, CHUNK_PER_THREAD, Grid, run_stream};
use std::path::Path;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// Runs a streamed sweep of `n` points on one thread whose rows are counted and dropped, and
/// returns the peak of live heap bytes since the profiler started.
fn peak_after(text: &str, n21: usize, n22: usize) -> usize {
    // Two axes, so that the axes' own values (8 bytes each) stay a few hundred bytes.
    let grid = Grid {
        axes: vec![
            Axis::parse(&format!("controller.gamma_21=5:60:{n21}")).unwrap(),
            Axis::parse(&format!("controller.gamma_22=-5:-60:{n22}")).unwrap(),
        ],
    };
    let n = n21 * n22;
    let mut rows = 0;
    run_stream::<()>(
        text,
        "downshift",
        &["sim.duration_s=0.9".into()],
        &grid,
        &|_| true,
        1,
        &|| {},
        &mut |_, r| {
            assert!(r.outcome.is_ok(), "{:?}", r.outcome);
            rows += 1;
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(rows, n);
    dhat::HeapStats::get().max_bytes
}

#[test]
fn a_streamed_sweep_holds_one_chunk_whatever_the_grid() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/downshift.toml"),
    )
    .unwrap();
    let _profiler = dhat::Profiler::builder().testing().build();
    // dhat's peak only rises, so the small sweep goes first: after the large one the peak is
    // the larger of the two.
    let small = peak_after(&text, 8, CHUNK_PER_THREAD / 4);
    let large = peak_after(&text, 40, CHUNK_PER_THREAD / 2);
    println!(
        "peak live heap: {small} B for {} points, {large} B for {}",
        2 * CHUNK_PER_THREAD,
        20 * CHUNK_PER_THREAD
    );
    // Ten times the points; a sweep that kept its rows would need ten times the row memory.
    // Allow a quarter more than the small sweep for the allocator's ups and downs.
    assert!(
        large <= small + small / 4,
        "peak heap {large} B for {} points against {small} B for {}",
        20 * CHUNK_PER_THREAD,
        2 * CHUNK_PER_THREAD
    );
}
