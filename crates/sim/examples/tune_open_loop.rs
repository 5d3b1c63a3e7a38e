//! Tunes the open-loop baseline over its grid on the shipped shift scenarios and prints the
//! table and the best pair: `cargo run --release -p powershift-sim --example tune_open_loop`.
use powershift_sim::Scenario;
use powershift_sim::baseline::{best, open_loop_grid};
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let scenarios: Vec<Scenario> = ["upshift.toml", "downshift.toml"]
        .iter()
        .map(|f| Scenario::load(&dir.join(f), &[]).expect("shipped scenario"))
        .collect();
    let grid = open_loop_grid(&scenarios);
    println!("overlap_s,overpressure,normalised_ise_s");
    for p in &grid {
        println!("{},{},{}", p.overlap_s, p.overpressure, p.metric_s);
    }
    let b = best(&grid).expect("non-empty grid");
    println!(
        "best: overlap_s = {}, overpressure = {} (normalised ISE {:.4} s)",
        b.overlap_s, b.overpressure, b.metric_s
    );
}
