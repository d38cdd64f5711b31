//! REP-2011 type hashes (`RIHS01_…`, Jazzy and later), computed from a
//! message's `ros2msg` definition as rosidl computes them from its type
//! description: the type and every type it refers to, each as its fields'
//! names and types (no constants, no defaults), written as JSON with `", "`
//! and `": "` separators, the referenced types sorted by name, and hashed
//! with SHA-256. `tests/ros_rclpy.rs` checks every type we put on a topic
//! against the hash rosidl wrote for it.

use sha2::{Digest, Sha256};

use super::diagnostics::DiagnosticArray;
use super::lifecycle::TransitionEvent;
use super::{
    BatteryState, Clock, FleetConstants, FleetStatus, Float64, MarkerArray, MoveCommand, PoseArray,
    PoseStamped, RosMessage, TIME_MSG, concat,
};

/// The type hash of `M`, e.g. `RIHS01_b555ce…` for `uavreg_msgs/msg/MoveCommand`.
pub fn type_hash<M: RosMessage>() -> String {
    hash_of(M::PACKAGE, M::NAME, &M::definition())
}

/// `rcl_interfaces/msg/Log` (`/rosout`), constants left out as the hash does.
const LOG_MSG: &str = "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\n\
string file\nstring function\nuint32 line\n";
/// `rcl_interfaces/msg/ParameterEvent` (`/parameter_events`) and its parts.
const PARAMETER_EVENT_MSG: &str = "builtin_interfaces/Time stamp\nstring node\n\
Parameter[] new_parameters\nParameter[] changed_parameters\nParameter[] deleted_parameters\n";
const PARAMETER_MSG: &str = "string name\nParameterValue value\n";
const PARAMETER_VALUE_MSG: &str = "uint8 type\nbool bool_value\nint64 integer_value\n\
float64 double_value\nstring string_value\nbyte[] byte_array_value\nbool[] bool_array_value\n\
int64[] integer_array_value\nfloat64[] double_array_value\nstring[] string_array_value\n";

/// Every message type our nodes put on a topic, with its hash:
/// `(package, name, "RIHS01_…")`. The nodes announce each of them in their
/// endpoints' USER_DATA as `typehash=RIHS01_…;`, as the rmw layers do.
pub fn announced_type_hashes() -> Vec<(&'static str, &'static str, String)> {
    fn of<M: RosMessage>() -> (&'static str, &'static str, String) {
        (M::PACKAGE, M::NAME, type_hash::<M>())
    }
    let rcl = |name, definition: String| {
        (
            "rcl_interfaces",
            name,
            hash_of("rcl_interfaces", name, &definition),
        )
    };
    vec![
        of::<Float64>(),
        of::<PoseStamped>(),
        of::<PoseArray>(),
        of::<BatteryState>(),
        of::<Clock>(),
        of::<DiagnosticArray>(),
        of::<MoveCommand>(),
        of::<FleetStatus>(),
        of::<FleetConstants>(),
        of::<TransitionEvent>(),
        of::<MarkerArray>(),
        rcl(
            "Log",
            concat(LOG_MSG, &[("builtin_interfaces/Time", TIME_MSG)]),
        ),
        rcl(
            "ParameterEvent",
            concat(
                PARAMETER_EVENT_MSG,
                &[
                    ("builtin_interfaces/Time", TIME_MSG),
                    ("rcl_interfaces/Parameter", PARAMETER_MSG),
                    ("rcl_interfaces/ParameterValue", PARAMETER_VALUE_MSG),
                ],
            ),
        ),
    ]
}

/// The USER_DATA an rmw layer announces for a type of this hash:
/// `typehash=RIHS01_…;` (rmw_dds_common's encoding).
pub fn type_hash_user_data(hash: &str) -> Vec<u8> {
    format!("typehash={hash};").into_bytes()
}

/// One field of a type description.
struct Field {
    name: String,
    type_id: u8,
    capacity: u64,
    string_capacity: u64,
    nested: String,
}

/// One type: `pkg/msg/Name` and its fields.
struct Described {
    name: String,
    fields: Vec<Field>,
}

/// rosidl's `FieldType` id of a primitive, or `None` for a nested type.
fn primitive_id(ty: &str) -> Option<u8> {
    Some(match ty {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// `pkg/Name` or `Name` (in `package`) as `pkg/msg/Name`.
fn full_name(package: &str, ty: &str) -> String {
    match ty.split_once('/') {
        Some((pkg, name)) => format!("{pkg}/msg/{}", name.trim_start_matches("msg/")),
        None if ty == "Header" => "std_msgs/msg/Header".to_string(),
        None => format!("{package}/msg/{ty}"),
    }
}

/// The fields of one `.msg` text of `package`: constants (`TYPE NAME=…`)
/// and comments left out, defaults dropped.
fn fields(package: &str, text: &str) -> Vec<Field> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let mut parts = line.split_whitespace();
        let (Some(ty), Some(name)) = (parts.next(), parts.next()) else {
            continue;
        };
        if name.contains('=') || parts.next().is_some_and(|p| p.starts_with('=')) {
            continue; // a constant
        }
        // `T[]`, `T[N]`, `T[<=N]`; `string<=N`.
        let (base, array) = match ty.split_once('[') {
            Some((b, rest)) => (b, Some(rest.trim_end_matches(']'))),
            None => (ty, None),
        };
        let (base, string_capacity) = match base.split_once("<=") {
            Some((b, n)) => (b, n.parse().unwrap_or(0)),
            None => (base, 0),
        };
        let (mut id, nested) = match primitive_id(base) {
            Some(id) if string_capacity > 0 => (id + 4, String::new()), // bounded (w)string
            Some(id) => (id, String::new()),
            None => (1, full_name(package, base)),
        };
        let capacity = match array {
            None => 0,
            Some("") => {
                id += 144;
                0
            }
            Some(n) => match n.strip_prefix("<=") {
                Some(b) => {
                    id += 96;
                    b.parse().unwrap_or(0)
                }
                None => {
                    id += 48;
                    n.parse().unwrap_or(0)
                }
            },
        };
        out.push(Field {
            name: name.to_string(),
            type_id: id,
            capacity,
            string_capacity,
            nested,
        });
    }
    out
}

fn json_type(t: &Described) -> String {
    let fields: Vec<String> = t
        .fields
        .iter()
        .map(|f| {
            format!(
                "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": \"{}\"}}}}",
                f.name, f.type_id, f.capacity, f.string_capacity, f.nested
            )
        })
        .collect();
    format!(
        "{{\"type_name\": \"{}\", \"fields\": [{}]}}",
        t.name,
        fields.join(", ")
    )
}

/// The hash of `package/Name` from its concatenated definition (its own
/// text, then each dependency after a line of `=` and `MSG: pkg/Type`).
fn hash_of(package: &str, name: &str, definition: &str) -> String {
    let rule = "=".repeat(80);
    let mut sections = definition.split(rule.as_str());
    let own = Described {
        name: format!("{package}/msg/{name}"),
        fields: fields(package, sections.next().unwrap_or("")),
    };
    let mut referenced: Vec<Described> = sections
        .filter_map(|s| {
            let s = s.trim_start_matches('\n');
            let (head, body) = s.split_once('\n')?;
            let ty = head.strip_prefix("MSG: ")?.trim();
            let pkg = ty.split('/').next().unwrap_or(package);
            Some(Described {
                name: full_name(pkg, ty),
                fields: fields(pkg, body),
            })
        })
        .collect();
    referenced.sort_by(|a, b| a.name.cmp(&b.name));
    let refs: Vec<String> = referenced.iter().map(json_type).collect();
    let json = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        json_type(&own),
        refs.join(", ")
    );
    let digest = Sha256::digest(json.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("RIHS01_{hex}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msg::MoveCommand;

    #[test]
    fn move_command_hashes_as_rosidl_wrote_it() {
        // From rosidl_generator_type_description's MoveCommand.json (the
        // bindings build of bringup/setup.sh --rclpy).
        assert_eq!(
            type_hash::<MoveCommand>(),
            "RIHS01_b555ce503755094c49705f42a08368ebc55b91c8598886fdd17dfdd30db5a175"
        );
    }

    #[test]
    fn array_and_bounded_types_get_rosidl_s_ids() {
        let f = fields(
            "p",
            "float32[] a\nuint8[4] b\nint32[<=3] c\nstring<=5 d\nX e\nuint8 K=1\n",
        );
        let ids: Vec<(u8, u64, u64)> = f
            .iter()
            .map(|f| (f.type_id, f.capacity, f.string_capacity))
            .collect();
        assert_eq!(
            ids,
            vec![(154, 0, 0), (51, 4, 0), (102, 3, 0), (21, 0, 5), (1, 0, 0)]
        );
        assert_eq!(f[4].nested, "p/msg/X");
        assert_eq!(f.len(), 5, "the constant is not a field");
    }
}
