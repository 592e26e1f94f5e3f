//! Rewriting a cut-short recording (killed process, full disk, failing writer) into a valid
//! file with summary and indexes.
//!
//! The input is read record by record from the start. Every complete, CRC-valid chunk is
//! copied with its messages (and kept as one chunk), as are metadata and attachments outside
//! chunks. Reading stops at the first record that is incomplete or damaged: a truncated last
//! chunk is dropped whole (its CRC cannot be checked), never half-copied. Records after the
//! input's data section (its old summary) are ignored; a complete input is copied entirely.

use crate::writer::write_options;
use crate::{RecordError, RecorderOptions};
use mcap::records::{MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::Attachment;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

/// Largest record [`recover()`] accepts (1 GiB); chunks of this crate are a few MiB.
const MAX_RECORD_BYTES: usize = 1 << 30;

/// What [`recover()`] kept.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecoverReport {
    /// Messages copied.
    pub messages: u64,
    /// Chunks copied.
    pub chunks: u64,
    /// Metadata records copied.
    pub metadata: u64,
    /// Attachments copied.
    pub attachments: u64,
    /// Bytes of the input read as valid records (from the start of the file).
    pub valid_bytes: u64,
    /// The input had its data-end record (it was complete, or at least its data section was).
    pub input_complete: bool,
    /// Why reading stopped before the end, if it did (e.g. a truncated chunk).
    pub stopped_because: Option<String>,
    /// Log time of the last message kept \[ns\].
    pub last_log_time: u64,
}

impl std::fmt::Display for RecoverReport {
    /// One line, e.g. `kept 1058 messages in 10 chunks, 5 metadata records, 0 attachments
    /// (314234 bytes of input, up to t = 10.320 s); input cut short: at byte 314234: ...`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "kept {} messages in {} chunks, {} metadata records, {} attachments ({} bytes of \
             input, up to t = {:.3} s)",
            self.messages,
            self.chunks,
            self.metadata,
            self.attachments,
            self.valid_bytes,
            self.last_log_time as f64 * 1e-9
        )?;
        match (&self.stopped_because, self.input_complete) {
            (Some(why), _) => write!(f, "; input cut short: {why}"),
            (None, true) => write!(f, "; input was complete"),
            (None, false) => write!(f, "; input ended without its data-end record"),
        }
    }
}

/// Recover `input` into `output`; returns the flushed output and what was kept.
pub fn recover<R: Read, W: Write + Seek>(
    mut input: R,
    output: W,
) -> Result<(W, RecoverReport), RecordError> {
    recover_labelled(&mut input, output, "<reader>", "<writer>")
}

/// Recover the file `input` into a new file `output` (created or truncated).
pub fn recover_file(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoverReport, RecordError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let in_label = input.display().to_string();
    let out_label = output.display().to_string();
    if input == output {
        return Err(RecordError::io(
            &out_label,
            std::io::Error::other("output would overwrite the input"),
        ));
    }
    let mut reader = BufReader::new(File::open(input).map_err(|e| RecordError::io(&in_label, e))?);
    let writer = BufWriter::new(File::create(output).map_err(|e| RecordError::io(&out_label, e))?);
    let (_, report) = recover_labelled(&mut reader, writer, &in_label, &out_label)?;
    Ok(report)
}

/// Records of one input chunk, parsed and CRC-checked, before any is written.
enum Item {
    Schema {
        id: u16,
        name: String,
        encoding: String,
        data: Vec<u8>,
    },
    Channel(mcap::records::Channel),
    Message(MessageHeader, Vec<u8>),
}

fn collect_chunk(header: mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<Item>, String> {
    let mut items = Vec::new();
    let reader = mcap::read::ChunkReader::new(header, data).map_err(|e| e.to_string())?;
    for rec in reader {
        match rec.map_err(|e| e.to_string())? {
            Record::Schema { header, data } => items.push(Item::Schema {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.into_owned(),
            }),
            Record::Channel(c) => items.push(Item::Channel(c)),
            Record::Message { header, data } => {
                items.push(Item::Message(header, data.into_owned()))
            }
            _ => {}
        }
    }
    Ok(items)
}

fn recover_labelled<R: Read, W: Write + Seek>(
    input: &mut R,
    output: W,
    in_label: &str,
    out_label: &str,
) -> Result<(W, RecoverReport), RecordError> {
    let out_err = |e: mcap::McapError| match e {
        mcap::McapError::Io(io) => RecordError::io(out_label, io),
        other => RecordError::Mcap(other),
    };
    let mut writer = write_options(&RecorderOptions::default())
        .chunk_size(None)
        .create(output)
        .map_err(out_err)?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(true)
            // a damaged length field must not make the reader allocate without bound
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut report = RecoverReport::default();
    let mut offset: u64 = 8; // magic
    let mut saw_header = false;
    loop {
        let event = match reader.next_event() {
            None => break,
            Some(Ok(e)) => e,
            Some(Err(e)) => {
                if !saw_header {
                    return Err(RecordError::NotMcap {
                        path: in_label.to_string(),
                        reason: e.to_string(),
                    });
                }
                report.stopped_because = Some(format!("at byte {offset}: {e}"));
                break;
            }
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n);
                let got = read_some(input, buf).map_err(|e| RecordError::io(in_label, e))?;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { data, opcode } => {
                let len = data.len() as u64;
                let record = match mcap::parse_record(opcode, data) {
                    Ok(r) => r,
                    Err(e) => {
                        report.stopped_because = Some(format!("at byte {offset}: {e}"));
                        break;
                    }
                };
                let mut stop = false;
                match record {
                    Record::Header(_) => saw_header = true,
                    Record::Chunk { header, data } => match collect_chunk(header, &data) {
                        Ok(items) => {
                            for item in items {
                                match item {
                                    Item::Schema {
                                        id,
                                        name,
                                        encoding,
                                        data,
                                    } => {
                                        writer
                                            .add_schema_with_id(id, &name, &encoding, &data)
                                            .map_err(out_err)?;
                                    }
                                    Item::Channel(c) => {
                                        writer
                                            .add_channel_with_id(
                                                c.id,
                                                c.schema_id,
                                                &c.topic,
                                                &c.message_encoding,
                                                &c.metadata,
                                            )
                                            .map_err(out_err)?;
                                    }
                                    Item::Message(h, d) => {
                                        writer.write_to_known_channel(&h, &d).map_err(out_err)?;
                                        report.messages += 1;
                                        report.last_log_time = report.last_log_time.max(h.log_time);
                                    }
                                }
                            }
                            // keep the input's chunk boundaries
                            writer.flush().map_err(out_err)?;
                            report.chunks += 1;
                        }
                        Err(e) => {
                            report.stopped_because =
                                Some(format!("damaged chunk at byte {offset}: {e}"));
                            stop = true;
                        }
                    },
                    Record::Schema { header, data } => {
                        writer
                            .add_schema_with_id(header.id, &header.name, &header.encoding, &data)
                            .map_err(out_err)?;
                    }
                    Record::Channel(c) => {
                        writer
                            .add_channel_with_id(
                                c.id,
                                c.schema_id,
                                &c.topic,
                                &c.message_encoding,
                                &c.metadata,
                            )
                            .map_err(out_err)?;
                    }
                    Record::Message { header, data } => {
                        writer
                            .write_to_known_channel(&header, &data)
                            .map_err(out_err)?;
                        report.messages += 1;
                        report.last_log_time = report.last_log_time.max(header.log_time);
                    }
                    Record::Metadata(m) => {
                        writer.write_metadata(&m).map_err(out_err)?;
                        report.metadata += 1;
                    }
                    Record::Attachment { header, data, .. } => {
                        writer
                            .attach(&Attachment {
                                log_time: header.log_time,
                                create_time: header.create_time,
                                name: header.name,
                                media_type: header.media_type,
                                data,
                            })
                            .map_err(out_err)?;
                        report.attachments += 1;
                    }
                    Record::DataEnd(_) => {
                        report.input_complete = true;
                        stop = true;
                    }
                    // indexes and statistics are rebuilt; anything else is not data
                    _ => {}
                }
                if stop {
                    if report.input_complete {
                        offset += 9 + len;
                        report.valid_bytes = offset;
                    }
                    break;
                }
                offset += 9 + len;
                report.valid_bytes = offset;
            }
        }
    }
    if !saw_header {
        return Err(RecordError::NotMcap {
            path: in_label.to_string(),
            reason: "no MCAP header record".to_string(),
        });
    }
    writer.finish().map_err(out_err)?;
    let mut out = writer.into_inner();
    out.flush().map_err(|e| RecordError::io(out_label, e))?;
    Ok((out, report))
}

/// `read` that retries on `Interrupted`.
fn read_some<R: Read>(r: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match r.read(buf) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            other => return other,
        }
    }
}
