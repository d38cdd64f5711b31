//! What both nodes share: the DDS context on `ROS_DOMAIN_ID`, a node with
//! `/rosout` and the parameter services, its spinner on a thread, logging to
//! stderr and `/rosout`, and DDS-Security (SROS2 enclaves). What the
//! environment says is read in [`super::environment`]; signals and the
//! runtime are [`super::signals`].

use std::thread::JoinHandle;

use ros2_client::dds::rustdds::{DomainParticipantBuilder, RTPSEntity};
use ros2_client::parameters::SetParametersResult;
use ros2_client::{Context, Node, NodeName, NodeOptions, Parameter};

use crate::ros::error::RosError;
use crate::ros::msg::RosMessage;
use crate::ros::rcl::environment::{
    DiscoveryRange, Security, check_distro, discovery_range, domain_id, security, service_mapping,
};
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
    /// Below WARN, nothing on stderr.
    pub(super) quiet: bool,
    /// The rclcpp-style logger name: `ns.sub.node`.
    pub(super) logger: String,
    /// The flood limits of its log lines.
    pub(super) limiter: std::sync::Mutex<Limiter>,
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

    /// Stops the spinner and waits for it, once the node's last `/rosout`
    /// lines are acknowledged by the reliable readers that matched them (at
    /// most [`ROSOUT_FLUSH`]): the writer sends from the participant's event
    /// loop, and a process that left at once could take its last words
    /// (the `stopped (…)` summary) with it.
    pub fn shutdown(mut self) {
        if !self.node.wait_for_rosout_acknowledgments(ROSOUT_FLUSH) {
            log::debug!("left with /rosout lines not yet acknowledged");
        }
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

/// How long [`RosNode::shutdown`] waits at most for the last `/rosout` lines
/// to be acknowledged.
pub const ROSOUT_FLUSH: std::time::Duration = std::time::Duration::from_millis(300);

fn setup(message: String) -> RosError {
    RosError::Setup(message)
}
