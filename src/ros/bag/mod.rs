//! A rosbag2 recording in MCAP storage: a folder holding `metadata.yaml` and
//! one `.mcap` file whose schemas are `ros2msg` definitions and whose
//! messages are CDR, as `ros2 bag record -s mcap` writes it, so that
//! `ros2 bag play`, Foxglove and `rosbags` open it.
//!
//! It survives a crash: `metadata.yaml` is written when the recording starts
//! and again at every [`BagWriter::checkpoint`] (fleet_sim calls it every
//! epoch), which also closes the MCAP chunk, so after `kill -9` everything
//! up to the last checkpoint is in whole chunks. [`repair`](crate::ros::bag::repair::repair) (`uavreg bag
//! repair DIR`, the counterpart of `ros2 bag reindex`) rewrites such a
//! recording as a complete one. Files are created exclusively: a planted
//! file or symlink is refused, never followed, and `metadata.yaml` is
//! replaced by a rename, which replaces a link rather than its target.

/// A recording cut by a crash, made whole.
pub mod markers;
pub mod repair;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::ros::error::BagError;
use crate::ros::msg::{RosMessage, to_cdr};

/// rosbag2's `offered_qos_profiles` for a reliable, volatile, keep-last 10
/// topic (enum values of rmw: reliability 1 = reliable, 2 = best effort;
/// durability 2 = volatile; history 1 = keep last).
pub(super) fn qos_yaml(best_effort: bool) -> String {
    let (rel, depth) = if best_effort { (2, 1) } else { (1, 10) };
    let inf = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 1\n  depth: {depth}\n  reliability: {rel}\n  durability: 2\n  \
         deadline:{inf}\n  lifespan:{inf}\n  liveliness: 1\n  \
         liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false"
    )
}

/// One topic of a recording and its message count.
pub(super) struct Topic {
    pub name: String,
    pub type_name: String,
    pub channel: u16,
    pub count: u64,
    pub best_effort: bool,
}

/// A new file at `path`, created exclusively (an existing file or symlink
/// there is an error, and never followed).
pub(super) fn create_new(path: &Path) -> Result<File, BagError> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| BagError::new(path.display(), format!("cannot create: {e}")))
}

/// `metadata.yaml` of a recording in `dir` with one MCAP file `file_name`.
pub(super) fn write_metadata(
    dir: &Path,
    file_name: &str,
    topics: &[Topic],
    first_ns: Option<u64>,
    last_ns: u64,
) -> Result<(), BagError> {
    let start = first_ns.unwrap_or(0);
    let duration = last_ns.saturating_sub(start);
    let count: u64 = topics.iter().map(|t| t.count).sum();
    let mut y = String::new();
    y.push_str("rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n");
    y.push_str(&format!("  duration:\n    nanoseconds: {duration}\n"));
    y.push_str(&format!(
        "  starting_time:\n    nanoseconds_since_epoch: {start}\n"
    ));
    y.push_str(&format!(
        "  message_count: {count}\n  topics_with_message_count:\n"
    ));
    for t in topics {
        y.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        \
             serialization_format: cdr\n        offered_qos_profiles: {}\n      \
             message_count: {}\n",
            t.name,
            t.type_name,
            yaml_quote(&qos_yaml(t.best_effort)),
            t.count
        ));
    }
    y.push_str("  compression_format: \"\"\n  compression_mode: \"\"\n");
    y.push_str(&format!("  relative_file_paths:\n    - {file_name}\n"));
    y.push_str(&format!(
        "  files:\n    - path: {file_name}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      \
         duration:\n        nanoseconds: {duration}\n      message_count: {count}\n"
    ));
    let meta = dir.join("metadata.yaml");
    let tmp = dir.join(".metadata.yaml.tmp");
    let _ = std::fs::remove_file(&tmp);
    let mut f = create_new(&tmp)?;
    std::io::Write::write_all(&mut f, y.as_bytes())
        .and_then(|()| f.sync_data())
        .map_err(|e| BagError::new(tmp.display(), format!("cannot write: {e}")))?;
    std::fs::rename(&tmp, &meta)
        .map_err(|e| BagError::new(meta.display(), format!("cannot write: {e}")))
}

/// Writes one rosbag2 MCAP recording.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
    topics: Vec<Topic>,
    by_name: BTreeMap<String, usize>,
    first_ns: Option<u64>,
    last_ns: u64,
    sequence: u32,
}

impl BagWriter {
    /// Creates the recording folder `dir` (which must not exist yet, as
    /// rosbag2 requires) and its MCAP file.
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::new(
                dir.display(),
                "already exists; rosbag2 writes a new folder",
            ));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| BagError::new(dir.display(), format!("cannot create: {e}")))?;
        let stem = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "recording".into());
        let file_name = format!("{stem}_0.mcap");
        let path = dir.join(&file_name);
        let f = create_new(&path)?;
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library("uavreg")
            .compression(None)
            .create(BufWriter::new(f))
            .map_err(|e| BagError::new(path.display(), format!("cannot start MCAP: {e}")))?;
        Self {
            dir: dir.to_path_buf(),
            file_name,
            mcap,
            schemas: BTreeMap::new(),
            topics: Vec::new(),
            by_name: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            sequence: 0,
        }
        .started()
    }

    /// Brings `metadata.yaml` up to date with what was written.
    fn metadata(&self) -> Result<(), BagError> {
        write_metadata(
            &self.dir,
            &self.file_name,
            &self.topics,
            self.first_ns,
            self.last_ns,
        )
    }

    /// Writes the (empty) metadata at once, so the folder is a recording
    /// from its first moment.
    fn started(self) -> Result<Self, BagError> {
        self.metadata()?;
        Ok(self)
    }

    /// Closes the MCAP chunk, flushes it to the file and brings
    /// `metadata.yaml` up to date: what was written so far survives a crash.
    pub fn checkpoint(&mut self) -> Result<(), BagError> {
        self.mcap.flush().map_err(|e| self.mcap_error(e))?;
        self.metadata()
    }

    fn topic<M: RosMessage>(&mut self, name: &str, best_effort: bool) -> Result<usize, BagError> {
        if let Some(&i) = self.by_name.get(name) {
            return Ok(i);
        }
        let type_name = M::ros_name();
        let schema = match self.schemas.get(&type_name) {
            Some(&id) => id,
            None => {
                let id = self
                    .mcap
                    .add_schema(&type_name, "ros2msg", M::definition().as_bytes())
                    .map_err(|e| self.mcap_error(e))?;
                self.schemas.insert(type_name.clone(), id);
                id
            }
        };
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), qos_yaml(best_effort));
        let channel = self
            .mcap
            .add_channel(schema, name, "cdr", &meta)
            .map_err(|e| self.mcap_error(e))?;
        self.topics.push(Topic {
            name: name.to_string(),
            type_name,
            channel,
            count: 0,
            best_effort,
        });
        self.by_name.insert(name.to_string(), self.topics.len() - 1);
        Ok(self.topics.len() - 1)
    }

    /// Records `msg` on topic `name` at `time_ns` (ROS time, ns).
    pub fn write<M: RosMessage>(
        &mut self,
        name: &str,
        msg: &M,
        time_ns: u64,
    ) -> Result<(), BagError> {
        self.write_qos(name, msg, time_ns, false)
    }

    /// [`BagWriter::write`] for a best-effort topic (`/clock`).
    pub fn write_qos<M: RosMessage>(
        &mut self,
        name: &str,
        msg: &M,
        time_ns: u64,
        best_effort: bool,
    ) -> Result<(), BagError> {
        let i = self.topic::<M>(name, best_effort)?;
        let data = to_cdr(msg).map_err(|e| BagError::new(name, e))?;
        let header = mcap::records::MessageHeader {
            channel_id: self.topics[i].channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.mcap_error(e))?;
        self.sequence = self.sequence.wrapping_add(1);
        self.topics[i].count += 1;
        self.first_ns = Some(self.first_ns.map_or(time_ns, |f| f.min(time_ns)));
        self.last_ns = self.last_ns.max(time_ns);
        Ok(())
    }

    fn mcap_error(&self, e: mcap::McapError) -> BagError {
        BagError::new(self.dir.join(&self.file_name).display(), e)
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// Ends the MCAP file and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<PathBuf, BagError> {
        self.mcap.finish().map_err(|e| {
            BagError::new(
                self.dir.join(&self.file_name).display(),
                format!("cannot finish the MCAP file: {e}"),
            )
        })?;
        self.metadata()?;
        Ok(self.dir)
    }
}

/// A YAML double-quoted scalar.
fn yaml_quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msg::{Float64, MoveCommand};

    #[test]
    fn a_recording_cut_after_a_checkpoint_is_repaired_to_the_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("cut");
        let mut w = BagWriter::create(&bag).unwrap();
        // The folder is a recording from the start.
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        assert!(meta.contains("message_count: 0"), "{meta}");
        for t in 0..3u64 {
            w.write("/uav1/altitude", &Float64 { data: 300.0 }, t * 10)
                .unwrap();
            w.write("/uav1/cmd", &MoveCommand::default(), t * 10)
                .unwrap();
            w.checkpoint().unwrap();
        }
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        assert!(meta.contains("message_count: 6"), "{meta}");
        // Half an epoch more, then the process dies: no finish, no footer.
        w.write("/uav1/altitude", &Float64 { data: 300.0 }, 30)
            .unwrap();
        std::mem::forget(w);
        let mcap_path = bag.join("cut_0.mcap");
        let cut = std::fs::read(&mcap_path).unwrap();
        assert!(mcap::read::footer(&cut).is_err(), "the file is cut");
        // Repaired into another folder: the cut one is left as it is.
        let elsewhere = dir.path().join("repaired");
        let r = crate::ros::bag::repair::repair(&bag, Some(&elsewhere)).unwrap();
        assert_eq!((r.messages, r.was_cut), (6, true));
        assert_eq!(std::fs::read(&mcap_path).unwrap(), cut);
        let copy = std::fs::read(elsewhere.join("cut_0.mcap")).unwrap();
        assert_eq!(mcap::MessageStream::new(&copy).unwrap().count(), 6);
        assert!(elsewhere.join("metadata.yaml").exists());
        let r = crate::ros::bag::repair::repair(&bag, None).unwrap();
        assert_eq!(r.messages, 6);
        assert!(r.was_cut);
        let whole = std::fs::read(&mcap_path).unwrap();
        let n = mcap::MessageStream::new(&whole).unwrap().count();
        assert_eq!(n, 6);
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        assert!(meta.contains("message_count: 6"), "{meta}");
        // Repairing a whole recording keeps it as it is.
        let r = crate::ros::bag::repair::repair(&bag, None).unwrap();
        assert_eq!((r.messages, r.was_cut), (6, false));
    }

    #[test]
    fn a_planted_symlink_is_replaced_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("run");
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        let mut w = BagWriter::create(&bag).unwrap();
        std::fs::remove_file(bag.join("metadata.yaml")).unwrap();
        std::os::unix::fs::symlink(&victim, bag.join("metadata.yaml")).unwrap();
        w.write("/uav1/altitude", &Float64 { data: 300.0 }, 0)
            .unwrap();
        w.checkpoint().unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert!(!bag.join("metadata.yaml").is_symlink());
        w.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
    }

    #[test]
    fn writes_a_readable_mcap_and_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("run");
        let mut w = BagWriter::create(&bag).unwrap();
        w.write("/uav1/altitude", &Float64 { data: 300.0 }, 0)
            .unwrap();
        w.write("/uav1/cmd", &MoveCommand::default(), 10).unwrap();
        w.write("/uav1/altitude", &Float64 { data: 300.0 }, 10_000_000_000)
            .unwrap();
        assert_eq!(w.message_count(), 3);
        let out = w.finish().unwrap();
        let meta = std::fs::read_to_string(out.join("metadata.yaml")).unwrap();
        assert!(meta.contains("storage_identifier: mcap"));
        assert!(meta.contains("type: uavreg_msgs/msg/MoveCommand"));
        let bytes = std::fs::read(out.join("run_0.mcap")).unwrap();
        let n = mcap::MessageStream::new(&bytes).unwrap().count();
        assert_eq!(n, 3);
        assert!(
            BagWriter::create(&bag).is_err(),
            "refuses an existing folder"
        );
    }
}
