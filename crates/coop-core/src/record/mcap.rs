//! MCAP logs that open and play in Foxglove: JSON message encoding on
//! Foxglove's well-known schemas (schema encoding `jsonschema`), `log_time` =
//! [`foxglove::LOG_START_NS`] + simulated time in ns, a `/tf` message that
//! places each variant's frame beside the others, and two metadata records
//! that make a run repeatable from its log alone: `coop` (the resolved
//! scenario TOML, seed, steps, kind, log start and coop version) and
//! `coop.summary` (the `--json` summary).
//!
//! Output is deterministic: messages are merged by (log time, variant order,
//! emission order), and zstd compresses on the calling thread.

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use super::{foxglove, RunResult, Topic};

/// The coop version written into logs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

const SCENE_UPDATE_SCHEMA: &str = include_str!("../../schemas/SceneUpdate.json");
const LOCATION_FIX_SCHEMA: &str = include_str!("../../schemas/LocationFix.json");
const GRID_SCHEMA: &str = include_str!("../../schemas/Grid.json");
const FRAME_TRANSFORMS_SCHEMA: &str = include_str!("../../schemas/FrameTransforms.json");

/// The topic of the frame transforms.
pub const TF_TOPIC: &str = "/tf";

/// Errors writing or reading a log.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The MCAP layer failed (I/O or a malformed file).
    #[error("MCAP error: {0}")]
    Mcap(#[from] ::mcap::McapError),
    /// The file is MCAP but not a coop log.
    #[error("not a coop log: {0}")]
    NotCoop(String),
    /// The cancel flag was set while reading.
    #[error("reading the log was interrupted")]
    Interrupted,
    /// Bytes follow the log's end (two files joined, or a damaged copy).
    #[error("{0} bytes follow the end of the log (two logs joined, or a damaged copy)")]
    Trailing(usize),
}

/// Writes `result` (whose variants carry log messages) as MCAP to `w`;
/// returns how many messages it wrote (`/tf`'s and every variant's).
pub fn write_log<W: Write + Seek>(w: W, result: &RunResult) -> Result<u64, LogError> {
    let options = ::mcap::WriteOptions::new()
        .compression(Some(::mcap::Compression::Zstd))
        .compression_threads(0)
        .library(format!("coop-{VERSION}"))
        .profile("");
    let mut out = options.create(w)?;
    let mut schema_ids = BTreeMap::new();
    let recharges = result
        .variants
        .iter()
        .any(|v| v.arrays.contains_key("recharges"));
    let metrics = foxglove::metrics_schema(&result.kind, recharges);
    for (name, text) in [
        ("foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA),
        ("foxglove.Grid", GRID_SCHEMA),
        ("foxglove.FrameTransforms", FRAME_TRANSFORMS_SCHEMA),
        ("coop.Metrics", metrics.as_str()),
    ] {
        schema_ids.insert(name, out.add_schema(name, "jsonschema", text.as_bytes())?);
    }
    // Only a log with geographic fixes (`region.origin`) carries their
    // schema, so every other log keeps its bytes.
    let fixes = result.variants.iter().any(|v| {
        v.log
            .iter()
            .any(|m| matches!(m.topic, Topic::Fix(_) | Topic::Outline(_)))
    });
    if fixes {
        let name = "foxglove.LocationFix";
        let id = out.add_schema(name, "jsonschema", LOCATION_FIX_SCHEMA.as_bytes())?;
        schema_ids.insert(name, id);
    }
    // The frames, first: every scene is stamped at or after their time.
    let names: Vec<&str> = result.variants.iter().map(|v| v.name.as_str()).collect();
    let bounds: Vec<_> = result.variants.iter().map(|v| v.bounds).collect();
    let tf = foxglove::frame_transforms(
        foxglove::LOG_START_NS,
        &foxglove::root_frame(&names),
        &names,
        &foxglove::frame_offsets(&bounds),
    );
    let tf_channel = out.add_channel(
        schema_ids["foxglove.FrameTransforms"],
        TF_TOPIC,
        "json",
        &BTreeMap::new(),
    )?;
    out.write_to_known_channel(
        &::mcap::records::MessageHeader {
            channel_id: tf_channel,
            sequence: 0,
            log_time: foxglove::LOG_START_NS,
            publish_time: foxglove::LOG_START_NS,
        },
        tf.to_string().as_bytes(),
    )?;
    let mut channels: BTreeMap<(usize, Topic), (u16, u32)> = BTreeMap::new();
    let mut order: Vec<(u64, usize, usize)> = Vec::new();
    for (vi, v) in result.variants.iter().enumerate() {
        for (mi, m) in v.log.iter().enumerate() {
            if let std::collections::btree_map::Entry::Vacant(e) = channels.entry((vi, m.topic)) {
                let topic = format!("/{}/{}", v.name, m.topic.suffix());
                let id = out.add_channel(
                    schema_ids[m.topic.schema()],
                    &topic,
                    "json",
                    &BTreeMap::new(),
                )?;
                e.insert((id, 0));
            }
            order.push((m.log_time, vi, mi));
        }
    }
    order.sort_unstable();
    let messages = 1 + order.len() as u64;
    for (t, vi, mi) in order {
        let m = &result.variants[vi].log[mi];
        let entry = channels
            .get_mut(&(vi, m.topic))
            .expect("channel added above");
        out.write_to_known_channel(
            &::mcap::records::MessageHeader {
                channel_id: entry.0,
                sequence: entry.1,
                log_time: t,
                publish_time: t,
            },
            &m.data,
        )?;
        entry.1 += 1;
    }
    let mut meta = BTreeMap::new();
    meta.insert("scenario_toml".to_owned(), result.resolved_toml.clone());
    meta.insert("scenario".to_owned(), result.scenario.clone());
    meta.insert("kind".to_owned(), result.kind.clone());
    meta.insert("seed".to_owned(), result.seed.to_string());
    meta.insert("steps".to_owned(), result.steps.to_string());
    meta.insert("coop_version".to_owned(), VERSION.to_owned());
    meta.insert("log_start".to_owned(), foxglove::LOG_START.to_owned());
    meta.insert(
        "log_start_ns".to_owned(),
        foxglove::LOG_START_NS.to_string(),
    );
    out.write_metadata(&::mcap::records::Metadata {
        name: "coop".to_owned(),
        metadata: meta,
    })?;
    let mut summary = BTreeMap::new();
    summary.insert("json".to_owned(), result.summary().to_string());
    out.write_metadata(&::mcap::records::Metadata {
        name: "coop.summary".to_owned(),
        metadata: summary,
    })?;
    out.finish()?;
    Ok(messages)
}

/// One channel of a log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Topic name.
    pub topic: String,
    /// Schema name.
    pub schema: String,
    /// Schema encoding.
    pub schema_encoding: String,
    /// Message encoding.
    pub message_encoding: String,
    /// Number of messages.
    pub count: u64,
}

/// One message of a log.
#[derive(Clone, Debug)]
pub struct LoggedMessage {
    /// Index into [`LogContents::channels`].
    pub channel: usize,
    /// log_time, ns.
    pub log_time: u64,
    /// The message bytes.
    pub data: Vec<u8>,
}

/// What a coop log holds.
#[derive(Clone, Debug, Default)]
pub struct LogContents {
    /// Channels in the order they were defined.
    pub channels: Vec<ChannelInfo>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Every message (only when asked for).
    pub messages: Vec<LoggedMessage>,
    /// Schemas by name: (encoding, data).
    pub schemas: BTreeMap<String, (String, Vec<u8>)>,
}

impl LogContents {
    /// The `coop` metadata value `key`.
    pub fn coop(&self, key: &str) -> Option<&str> {
        self.metadata.get("coop")?.get(key).map(String::as_str)
    }

    /// The log time of step 0 (`log_start_ns` in the `coop` metadata; 0 in
    /// logs from before coop 0.1 stored it, which started at 0).
    pub fn log_start_ns(&self) -> u64 {
        self.coop("log_start_ns")
            .and_then(|s| s.parse().ok())
            .unwrap_or(0)
    }

    /// The summary JSON stored in the log.
    pub fn summary(&self) -> Result<serde_json::Value, LogError> {
        let text = self
            .metadata
            .get("coop.summary")
            .and_then(|m| m.get("json"))
            .ok_or_else(|| LogError::NotCoop("no coop.summary metadata".into()))?;
        serde_json::from_str(text).map_err(|e| LogError::NotCoop(format!("bad summary JSON: {e}")))
    }
}

/// Reads a log's channels, metadata and (with `with_messages`) messages.
pub fn read_log(bytes: &[u8], with_messages: bool) -> Result<LogContents, LogError> {
    let mut messages = Vec::new();
    let mut out = read_log_with(bytes, None, |m| {
        if with_messages {
            messages.push(LoggedMessage {
                channel: m.channel,
                log_time: m.log_time,
                data: m.data.to_vec(),
            });
        }
        Ok(())
    })?;
    out.messages = messages;
    Ok(out)
}

/// A message as [`read_log_with`] hands it over.
pub struct MessageRef<'a> {
    /// Index into [`LogContents::channels`].
    pub channel: usize,
    /// Its channel's topic.
    pub topic: &'a str,
    /// log_time, ns.
    pub log_time: u64,
    /// The message bytes.
    pub data: &'a [u8],
}

/// Reads a log's channels and metadata, handing each message to
/// `on_message` as it is read instead of keeping it;
/// `cancel` stops the read with [`LogError::Interrupted`].
pub fn read_log_with(
    bytes: &[u8],
    cancel: Option<&AtomicBool>,
    mut on_message: impl FnMut(MessageRef<'_>) -> Result<(), LogError>,
) -> Result<LogContents, LogError> {
    use ::mcap::records::Record;
    use ::mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let mut out = LogContents::default();
    let mut schema_names: BTreeMap<u16, String> = BTreeMap::new();
    let mut channel_index: BTreeMap<u16, usize> = BTreeMap::new();
    // A chunk's CRC is checked over the whole chunk before any of its
    // records is trusted, and no record (or chunk) may claim more than
    // MAX_RECORD_BYTES: damage is an error, never a huge allocation.
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(LogError::Interrupted);
        }
        let (opcode, data) = match event? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        match ::mcap::parse_record(opcode, data)? {
            Record::Schema { header, data } => {
                schema_names.insert(header.id, header.name.clone());
                out.schemas
                    .insert(header.name, (header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                if let std::collections::btree_map::Entry::Vacant(e) = channel_index.entry(c.id) {
                    e.insert(out.channels.len());
                    out.channels.push(ChannelInfo {
                        topic: c.topic,
                        schema: schema_names.get(&c.schema_id).cloned().unwrap_or_default(),
                        schema_encoding: String::new(),
                        message_encoding: c.message_encoding,
                        count: 0,
                    });
                }
            }
            Record::Message { header, data } => {
                let Some(&idx) = channel_index.get(&header.channel_id) else {
                    return Err(LogError::NotCoop(format!(
                        "message on unknown channel {}",
                        header.channel_id
                    )));
                };
                out.channels[idx].count += 1;
                on_message(MessageRef {
                    channel: idx,
                    topic: &out.channels[idx].topic,
                    log_time: header.log_time,
                    data: &data,
                })?;
            }
            Record::Metadata(m) => {
                out.metadata.insert(m.name, m.metadata);
            }
            _ => {}
        }
    }
    if !rest.is_empty() {
        return Err(LogError::Trailing(rest.len()));
    }
    for c in &mut out.channels {
        if let Some((enc, _)) = out.schemas.get(&c.schema) {
            c.schema_encoding = enc.clone();
        }
    }
    if !out.metadata.contains_key("coop") {
        return Err(LogError::NotCoop("no coop metadata record".into()));
    }
    Ok(out)
}

/// The largest record a coop log holds, uncompressed chunks included, is
/// its chunk size plus one message, at most a map grid (about 100 MB for
/// the largest map allowed); a record claiming more than this is damaged.
const MAX_RECORD_BYTES: usize = 1 << 30;
