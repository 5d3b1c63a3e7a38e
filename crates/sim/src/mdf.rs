//! The trace as ASAM MDF 4 (`trace.mf4`), for CANape, INCA, asammdf and the like.
//!
//! One data group with one channel group holds every column of [`COLUMNS`], in its order,
//! under its name, with its unit and its description as the channel's comment: `t_s` is the
//! master (time) channel; numbers are 64-bit floats (an absent driver target is NaN); counts
//! (the gear, the lock flags) are 32-bit unsigned integers; the names (phase, reason, the shift
//! manager's telemetry, the injected fault) are 32-bit codes with a value-to-text conversion
//! that gives each code its name, the controller's enums with their C and FMI codes. The
//! records stream to the file as the run goes, in data blocks of at most 4 MB (the `mdf4-rs`
//! writer), so memory stays flat. The header and file-history times are 0 (1970), so that the
//! same run gives the same bytes.

use crate::faults::FaultSpec;
use crate::recorder::{COLUMNS, Kind, Recorder, TraceRow, Value};
use mdf4_rs::blocks::{DataType, FileHistoryBlock, MetadataBlock};
use mdf4_rs::writer::MdfWrite;
use mdf4_rs::{DecodedValue, MdfWriter};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

/// A file for the MDF writer: buffered, seekable (the writer patches links and sizes).
struct Out {
    w: BufWriter<File>,
    pos: u64,
}

impl MdfWrite for Out {
    fn write_all(&mut self, bytes: &[u8]) -> mdf4_rs::Result<()> {
        self.w.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    fn seek(&mut self, pos: u64) -> mdf4_rs::Result<u64> {
        self.w.seek(SeekFrom::Start(pos))?;
        self.pos = pos;
        Ok(pos)
    }

    fn position(&self) -> u64 {
        self.pos
    }

    fn flush(&mut self) -> mdf4_rs::Result<()> {
        self.w.flush()?;
        Ok(())
    }
}

fn io(e: mdf4_rs::Error) -> std::io::Error {
    match e {
        mdf4_rs::Error::IOError(e) => e,
        other => std::io::Error::other(format!("MDF4: {other}")),
    }
}

/// How one column's value becomes a channel's.
enum Cell {
    Real,
    Count,
    /// A name: its code is its index in the vocabulary.
    Text(Vec<&'static str>),
}

/// Writes rows to an MDF4 file.
pub struct MdfRecorder {
    mdf: MdfWriter<Out>,
    cg: String,
    cells: Vec<Cell>,
    values: Vec<DecodedValue>,
    rows: u64,
}

impl MdfRecorder {
    /// Creates `path` with a channel per trace column; `faults` are the run's injected faults
    /// (they name the codes of `fault_injected`).
    pub fn create(path: &Path, faults: &[FaultSpec]) -> std::io::Result<Self> {
        let out = Out {
            w: BufWriter::with_capacity(1 << 20, File::create(path)?),
            pos: 0,
        };
        let mut mdf = MdfWriter::from_writer(out);
        mdf.init_mdf_file().map_err(io)?;
        // The file history the standard asks for, at time 0: the bytes do not depend on when
        // the run was made.
        let fh = FileHistoryBlock::new(0).to_bytes().map_err(io)?;
        mdf.write_block_with_id(&fh, "fh_0").map_err(io)?;
        mdf.update_block_link("hd_block", 32, "fh_0").map_err(io)?;
        let comment = MetadataBlock::new(concat!(
            "<FHcomment xmlns=\"http://www.asam.net/mdf/v4\"><TX>trace of a powershift run</TX>",
            "<tool_id>powershift</tool_id><tool_vendor>powershift</tool_vendor><tool_version>",
            env!("CARGO_PKG_VERSION"),
            "</tool_version></FHcomment>"
        ))
        .to_bytes()
        .map_err(io)?;
        mdf.write_block_with_id(&comment, "md_fh_0").map_err(io)?;
        mdf.update_block_link("fh_0", 32, "md_fh_0").map_err(io)?;
        let cg = mdf.add_channel_group(None, |_| {}).map_err(io)?;
        mdf.set_channel_group_name(&cg, "powershift trace")
            .map_err(io)?;
        let mut prev: Option<String> = None;
        let mut cells = Vec::with_capacity(COLUMNS.len());
        for c in COLUMNS {
            let (data_type, bits) = match c.kind {
                Kind::Real => (DataType::FloatLE, 64),
                Kind::Count | Kind::Text(_) => (DataType::UnsignedIntegerLE, 32),
            };
            let cn = mdf
                .add_channel(&cg, prev.as_deref(), |ch| {
                    ch.data_type = data_type;
                    ch.bit_count = bits;
                    ch.name = Some(c.name.to_string());
                })
                .map_err(io)?;
            if c.name == "t_s" {
                mdf.set_time_channel(&cn).map_err(io)?;
            }
            mdf.set_channel_unit(&cn, c.unit).map_err(io)?;
            mdf.set_channel_comment(&cn, c.doc).map_err(io)?;
            cells.push(match c.kind {
                Kind::Real => Cell::Real,
                Kind::Count => Cell::Count,
                Kind::Text(vocabulary) => {
                    let words = vocabulary(faults);
                    let mapping: Vec<(i64, &str)> = words
                        .iter()
                        .enumerate()
                        .map(|(i, w)| (i as i64, *w))
                        .collect();
                    mdf.add_value_to_text_conversion(&mapping, "", Some(&cn))
                        .map_err(io)?;
                    Cell::Text(words)
                }
            });
            prev = Some(cn);
        }
        mdf.start_data_block_for_cg(&cg, 0).map_err(io)?;
        Ok(Self {
            mdf,
            cg,
            values: Vec::with_capacity(cells.len()),
            cells,
            rows: 0,
        })
    }

    /// Records written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Closes the data block, finalizes and flushes the file.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.mdf.finish_data_block(&self.cg).map_err(io)?;
        self.mdf.finalize().map_err(io)?;
        self.mdf.into_inner().w.flush()
    }
}

impl Recorder for MdfRecorder {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.values.clear();
        for (c, cell) in COLUMNS.iter().zip(&self.cells) {
            let v = match ((c.value)(row), cell) {
                (Value::Real(x), _) => DecodedValue::Float(x),
                (Value::Maybe(x), _) => DecodedValue::Float(x.unwrap_or(f64::NAN)),
                (Value::Count(n), _) => DecodedValue::UnsignedInteger(u64::from(n)),
                (Value::Text(name), Cell::Text(words)) => {
                    let code = words.iter().position(|w| *w == name).ok_or_else(|| {
                        std::io::Error::other(format!(
                            "MDF4: {:?} is not a name of column {}",
                            name, c.name
                        ))
                    })?;
                    DecodedValue::UnsignedInteger(code as u64)
                }
                (Value::Text(_), _) => DecodedValue::UnsignedInteger(0),
            };
            self.values.push(v);
        }
        self.rows += 1;
        self.mdf.write_record(&self.cg, &self.values).map_err(io)
    }
}
