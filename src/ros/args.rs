//! ROS 2's own command-line forms, `--ros-args -p name:=value -r __ns:=/ns`,
//! and typed node parameters built from them.

use ros2_client::ParameterValue;

use super::error::ArgsError;

/// What followed `--ros-args` on a command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-p name:=value`, in order (a later one wins).
    pub params: Vec<(String, ParameterValue)>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name` (or `__name`).
    pub node_name: Option<String>,
}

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

/// Parses the arguments that followed `--ros-args`; the error is one line.
pub fn parse_ros_args(args: &[String]) -> Result<RosArgs, ArgsError> {
    let mut out = RosArgs::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-p" | "--param" => {
                let kv = it
                    .next()
                    .ok_or_else(|| ArgsError::new(a, format!("`{a}` needs `name:=value`")))?;
                let (k, v) = split_assignment(kv)?;
                out.params.push((k.to_string(), parse_value(v)));
            }
            "-r" | "--remap" => {
                let kv = it
                    .next()
                    .ok_or_else(|| ArgsError::new(a, format!("`{a}` needs `from:=to`")))?;
                let (k, v) = split_assignment(kv)?;
                match k {
                    "__ns" => out.namespace = Some(normalize_namespace(v)?),
                    "__node" | "__name" => out.node_name = Some(v.to_string()),
                    _ => {
                        return Err(ArgsError::new(
                            k,
                            format!("remapping `{k}` is not supported (only __ns and __node)"),
                        ));
                    }
                }
            }
            "--log-level" | "-e" | "--enclave" => {
                it.next(); // accepted; logging goes to stderr and /rosout
            }
            "--params-file" => {
                return Err(ArgsError::new(
                    "--params-file",
                    "--params-file is not supported; pass -p name:=value",
                ));
            }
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

/// A parameter value as ROS 2 reads `-p` values (YAML scalars and flat
/// lists): booleans, integers, doubles, `[a, b]` arrays, else a string.
pub fn parse_value(v: &str) -> ParameterValue {
    let v = v.trim();
    if let Some(inner) = v.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
        let items: Vec<&str> = inner
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        let scalars: Vec<ParameterValue> = items.iter().map(|s| parse_value(s)).collect();
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Boolean(_)))
        {
            return ParameterValue::BooleanArray(
                scalars
                    .iter()
                    .map(|s| matches!(s, ParameterValue::Boolean(true)))
                    .collect(),
            );
        }
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Integer(_)))
        {
            return ParameterValue::IntegerArray(
                scalars
                    .iter()
                    .filter_map(|s| match s {
                        ParameterValue::Integer(i) => Some(*i),
                        _ => None,
                    })
                    .collect(),
            );
        }
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Integer(_) | ParameterValue::Double(_)))
        {
            return ParameterValue::DoubleArray(
                scalars
                    .iter()
                    .filter_map(|s| match s {
                        ParameterValue::Integer(i) => Some(*i as f64),
                        ParameterValue::Double(d) => Some(*d),
                        _ => None,
                    })
                    .collect(),
            );
        }
        return ParameterValue::StringArray(items.iter().map(|s| unquote(s).to_string()).collect());
    }
    match v.to_ascii_lowercase().as_str() {
        "true" => return ParameterValue::Boolean(true),
        "false" => return ParameterValue::Boolean(false),
        _ => {}
    }
    if let Ok(i) = v.parse::<i64>() {
        return ParameterValue::Integer(i);
    }
    if let Ok(d) = v.parse::<f64>() {
        return ParameterValue::Double(d);
    }
    ParameterValue::String(unquote(v).to_string())
}

fn unquote(s: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(inner) = s.strip_prefix(q).and_then(|t| t.strip_suffix(q)) {
            return inner;
        }
    }
    s
}

/// A typed read of one parameter; the error names it and what it wanted.
pub trait FromParameter: Sized {
    /// The value `v`, or why it is not one.
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError>;
}

fn wrong(name: &str, want: &str, v: &ParameterValue) -> ArgsError {
    ArgsError::new(
        name,
        format!("parameter `{name}` must be {want}, got {v:?}"),
    )
}

impl FromParameter for f64 {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Double(d) if d.is_finite() => Ok(*d),
            ParameterValue::Integer(i) => Ok(*i as f64),
            _ => Err(wrong(name, "a finite number", v)),
        }
    }
}

impl FromParameter for bool {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Boolean(b) => Ok(*b),
            _ => Err(wrong(name, "true or false", v)),
        }
    }
}

impl FromParameter for u32 {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Integer(i) if (0..=i64::from(u32::MAX)).contains(i) => Ok(*i as u32),
            _ => Err(wrong(name, "a non-negative integer", v)),
        }
    }
}

impl FromParameter for String {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::String(s) => Ok(s.clone()),
            _ => Err(wrong(name, "a string", v)),
        }
    }
}

impl FromParameter for Vec<String> {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::StringArray(s) => Ok(s.clone()),
            ParameterValue::String(s) => Ok(s
                .split(',')
                .map(|t| t.trim().to_string())
                .filter(|t| !t.is_empty())
                .collect()),
            _ => Err(wrong(name, "a list of names", v)),
        }
    }
}

/// The value a typed parameter takes on the wire.
pub trait ToParameter {
    /// `self` as a parameter value.
    fn to_parameter(&self) -> ParameterValue;
}

impl ToParameter for f64 {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Double(*self)
    }
}
impl ToParameter for bool {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Boolean(*self)
    }
}
impl ToParameter for u32 {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Integer(i64::from(*self))
    }
}
impl ToParameter for String {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::String(self.clone())
    }
}
impl ToParameter for Vec<String> {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::StringArray(self.clone())
    }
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
            vec!["-r", "/a:=/b"],
            vec!["--bogus"],
            vec!["-r", "__ns:=/9bad"],
        ] {
            let e = parse_ros_args(&s(&bad)).unwrap_err().to_string();
            assert!(!e.contains('\n'), "{e}");
        }
        let r = parse_ros_args(&s(&["-p", "typo:=1"])).unwrap();
        assert!(check_known(&r, &["policy"]).is_err());
    }
}
