//! The writer context: the mcap write options of every file, and [`Out`], where one cycle's
//! messages go (the writer, the encoding, the reused payload buffer, sequence numbers, log time).

use crate::metadata::PROFILE;
use crate::{Compression, Encoding, RecordError, RecorderOptions};
use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use serde::Serialize;
use std::io::{Seek, Write};

/// The mcap write options every file of this crate uses (also for recovered files).
pub(crate) fn write_options(options: &RecorderOptions) -> WriteOptions {
    let (compression, level) = match options.compression {
        Compression::Zstd => (Some(mcap::Compression::Zstd), options.zstd_level),
        // LZ4's fast mode (levels below 3)
        Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
        Compression::None => (None, 0),
    };
    WriteOptions::new()
        .profile(PROFILE)
        .library(concat!("rst-record ", env!("CARGO_PKG_VERSION")))
        .compression(compression)
        .compression_level(level)
        // single-threaded zstd: byte-identical output, no worker threads
        .compression_threads(0)
        .chunk_size(Some(options.chunk_size_bytes))
        // assemble each chunk in memory and write it whole: the file only grows by complete
        // records, so a kill leaves a clean prefix
        .disable_seeking(true)
}

/// An mcap error as a [`RecordError`], i/o errors naming the output `label`.
pub(crate) fn mcap_error(label: &str, e: mcap::McapError) -> RecordError {
    match e {
        mcap::McapError::Io(io) => RecordError::io(label, io),
        other => RecordError::Mcap(other),
    }
}

/// Where a cycle's messages go: the MCAP writer and what every message of the cycle shares (the
/// output's label for errors, the encoding, the reused payload buffer, the channels' sequence
/// numbers and the log time).
pub(crate) struct Out<'a, W: Write + Seek> {
    pub writer: &'a mut Writer<W>,
    pub label: &'a str,
    pub encoding: Encoding,
    pub buf: &'a mut Vec<u8>,
    pub seq: &'a mut [u32],
    pub log_time: u64,
}

impl<W: Write + Seek> Out<'_, W> {
    /// One per-cycle message on channel `ch` in the recorder's encoding: `msg` serialised as
    /// JSON, or `proto` writing its protobuf form into the buffer.
    #[inline]
    pub fn emit_as<T: Serialize + ?Sized>(
        &mut self,
        ch: u16,
        msg: &T,
        proto: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), RecordError> {
        match self.encoding {
            Encoding::Json => self.emit_json(ch, msg),
            Encoding::Protobuf => {
                self.buf.clear();
                proto(self.buf);
                self.write_payload(ch)
            }
        }
    }

    /// `msg` serialised as JSON on channel `ch`, whatever the encoding (the JSON-schema channels:
    /// `/scene`, `/log`, the custom topics).
    pub fn emit_json<T: Serialize + ?Sized>(
        &mut self,
        ch: u16,
        msg: &T,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut *self.buf, msg)?;
        self.write_payload(ch)
    }

    /// The payload in the buffer on channel `ch`, with the channel's next sequence number.
    fn write_payload(&mut self, ch: u16) -> Result<(), RecordError> {
        let s = &mut self.seq[usize::from(ch)];
        let header = MessageHeader {
            channel_id: ch,
            sequence: *s,
            log_time: self.log_time,
            publish_time: self.log_time,
        };
        *s = s.wrapping_add(1);
        let label = self.label;
        self.writer
            .write_to_known_channel(&header, self.buf)
            .map_err(|e| mcap_error(label, e))
    }
}
