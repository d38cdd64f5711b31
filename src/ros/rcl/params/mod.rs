//! Every ROS parameter of the two nodes, defined once: name, type, default,
//! unit, description, range and whether it is read-only once the node runs.
//!
//! The table feeds the parameters' declarations and their checks (type and
//! range, read-only), `describe_parameters`, the command-line flags
//! (`--epoch-period` for `epoch_period`) and the parameter table of
//! docs/ros.md (a test keeps that table equal to [`markdown`]'s).

pub mod handles;
mod tables;

pub use tables::{FLEET_SIM, GROUND_CONTROL};

use crate::ros::error::ArgsError;
use ros2_client::ParameterValue;
use ros2_client::parameters::{NumericRange, ParameterDescriptor, ParameterType};

/// A parameter's type on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `bool`.
    Bool,
    /// `integer` (i64).
    Integer,
    /// `double` (an integer is taken too, as rclcpp's YAML does not).
    Double,
    /// `string`.
    String,
    /// `string_array` (a comma-separated string is taken too).
    StringArray,
}

impl Kind {
    fn doc(self) -> &'static str {
        match self {
            Kind::Bool => "bool",
            Kind::Integer => "integer",
            Kind::Double => "double",
            Kind::String => "string",
            Kind::StringArray => "string array",
        }
    }
}

/// The inclusive range of a numeric parameter, as `describe_parameters`
/// gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// No range.
    Any,
    /// `from..=to`.
    Integer(i64, i64),
    /// `from..=to`.
    Double(f64, f64),
}

/// A default value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    /// A bool.
    Bool(bool),
    /// An integer.
    Integer(i64),
    /// A double.
    Double(f64),
    /// A string.
    Str(&'static str),
    /// Worked out at start-up, as the text says (documentation only).
    Derived(&'static str),
}

/// One parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The ROS name (`snake_case`; the flag is its `--kebab-case`).
    pub name: &'static str,
    /// Its type.
    pub kind: Kind,
    /// Its default.
    pub default: Default,
    /// Its unit, "" for none.
    pub unit: &'static str,
    /// What it does, one sentence.
    pub description: &'static str,
    /// Its range.
    pub range: Range,
    /// Whether it is read-only once the node runs.
    pub read_only: bool,
}

/// The spec of `name` in `table`.
pub fn find(table: &'static [ParamSpec], name: &str) -> Option<&'static ParamSpec> {
    table.iter().find(|s| s.name == name)
}

/// The names in `table`, in order.
pub fn names(table: &[ParamSpec]) -> Vec<&'static str> {
    table.iter().map(|s| s.name).collect()
}

impl ParamSpec {
    /// The command-line flag: `--epoch-period` for `epoch_period`.
    pub fn flag(&self) -> String {
        self.name.replace('_', "-")
    }

    /// Refuses a value of the wrong type or out of range, with the reason
    /// (as `set_parameters` answers it).
    pub fn check(&self, v: &ParameterValue) -> Result<(), ArgsError> {
        let name = self.name;
        let number = match (self.kind, v) {
            (Kind::Bool, ParameterValue::Boolean(_))
            | (Kind::String, ParameterValue::String(_))
            | (Kind::StringArray, ParameterValue::StringArray(_) | ParameterValue::String(_)) => {
                None
            }
            (Kind::Integer, ParameterValue::Integer(i)) => Some(*i as f64),
            (Kind::Double, ParameterValue::Double(d)) if d.is_finite() => Some(*d),
            (Kind::Double, ParameterValue::Integer(i)) => Some(*i as f64),
            _ => {
                return Err(ArgsError::new(
                    name,
                    format!("{name} must be a {}, got {v:?}", self.kind.doc()),
                ));
            }
        };
        let inside = match (self.range, number, v) {
            (Range::Integer(lo, hi), _, ParameterValue::Integer(i)) => (lo..=hi).contains(i),
            (Range::Double(lo, hi), Some(x), _) => (lo..=hi).contains(&x),
            _ => true,
        };
        if inside {
            Ok(())
        } else {
            Err(ArgsError::new(
                name,
                format!("{name} must be in {}, got {v:?}", self.range_doc()),
            ))
        }
    }

    fn range_doc(&self) -> String {
        match self.range {
            Range::Any => String::new(),
            Range::Integer(lo, i64::MAX) => format!("[{lo}, ∞)"),
            Range::Integer(lo, hi) => format!("[{lo}, {hi}]"),
            Range::Double(lo, hi) => format!("[{lo}, {hi}]"),
        }
    }

    /// What `describe_parameters` answers for it.
    pub fn descriptor(&self) -> ParameterDescriptor {
        let range = match self.range {
            Range::Any => NumericRange::NotSpecified,
            Range::Integer(from_value, to_value) => NumericRange::IntegerRange {
                from_value,
                to_value,
                step: 0,
            },
            Range::Double(from_value, to_value) => NumericRange::FloatingPointRange {
                from_value,
                to_value,
                step: 0.0,
            },
        };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" Unit: {}.", self.unit)
        };
        ParameterDescriptor {
            name: self.name.to_string(),
            param_type: ParameterType::NotSet,
            description: format!("{}{unit}", self.description),
            additional_constraints: String::new(),
            read_only: self.read_only,
            dynamic_typing: false,
            range,
        }
    }

    /// The value of a command-line flag `--NAME TEXT`, typed as the table says.
    pub fn parse_flag(&self, text: &str) -> Result<ParameterValue, ArgsError> {
        let flag = self.flag();
        let v = match self.kind {
            Kind::Bool => match text {
                "true" | "True" | "1" => ParameterValue::Boolean(true),
                "false" | "False" | "0" => ParameterValue::Boolean(false),
                _ => {
                    return Err(ArgsError::new(
                        &flag,
                        format!("--{flag}: `{text}` is not true or false"),
                    ));
                }
            },
            Kind::Integer => ParameterValue::Integer(text.trim().parse().map_err(|_| {
                ArgsError::new(&flag, format!("--{flag}: `{text}` is not an integer"))
            })?),
            Kind::Double => ParameterValue::Double(text.trim().parse().map_err(|_| {
                ArgsError::new(&flag, format!("--{flag}: `{text}` is not a number"))
            })?),
            Kind::String => ParameterValue::String(text.to_string()),
            Kind::StringArray => ParameterValue::StringArray(
                text.split(',')
                    .map(|t| t.trim().to_string())
                    .filter(|t| !t.is_empty())
                    .collect(),
            ),
        };
        self.check(&v)
            .map_err(|e| ArgsError::new(&flag, format!("--{flag}: {e}")))?;
        Ok(v)
    }

    /// The default as docs/ros.md writes it.
    pub fn default_doc(&self) -> String {
        match self.default {
            Default::Bool(b) => format!("`{b}`"),
            Default::Integer(i) => format!("`{i}`"),
            Default::Double(d) => format!("`{d:?}`"),
            Default::Str(s) => format!("`\"{s}\"`"),
            Default::Derived(s) => s.to_string(),
        }
    }
}

/// The parameter table of docs/ros.md for one node: one row per parameter.
pub fn markdown(node: &str, table: &[ParamSpec]) -> String {
    let mut out = String::new();
    for s in table {
        let ty = if s.unit.is_empty() {
            s.kind.doc().to_string()
        } else {
            format!("{}, {}", s.kind.doc(), s.unit)
        };
        out.push_str(&format!(
            "| {node} | `{}` | `--{}` | {ty} | {} | {} | {} | {} |\n",
            s.name,
            s.flag(),
            s.default_doc(),
            match s.range_doc().as_str() {
                "" => "—".to_string(),
                r => r.to_string(),
            },
            if s.read_only { "yes" } else { "no" },
            s.description
        ));
    }
    out
}

/// The whole docs/ros.md table: header and both nodes' rows.
pub fn markdown_table() -> String {
    format!(
        "| node | parameter | flag | type | default | range | read-only | what it does |\n|---|---|---|---|---|---|---|---|\n{}{}",
        markdown("ground_control", GROUND_CONTROL),
        markdown("fleet_sim", FLEET_SIM)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_type_and_range() {
        let p = find(GROUND_CONTROL, "epoch_period").unwrap();
        assert!(p.check(&ParameterValue::Double(10.0)).is_ok());
        assert!(p.check(&ParameterValue::Integer(5)).is_ok());
        assert!(p.check(&ParameterValue::Double(0.0)).is_err());
        assert!(p.check(&ParameterValue::Double(f64::NAN)).is_err());
        assert!(p.check(&ParameterValue::String("10".into())).is_err());
        let s = find(GROUND_CONTROL, "stale_after").unwrap();
        assert!(s.check(&ParameterValue::Integer(0)).is_err());
        assert!(s.check(&ParameterValue::Double(3.0)).is_err());
        let o = find(GROUND_CONTROL, "epoch_origin").unwrap();
        assert!(o.check(&ParameterValue::Integer(-1)).is_ok());
        assert!(o.check(&ParameterValue::Integer(-2)).is_err());
    }

    #[test]
    fn flags_are_typed_by_the_table() {
        let p = find(GROUND_CONTROL, "stale_after").unwrap();
        assert_eq!(p.flag(), "stale-after");
        assert_eq!(p.parse_flag("5"), Ok(ParameterValue::Integer(5)));
        assert!(
            p.parse_flag("0")
                .unwrap_err()
                .to_string()
                .contains("--stale-after")
        );
        let u = find(GROUND_CONTROL, "uavs").unwrap();
        assert_eq!(
            u.parse_flag("a, b"),
            Ok(ParameterValue::StringArray(vec!["a".into(), "b".into()]))
        );
    }

    #[test]
    fn descriptors_carry_range_and_read_only() {
        let d = find(GROUND_CONTROL, "decision_timeout")
            .unwrap()
            .descriptor();
        assert!(!d.read_only);
        assert!(matches!(
            d.range,
            NumericRange::FloatingPointRange { from_value, to_value, .. } if from_value == 0.0 && to_value == 3600.0
        ));
        assert!(find(FLEET_SIM, "scenario").unwrap().descriptor().read_only);
    }

    #[test]
    fn the_defaults_are_the_models() {
        let p = crate::model::params::Params::default();
        assert_eq!(
            find(GROUND_CONTROL, "epoch_period").unwrap().default,
            Default::Double(p.slot_s)
        );
        assert_eq!(
            find(GROUND_CONTROL, "battery_capacity").unwrap().default,
            Default::Double(p.e_cap)
        );
    }

    #[test]
    fn docs_ros_md_has_the_table() {
        let doc = include_str!("../../../../docs/ros.md");
        let want = markdown_table();
        assert!(
            doc.contains(&want),
            "docs/ros.md's parameter table differs from src/ros/rcl/params.rs; it should read:\n{want}"
        );
    }
}
