//! rcl's parameter files (`--params-file FILE`), as `ros2 param dump` writes
//! them and launch_ros passes them:
//!
//! ```yaml
//! /ground_control:          # or ground_control, /team_a/ground_control, /**, /**/ground_control
//!   ros__parameters:
//!     stale_after: 5
//!     uavs: [uav1, uav2]
//!     qos_overrides:        # nested names become dotted: qos_overrides./clock.…
//!       /clock: {subscription: {depth: 1}}
//! ```
//!
//! The entries whose node name matches the node (`*` one name, `**` any
//! number) are applied in file order, a later value winning.

use std::path::Path;

use ros2_client::ParameterValue;
use yaml_rust2::{Event, Yaml, YamlLoader};

use crate::ros::error::ArgsError;

/// The parameters `file` gives the node `fqn` (`/namespace/name`), in order.
pub fn read(file: &Path, fqn: &str) -> Result<Vec<(String, ParameterValue)>, ArgsError> {
    let name = file.display().to_string();
    let bad = |reason: String| ArgsError::new(&name, format!("--params-file {name}: {reason}"));
    let text = crate::files::read_text(file, MAX_PARAMS_FILE).map_err(|e| bad(e.0))?;
    parse(&text, fqn).map_err(|e| bad(e.0))
}

/// The largest parameter file read, bytes (`ros2 param dump` of a node
/// writes a few kB).
pub const MAX_PARAMS_FILE: u64 = 1 << 20;

/// Refuses YAML aliases (`*name`) before anything is built: rcl's parser
/// refuses them too ("Will not support aliasing"), and expanded they make
/// a 580-byte file into gigabytes (an alias bomb).
fn no_aliases(text: &str) -> Result<(), ParamsError> {
    let mut parser = yaml_rust2::parser::Parser::new_from_str(text);
    loop {
        match parser.next_token() {
            Ok((Event::StreamEnd, _)) => return Ok(()),
            Ok((Event::Alias(_), mark)) => {
                return Err(ParamsError(format!(
                    "line {}: YAML aliases (*name) are not supported, as rcl does not support them",
                    mark.line()
                )));
            }
            Ok(_) => {}
            Err(e) => return Err(ParamsError(format!("not YAML: {e}"))),
        }
    }
}

/// What is wrong with a parameter file's content (the file is named by the
/// caller).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ParamsError(pub String);

/// [`read`] of YAML text.
pub fn parse(text: &str, fqn: &str) -> Result<Vec<(String, ParameterValue)>, ParamsError> {
    parse_docs(text, fqn)
}

fn parse_docs(text: &str, fqn: &str) -> Result<Vec<(String, ParameterValue)>, ParamsError> {
    no_aliases(text)?;
    let docs =
        YamlLoader::load_from_str(text).map_err(|e| ParamsError(format!("not YAML: {e}")))?;
    let mut out = Vec::new();
    for doc in &docs {
        let Yaml::Hash(nodes) = doc else {
            return Err(ParamsError(
                "the top level must map node names to `ros__parameters`".into(),
            ));
        };
        for (key, entry) in nodes {
            let Yaml::String(pattern) = key else {
                return Err(ParamsError("a node name must be a string".into()));
            };
            let params = match entry {
                Yaml::Hash(h) => h.get(&Yaml::String("ros__parameters".into())),
                _ => None,
            };
            let Some(params) = params else {
                return Err(ParamsError(format!(
                    "`{pattern}` has no `ros__parameters` map"
                )));
            };
            if !node_matches(pattern, fqn) {
                continue;
            }
            flatten("", params, &mut out)?;
        }
    }
    Ok(out)
}

/// Whether the node-name pattern `pattern` (absolute or not, with `*` and
/// `**` tokens) names the node `fqn`.
pub fn node_matches(pattern: &str, fqn: &str) -> bool {
    let pat: Vec<&str> = pattern.trim_start_matches('/').split('/').collect();
    let name: Vec<&str> = fqn.trim_start_matches('/').split('/').collect();
    tokens_match(&pat, &name)
}

fn tokens_match(pat: &[&str], name: &[&str]) -> bool {
    match (pat.first(), name.first()) {
        (None, None) => true,
        (Some(&"**"), _) => {
            tokens_match(&pat[1..], name) || (!name.is_empty() && tokens_match(pat, &name[1..]))
        }
        (Some(p), Some(n)) => glob(p, n) && tokens_match(&pat[1..], &name[1..]),
        _ => false,
    }
}

/// `*` within a name matches any run of characters.
fn glob(p: &str, n: &str) -> bool {
    match p.split_once('*') {
        None => p == n,
        Some((head, tail)) => {
            n.starts_with(head) && (head.len()..=n.len()).any(|i| glob(tail, &n[i..]))
        }
    }
}

fn flatten(
    prefix: &str,
    v: &Yaml,
    out: &mut Vec<(String, ParameterValue)>,
) -> Result<(), ParamsError> {
    let Yaml::Hash(h) = v else {
        return Err(ParamsError("`ros__parameters` must be a map".into()));
    };
    for (k, v) in h {
        let k = match k {
            Yaml::String(s) => s.clone(),
            Yaml::Integer(i) => i.to_string(),
            other => {
                return Err(ParamsError(format!(
                    "a parameter name must be a string (got {other:?})"
                )));
            }
        };
        let name = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Yaml::Hash(_) => flatten(&name, v, out)?,
            _ => out.push((name.clone(), value(&name, v)?)),
        }
    }
    Ok(())
}

fn value(name: &str, v: &Yaml) -> Result<ParameterValue, ParamsError> {
    let real = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| ParamsError(format!("{name}: `{s}` is not a number")))
    };
    Ok(match v {
        Yaml::Boolean(b) => ParameterValue::Boolean(*b),
        Yaml::Integer(i) => ParameterValue::Integer(*i),
        Yaml::Real(s) => ParameterValue::Double(real(s)?),
        Yaml::String(s) => ParameterValue::String(s.clone()),
        Yaml::Array(items) => array(name, items)?,
        Yaml::Null => return Err(ParamsError(format!("{name}: has no value"))),
        other => return Err(ParamsError(format!("{name}: unsupported value {other:?}"))),
    })
}

/// A list of one type (integers and reals together make doubles).
fn array(name: &str, items: &[Yaml]) -> Result<ParameterValue, ParamsError> {
    let all = |f: fn(&Yaml) -> bool| items.iter().all(f);
    if items.is_empty() || all(|y| matches!(y, Yaml::String(_))) {
        return Ok(ParameterValue::StringArray(
            items
                .iter()
                .filter_map(|y| y.as_str().map(str::to_string))
                .collect(),
        ));
    }
    if all(|y| matches!(y, Yaml::Boolean(_))) {
        return Ok(ParameterValue::BooleanArray(
            items.iter().filter_map(Yaml::as_bool).collect(),
        ));
    }
    if all(|y| matches!(y, Yaml::Integer(_))) {
        return Ok(ParameterValue::IntegerArray(
            items.iter().filter_map(Yaml::as_i64).collect(),
        ));
    }
    if all(|y| matches!(y, Yaml::Integer(_) | Yaml::Real(_))) {
        return Ok(ParameterValue::DoubleArray(
            items
                .iter()
                .map(|y| y.as_i64().map(|i| i as f64).or_else(|| y.as_f64()))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| {
                    ParamsError(format!("{name}: a list of numbers that do not parse"))
                })?,
        ));
    }
    Err(ParamsError(format!("{name}: a list must hold one type")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_alias_bomb_is_refused_before_it_expands() {
        // Nine levels of nine aliases: 9^9 strings if expanded.
        let mut y = String::from("a0: &a0 [\"lol\"]\n");
        for k in 1..10 {
            let refs: Vec<String> = (0..9).map(|_| format!("*a{}", k - 1)).collect();
            y += &format!("a{k}: &a{k} [{}]\n", refs.join(", "));
        }
        let text = format!("/**:\n  ros__parameters:\n    x: 1\n{y}");
        assert!(text.len() < 1000);
        let t0 = std::time::Instant::now();
        let e = parse(&text, "/ground_control").unwrap_err().0;
        assert!(e.contains("aliases") && e.contains("line"), "{e}");
        assert!(t0.elapsed().as_secs() < 2);
        // An anchor alone is harmless and stays readable.
        let ok = "/**:\n  ros__parameters: &p\n    stale_after: 4\n";
        assert_eq!(parse(ok, "/ground_control").unwrap().len(), 1);
    }

    #[test]
    fn a_params_file_over_a_mebibyte_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("p.yaml");
        std::fs::write(&big, "#".repeat(2 << 20)).unwrap();
        let e = read(&big, "/ground_control").unwrap_err().to_string();
        assert!(e.contains("more than the 1048576"), "{e}");
    }

    #[test]
    fn patterns_match_as_rcl_does() {
        assert!(node_matches("/ground_control", "/ground_control"));
        assert!(node_matches("ground_control", "/ground_control"));
        assert!(node_matches("/**", "/team_a/ground_control"));
        assert!(node_matches("/**/ground_control", "/team_a/ground_control"));
        assert!(node_matches("/**/ground_control", "/ground_control"));
        assert!(node_matches("/*/ground_*", "/team_a/ground_control"));
        assert!(!node_matches("/ground_control", "/team_a/ground_control"));
        assert!(!node_matches("/fleet_sim", "/ground_control"));
    }
}
