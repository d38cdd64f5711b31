//! What rcl reads from the environment, read the same way:
//! `ROS_DISTRO`, `ROS_AUTOMATIC_DISCOVERY_RANGE` and `ROS_LOCALHOST_ONLY`,
//! `RMW_IMPLEMENTATION`, `ROS_DOMAIN_ID` and the `ROS_SECURITY_*`
//! variables of SROS2.

use ros2_client::ServiceMapping;

use crate::ros::error::RosError;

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
    Err(RosError::Setup(format!(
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
            let d: u16 = v.trim().parse().map_err(|_| {
                RosError::Setup(format!("ROS_DOMAIN_ID `{v}` is not a domain id (0..232)"))
            })?;
            if d > 232 {
                return Err(RosError::Setup(format!("ROS_DOMAIN_ID {d} is above 232")));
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
            Err(RosError::Setup(format!(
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
