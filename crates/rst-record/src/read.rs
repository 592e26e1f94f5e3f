//! Reading recorded files back: messages as JSON values, per-topic counts, metadata, the run
//! summary. For tests and tools; everything reads a whole file held in memory.
//!
//! Protobuf channels are decoded by the `FileDescriptorSet` stored as their schema into the
//! same JSON values their JSON form has (same field names; `google.protobuf.Timestamp` as
//! `{sec, nsec}`; non-finite doubles as `null`), so a reader sees one form whatever
//! [`crate::Encoding`] wrote the file.

use crate::decode::Registry;
use crate::metadata::metadata_names;
use crate::RecordError;
use mcap::records::Record;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// One message of a recorded file.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedMessage {
    /// Topic, e.g. `/left/por`.
    pub topic: String,
    /// Schema name, e.g. `rst.PorState`.
    pub schema: String,
    /// Log time \[ns\] (sim time).
    pub log_time: u64,
    /// Publish time \[ns\] (equal to `log_time` in files of this crate).
    pub publish_time: u64,
    /// Per-channel sequence number.
    pub sequence: u32,
    /// The payload as JSON (decoded from protobuf for protobuf channels).
    pub value: serde_json::Value,
}

/// Read a whole file.
pub fn read_file(path: impl AsRef<Path>) -> Result<Vec<u8>, RecordError> {
    let path = path.as_ref();
    std::fs::read(path).map_err(|e| RecordError::io(path.display().to_string(), e))
}

/// Iterate over the messages of a complete MCAP file in file order, payloads as JSON values
/// (JSON parsed, protobuf decoded by the channel's schema). Chunk CRCs are checked.
pub fn messages(
    bytes: &[u8],
) -> Result<impl Iterator<Item = Result<RecordedMessage, RecordError>> + '_, RecordError> {
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        mcap::read::Options::ValidateChunkCrcs.into(),
    )?;
    // parsed descriptor sets by channel id
    let mut registries: BTreeMap<u16, Arc<Registry>> = BTreeMap::new();
    Ok(stream.map(move |m| {
        let m = m?;
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let value = if m.channel.message_encoding == crate::schema::PROTOBUF_MESSAGE_ENCODING {
            let fail = |reason: String| RecordError::Protobuf {
                topic: m.channel.topic.clone(),
                schema: schema.clone(),
                reason,
            };
            let registry = match registries.get(&m.channel.id) {
                Some(r) => r.clone(),
                None => {
                    let data = m.channel.schema.as_ref().map_or(&[][..], |s| &s.data[..]);
                    let r = Arc::new(Registry::from_descriptor_set(data).map_err(|e| fail(e.0))?);
                    registries.insert(m.channel.id, r.clone());
                    r
                }
            };
            registry.decode(&schema, &m.data).map_err(|e| fail(e.0))?
        } else {
            serde_json::from_slice(&m.data)?
        };
        Ok(RecordedMessage {
            topic: m.channel.topic.clone(),
            schema,
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            value,
        })
    }))
}

/// All messages of a complete file (see [`messages`]).
pub fn read_messages(bytes: &[u8]) -> Result<Vec<RecordedMessage>, RecordError> {
    messages(bytes)?.collect()
}

/// All messages on `topic`, in file order.
pub fn topic_messages(bytes: &[u8], topic: &str) -> Result<Vec<RecordedMessage>, RecordError> {
    let mut out = Vec::new();
    for m in messages(bytes)? {
        let m = m?;
        if m.topic == topic {
            out.push(m);
        }
    }
    Ok(out)
}

/// Messages per topic, counted by reading every message (not trusting the summary).
pub fn topic_counts(bytes: &[u8]) -> Result<BTreeMap<String, u64>, RecordError> {
    let mut counts = BTreeMap::new();
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        mcap::read::Options::ValidateChunkCrcs.into(),
    )?;
    for m in stream {
        *counts.entry(m?.channel.topic.clone()).or_insert(0) += 1;
    }
    Ok(counts)
}

/// Messages per topic according to the file's summary section (`None` without one).
pub fn summary_counts(bytes: &[u8]) -> Result<Option<BTreeMap<String, u64>>, RecordError> {
    let Some(summary) = mcap::Summary::read(bytes)? else {
        return Ok(None);
    };
    let Some(stats) = summary.stats else {
        return Ok(None);
    };
    let mut counts = BTreeMap::new();
    for (cid, n) in &stats.channel_message_counts {
        if let Some(ch) = summary.channels.get(cid) {
            counts.insert(ch.topic.clone(), *n);
        }
    }
    Ok(Some(counts))
}

/// Every metadata record of the file by name (`rst.run`, `rst.scenario`, `rst.parameters`,
/// `rst.arm.<id>`, `rst.summary`). Reads the data section, so it works on recovered files too.
pub fn read_metadata(
    bytes: &[u8],
) -> Result<BTreeMap<String, BTreeMap<String, String>>, RecordError> {
    let mut out = BTreeMap::new();
    for rec in mcap::read::LinearReader::new(bytes)? {
        match rec? {
            Record::Metadata(m) => {
                out.insert(m.name, m.metadata);
            }
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    Ok(out)
}

/// The run summary given to `finish`, parsed (`None` when the file has none, e.g. when
/// `finish` was never called).
pub fn run_summary(bytes: &[u8]) -> Result<Option<serde_json::Value>, RecordError> {
    let meta = read_metadata(bytes)?;
    match meta
        .get(metadata_names::SUMMARY)
        .and_then(|m| m.get("json"))
    {
        Some(text) => Ok(Some(serde_json::from_str(text)?)),
        None => Ok(None),
    }
}

/// Name, media type and bytes of every attachment (read from the data section).
pub fn read_attachments(bytes: &[u8]) -> Result<Vec<(String, String, Vec<u8>)>, RecordError> {
    let mut out = Vec::new();
    for rec in mcap::read::LinearReader::new(bytes)? {
        match rec? {
            Record::Attachment { header, data, .. } => {
                out.push((header.name, header.media_type, data.into_owned()))
            }
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    Ok(out)
}

/// Schema name and JSON schema of every channel, by topic. For a protobuf channel, the JSON
/// schema is the view of its message definition that [`messages`] decodes into (`type`,
/// `properties`, `items`; no descriptions).
pub fn read_schemas(
    bytes: &[u8],
) -> Result<BTreeMap<String, (String, serde_json::Value)>, RecordError> {
    let Some(summary) = mcap::Summary::read(bytes)? else {
        return Err(RecordError::NotMcap {
            path: "<bytes>".to_string(),
            reason: "no summary section".to_string(),
        });
    };
    let mut out = BTreeMap::new();
    for ch in summary.channels.values() {
        if let Some(s) = &ch.schema {
            let schema = if s.encoding == crate::schema::PROTOBUF_SCHEMA_ENCODING {
                Registry::from_descriptor_set(&s.data)
                    .and_then(|r| r.json_schema(&s.name))
                    .map_err(|e| RecordError::Protobuf {
                        topic: ch.topic.clone(),
                        schema: s.name.clone(),
                        reason: e.0,
                    })?
            } else {
                serde_json::from_slice(&s.data)?
            };
            out.insert(ch.topic.clone(), (s.name.clone(), schema));
        }
    }
    Ok(out)
}
