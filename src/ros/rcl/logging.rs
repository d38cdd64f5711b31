//! A node's log lines: on stderr and `/rosout`, under its rclcpp-style
//! logger name and the caller's file and line, a flood cut per cause and
//! overall ([`crate::ros::rcl::ratelimit`]).

use ros2_client::log::LogLevel;
use ros2_client::rosout::RosoutRaw;

use crate::ros::rcl::node::RosNode;

impl RosNode {
    /// Logs `msg` on stderr (unless quiet and below WARN) and `/rosout`,
    /// under the node's logger name and the caller's file and line; a flood
    /// is cut per cause and overall ([`crate::ros::rcl::ratelimit`]).
    fn log(&self, level: LogLevel, tag: &str, msg: &str, at: &std::panic::Location<'_>) {
        self.emit(level, tag, msg, at, false);
    }

    /// [`Self::log`]; `always`: past the flood limits (a node's last line).
    fn emit(
        &self,
        level: LogLevel,
        tag: &str,
        msg: &str,
        at: &std::panic::Location<'_>,
        always: bool,
    ) {
        let msg = match self.limiter.lock() {
            Ok(mut l) if always => Some(l.always(msg)),
            // Info lines are the node's own state changes: each one is shown.
            Ok(mut l) => l.admit(msg, std::time::Instant::now(), level != LogLevel::Info),
            Err(_) => Some(msg.to_string()),
        };
        let Some(msg) = msg else {
            return;
        };
        if !self.quiet || matches!(level, LogLevel::Warn | LogLevel::Error | LogLevel::Fatal) {
            eprintln!("[{tag}] [{}]: {msg}", self.logger);
        }
        self.node.rosout_raw(
            self.node.time_now().into(),
            level,
            &self.logger,
            &msg,
            at.file(),
            "",
            at.line(),
        );
    }

    /// Logs at INFO (stderr unless quiet, and `/rosout`).
    #[track_caller]
    pub fn info(&self, msg: &str) {
        self.log(LogLevel::Info, "INFO", msg, std::panic::Location::caller());
    }

    /// Logs the node's last line at INFO, whatever flood came before it
    /// (with a count of the lines held back).
    #[track_caller]
    pub fn summary(&self, msg: &str) {
        self.emit(
            LogLevel::Info,
            "INFO",
            msg,
            std::panic::Location::caller(),
            true,
        );
    }

    /// Logs at WARN (stderr and `/rosout`).
    #[track_caller]
    pub fn warn(&self, msg: &str) {
        self.log(LogLevel::Warn, "WARN", msg, std::panic::Location::caller());
    }

    /// Logs at ERROR (stderr and `/rosout`).
    #[track_caller]
    pub fn error(&self, msg: &str) {
        self.log(
            LogLevel::Error,
            "ERROR",
            msg,
            std::panic::Location::caller(),
        );
    }
}
