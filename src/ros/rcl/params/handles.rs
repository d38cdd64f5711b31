//! Typed handles on the parameter tables' rows: a node's code reads a
//! parameter through its handle (`gc::EPOCH_PERIOD.get(&ros_args)`), never
//! by its name string. Each handle is made from its table at compile time:
//! a name not in the table, or a Rust type that does not fit the row's
//! kind, does not build.

use std::marker::PhantomData;

use super::{FLEET_SIM, GROUND_CONTROL, Kind, ParamSpec};
use crate::ros::error::ArgsError;
use crate::ros::rcl::args::{RosArgs, lookup};
use crate::ros::rcl::values::FromParameter;

/// The kind of parameter a Rust type reads.
pub trait Typed: FromParameter {
    /// The table kind it fits.
    const KIND: Kind;
}

impl Typed for f64 {
    const KIND: Kind = Kind::Double;
}
impl Typed for bool {
    const KIND: Kind = Kind::Bool;
}
impl Typed for i64 {
    const KIND: Kind = Kind::Integer;
}
impl Typed for u32 {
    const KIND: Kind = Kind::Integer;
}
impl Typed for String {
    const KIND: Kind = Kind::String;
}
impl Typed for Vec<String> {
    const KIND: Kind = Kind::StringArray;
}

/// One parameter of a table, read as `T`.
#[derive(Debug)]
pub struct Param<T> {
    spec: &'static ParamSpec,
    _t: PhantomData<fn() -> T>,
}

impl<T> Clone for Param<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Param<T> {}

/// Whether two names are equal, at compile time.
const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl<T: Typed> Param<T> {
    /// The row `name` of `table`; a missing row or a kind that `T` does
    /// not fit stops the build.
    pub const fn of(table: &'static [ParamSpec], name: &str) -> Self {
        let mut i = 0;
        while i < table.len() {
            if same(table[i].name, name) {
                assert!(
                    table[i].kind as u8 == T::KIND as u8,
                    "a parameter handle's type does not fit its row's kind"
                );
                return Self {
                    spec: &table[i],
                    _t: PhantomData,
                };
            }
            i += 1;
        }
        panic!("a parameter handle names a row its table does not have")
    }

    /// The parameter's name.
    pub fn name(&self) -> &'static str {
        self.spec.name
    }

    /// Its row of the table.
    pub fn spec(&self) -> &'static ParamSpec {
        self.spec
    }

    /// Its value on the command line (`-p`, a params file), if given.
    pub fn get(&self, ros: &RosArgs) -> Result<Option<T>, ArgsError> {
        lookup(ros, self.spec.name)
    }

    /// Its value in the running node now (as `set_parameters` left it);
    /// `None` when unset or not a `T`.
    pub fn read(&self, node: &ros2_client::Node) -> Option<T> {
        let v = node.get_parameter(self.spec.name)?;
        T::from_parameter(self.spec.name, &v).ok()
    }
}

/// ground_control's parameters.
pub mod gc {
    use super::{GROUND_CONTROL as T, Param};

    /// `policy`.
    pub const POLICY: Param<String> = Param::of(T, "policy");
    /// `schedule`.
    pub const SCHEDULE: Param<String> = Param::of(T, "schedule");
    /// `uavs`.
    pub const UAVS: Param<Vec<String>> = Param::of(T, "uavs");
    /// `epoch_period`, s.
    pub const EPOCH_PERIOD: Param<f64> = Param::of(T, "epoch_period");
    /// `use_sim_time`.
    pub const USE_SIM_TIME: Param<bool> = Param::of(T, "use_sim_time");
    /// `battery_capacity`, unit·s.
    pub const BATTERY_CAPACITY: Param<f64> = Param::of(T, "battery_capacity");
    /// `decision_timeout`, s.
    pub const DECISION_TIMEOUT: Param<f64> = Param::of(T, "decision_timeout");
    /// `stale_after`, epochs.
    pub const STALE_AFTER: Param<u32> = Param::of(T, "stale_after");
    /// `frame_id`.
    pub const FRAME_ID: Param<String> = Param::of(T, "frame_id");
    /// `epoch_origin` (−1: the first epoch heard).
    pub const EPOCH_ORIGIN: Param<i64> = Param::of(T, "epoch_origin");
    /// `guard`.
    pub const GUARD: Param<bool> = Param::of(T, "guard");
    /// `guard_margin`, users.
    pub const GUARD_MARGIN: Param<f64> = Param::of(T, "guard_margin");
    /// `guard_epochs`.
    pub const GUARD_EPOCHS: Param<u32> = Param::of(T, "guard_epochs");
    /// `autostart`.
    pub const AUTOSTART: Param<bool> = Param::of(T, "autostart");
    /// `fleet`.
    pub const FLEET: Param<String> = Param::of(T, "fleet");
}

/// fleet_sim's parameters.
pub mod fs {
    use super::{FLEET_SIM as T, Param};

    /// `scenario`.
    pub const SCENARIO: Param<String> = Param::of(T, "scenario");
    /// `draw`.
    pub const DRAW: Param<i64> = Param::of(T, "draw");
    /// `use_sim_time`.
    pub const USE_SIM_TIME: Param<bool> = Param::of(T, "use_sim_time");
    /// `lockstep`.
    pub const LOCKSTEP: Param<bool> = Param::of(T, "lockstep");
    /// `command_timeout`, s.
    pub const COMMAND_TIMEOUT: Param<f64> = Param::of(T, "command_timeout");
    /// `discovery_settle`.
    pub const DISCOVERY_SETTLE: Param<f64> = Param::of(T, "discovery_settle");
    /// `record`.
    pub const RECORD: Param<String> = Param::of(T, "record");
    /// `on_controller_lost`.
    pub const ON_CONTROLLER_LOST: Param<String> = Param::of(T, "on_controller_lost");
    /// `controller`.
    pub const CONTROLLER: Param<String> = Param::of(T, "controller");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handles_read_their_rows() {
        assert_eq!(gc::STALE_AFTER.name(), "stale_after");
        assert_eq!(fs::COMMAND_TIMEOUT.spec().kind, Kind::Double);
        let ros = RosArgs {
            params: vec![(
                "stale_after".into(),
                ros2_client::ParameterValue::Integer(5),
            )],
            ..Default::default()
        };
        assert_eq!(gc::STALE_AFTER.get(&ros).unwrap(), Some(5));
        assert_eq!(gc::DECISION_TIMEOUT.get(&ros).unwrap(), None);
    }
}
