//! ROS 2's own command-line forms, `--ros-args -p name:=value -r __ns:=/ns`,
//! and typed node parameters built from them.

use ros2_client::ParameterValue;

use crate::ros::error::ArgsError;
use crate::ros::rcl::values::{FromParameter, parse_value};

/// What followed `--ros-args` on a command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// The parameters: every `--params-file`'s for this node first (once
    /// [`RosArgs::with_params_files`] has read them), then `-p name:=value`,
    /// in order (a later one wins).
    pub params: Vec<(String, ParameterValue)>,
    /// `--params-file FILE`, in order.
    pub params_files: Vec<std::path::PathBuf>,
    /// `-r [node:]from:=to` topic remappings, in order (the first match wins).
    pub remaps: Vec<Remap>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name` (or `__name`).
    pub node_name: Option<String>,
    /// `--log-level [name:=]level`: the level for this node's messages on
    /// stderr (the last one without a name, or with the node's name).
    pub log_levels: Vec<(Option<String>, LogLevel)>,
    /// `--enclave NAME` (`-e`): the SROS2 enclave, used when
    /// `ROS_SECURITY_ENABLE=true`.
    pub enclave: Option<String>,
    /// Arguments rcl knows that these nodes do not use, to warn about.
    pub ignored: Vec<String>,
}

/// One `-r [node:]from:=to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remap {
    /// The node it is for; `None` = every node.
    pub node: Option<String>,
    /// The name remapped (relative names are in the node's namespace).
    pub from: String,
    /// What it becomes.
    pub to: String,
}

/// A log level of `--log-level`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Everything.
    Debug,
    /// The default.
    Info,
    /// Warnings and errors only.
    Warn,
    /// Errors only.
    Error,
    /// Fatal errors only.
    Fatal,
}

impl LogLevel {
    fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Some(Self::Debug),
            "info" => Some(Self::Info),
            "warn" | "warning" => Some(Self::Warn),
            "error" => Some(Self::Error),
            "fatal" => Some(Self::Fatal),
            _ => None,
        }
    }
}

/// rcl's flags that take a value and mean nothing to these nodes.
const IGNORED_WITH_VALUE: [&str; 2] = ["--log-config-file", "--log-file-name"];

/// Splits a process's arguments at `--ros-args`: what comes before is ours;
/// what follows, up to an optional `--`, is ROS's (anything after `--` is
/// ours again).
pub fn split_ros_args(args: Vec<String>) -> (Vec<String>, Vec<String>) {
    let Some(i) = args.iter().position(|a| a == "--ros-args") else {
        return (args, Vec::new());
    };
    let mut ours: Vec<String> = args[..i].to_vec();
    let rest = &args[i + 1..];
    let end = rest.iter().position(|a| a == "--").unwrap_or(rest.len());
    let ros = rest[..end].to_vec();
    if end < rest.len() {
        ours.extend(rest[end + 1..].iter().cloned());
    }
    (ours, ros)
}

fn value<'a>(
    it: &mut std::slice::Iter<'a, String>,
    flag: &str,
    what: &str,
) -> Result<&'a String, ArgsError> {
    it.next()
        .ok_or_else(|| ArgsError::new(flag, format!("`{flag}` needs `{what}`")))
}

/// Parses the arguments that followed `--ros-args`; the error is one line.
/// rcl flags these nodes have no use for (`--disable-rosout-logs`,
/// an unknown `--flag`) are kept in [`RosArgs::ignored`], to warn about.
pub fn parse_ros_args(args: &[String]) -> Result<RosArgs, ArgsError> {
    let mut out = RosArgs::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-p" | "--param" => {
                let (k, v) = split_assignment(value(&mut it, a, "name:=value")?)?;
                out.params.push((k.to_string(), parse_value(v)));
            }
            "-r" | "--remap" => {
                let (k, v) = split_assignment(value(&mut it, a, "from:=to")?)?;
                out.remap(k, v)?;
            }
            "--params-file" => {
                out.params_files.push(value(&mut it, a, "FILE")?.into());
            }
            "-e" | "--enclave" => {
                out.enclave = Some(value(&mut it, a, "an enclave name")?.to_string());
            }
            "--log-level" => {
                let v = value(&mut it, a, "[name:=]level")?;
                let (name, level) = match v.split_once(":=") {
                    Some((n, l)) => (Some(n.to_string()), l),
                    None => (None, v.as_str()),
                };
                let level = LogLevel::parse(level).ok_or_else(|| {
                    ArgsError::new(
                        a,
                        format!(
                            "`--log-level {v}`: the level is debug, info, warn, error or fatal"
                        ),
                    )
                })?;
                out.log_levels.push((name, level));
            }
            f if IGNORED_WITH_VALUE.contains(&f) => {
                let v = value(&mut it, a, "a value")?;
                out.ignored.push(format!("{f} {v}"));
            }
            f if f.starts_with('-') => out.ignored.push(f.to_string()),
            other => {
                return Err(ArgsError::new(
                    other,
                    format!("unknown ROS argument `{other}`"),
                ));
            }
        }
    }
    Ok(out)
}

impl RosArgs {
    fn remap(&mut self, k: &str, v: &str) -> Result<(), ArgsError> {
        let (node, from) = match k.split_once(':') {
            Some((n, f)) if !n.is_empty() && !f.is_empty() => (Some(n.to_string()), f),
            _ => (None, k),
        };
        match (from, &node) {
            ("__ns", None) => self.namespace = Some(normalize_namespace(v)?),
            ("__node" | "__name", None) => self.node_name = Some(v.to_string()),
            ("__ns" | "__node" | "__name", Some(_)) => self.remaps.push(Remap {
                node,
                from: from.to_string(),
                to: v.to_string(),
            }),
            _ => {
                if v.is_empty() {
                    return Err(ArgsError::new(k, format!("`-r {k}:=` remaps to nothing")));
                }
                self.remaps.push(Remap {
                    node,
                    from: from.to_string(),
                    to: v.to_string(),
                });
            }
        }
        Ok(())
    }

    /// The arguments as node `node` (its default name) takes them: the
    /// `node:`-prefixed remaps of other nodes dropped, its own `__ns` and
    /// `__node` applied.
    pub fn for_node(&self, node: &str) -> Result<RosArgs, ArgsError> {
        let mut out = self.clone();
        out.remaps.clear();
        for r in &self.remaps {
            match &r.node {
                Some(n) if n != node => {}
                Some(_) if r.from == "__ns" => out.namespace = Some(normalize_namespace(&r.to)?),
                Some(_) if r.from == "__node" || r.from == "__name" => {
                    out.node_name = Some(r.to.clone())
                }
                _ => out.remaps.push(Remap {
                    node: None,
                    ..r.clone()
                }),
            }
        }
        Ok(out)
    }

    /// The log level for node `node`: the last `--log-level` naming it, or
    /// else the last without a name.
    pub fn log_level(&self, node: &str) -> Option<LogLevel> {
        let named = self
            .log_levels
            .iter()
            .rev()
            .find(|(n, _)| n.as_deref() == Some(node));
        named
            .or_else(|| self.log_levels.iter().rev().find(|(n, _)| n.is_none()))
            .map(|(_, l)| *l)
    }

    /// Puts the parameters of every `--params-file` for the node `fqn`
    /// (`/namespace/name`) before the `-p` ones, keeping those named in
    /// `known`; returns the names left out, to warn about.
    pub fn with_params_files(
        mut self,
        fqn: &str,
        known: &[&str],
    ) -> Result<(RosArgs, Vec<String>), ArgsError> {
        let mut from_files = Vec::new();
        let mut unused = Vec::new();
        for f in &self.params_files {
            for (k, v) in crate::ros::rcl::params_file::read(f, fqn)? {
                if known.contains(&k.as_str()) {
                    from_files.push((k, v));
                } else if !unused.contains(&k) {
                    unused.push(k);
                }
            }
        }
        from_files.append(&mut self.params);
        self.params = from_files;
        Ok((self, unused))
    }
}

fn split_assignment(kv: &str) -> Result<(&str, &str), ArgsError> {
    match kv.split_once(":=") {
        Some((k, v)) if !k.is_empty() => Ok((k, v)),
        _ => Err(ArgsError::new(kv, format!("`{kv}` is not `name:=value`"))),
    }
}

/// A namespace as ROS writes it: absolute, no trailing slash ("/" = root).
pub fn normalize_namespace(ns: &str) -> Result<String, ArgsError> {
    let t = ns.trim().trim_end_matches('/');
    let t = if t.starts_with('/') {
        t.to_string()
    } else {
        format!("/{t}")
    };
    let ok = t == "/"
        || t[1..].split('/').all(|tok| {
            !tok.is_empty()
                && tok.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !tok.starts_with(|c: char| c.is_ascii_digit())
        });
    if !ok {
        return Err(ArgsError::new(
            ns,
            format!("`{ns}` is not a valid namespace"),
        ));
    }
    Ok(if t.is_empty() { "/".into() } else { t })
}

/// The last `-p name:=…` given for `name`, typed; `None` when not given.
pub fn lookup<T: FromParameter>(ros: &RosArgs, name: &str) -> Result<Option<T>, ArgsError> {
    ros.params
        .iter()
        .rev()
        .find(|(k, _)| k == name)
        .map(|(_, v)| T::from_parameter(name, v))
        .transpose()
}

/// Refuses `-p` names not in `known` (a typo would otherwise be ignored).
pub fn check_known(ros: &RosArgs, known: &[&str]) -> Result<(), ArgsError> {
    for (k, _) in &ros.params {
        if !known.contains(&k.as_str()) {
            return Err(ArgsError::new(
                k,
                format!("unknown parameter `{k}` (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn splits_and_parses_ros_forms() {
        let (ours, ros) = split_ros_args(s(&[
            "uavreg",
            "fleet-sim",
            "--scenario",
            "a.toml",
            "--ros-args",
            "-p",
            "lockstep:=false",
            "-r",
            "__ns:=/team",
            "--",
            "--record",
            "x",
        ]));
        assert_eq!(
            ours,
            s(&[
                "uavreg",
                "fleet-sim",
                "--scenario",
                "a.toml",
                "--record",
                "x"
            ])
        );
        let r = parse_ros_args(&ros).unwrap();
        assert_eq!(r.namespace.as_deref(), Some("/team"));
        assert_eq!(lookup::<bool>(&r, "lockstep").unwrap(), Some(false));
        assert_eq!(lookup::<f64>(&r, "absent").unwrap(), None);
    }

    #[test]
    fn values_are_typed_like_ros() {
        assert_eq!(parse_value("true"), ParameterValue::Boolean(true));
        assert_eq!(parse_value("3"), ParameterValue::Integer(3));
        assert_eq!(parse_value("2.5"), ParameterValue::Double(2.5));
        assert_eq!(
            parse_value("'x.toml'"),
            ParameterValue::String("x.toml".into())
        );
        assert_eq!(
            parse_value("[uav1, uav2]"),
            ParameterValue::StringArray(vec!["uav1".into(), "uav2".into()])
        );
        assert_eq!(
            parse_value("[1, 2.5]"),
            ParameterValue::DoubleArray(vec![1.0, 2.5])
        );
        let r = parse_ros_args(&s(&["-p", "stale_after:=x"])).unwrap();
        let e = lookup::<u32>(&r, "stale_after").unwrap_err().to_string();
        assert!(e.contains("stale_after"), "{e}");
    }

    #[test]
    fn bad_forms_are_one_line_errors() {
        for bad in [
            vec!["-p"],
            vec!["-p", "novalue"],
            vec!["-r", "/a:="],
            vec!["bare"],
            vec!["--log-level", "loud"],
            vec!["--params-file"],
            vec!["-r", "__ns:=/9bad"],
        ] {
            let e = parse_ros_args(&s(&bad)).unwrap_err().to_string();
            assert!(!e.contains('\n'), "{e}");
        }
        let r = parse_ros_args(&s(&["-p", "typo:=1"])).unwrap();
        assert!(check_known(&r, &["policy"]).is_err());
    }

    #[test]
    fn remaps_log_levels_and_ignored_flags() {
        let r = parse_ros_args(&s(&[
            "-r",
            "uav1/pose:=/bridge/pose",
            "-r",
            "fleet_sim:fleet/status:=/x",
            "-r",
            "ground_control:__ns:=/team",
            "--log-level",
            "warn",
            "--log-level",
            "ground_control:=debug",
            "--enclave",
            "/e",
            "--disable-rosout-logs",
            "--params-file",
            "p.yaml",
        ]))
        .unwrap();
        assert_eq!(r.ignored, ["--disable-rosout-logs"]);
        assert_eq!(r.enclave.as_deref(), Some("/e"));
        assert_eq!(r.params_files, [std::path::PathBuf::from("p.yaml")]);
        let gc = r.for_node("ground_control").unwrap();
        assert_eq!(gc.namespace.as_deref(), Some("/team"));
        assert_eq!(gc.remaps.len(), 1);
        assert_eq!(gc.remaps[0].from, "uav1/pose");
        assert_eq!(gc.log_level("ground_control"), Some(LogLevel::Debug));
        let fs = r.for_node("fleet_sim").unwrap();
        assert_eq!(fs.namespace, None);
        assert_eq!(fs.remaps.len(), 2);
        assert_eq!(fs.log_level("fleet_sim"), Some(LogLevel::Warn));
    }

    #[test]
    fn a_params_file_as_ros2_param_dump_writes_it_comes_before_p() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("gc.yaml");
        // `ros2 param dump /ground_control` (Jazzy), verbatim in layout.
        std::fs::write(
            &f,
            "/ground_control:\n  ros__parameters:\n    battery_capacity: 2000.0\n    decision_timeout: 2.0\n    epoch_period: 10.0\n    policy: policies/quit-n5.toml\n    qos_overrides:\n      /parameter_events:\n        publisher:\n          depth: 1000\n          durability: volatile\n          history: keep_last\n          reliability: reliable\n    stale_after: 5\n    start_type_description_service: true\n    uavs:\n    - uav1\n    - uav2\n    use_sim_time: false\n/**:\n  ros__parameters:\n    use_sim_time: true\n/fleet_sim:\n  ros__parameters:\n    lockstep: false\n",
        )
        .unwrap();
        let r = parse_ros_args(&s(&[
            "--params-file",
            f.to_str().unwrap(),
            "-p",
            "stale_after:=7",
        ]))
        .unwrap();
        let known = [
            "policy",
            "uavs",
            "stale_after",
            "use_sim_time",
            "epoch_period",
        ];
        let (r, unused) = r.with_params_files("/ground_control", &known).unwrap();
        assert_eq!(
            lookup::<u32>(&r, "stale_after").unwrap(),
            Some(7),
            "-p wins"
        );
        assert_eq!(
            lookup::<Vec<String>>(&r, "uavs").unwrap(),
            Some(vec!["uav1".to_string(), "uav2".to_string()])
        );
        assert_eq!(lookup::<f64>(&r, "epoch_period").unwrap(), Some(10.0));
        // `/**` comes later in the file: it wins over the node's own entry.
        assert_eq!(lookup::<bool>(&r, "use_sim_time").unwrap(), Some(true));
        assert!(unused.contains(&"qos_overrides./parameter_events.publisher.depth".to_string()));
        assert!(unused.contains(&"battery_capacity".to_string()));
        assert!(
            !unused.contains(&"lockstep".to_string()),
            "fleet_sim's entry is not ours"
        );
        std::fs::write(&f, "/ground_control:\n  stale_after: 3\n").unwrap();
        let r = parse_ros_args(&s(&["--params-file", f.to_str().unwrap()])).unwrap();
        let e = r
            .with_params_files("/ground_control", &known)
            .unwrap_err()
            .to_string();
        assert!(e.contains("has no `ros__parameters` map"), "{e}");
        assert!(!e.contains('\n'));
    }
}
