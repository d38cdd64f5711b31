//! Every ROS parameter of the two nodes, defined once: name, type, default,
//! unit, description, range and whether it is read-only once the node runs.
//!
//! The table feeds the parameters' declarations and their checks (type and
//! range, read-only), `describe_parameters`, the command-line flags
//! (`--epoch-period` for `epoch_period`) and the parameter table of
//! docs/ros.md (a test keeps that table equal to [`markdown`]'s).

pub mod handles;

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

const fn spec(
    name: &'static str,
    kind: Kind,
    default: Default,
    unit: &'static str,
    description: &'static str,
    range: Range,
    read_only: bool,
) -> ParamSpec {
    ParamSpec {
        name,
        kind,
        default,
        unit,
        description,
        range,
        read_only,
    }
}

/// ground_control's parameters, in the documented order.
pub const GROUND_CONTROL: &[ParamSpec] = &[
    spec(
        "policy",
        Kind::String,
        Default::Derived("none: `policy` or `schedule` is needed"),
        "path",
        "The policy sidecar it serves (policies/NAME.toml).",
        Range::Any,
        true,
    ),
    spec(
        "schedule",
        Kind::String,
        Default::Str(""),
        "path",
        "A policy schedule (policies/NAME.schedule.toml) instead of a policy: one policy per lineup change; wins over `policy`.",
        Range::Any,
        true,
    ),
    spec(
        "uavs",
        Kind::StringArray,
        Default::Derived("`uav1..uavN` of the policy (of a schedule's scenario)"),
        "",
        "The UAV names, in the policy's order; no name twice.",
        Range::Any,
        true,
    ),
    spec(
        "epoch_period",
        Kind::Double,
        Default::Double(10.0),
        "s",
        "The epoch period T. Set during a run, it takes effect when the next run starts.",
        Range::Double(0.001, 86_400.0),
        false,
    ),
    spec(
        "use_sim_time",
        Kind::Bool,
        Default::Bool(false),
        "",
        "Follow `/clock` (simulated time); read at start.",
        Range::Any,
        false,
    ),
    spec(
        "battery_capacity",
        Kind::Double,
        Default::Double(2000.0),
        "unit·s",
        "E_cap: the battery `percentage` times this is the state's E. Set during a run, it takes effect when the next run starts.",
        Range::Double(0.001, 1.0e9),
        false,
    ),
    spec(
        "decision_timeout",
        Kind::Double,
        Default::Double(2.0),
        "s",
        "Longest wall-time wait for an epoch's states after its first one arrived; then it decides with the newest.",
        Range::Double(0.0, 3600.0),
        false,
    ),
    spec(
        "stale_after",
        Kind::Integer,
        Default::Integer(3),
        "epochs",
        "Epochs without a good state after which a UAV hovers; also how many older readings in a row mean a restarted run.",
        Range::Integer(1, 1_000_000),
        false,
    ),
    spec(
        "frame_id",
        Kind::String,
        Default::Str("map"),
        "",
        "The frame poses must be in; a pose in another frame is dropped with a warning.",
        Range::Any,
        true,
    ),
    spec(
        "epoch_origin",
        Kind::Integer,
        Default::Integer(-1),
        "epoch",
        "The epoch counted as the policy's t = 0; -1: the first epoch heard in each run.",
        Range::Integer(-1, i64::MAX),
        true,
    ),
    spec(
        "guard",
        Kind::Bool,
        Default::Bool(false),
        "",
        "Run the policy under the runtime guard: passive reaction takes over when its moves predict fewer served users (docs/model.md); needs `/users`.",
        Range::Any,
        true,
    ),
    spec(
        "guard_margin",
        Kind::Double,
        Default::Double(2.0),
        "users",
        "Users by which the policy's predicted served count may fall short of passive's.",
        Range::Double(0.0, 1.0e6),
        true,
    ),
    spec(
        "guard_epochs",
        Kind::Integer,
        Default::Integer(2),
        "epochs",
        "Epochs in a row of falling short before passive reaction takes over.",
        Range::Integer(1, 1000),
        true,
    ),
    spec(
        "autostart",
        Kind::Bool,
        Default::Bool(true),
        "",
        "Configure and activate at start and command at once; false starts unconfigured, for a lifecycle manager to drive through `~/change_state`.",
        Range::Any,
        true,
    ),
    spec(
        "fleet",
        Kind::String,
        Default::Str("fleet_sim"),
        "node",
        "The node whose `/fleet/status` binds this controller: the first status from a writer this node announces on the graph (`ros_discovery_info`); then states, users, constants and `/clock` count only from that fleet's participant. A relative name is in ground_control's namespace.",
        Range::Any,
        true,
    ),
];

/// fleet_sim's parameters, in the documented order.
pub const FLEET_SIM: &[ParamSpec] = &[
    spec(
        "scenario",
        Kind::String,
        Default::Derived("none: needed"),
        "path",
        "The scenario file (TOML) it emulates.",
        Range::Any,
        true,
    ),
    spec(
        "draw",
        Kind::Integer,
        Default::Integer(0),
        "seed",
        "The day of the scenario's family to emulate (docs/model.md, \"Families of days\"); 0: the file as written.",
        Range::Integer(0, i64::MAX),
        true,
    ),
    spec(
        "use_sim_time",
        Kind::Bool,
        Default::Bool(true),
        "",
        "Publish `/clock` and stamp with simulated time; read at start.",
        Range::Any,
        false,
    ),
    spec(
        "lockstep",
        Kind::Bool,
        Default::Derived("as `use_sim_time`"),
        "",
        "Step as soon as every command is in; false steps every epoch period of wall time.",
        Range::Any,
        true,
    ),
    spec(
        "command_timeout",
        Kind::Double,
        Default::Double(5.0),
        "s",
        "Lockstep's longest wall-time wait for an epoch's commands; the missing UAVs hover.",
        Range::Double(0.0, 3600.0),
        false,
    ),
    spec(
        "discovery_settle",
        Kind::Double,
        Default::Double(2.5),
        "s",
        "Lockstep: epoch 0 comes no sooner than this after the node started, so that the readers already on the graph (an echo started first) are matched before the run; 0: as soon as the controller is.",
        Range::Double(0.0, 60.0),
        true,
    ),
    spec(
        "record",
        Kind::String,
        Default::Str(""),
        "folder",
        "Write a rosbag2 MCAP recording to this new folder; empty: none.",
        Range::Any,
        true,
    ),
    spec(
        "on_controller_lost",
        Kind::String,
        Default::Str("stop"),
        "",
        "When the controller goes away mid-run: `stop` ends the run (recording kept), `hover` holds the fleet until a controller commands again.",
        Range::Any,
        true,
    ),
    spec(
        "controller",
        Kind::String,
        Default::Str("ground_control"),
        "node",
        "The node whose commands move the fleet: only the `/uavK/cmd` writers this node announces on the graph (`ros_discovery_info`) are taken, and epoch 0 waits for them; a relative name is in fleet_sim's namespace.",
        Range::Any,
        true,
    ),
];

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
