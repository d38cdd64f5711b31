//! Who is who on the graph: the writers a ROS 2 node announces as its own
//! (`ros_discovery_info`, which every rmw layer publishes), and the start
//! time a fleet announces with its `/fleet/status` writer.
//!
//! Both answer "is this the node I am configured for?" by name, not by who
//! spoke first. Neither is proof: on an open domain anyone can announce any
//! node name, and SROS2 is the answer there (docs/ros.md, "Who binds to
//! whom").

use crate::ros::error::ArgsError;
use std::collections::HashSet;

use ros2_client::Node;

/// A DDS writer's GID: its participant's 12-byte GUID prefix, then its
/// 4-byte entity id.
pub type WriterGid = [u8; 16];

/// A GID or participant prefix as lowercase hex, as the nodes log it and
/// fleet_sim's `/diagnostics` names its controller.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The participant part of a writer's GID.
pub fn participant_of(w: &WriterGid) -> [u8; 12] {
    let mut p = [0u8; 12];
    p.copy_from_slice(&w[..12]);
    p
}

/// The writers that the node named `fqn` (e.g. `/ground_control`) announces
/// on `ros_discovery_info`, over every participant that names such a node.
pub fn writers_of(node: &Node, fqn: &str) -> HashSet<WriterGid> {
    node.discovered_nodes()
        .into_iter()
        .flat_map(|(_, nodes)| nodes)
        .filter(|n| n.fully_qualified_name() == fqn)
        .flat_map(|n| {
            n.writer_gids()
                .iter()
                .map(|g| g.to_bytes16())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Whether the participant `prefix` announces any ROS 2 node at all (a
/// plain DDS program does not).
pub fn is_a_ros_participant(node: &Node, prefix: &[u8; 12]) -> bool {
    node.discovered_nodes()
        .iter()
        .any(|(gid, nodes)| !nodes.is_empty() && gid.to_bytes16()[..12] == prefix[..])
}

/// The fully qualified name of node `name` as seen from `namespace`: an
/// absolute name as it is, a relative one inside the namespace, as rcl
/// resolves names; refused when it is not a valid ROS 2 node name.
pub fn resolve_node(namespace: &str, name: &str) -> Result<String, ArgsError> {
    let full = if name.starts_with('/') {
        name.to_string()
    } else if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    };
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", &full));
    let ns = if ns.is_empty() { "/" } else { ns };
    ros2_client::NodeName::new(ns, base)
        .map(|n| n.fully_qualified_name())
        .map_err(|e| ArgsError::new(name, format!("`{name}` is not a node name ({e:?})")))
}

/// The key under which a fleet announces, in its `/fleet/status` writer's
/// USER_DATA, when it started (ns since 1970): `uavregstarted=N;`. Letters
/// and digits only: rmw's `parse_key_value` refuses the whole USER_DATA
/// (the type hash with it) over a key with any other character.
pub const STARTED_KEY: &str = "uavregstarted";

/// `user_data` with the start time `started_ns` appended in the REP-2011
/// `key=value;` form.
pub fn with_started(mut user_data: Vec<u8>, started_ns: u128) -> Vec<u8> {
    user_data.extend_from_slice(format!("{STARTED_KEY}={started_ns};").as_bytes());
    user_data
}

/// The start time a USER_DATA announces, if it holds a well-formed one.
pub fn started_of(user_data: &[u8]) -> Option<u128> {
    std::str::from_utf8(user_data)
        .ok()?
        .split(';')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == STARTED_KEY)
        .and_then(|(_, v)| v.parse().ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_time_round_trips_beside_a_type_hash() {
        let ud = with_started(b"typehash=RIHS01_ab;".to_vec(), 1_766_198_000_123_456_789);
        assert_eq!(
            std::str::from_utf8(&ud).unwrap(),
            "typehash=RIHS01_ab;uavregstarted=1766198000123456789;"
        );
        assert_eq!(started_of(&ud), Some(1_766_198_000_123_456_789));
    }

    #[test]
    fn the_key_is_one_that_rmw_reads() {
        // rmw's parse_key_value takes keys of letters and digits only.
        assert!(STARTED_KEY.bytes().all(|b| b.is_ascii_alphanumeric()));
    }

    #[test]
    fn no_or_a_malformed_start_time_is_none() {
        assert_eq!(started_of(b"typehash=RIHS01_ab;"), None);
        assert_eq!(started_of(b"uavregstarted=soon;"), None);
        assert_eq!(started_of(&[0xff, 0xfe]), None);
        assert_eq!(started_of(b""), None);
    }

    #[test]
    fn node_names_resolve_as_rcl_resolves_them() {
        assert_eq!(
            resolve_node("/", "ground_control").unwrap(),
            "/ground_control"
        );
        assert_eq!(
            resolve_node("/team_a", "ground_control").unwrap(),
            "/team_a/ground_control"
        );
        assert_eq!(resolve_node("/team_a", "/gc").unwrap(), "/gc");
        assert_eq!(resolve_node("/", "/a/b/gc").unwrap(), "/a/b/gc");
        assert!(resolve_node("/", "").is_err());
        assert!(resolve_node("/", "9lives").is_err());
        assert!(resolve_node("/", "a b").is_err());
    }

    #[test]
    fn the_participant_is_the_first_twelve_bytes() {
        let w: WriterGid = std::array::from_fn(|i| i as u8);
        assert_eq!(participant_of(&w), std::array::from_fn(|i| i as u8));
    }
}
