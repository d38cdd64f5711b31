//! What both nodes share: the DDS context on `ROS_DOMAIN_ID`, a node with
//! `/rosout` and the parameter services, its spinner on a thread, logging to
//! stderr and `/rosout`, DDS-Security (SROS2 enclaves), and SIGINT/SIGTERM.

use std::thread::JoinHandle;

use ros2_client::dds::rustdds::{DomainParticipantBuilder, RTPSEntity};
use ros2_client::log::LogLevel;
use ros2_client::parameters::SetParametersResult;
use ros2_client::rosout::RosoutRaw;
use ros2_client::{Context, Node, NodeName, NodeOptions, Parameter, ServiceMapping};

use crate::ros::error::RosError;
use crate::ros::msg::RosMessage;
use crate::ros::rcl::graph::WriterGid;
use crate::ros::rcl::middleware_log;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::ratelimit::Limiter;
use crate::ros::rcl::topics::type_name;

/// The DDS participant on `domain`: on loopback alone when rcl's
/// variables say so, secured with the node's enclave when
/// `ROS_SECURITY_ENABLE=true` (see [`security`]).
fn participant(
    domain: u16,
    enclave: Option<&str>,
) -> Result<ros2_client::dds::rustdds::DomainParticipant, RosError> {
    let secured = security(&|k| std::env::var(k).ok(), enclave)?;
    let range = discovery_range(
        std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .ok()
            .as_deref(),
        std::env::var("ROS_LOCALHOST_ONLY").ok().as_deref(),
    );
    let build = |secure: Option<&std::path::Path>| {
        let mut b = DomainParticipantBuilder::new(domain);
        if range == DiscoveryRange::Localhost {
            b = b.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
        }
        if let Some(dir) = secure {
            b = with_security(b, dir)?;
        }
        b.build()
            .map_err(|e| setup(format!("cannot start DDS on domain {domain}: {e:?}")))
    };
    match &secured {
        Security::Off => build(None),
        Security::Enclave { dir, enforce } => match build(Some(dir)) {
            Ok(p) => Ok(p),
            Err(e) if *enforce => Err(setup(format!(
                "ROS_SECURITY_STRATEGY=Enforce: the enclave in {} is not valid ({e}); refusing to start unsecured",
                dir.display()
            ))),
            Err(e) => {
                eprintln!(
                    "[WARN] uavreg: the enclave in {} is not valid ({e}); running unsecured",
                    dir.display()
                );
                build(None)
            }
        },
    }
}

/// The node's options: `/rosout`, the parameter services in the system's
/// mapping, and every parameter of `params` declared, described by `table`
/// and checked by `validator`.
fn node_options(table: &[ParamSpec], params: Vec<Parameter>, validator: Validator) -> NodeOptions {
    let mapping = service_mapping(std::env::var("RMW_IMPLEMENTATION").ok().as_deref());
    let mut options = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(true)
        .parameter_service_mapping(mapping)
        .parameter_validator(validator);
    for s in table {
        options = options.describe_parameter(s.descriptor());
    }
    for p in params {
        options = options.declare_parameter(&p.name, p.value);
    }
    options
}

/// rclcpp's logger name of node `name` in `namespace`: `ns.sub.node`.
fn logger_name(namespace: &str, name: &str) -> String {
    namespace
        .trim_matches('/')
        .split('/')
        .filter(|t| !t.is_empty())
        .chain(std::iter::once(name))
        .collect::<Vec<_>>()
        .join(".")
}

/// The distributions whose graph this build speaks: Humble's 24-byte GIDs
/// (feature `humble`) or the 16-byte GIDs of Iron and later (`jazzy`).
pub const DISTROS: &[&str] = if cfg!(feature = "jazzy") {
    &["iron", "jazzy", "kilted", "rolling"]
} else {
    &["humble"]
};

/// Refuses, in one line, to start on a ROS 2 distribution (`ROS_DISTRO`,
/// when set) this build cannot talk to.
pub fn check_distro(ros_distro: Option<&str>) -> Result<(), RosError> {
    let Some(d) = ros_distro.map(str::trim).filter(|d| !d.is_empty()) else {
        return Ok(());
    };
    if DISTROS.contains(&d.to_ascii_lowercase().as_str()) {
        return Ok(());
    }
    let (built, other) = if cfg!(feature = "jazzy") {
        (
            "Jazzy (Iron and later)",
            "cargo build --release --no-default-features --features humble",
        )
    } else {
        ("Humble", "cargo build --release")
    };
    Err(setup(format!(
        "ROS_DISTRO={d}, but this build speaks {built}: build the other one with `{other}`"
    )))
}

/// How far discovery reaches (rcl's `ROS_AUTOMATIC_DISCOVERY_RANGE`, and
/// the older `ROS_LOCALHOST_ONLY`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only this machine: the participant announces and is reached on
    /// 127.0.0.1 alone.
    Localhost,
    /// Every interface (the default).
    Subnet,
}

/// `builder` secured with the SROS2 enclave in `dir`.
#[cfg(feature = "security")]
fn with_security(
    builder: DomainParticipantBuilder,
    dir: &std::path::Path,
) -> Result<DomainParticipantBuilder, RosError> {
    use ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles;
    Ok(builder.builtin_security(
        DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new()),
    ))
}

/// Without the `security` feature an enclave cannot be used.
#[cfg(not(feature = "security"))]
fn with_security(
    _builder: DomainParticipantBuilder,
    dir: &std::path::Path,
) -> Result<DomainParticipantBuilder, RosError> {
    Err(setup(format!(
        "this build has no DDS-Security (cargo feature `security`), so the enclave in {} cannot be used",
        dir.display()
    )))
}

/// The discovery range from the two variables' values: a set
/// `ROS_AUTOMATIC_DISCOVERY_RANGE` wins (`LOCALHOST` or `OFF`: this
/// machine), else `ROS_LOCALHOST_ONLY=1`.
pub fn discovery_range(range: Option<&str>, localhost_only: Option<&str>) -> DiscoveryRange {
    match range.map(str::trim).filter(|r| !r.is_empty()) {
        Some(r) if r.eq_ignore_ascii_case("LOCALHOST") || r.eq_ignore_ascii_case("OFF") => {
            DiscoveryRange::Localhost
        }
        Some(_) => DiscoveryRange::Subnet,
        None if localhost_only.map(str::trim) == Some("1") => DiscoveryRange::Localhost,
        None => DiscoveryRange::Subnet,
    }
}

/// The parameter services' DDS mapping for the system's middleware
/// (`RMW_IMPLEMENTATION`): rmw_cyclonedds clients put the request header in
/// the payload, the others (rmw_fastrtps, the default; rmw_connextdds) in
/// the sample's related identity.
pub fn service_mapping(rmw: Option<&str>) -> ServiceMapping {
    match rmw.map(str::trim) {
        Some(r) if r.starts_with("rmw_cyclonedds") => ServiceMapping::Cyclone,
        _ => ServiceMapping::Enhanced,
    }
}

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

/// How a node runs DDS-Security (SROS2), from rcl's variables and
/// `--enclave`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Security {
    /// Unsecured (`ROS_SECURITY_ENABLE` is not `true`).
    Off,
    /// Secured with the enclave in this folder (cert.pem, key.pem,
    /// identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s,
    /// permissions.p7s).
    Enclave {
        /// The enclave's folder in the keystore.
        dir: std::path::PathBuf,
        /// `ROS_SECURITY_STRATEGY=Enforce`: no unsecured fallback.
        enforce: bool,
    },
}

/// The files an SROS2 enclave holds.
pub const ENCLAVE_FILES: [&str; 6] = [
    "cert.pem",
    "key.pem",
    "identity_ca.cert.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// The security a node runs with, as rcl decides it: with
/// `ROS_SECURITY_ENABLE=true`, the enclave `ROS_SECURITY_ENCLAVE_OVERRIDE`,
/// else `enclave` (`--enclave`), else `/`, in `ROS_SECURITY_KEYSTORE`'s
/// `enclaves/`. Under `ROS_SECURITY_STRATEGY=Enforce` a missing keystore or
/// enclave stops the node with one line; otherwise (Permissive) it warns
/// and runs unsecured.
pub fn security(
    var: &dyn Fn(&str) -> Option<String>,
    enclave: Option<&str>,
) -> Result<Security, RosError> {
    let get = |k: &str| {
        var(k)
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
    };
    if get("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
        return Ok(Security::Off);
    }
    let enforce = get("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
    let fail = |why: String| -> Result<Security, RosError> {
        if enforce {
            Err(setup(format!(
                "ROS_SECURITY_STRATEGY=Enforce: {why}; refusing to start unsecured"
            )))
        } else {
            eprintln!("[WARN] uavreg: ROS_SECURITY_ENABLE=true: {why}; running unsecured");
            Ok(Security::Off)
        }
    };
    let Some(keystore) = get("ROS_SECURITY_KEYSTORE") else {
        return fail("ROS_SECURITY_KEYSTORE is not set".into());
    };
    let name = get("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .or_else(|| enclave.map(str::to_string))
        .unwrap_or_else(|| "/".into());
    let dir = std::path::Path::new(&keystore)
        .join("enclaves")
        .join(name.trim_start_matches('/'));
    let missing: Vec<&str> = ENCLAVE_FILES
        .iter()
        .copied()
        .filter(|f| !dir.join(f).is_file())
        .collect();
    if !missing.is_empty() {
        return fail(format!(
            "enclave {name} in {keystore} lacks {}",
            missing.join(", ")
        ));
    }
    Ok(Security::Enclave { dir, enforce })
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
    /// The DDS participant under the node.
    participant: ros2_client::dds::rustdds::DomainParticipant,
    /// The ros2-client context: what each endpoint announces.
    context: Context,
    spinner: Option<JoinHandle<()>>,
    quiet: bool,
    /// The rclcpp-style logger name: `ns.sub.node`.
    logger: String,
    limiter: std::sync::Mutex<Limiter>,
}

impl RosNode {
    /// Starts node `name` in `namespace` on DDS domain `domain` (`None`:
    /// `ROS_DOMAIN_ID`) with the parameters `params`, each described and
    /// checked by its row of `table` (type, range, read-only once running).
    ///
    /// A node with ground_control's parameter table on a DDS domain of its
    /// own, logging to `/rosout`, then stopped:
    ///
    /// ```
    /// use uavreg::ros::RosError;
    /// use uavreg::ros::rcl::node::RosNode;
    /// use uavreg::ros::rcl::params::GROUND_CONTROL;
    ///
    /// let node = RosNode::start(Some(171), "doc_node", "/", Vec::new(), GROUND_CONTROL, None, true)?;
    /// assert_eq!(node.namespace, "/");
    /// node.info("started");
    /// node.shutdown();
    /// # Ok::<(), RosError>(())
    /// ```
    pub fn start(
        domain: Option<u16>,
        name: &str,
        namespace: &str,
        params: Vec<Parameter>,
        table: &'static [ParamSpec],
        enclave: Option<&str>,
        quiet: bool,
    ) -> Result<Self, RosError> {
        use std::sync::Arc;
        use std::sync::atomic::{AtomicBool, Ordering};
        check_distro(std::env::var("ROS_DISTRO").ok().as_deref())?;
        let started = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&started);
        let validator: Validator = Box::new(move |name, value| match params::find(table, name) {
            Some(s) if s.read_only && flag.load(Ordering::SeqCst) => {
                Err(format!("{name} is read-only once the node runs"))
            }
            Some(s) => s.check(value).map_err(|e| e.to_string()),
            None if name == "use_sim_time" => Ok(()),
            None => Err(format!("{name} is not a parameter of this node")),
        });
        let domain = match domain {
            Some(d) => d,
            None => domain_id()?,
        };
        let participant = participant(domain, enclave)?;
        let context = Context::from_domain_participant(participant.clone())
            .map_err(|e| setup(format!("cannot start DDS on domain {domain}: {e:?}")))?;
        // REP-2011: every endpoint says its type's hash, as the rmw layers do.
        for (package, type_name, hash) in crate::ros::msg::announced_type_hashes() {
            context.announce_user_data(
                &ros2_client::MessageTypeName::new(package, type_name).dds_msg_type(),
                crate::ros::msg::type_hash_user_data(&hash),
            );
        }
        let node_name = NodeName::new(namespace, name)
            .map_err(|e| setup(format!("bad node name {namespace}/{name}: {e:?}")))?;
        let options = node_options(table, params, validator);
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
        let logger = logger_name(namespace, name);
        middleware_log::forward_to_rosout(node.logging_handle(), logger.clone());
        Ok(Self {
            node,
            namespace: namespace.to_string(),
            participant,
            context,
            spinner: Some(handle),
            quiet,
            logger,
            limiter: std::sync::Mutex::new(Limiter::default()),
        })
    }

    /// Forgets the DDS participant with GUID prefix `prefix` at once, as if
    /// it had announced leaving: its endpoints are unmatched and their state
    /// dropped. For one known to be gone: a killed process says no farewell,
    /// and would stay in memory, matched, until its lease ends (50 s). If it
    /// is alive after all, its next announcement discovers it again.
    pub fn forget_participant(&self, prefix: [u8; 12]) {
        let mut guid = [0u8; 16];
        guid[..12].copy_from_slice(&prefix);
        let prefix = ros2_client::dds::rustdds::GUID::from_bytes(guid).prefix;
        if self.participant.forget_participant(prefix).is_err() {
            self.warn("cannot forget a lost participant: the discovery queue is full");
        }
    }

    /// Announces `extra` (REP-2011 `key=value;` pairs) after the type hash
    /// in the USER_DATA of every endpoint of `M` made from now on.
    pub fn announce_beside_type_hash<M: RosMessage>(&self, extra: &[u8]) {
        let dds_type = ros2_client::MessageTypeName::new(M::PACKAGE, M::NAME).dds_msg_type();
        let mut user_data =
            crate::ros::msg::type_hash_user_data(&crate::ros::msg::type_hash::<M>());
        user_data.extend_from_slice(extra);
        self.context.announce_user_data(&dds_type, user_data);
    }

    /// The writers of other participants discovered on the DDS topic
    /// `dds_name` (e.g. `rt/fleet/status`): each one's GID and USER_DATA.
    pub fn remote_writers_on(&self, dds_name: &str) -> Vec<(WriterGid, Vec<u8>)> {
        let me = self.participant.guid().prefix;
        self.participant
            .discovered_writers()
            .into_iter()
            .filter(|w| w.publication_topic_data.topic_name == dds_name)
            .map(|w| (w.publication_topic_data.key, w.user_data))
            .filter(|(guid, _)| guid.prefix != me)
            .map(|(guid, ud)| (guid.to_bytes(), ud))
            .collect()
    }

    /// This node's DDS participant: its 12-byte GUID prefix.
    pub fn participant_prefix(&self) -> [u8; 12] {
        crate::ros::rcl::graph::participant_of(&self.participant.guid().to_bytes())
    }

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

    /// A server of service `~/name` (under the node's name) of type
    /// `package/srv/service`, in the system's mapping, with the QoS the
    /// parameter services have.
    pub fn server<Req, Resp>(
        &mut self,
        name: &str,
        package: &str,
        service: &str,
    ) -> Result<ros2_client::service::Server<Req, Resp>, RosError>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let full = ros2_client::Name::new(&self.node.fully_qualified_name(), name)
            .map_err(|e| setup(format!("bad service name ~/{name}: {e:?}")))?;
        let mapping = service_mapping(std::env::var("RMW_IMPLEMENTATION").ok().as_deref());
        let qos = ros2_client::QosProfile::publisher_default()
            .history(ros2_client::qos::History::KeepLast { depth: 10 });
        self.node
            .create_server(
                mapping,
                &full,
                &ros2_client::ServiceTypeName::new(package, service),
                qos.clone(),
                qos,
            )
            .map_err(|e| setup(format!("cannot serve ~/{name}: {e:?}")))
    }

    /// A reliable publisher of `M` on `~/name`, under the node's name.
    pub fn private_publisher<M: RosMessage>(
        &mut self,
        name: &str,
    ) -> Result<ros2_client::Publisher<M>, RosError> {
        let full = ros2_client::Name::new(&self.node.fully_qualified_name(), name)
            .map_err(|e| setup(format!("bad topic name ~/{name}: {e:?}")))?;
        self.publisher(&full, &crate::ros::rcl::topics::qos_reliable())
    }

    /// Stops the spinner and waits for it.
    pub fn shutdown(mut self) {
        // The middleware reports its own teardown (a spinner already
        // stopped, writers removed after the event loop) as errors: the
        // process is leaving, they say nothing about the run.
        log::set_max_level(log::LevelFilter::Off);
        middleware_log::stop_forwarding();
        self.node.stop_spinner();
        if let Some(h) = self.spinner.take() {
            let _ = h.join();
        }
    }
}

/// The node's SIGINT and SIGTERM listeners.
///
/// Installed once, first thing, and kept for the whole run: a signal that
/// comes while the node starts (right after its first discovery
/// announcement, say) is held until the event loop reads it. Installed only
/// when the loop begins, it was lost where the process had inherited SIGINT
/// ignored (a non-interactive shell's background jobs, and so every child
/// of a test run started with `&`), and the node ran on.
pub struct ShutdownSignals {
    int: tokio::signal::unix::Signal,
    term: tokio::signal::unix::Signal,
}

impl ShutdownSignals {
    /// Installs the listeners in `rt`'s context.
    pub fn install(rt: &tokio::runtime::Runtime) -> Result<Self, RosError> {
        use tokio::signal::unix::{SignalKind, signal};
        let _context = rt.enter();
        let int = signal(SignalKind::interrupt())
            .map_err(|e| setup(format!("cannot catch SIGINT: {e}")))?;
        let term = signal(SignalKind::terminate())
            .map_err(|e| setup(format!("cannot catch SIGTERM: {e}")))?;
        Ok(Self { int, term })
    }

    /// Resolves with the signal's name when SIGINT or SIGTERM has arrived
    /// since the listeners were installed (cancel-safe: a `select!` branch
    /// may drop it and ask again).
    pub async fn recv(&mut self) -> &'static str {
        tokio::select! {
            _ = self.int.recv() => "SIGINT",
            _ = self.term.recv() => "SIGTERM",
        }
    }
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
    fn the_distribution_must_match_the_build() {
        assert!(check_distro(None).is_ok());
        assert!(check_distro(Some("")).is_ok());
        let (ours, other) = if cfg!(feature = "jazzy") {
            ("jazzy", "humble")
        } else {
            ("humble", "jazzy")
        };
        assert!(check_distro(Some(ours)).is_ok());
        let e = check_distro(Some(other)).unwrap_err().to_string();
        assert!(e.contains(&format!("ROS_DISTRO={other}")), "{e}");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn security_follows_rcl() {
        let dir = tempfile_dir();
        let e = dir.join("enclaves/gc");
        std::fs::create_dir_all(&e).unwrap();
        for f in ENCLAVE_FILES {
            std::fs::write(e.join(f), "x").unwrap();
        }
        let ks = dir.display().to_string();
        let env = |pairs: Vec<(&'static str, String)>| {
            move |k: &str| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.clone())
        };
        let off = env(vec![]);
        assert_eq!(security(&off, Some("/gc")).unwrap(), Security::Off);
        let on = env(vec![
            ("ROS_SECURITY_ENABLE", "true".into()),
            ("ROS_SECURITY_STRATEGY", "Enforce".into()),
            ("ROS_SECURITY_KEYSTORE", ks.clone()),
        ]);
        assert_eq!(
            security(&on, Some("/gc")).unwrap(),
            Security::Enclave {
                dir: e.clone(),
                enforce: true
            }
        );
        let missing = security(&on, Some("/other")).unwrap_err().to_string();
        assert!(missing.contains("refusing to start unsecured"), "{missing}");
        assert!(missing.contains("cert.pem"), "{missing}");
        let permissive = env(vec![
            ("ROS_SECURITY_ENABLE", "true".into()),
            ("ROS_SECURITY_KEYSTORE", ks.clone()),
        ]);
        assert_eq!(
            security(&permissive, Some("/other")).unwrap(),
            Security::Off
        );
        let no_keystore = env(vec![
            ("ROS_SECURITY_ENABLE", "true".into()),
            ("ROS_SECURITY_STRATEGY", "Enforce".into()),
        ]);
        assert!(security(&no_keystore, None).is_err());
        let overridden = env(vec![
            ("ROS_SECURITY_ENABLE", "true".into()),
            ("ROS_SECURITY_KEYSTORE", ks),
            ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/gc".into()),
        ]);
        assert!(matches!(
            security(&overridden, Some("/other")).unwrap(),
            Security::Enclave { enforce: false, .. }
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn tempfile_dir() -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("uavreg-sec-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn discovery_range_follows_rcl() {
        use DiscoveryRange::*;
        assert_eq!(discovery_range(None, None), Subnet);
        assert_eq!(discovery_range(None, Some("1")), Localhost);
        assert_eq!(discovery_range(None, Some("0")), Subnet);
        assert_eq!(discovery_range(Some("LOCALHOST"), None), Localhost);
        assert_eq!(discovery_range(Some("OFF"), None), Localhost);
        assert_eq!(discovery_range(Some("SUBNET"), Some("1")), Subnet);
        assert_eq!(discovery_range(Some("SYSTEM_DEFAULT"), None), Subnet);
    }

    #[test]
    fn parameter_services_speak_the_middlewares_mapping() {
        assert_eq!(
            service_mapping(Some("rmw_cyclonedds_cpp")),
            ServiceMapping::Cyclone
        );
        assert_eq!(
            service_mapping(Some("rmw_fastrtps_cpp")),
            ServiceMapping::Enhanced
        );
        assert_eq!(service_mapping(None), ServiceMapping::Enhanced);
    }
}
