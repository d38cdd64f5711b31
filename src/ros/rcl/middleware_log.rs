//! The `log` backend for the middleware (RustDDS, ros2-client): their
//! messages go to stderr through env_logger (warnings and above unless
//! `RUST_LOG` says otherwise), and their warnings and errors also to
//! `/rosout` under the node's logger name, as rcl forwards its own.
//!
//! `/rosout` is written from a thread of its own, fed through a bounded
//! queue: a message logged inside the DDS event loop never waits on a DDS
//! write, and a flood drops lines instead of growing memory.

use std::sync::mpsc::{SyncSender, sync_channel};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use ros2_client::log::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};

use crate::ros::rcl::ratelimit::Limiter;

/// One middleware message on its way to `/rosout`.
struct Line {
    level: LogLevel,
    text: String,
    file: String,
    line: u32,
}

struct Backend {
    stderr: env_logger::Logger,
    rosout: Mutex<Option<SyncSender<Line>>>,
    limiter: Mutex<Limiter>,
}

static BACKEND: OnceLock<Backend> = OnceLock::new();

/// Lines waiting for `/rosout` at most; more are dropped.
const QUEUE: usize = 256;

impl log::Log for Backend {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        self.stderr.enabled(m) || m.level() <= log::Level::Warn
    }

    fn log(&self, record: &log::Record<'_>) {
        let to_stderr = self.stderr.matches(record);
        if !to_stderr && record.level() > log::Level::Warn {
            return;
        }
        // RustDDS repeats some warnings for every message (a peer it has
        // no locator for yet): one line per cause, then a count.
        // (Only warnings and errors: lower levels are asked for with
        // RUST_LOG, to debug, and all of them go out.)
        let text = format!("{}", record.args());
        let text = match self.limiter.lock() {
            Ok(mut l) if record.level() <= log::Level::Warn => {
                match l.admit(&text, Instant::now(), true) {
                    Some(t) => t,
                    None => return,
                }
            }
            _ => text,
        };
        if to_stderr {
            self.stderr.log(
                &log::Record::builder()
                    .args(format_args!("{text}"))
                    .level(record.level())
                    .target(record.target())
                    .module_path(record.module_path())
                    .file(record.file())
                    .line(record.line())
                    .build(),
            );
        }
        if record.level() > log::Level::Warn {
            return;
        }
        let Ok(guard) = self.rosout.lock() else {
            return;
        };
        if let Some(tx) = guard.as_ref() {
            let line = Line {
                level: if record.level() == log::Level::Error {
                    LogLevel::Error
                } else {
                    LogLevel::Warn
                },
                text: format!("{}: {text}", record.target()),
                file: record.file().unwrap_or("").to_string(),
                line: record.line().unwrap_or(0),
            };
            // A full queue drops the line (it is on stderr already).
            let _ = tx.try_send(line);
        }
    }

    fn flush(&self) {
        self.stderr.flush();
    }
}

/// Installs the backend (once per process; later calls do nothing).
pub fn install() {
    let backend = BACKEND.get_or_init(|| Backend {
        stderr: env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
            .format_timestamp(None)
            .build(),
        rosout: Mutex::new(None),
        limiter: Mutex::new(Limiter::default()),
    });
    if log::set_logger(backend).is_ok() {
        log::set_max_level(backend.stderr.filter().max(log::LevelFilter::Warn));
    }
}

/// From now on, middleware warnings also go to `/rosout` through `handle`,
/// under `logger` (the node's `ns.node` name).
pub fn forward_to_rosout(handle: NodeLoggingHandle, logger: String) {
    let Some(backend) = BACKEND.get() else {
        return;
    };
    let (tx, rx) = sync_channel::<Line>(QUEUE);
    let spawned = std::thread::Builder::new()
        .name("middleware-rosout".into())
        .spawn(move || {
            for l in rx {
                handle.rosout_raw(
                    ros2_client::ROSTime::from(ros2_client::SystemTime::now()).into(),
                    l.level,
                    &logger,
                    &l.text,
                    &l.file,
                    "",
                    l.line,
                );
            }
        });
    if spawned.is_ok()
        && let Ok(mut g) = backend.rosout.lock()
    {
        *g = Some(tx);
    }
}

/// Stops forwarding to `/rosout` (the node is shutting down).
pub fn stop_forwarding() {
    if let Some(backend) = BACKEND.get()
        && let Ok(mut g) = backend.rosout.lock()
    {
        *g = None;
    }
}
