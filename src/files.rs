//! Reading input files with a size limit: a path that is not a regular file
//! (a FIFO, `/dev/zero`) or that is larger than its kind of file can be is
//! refused in one line instead of being read without end.

use std::io::Read;
use std::path::Path;

/// The largest scenario, sidecar, schedule or points file read, bytes.
pub const MAX_TEXT: u64 = 16 << 20;
/// The largest weights file read, bytes (a 16-UAV 1024-1024 actor is 4 MiB).
pub const MAX_WEIGHTS: u64 = 256 << 20;

/// Why a file was not read: the reason, without the path (the caller names
/// the file).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ReadError(pub String);

/// The bytes of the regular file `path`, at most `limit` of them.
pub fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let io = |e: std::io::Error| ReadError(format!("cannot read: {e}"));
    // Checked before opening too: opening a FIFO blocks until a writer
    // comes, which may be never.
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(ReadError("cannot read: not a regular file".into()));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(ReadError("cannot read: not a regular file".into()));
    }
    if meta.len() > limit {
        return Err(ReadError(format!(
            "cannot read: {} bytes, more than the {limit} a file of this kind may have",
            meta.len()
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError(format!("cannot read: more than {limit} bytes")));
    }
    Ok(bytes)
}

/// [`read_limited`] of a UTF-8 text file.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadError> {
    String::from_utf8(read_limited(path, limit)?)
        .map_err(|_| ReadError("cannot read: stream did not contain valid UTF-8".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_and_an_oversized_file_are_refused() {
        let e = read_limited(Path::new("/dev/zero"), 10).unwrap_err().0;
        assert!(e.contains("not a regular file"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big");
        std::fs::write(&big, vec![b'x'; 100]).unwrap();
        assert!(read_limited(&big, 10).unwrap_err().0.contains("100 bytes"));
        assert_eq!(read_limited(&big, 100).unwrap().len(), 100);
        assert!(read_limited(&dir.path().join("none"), 10).is_err());
    }

    #[test]
    fn a_fifo_is_refused_without_waiting_for_a_writer() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("weights.safetensors");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let (tx, rx) = std::sync::mpsc::channel();
        let path = fifo.clone();
        std::thread::spawn(move || tx.send(read_limited(&path, 10)).unwrap());
        let got = rx
            .recv_timeout(std::time::Duration::from_secs(5))
            .expect("read_limited hung on a FIFO");
        assert!(got.unwrap_err().0.contains("not a regular file"));
    }
}
