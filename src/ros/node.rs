//! What both nodes share: the DDS context on `ROS_DOMAIN_ID`, a node with
//! `/rosout` and the parameter services, its spinner on a thread, logging to
//! stderr and `/rosout`, and SIGINT/SIGTERM.

use std::thread::JoinHandle;

use ros2_client::log::LogLevel;
use ros2_client::parameters::SetParametersResult;
use ros2_client::rosout::RosoutRaw;
use ros2_client::{Context, ContextOptions, Node, NodeName, NodeOptions, Parameter};

use super::error::RosError;
use super::msg::RosMessage;
use super::topics::type_name;

/// The DDS domain: `ROS_DOMAIN_ID`, default 0; a bad value is an error.
pub fn domain_id() -> Result<u16, RosError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => {
            let d: u16 = v
                .trim()
                .parse()
                .map_err(|_| setup(format!("ROS_DOMAIN_ID `{v}` is not a domain id (0..232)")))?;
            if d > 232 {
                return Err(setup(format!("ROS_DOMAIN_ID {d} is above 232")));
            }
            Ok(d)
        }
        _ => Ok(0),
    }
}

/// SROS2 is not supported: with `ROS_SECURITY_ENABLE=true` and
/// `ROS_SECURITY_STRATEGY=Enforce` a node must not start unsecured (rcl
/// refuses too), so it stops with one line; with security enabled but
/// permissive it starts, saying it runs unsecured.
pub fn check_security() -> Result<(), RosError> {
    let var = |k: &str| std::env::var(k).unwrap_or_default();
    if var("ROS_SECURITY_ENABLE").trim() != "true" {
        return Ok(());
    }
    if var("ROS_SECURITY_STRATEGY").trim() == "Enforce" {
        return Err(setup(
            "ROS_SECURITY_ENABLE=true with ROS_SECURITY_STRATEGY=Enforce, but these nodes have no SROS2 support: refusing to start unsecured".into(),
        ));
    }
    eprintln!(
        "[WARN] uavreg: ROS_SECURITY_ENABLE=true, but these nodes have no SROS2 support: running unsecured"
    );
    Ok(())
}

/// A parameter check: `Err(reason)` refuses the value.
pub type Validator =
    Box<dyn Fn(&str, &ros2_client::ParameterValue) -> SetParametersResult + Send + Sync>;

/// A running ROS 2 node: the node and its spinner thread.
pub struct RosNode {
    /// The ros2-client node.
    pub node: Node,
    /// The node's namespace ("/" = root).
    pub namespace: String,
    spinner: Option<JoinHandle<()>>,
    quiet: bool,
    /// The rclcpp-style logger name: `ns.sub.node`.
    logger: String,
    limiter: std::sync::Mutex<Limiter>,
}

/// At most [`Limiter::PER_SECOND`] log lines a second; the rest are counted
/// and the count is logged with the next line let through.
#[derive(Debug)]
struct Limiter {
    window: std::time::Instant,
    lines: u32,
    suppressed: u64,
}

impl Limiter {
    const PER_SECOND: u32 = 20;

    /// Whether a line may go out now, and how many were held back before it.
    fn admit(&mut self) -> (bool, u64) {
        if self.window.elapsed() >= std::time::Duration::from_secs(1) {
            self.window = std::time::Instant::now();
            self.lines = 0;
        }
        if self.lines >= Self::PER_SECOND {
            self.suppressed += 1;
            return (false, 0);
        }
        self.lines += 1;
        (true, std::mem::take(&mut self.suppressed))
    }
}

impl RosNode {
    /// Starts node `name` in `namespace` on DDS domain `domain` (`None`:
    /// `ROS_DOMAIN_ID`) with the parameters `params`
    /// (settable through the parameter services but for `read_only`;
    /// `validator` refuses a bad value with its reason).
    pub fn start(
        domain: Option<u16>,
        name: &str,
        namespace: &str,
        params: Vec<Parameter>,
        read_only: &'static [&'static str],
        validator: Validator,
        quiet: bool,
    ) -> Result<Self, RosError> {
        use std::sync::Arc;
        use std::sync::atomic::{AtomicBool, Ordering};
        let started = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&started);
        let validator: Validator = Box::new(move |name, value| {
            if flag.load(Ordering::SeqCst) && read_only.contains(&name) {
                return Err(format!("{name} is read-only once the node runs"));
            }
            validator(name, value)
        });
        let domain = match domain {
            Some(d) => d,
            None => domain_id()?,
        };
        check_security()?;
        let context = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(|e| setup(format!("cannot start DDS on domain {domain}: {e:?}")))?;
        let node_name = NodeName::new(namespace, name)
            .map_err(|e| setup(format!("bad node name {namespace}/{name}: {e:?}")))?;
        let mut options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true)
            .parameter_validator(validator);
        for p in params {
            options = options.declare_parameter(&p.name, p.value);
        }
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| setup(format!("cannot create node {name}: {e:?}")))?;
        started.store(true, Ordering::SeqCst);
        let spinner = node
            .spinner()
            .map_err(|e| setup(format!("cannot create the spinner: {e:?}")))?;
        let tag = name.to_string();
        let handle = std::thread::Builder::new()
            .name(format!("{name}-spin"))
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    eprintln!("[{tag}] spinner stopped: {e:?}");
                }
            })
            .map_err(|e| setup(format!("cannot start the spinner thread: {e}")))?;
        let logger = namespace
            .trim_matches('/')
            .split('/')
            .filter(|t| !t.is_empty())
            .chain(std::iter::once(name))
            .collect::<Vec<_>>()
            .join(".");
        Ok(Self {
            node,
            namespace: namespace.to_string(),
            spinner: Some(handle),
            quiet,
            logger,
            limiter: std::sync::Mutex::new(Limiter {
                window: std::time::Instant::now(),
                lines: 0,
                suppressed: 0,
            }),
        })
    }

    /// Logs `msg` on stderr (unless quiet and below WARN) and `/rosout`,
    /// under the node's logger name and the caller's file and line; a flood
    /// is cut to [`Limiter::PER_SECOND`] lines a second.
    fn log(&self, level: LogLevel, tag: &str, msg: &str, at: &std::panic::Location<'_>) {
        let (admit, held) = match self.limiter.lock() {
            Ok(mut l) => l.admit(),
            Err(_) => (true, 0),
        };
        if !admit {
            return;
        }
        let msg = if held > 0 {
            format!("({held} earlier messages suppressed) {msg}")
        } else {
            msg.to_string()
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

    /// A topic of `M` named `name` with `qos`.
    pub fn topic<M: RosMessage>(
        &self,
        name: &ros2_client::Name,
        qos: &ros2_client::QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, RosError> {
        self.node
            .create_topic(name, type_name::<M>(), qos)
            .map_err(|e| setup(format!("cannot create topic {name}: {e:?}")))
    }

    /// A publisher of `M` on `name`.
    pub fn publisher<M: RosMessage>(
        &mut self,
        name: &ros2_client::Name,
        qos: &ros2_client::QosProfile,
    ) -> Result<ros2_client::Publisher<M>, RosError> {
        let t = self.topic::<M>(name, qos)?;
        self.node
            .create_publisher(&t, Some(qos.clone()))
            .map_err(|e| setup(format!("cannot publish {name}: {e:?}")))
    }

    /// A subscription to `M` on `name`.
    pub fn subscription<M: RosMessage>(
        &mut self,
        name: &ros2_client::Name,
        qos: &ros2_client::QosProfile,
    ) -> Result<ros2_client::Subscription<M>, RosError> {
        let t = self.topic::<M>(name, qos)?;
        self.node
            .create_subscription(&t, Some(qos.clone()))
            .map_err(|e| setup(format!("cannot subscribe to {name}: {e:?}")))
    }

    /// Stops the spinner and waits for it.
    pub fn shutdown(mut self) {
        // The middleware reports its own teardown (a spinner already
        // stopped, writers removed after the event loop) as errors: the
        // process is leaving, they say nothing about the run.
        log::set_max_level(log::LevelFilter::Off);
        self.node.stop_spinner();
        if let Some(h) = self.spinner.take() {
            let _ = h.join();
        }
    }
}

/// Resolves when SIGINT or SIGTERM arrives (or immediately, with an error,
/// when the handlers cannot be installed).
pub async fn shutdown_signal() -> Result<&'static str, RosError> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut int =
        signal(SignalKind::interrupt()).map_err(|e| setup(format!("cannot catch SIGINT: {e}")))?;
    let mut term =
        signal(SignalKind::terminate()).map_err(|e| setup(format!("cannot catch SIGTERM: {e}")))?;
    Ok(tokio::select! {
        _ = int.recv() => "SIGINT",
        _ = term.recv() => "SIGTERM",
    })
}

/// A single-threaded tokio runtime for a node's event loop.
pub fn runtime() -> Result<tokio::runtime::Runtime, RosError> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| setup(format!("cannot start the tokio runtime: {e}")))
}

fn setup(message: String) -> RosError {
    RosError::Setup(message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_build_speaks_its_distributions_gids() {
        // Humble's graph takes 24-byte GIDs, Iron and later 16-byte ones.
        let want = if cfg!(feature = "jazzy") { 16 } else { 24 };
        assert_eq!(ros2_client::gid::GID_LENGTH, want);
    }

    #[test]
    fn a_flood_is_cut_and_counted() {
        let mut l = Limiter {
            window: std::time::Instant::now(),
            lines: 0,
            suppressed: 0,
        };
        let admitted = (0..25).filter(|_| l.admit().0).count();
        assert_eq!(admitted, Limiter::PER_SECOND as usize);
        l.window -= std::time::Duration::from_secs(2);
        assert_eq!(l.admit(), (true, 5));
        assert_eq!(l.admit(), (true, 0));
    }
}
