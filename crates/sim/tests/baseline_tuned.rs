//! The open-loop baseline ships with the best settings of its tuning grid, so that the
//! comparison with the paper's controller is against a tuned conventional shift.
use powershift_control::openloop::{DEFAULT_OVERLAP_S, DEFAULT_OVERPRESSURE};
use powershift_sim::Scenario;
use powershift_sim::baseline::{best, open_loop_grid};
use std::path::Path;

#[test]
fn the_defaults_are_the_best_point_of_the_grid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let scenarios: Vec<Scenario> = ["upshift.toml", "downshift.toml"]
        .iter()
        .map(|f| Scenario::load(&dir.join(f), &[]).unwrap())
        .collect();
    let grid = open_loop_grid(&scenarios);
    let b = best(&grid).unwrap();
    assert!(b.metric_s.is_finite());
    assert_eq!(
        (b.overlap_s, b.overpressure),
        (DEFAULT_OVERLAP_S, DEFAULT_OVERPRESSURE),
        "{b:?}"
    );
}
