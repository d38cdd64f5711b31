//! `uavreg bag repair DIR`: a recording cut short (fleet_sim killed, the
//! machine down) rewritten as a complete one, as `ros2 bag reindex` does for
//! rosbag2's own. Every message in a whole chunk is kept (the recorder
//! closes a chunk every epoch); the rest of the cut file is dropped.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use mcap::read::{MessageStream, Options};

use crate::ros::bag::{Topic, create_new, write_metadata};
use crate::ros::error::BagError;

/// What a repair kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Repaired {
    /// Messages kept.
    pub messages: u64,
    /// Whether the file was cut (false: it was complete already, and is
    /// rewritten the same).
    pub was_cut: bool,
}

/// The recording's MCAP file: the only `*.mcap` in `dir`.
fn mcap_file(dir: &Path) -> Result<String, BagError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| BagError::new(dir.display(), format!("cannot read: {e}")))?;
    let mut found: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".mcap"))
        .collect();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(BagError::new(
            dir.display(),
            "no .mcap file: not a recording of ours",
        )),
        n => Err(BagError::new(
            dir.display(),
            format!("{n} .mcap files; expected one"),
        )),
    }
}

/// Rewrites the recording in `dir` with every message that can be read, and
/// its `metadata.yaml` to match.
pub fn repair(dir: &Path) -> Result<Repaired, BagError> {
    let name = mcap_file(dir)?;
    let path = dir.join(&name);
    let bytes = crate::files::read_limited(&path, 64 << 30)
        .map_err(|e| BagError::new(path.display(), e))?;
    let stream = MessageStream::new_with_options(&bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| BagError::new(path.display(), format!("not an MCAP file: {e}")))?;
    let tmp = dir.join(format!(".{name}.repair"));
    let _ = std::fs::remove_file(&tmp);
    let mut out = mcap::WriteOptions::new()
        .profile("ros2")
        .library("uavreg")
        .compression(None)
        .create(BufWriter::new(create_new(&tmp)?))
        .map_err(|e| BagError::new(tmp.display(), e))?;
    let mut topics: Vec<Topic> = Vec::new();
    let mut channels: BTreeMap<u16, usize> = BTreeMap::new();
    let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
    let (mut first_ns, mut last_ns, mut was_cut) = (None, 0u64, false);
    let werr = |e: mcap::McapError| BagError::new(tmp.display(), e);
    for m in stream {
        let Ok(m) = m else {
            was_cut = true;
            break;
        };
        let k = match channels.get(&m.channel.id) {
            Some(&k) => k,
            None => {
                let (type_name, schema_id) = match &m.channel.schema {
                    Some(sc) => {
                        let id = match schemas.get(&sc.name) {
                            Some(&id) => id,
                            None => {
                                let id = out
                                    .add_schema(&sc.name, &sc.encoding, &sc.data)
                                    .map_err(werr)?;
                                schemas.insert(sc.name.clone(), id);
                                id
                            }
                        };
                        (sc.name.clone(), id)
                    }
                    None => (String::new(), 0),
                };
                let id = out
                    .add_channel(
                        schema_id,
                        &m.channel.topic,
                        &m.channel.message_encoding,
                        &m.channel.metadata,
                    )
                    .map_err(werr)?;
                let best_effort = m
                    .channel
                    .metadata
                    .get("offered_qos_profiles")
                    .is_some_and(|q| q.contains("reliability: 2"));
                topics.push(Topic {
                    name: m.channel.topic.clone(),
                    type_name,
                    channel: id,
                    count: 0,
                    best_effort,
                });
                channels.insert(m.channel.id, topics.len() - 1);
                topics.len() - 1
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: topics[k].channel,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        out.write_to_known_channel(&header, &m.data).map_err(werr)?;
        topics[k].count += 1;
        first_ns = Some(first_ns.map_or(m.log_time, |f: u64| f.min(m.log_time)));
        last_ns = last_ns.max(m.log_time);
    }
    out.finish().map_err(werr)?;
    drop(out);
    std::fs::rename(&tmp, &path)
        .map_err(|e| BagError::new(path.display(), format!("cannot replace: {e}")))?;
    write_metadata(dir, &name, &topics, first_ns, last_ns)?;
    Ok(Repaired {
        messages: topics.iter().map(|t| t.count).sum(),
        was_cut,
    })
}
