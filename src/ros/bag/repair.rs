//! `uavreg bag repair DIR`: a recording cut short (fleet_sim killed, the
//! machine down) rewritten as a complete one, as `ros2 bag reindex` does for
//! rosbag2's own. Every message in a whole chunk is kept (the recorder
//! closes a chunk every epoch); the rest of the cut file is dropped.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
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
pub(super) fn mcap_file(dir: &Path) -> Result<String, BagError> {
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

/// What a rewrite read: the topics with their counts, the first and last
/// log times, and whether the input was cut.
struct Rewritten {
    topics: Vec<Topic>,
    first_ns: Option<u64>,
    last_ns: u64,
    was_cut: bool,
}

/// Rewrites the recording in `dir` with every message that can be read, and
/// its `metadata.yaml` to match; or, with `out`, writes the repaired
/// recording into the new folder `out` and leaves `dir` as it is. A write
/// that fails (a full disk) changes nothing and says so in one line.
pub fn repair(dir: &Path, out: Option<&Path>) -> Result<Repaired, BagError> {
    let name = mcap_file(dir)?;
    let path = dir.join(&name);
    let bytes = crate::files::read_limited(&path, 64 << 30)
        .map_err(|e| BagError::new(path.display(), e))?;
    let target = out.unwrap_or(dir);
    if let Some(o) = out {
        std::fs::create_dir(o)
            .map_err(|e| BagError::new(o.display(), format!("cannot create: {e}")))?;
    }
    let tmp = target.join(format!(".{name}.repair"));
    let _ = std::fs::remove_file(&tmp);
    let file = BufWriter::new(create_new(&tmp)?);
    let r = match rewrite(&bytes, file) {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(BagError::new(
                tmp.display(),
                format!(
                    "{e}; nothing was changed{}",
                    if out.is_none() {
                        " (with --out DIR the repair goes to another disk)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    };
    let dest = target.join(&name);
    std::fs::rename(&tmp, &dest)
        .map_err(|e| BagError::new(dest.display(), format!("cannot replace: {e}")))?;
    write_metadata(target, &name, &r.topics, r.first_ns, r.last_ns)?;
    Ok(Repaired {
        messages: r.topics.iter().map(|t| t.count).sum(),
        was_cut: r.was_cut,
    })
}

/// Copies every readable message of the MCAP `bytes` into a new MCAP on
/// `w`. On an error the half-written MCAP writer is forgotten, not dropped:
/// its drop would finish the file, and mcap panics finishing after a failed
/// write.
fn rewrite<W: Write + Seek>(bytes: &[u8], w: W) -> Result<Rewritten, RewriteError> {
    let stream = MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(RewriteError::NotMcap)?;
    let mut out = mcap::WriteOptions::new()
        .profile("ros2")
        .library("uavreg")
        .compression(None)
        .create(w)
        .map_err(RewriteError::Write)?;
    let copied = copy(stream, &mut out).and_then(|r| out.finish().map(|_| r));
    match copied {
        Ok(r) => Ok(r),
        Err(e) => {
            std::mem::forget(out);
            Err(RewriteError::Write(e))
        }
    }
}

/// Why a recording could not be copied.
#[derive(Debug, thiserror::Error)]
enum RewriteError {
    /// Its bytes do not start an MCAP file.
    #[error("not an MCAP file: {0}")]
    NotMcap(mcap::McapError),
    /// The copy could not be written (a full disk, say).
    #[error("{}", with_sources(.0))]
    Write(mcap::McapError),
}

/// `e` and its sources, `: `-joined (mcap's I/O error hides the OS's
/// reason, such as "No space left on device", in its source).
fn with_sources(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(c) = next {
        s += &format!(": {c}");
        next = c.source();
    }
    s
}

/// The messages of `stream` into `out`, up to the first that cannot be
/// read.
fn copy<W: Write + Seek>(
    stream: MessageStream<'_>,
    out: &mut mcap::Writer<W>,
) -> Result<Rewritten, mcap::McapError> {
    let mut topics: Vec<Topic> = Vec::new();
    let mut channels: BTreeMap<u16, usize> = BTreeMap::new();
    let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
    let (mut first_ns, mut last_ns, mut was_cut) = (None, 0u64, false);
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
                                let id = out.add_schema(&sc.name, &sc.encoding, &sc.data)?;
                                schemas.insert(sc.name.clone(), id);
                                id
                            }
                        };
                        (sc.name.clone(), id)
                    }
                    None => (String::new(), 0),
                };
                let id = out.add_channel(
                    schema_id,
                    &m.channel.topic,
                    &m.channel.message_encoding,
                    &m.channel.metadata,
                )?;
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
        out.write_to_known_channel(&header, &m.data)?;
        topics[k].count += 1;
        first_ns = Some(first_ns.map_or(m.log_time, |f: u64| f.min(m.log_time)));
        last_ns = last_ns.max(m.log_time);
    }
    Ok(Rewritten {
        topics,
        first_ns,
        last_ns,
        was_cut,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer with `room` bytes left, then "No space left on device".
    struct Full {
        inner: std::io::Cursor<Vec<u8>>,
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.room {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            self.room -= buf.len();
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for Full {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    /// A small MCAP of `n` messages on one channel.
    fn mcap_of(n: u64) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        {
            let mut w = mcap::WriteOptions::new().create(&mut buf).unwrap();
            let ch = w
                .add_channel(0, "/fleet/status", "cdr", &BTreeMap::new())
                .unwrap();
            for k in 0..n {
                let h = mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: k as u32,
                    log_time: k,
                    publish_time: k,
                };
                w.write_to_known_channel(&h, &[7u8; 64]).unwrap();
            }
            w.finish().unwrap();
        }
        buf.into_inner()
    }

    #[test]
    fn a_full_disk_is_an_error_not_a_panic() {
        let bytes = mcap_of(200);
        for room in [0, 10, 100, 1_000, 5_000] {
            let full = Full {
                inner: std::io::Cursor::new(Vec::new()),
                room,
            };
            let e = rewrite(&bytes, full).err().expect("no room").to_string();
            assert!(e.contains("No space left on device"), "{room}: {e}");
            assert!(!e.contains('\n'));
        }
        let roomy = Full {
            inner: std::io::Cursor::new(Vec::new()),
            room: usize::MAX,
        };
        let r = rewrite(&bytes, roomy).unwrap();
        assert_eq!((r.topics[0].count, r.was_cut), (200, false));
    }
}
