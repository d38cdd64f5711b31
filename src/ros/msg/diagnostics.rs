//! `diagnostic_msgs` (REP-107): what both nodes publish on `/diagnostics`
//! once a second, for `rqt_robot_monitor`, a diagnostic aggregator or
//! `ros2 topic echo /diagnostics`.

use serde::{Deserialize, Serialize};

use super::{DEP_HEADER, Header, RosMessage, concat};

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp (the node's time) and frame (empty).
    pub header: Header,
    /// One status per component.
    pub status: Vec<DiagnosticStatus>,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`: one component's level, what is
/// wrong and its values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`Level`]'s wire values (`byte` in the `.msg`).
    pub level: u8,
    /// `node: component`, e.g. `ground_control: uav1`.
    pub name: String,
    /// What the level means now, in a few words.
    pub message: String,
    /// The hardware it is about (`uav1`), or empty.
    pub hardware_id: String,
    /// Named values, as text.
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// The value's name.
    pub key: String,
    /// The value, as text.
    pub value: String,
}

/// A status's level: `DiagnosticStatus`'s constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// `OK = 0`.
    Ok,
    /// `WARN = 1`.
    Warn,
    /// `ERROR = 2`.
    Error,
    /// `STALE = 3`: no recent data.
    Stale,
}

impl Level {
    /// The wire value.
    pub fn wire(self) -> u8 {
        match self {
            Level::Ok => 0,
            Level::Warn => 1,
            Level::Error => 2,
            Level::Stale => 3,
        }
    }
}

impl DiagnosticStatus {
    /// A status of `name` (about `hardware_id`) at `level`, saying `message`.
    pub fn new(level: Level, name: &str, hardware_id: &str, message: &str) -> Self {
        Self {
            level: level.wire(),
            name: name.to_string(),
            message: message.to_string(),
            hardware_id: hardware_id.to_string(),
            values: Vec::new(),
        }
    }

    /// Adds the value `key` = `value`.
    pub fn value(mut self, key: &str, value: impl std::fmt::Display) -> Self {
        self.values.push(KeyValue {
            key: key.to_string(),
            value: value.to_string(),
        });
        self
    }
}

const DIAGNOSTIC_ARRAY_MSG: &str = "std_msgs/Header header\nDiagnosticStatus[] status\n";
const DIAGNOSTIC_STATUS_MSG: &str = "\
byte OK=0
byte WARN=1
byte ERROR=2
byte STALE=3
byte level
string name
string message
string hardware_id
KeyValue[] values
";
const KEY_VALUE_MSG: &str = "string key\nstring value\n";

impl RosMessage for DiagnosticArray {
    const PACKAGE: &'static str = "diagnostic_msgs";
    const NAME: &'static str = "DiagnosticArray";
    fn definition() -> String {
        concat(
            DIAGNOSTIC_ARRAY_MSG,
            &[
                DEP_HEADER[0],
                DEP_HEADER[1],
                ("diagnostic_msgs/DiagnosticStatus", DIAGNOSTIC_STATUS_MSG),
                ("diagnostic_msgs/KeyValue", KEY_VALUE_MSG),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_the_msg_constants() {
        let wire: Vec<u8> = [Level::Ok, Level::Warn, Level::Error, Level::Stale]
            .iter()
            .map(|l| l.wire())
            .collect();
        assert_eq!(wire, vec![0, 1, 2, 3]);
        for (name, v) in [("OK", 0), ("WARN", 1), ("ERROR", 2), ("STALE", 3)] {
            assert!(DIAGNOSTIC_STATUS_MSG.contains(&format!("byte {name}={v}\n")));
        }
    }
}
