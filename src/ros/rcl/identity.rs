//! Who a node is on the ROS graph and how it is reached, the same for both
//! nodes: its namespace and name, its remappings, its DDS domain, its SROS2
//! enclave, and whether it logs only warnings to stderr.

use ros2_client::Parameter;

use super::args::{LogLevel, Remap, RosArgs};
use super::node::RosNode;
use super::params::ParamSpec;
use super::topics::Naming;
use crate::ros::error::RosError;

/// A node's identity on the graph.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeIdentity {
    /// Namespace ("/" = root).
    pub namespace: String,
    /// Node name.
    pub node_name: String,
    /// `-r from:=to` topic remappings.
    pub remaps: Vec<Remap>,
    /// Log only warnings and errors to stderr.
    pub quiet: bool,
    /// DDS domain; `None` = `ROS_DOMAIN_ID` (default 0).
    pub domain: Option<u16>,
    /// `--enclave`: the SROS2 enclave (with `ROS_SECURITY_ENABLE=true`).
    pub enclave: Option<String>,
}

impl NodeIdentity {
    /// The node `name` at the root, with nothing remapped.
    pub fn new(name: &str) -> Self {
        Self {
            namespace: "/".into(),
            node_name: name.into(),
            remaps: Vec::new(),
            quiet: false,
            domain: None,
            enclave: None,
        }
    }

    /// The identity `--ros-args` gives the node `name` (`-r __ns:=`,
    /// `-r __node:=`, remaps, `--enclave`, `--log-level`), quiet also when
    /// `quiet` is set.
    pub fn from_args(name: &str, ros: &RosArgs, quiet: bool) -> Self {
        Self {
            namespace: ros.namespace.clone().unwrap_or_else(|| "/".into()),
            node_name: ros.node_name.clone().unwrap_or_else(|| name.into()),
            remaps: ros.remaps.clone(),
            quiet: quiet || ros.log_level(name).is_some_and(|l| l >= LogLevel::Warn),
            domain: None,
            enclave: ros.enclave.clone(),
        }
    }

    /// Where its topics are.
    pub fn naming(&self) -> Naming<'_> {
        Naming {
            namespace: &self.namespace,
            node: &self.node_name,
            remaps: &self.remaps,
        }
    }

    /// Starts the node with `params`, each checked by its row of `table`.
    pub fn start(
        &self,
        params: Vec<Parameter>,
        table: &'static [ParamSpec],
    ) -> Result<RosNode, RosError> {
        RosNode::start(
            self.domain,
            &self.node_name,
            &self.namespace,
            params,
            table,
            self.enclave.as_deref(),
            self.quiet,
        )
    }
}
