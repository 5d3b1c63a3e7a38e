//! The CSV writer: what it writes is the text of every row formatted anew, its header and one
//! line a sample (the writer copies a number's text from the last row when its bits repeat).
use powershift_sim::Scenario;
use powershift_sim::recorder::{CsvRecorder, MemoryRecorder, Recorder, push_header, push_row};

#[test]
fn the_csv_writer_s_copies_of_repeated_numbers_give_the_text_of_every_row_formatted_anew() {
    let text = include_str!("../../../scenarios/downshift.toml");
    let sc = Scenario::from_toml_str(text, "d", &["sim.duration_s=1".into()]).unwrap();
    let mut rows = MemoryRecorder::default();
    powershift_sim::simulate(&sc, &mut rows).unwrap();
    let mut csv = CsvRecorder::new(Vec::new()).unwrap();
    let mut want = Vec::new();
    push_header(&mut want);
    for r in &rows.rows {
        csv.record(r).unwrap();
        push_row(&mut want, r);
    }
    let got = csv.finish().unwrap();
    assert!(got == want, "the cached rows differ");
    assert_eq!(
        got.iter().filter(|&&b| b == b'\n').count(),
        rows.rows.len() + 1
    );
}
