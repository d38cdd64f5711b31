//! ground_control as a managed (lifecycle) node: rcl_lifecycle's default
//! state machine, its five services (`~/change_state`, `~/get_state`,
//! `~/get_available_states`, `~/get_available_transitions`,
//! `~/get_transition_graph`) and `~/transition_event`.
//!
//! What each transition does (docs/ros.md, "Lifecycle"): `configure` loads
//! and checks the policy again, and the fleet's constants when they have
//! come; `activate` starts commanding; `deactivate` makes every UAV hover
//! from the next epoch on; `cleanup` stops answering the epochs; `shutdown`
//! ends the node. The states, transitions, ids and labels are rcl_lifecycle's
//! (checked against an rclpy lifecycle node in `tests/ros_rclpy.rs`).

use super::{Control, load_decider};

mod answers;
mod services;

use crate::ros::error::RosError;
use crate::ros::msg::lifecycle::{
    ChangeStateResponse, GetAvailableStatesResponse, GetAvailableTransitionsResponse,
    GetStateResponse, State, Transition, TransitionDescription, TransitionEvent,
};
pub use services::{Call, Services};

/// A primary state of the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primary {
    /// Started, no policy in use: no epoch is answered.
    Unconfigured,
    /// Configured, not commanding: every UAV is told to hover.
    Inactive,
    /// Commanding with the policy.
    Active,
    /// Shut down: the node ends.
    Finalized,
}

/// Every state, `(id, label)`, as `get_available_states` lists them.
const STATES: [(u8, &str); 11] = [
    (0, "unknown"),
    (1, "unconfigured"),
    (2, "inactive"),
    (3, "active"),
    (4, "finalized"),
    (10, "configuring"),
    (11, "cleaningup"),
    (12, "shuttingdown"),
    (13, "activating"),
    (14, "deactivating"),
    (15, "errorprocessing"),
];

/// The transition graph, `(transition id, label, from state, to state)`:
/// each asked-for transition goes to a transitional state, which a result
/// transition leaves.
const GRAPH: [(u8, &str, u8, u8); 25] = [
    (1, "configure", 1, 10),
    (10, "transition_success", 10, 2),
    (11, "transition_failure", 10, 1),
    (12, "transition_error", 10, 15),
    (2, "cleanup", 2, 11),
    (20, "transition_success", 11, 1),
    (21, "transition_failure", 11, 2),
    (22, "transition_error", 11, 15),
    (3, "activate", 2, 13),
    (30, "transition_success", 13, 3),
    (31, "transition_failure", 13, 2),
    (32, "transition_error", 13, 15),
    (4, "deactivate", 3, 14),
    (40, "transition_success", 14, 2),
    (41, "transition_failure", 14, 3),
    (42, "transition_error", 14, 15),
    (5, "shutdown", 1, 12),
    (6, "shutdown", 2, 12),
    (7, "shutdown", 3, 12),
    (50, "transition_success", 12, 4),
    (51, "transition_failure", 12, 4),
    (52, "transition_error", 12, 15),
    (60, "transition_success", 15, 1),
    (61, "transition_failure", 15, 4),
    (62, "transition_error", 15, 4),
];

/// The state of id `id`.
fn state(id: u8) -> State {
    let label = STATES.iter().find(|s| s.0 == id).map_or("unknown", |s| s.1);
    State {
        id,
        label: label.to_string(),
    }
}

fn describe(&(id, label, from, to): &(u8, &str, u8, u8)) -> TransitionDescription {
    TransitionDescription {
        transition: Transition {
            id,
            label: label.to_string(),
        },
        start_state: state(from),
        goal_state: state(to),
    }
}

impl Primary {
    /// Its state id.
    pub fn id(self) -> u8 {
        match self {
            Primary::Unconfigured => 1,
            Primary::Inactive => 2,
            Primary::Active => 3,
            Primary::Finalized => 4,
        }
    }

    /// Its `lifecycle_msgs/State`.
    pub fn state(self) -> State {
        state(self.id())
    }

    fn of(id: u8) -> Option<Self> {
        Some(match id {
            1 => Primary::Unconfigured,
            2 => Primary::Inactive,
            3 => Primary::Active,
            4 => Primary::Finalized,
            _ => return None,
        })
    }

    /// The transitions that may be asked for in this state.
    pub fn available(self) -> Vec<TransitionDescription> {
        GRAPH
            .iter()
            .filter(|e| e.0 < 10 && e.2 == self.id())
            .map(describe)
            .collect()
    }
}

/// Every transition of the machine, as `get_transition_graph` lists them.
pub fn graph() -> Vec<TransitionDescription> {
    GRAPH.iter().map(describe).collect()
}

/// A transition asked for in some state: the edge into its transitional
/// state, and the result edges out of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The edge asked for.
    pub asked: TransitionDescription,
    /// The edge taken when its work succeeds, and the state it ends in.
    pub success: (TransitionDescription, Primary),
    /// The edge taken when its work fails, and the state it ends in.
    pub failure: (TransitionDescription, Primary),
}

/// A transition asked for that the current state does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no transition {asked} from {from}: {}", available.join(", "))]
pub struct NoTransition {
    /// The transition asked for: its id, or its label in backquotes.
    pub asked: String,
    /// The state's label.
    pub from: String,
    /// The transitions it has, `ID label` each.
    pub available: Vec<String>,
}

/// What asking for `t` in `now` does: by id, or by label when the id is 0
/// (`TRANSITION_CREATE`, never asked for), as rcl_lifecycle looks it up.
/// The reason, when `now` has no such transition.
pub fn change(now: Primary, t: &Transition) -> Result<Change, NoTransition> {
    let asked = GRAPH
        .iter()
        .filter(|e| e.0 < 10 && e.2 == now.id())
        .find(|e| {
            if t.id == 0 {
                e.1 == t.label
            } else {
                e.0 == t.id
            }
        })
        .ok_or_else(|| {
            let what = if t.id == 0 {
                format!("`{}`", t.label)
            } else {
                format!("{}", t.id)
            };
            NoTransition {
                asked: what,
                from: now.state().label.clone(),
                available: now
                    .available()
                    .iter()
                    .map(|d| format!("{} {}", d.transition.id, d.transition.label))
                    .collect(),
            }
        })?;
    let result = |label: &str| {
        let e = GRAPH
            .iter()
            .find(|e| e.2 == asked.3 && e.1 == label)
            .expect("every transitional state has a success and a failure edge");
        let to = Primary::of(e.3).expect("success and failure end in a primary state");
        (describe(e), to)
    };
    Ok(Change {
        asked: describe(asked),
        success: result("transition_success"),
        failure: result("transition_failure"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(id: u8, label: &str) -> Transition {
        Transition {
            id,
            label: label.into(),
        }
    }

    #[test]
    fn each_primary_state_offers_rcl_lifecycle_s_transitions() {
        let ids =
            |p: Primary| -> Vec<u8> { p.available().iter().map(|d| d.transition.id).collect() };
        assert_eq!(ids(Primary::Unconfigured), vec![1, 5]);
        assert_eq!(ids(Primary::Inactive), vec![2, 3, 6]);
        assert_eq!(ids(Primary::Active), vec![4, 7]);
        assert!(ids(Primary::Finalized).is_empty());
    }

    #[test]
    fn a_change_goes_through_its_transitional_state() {
        let c = change(Primary::Unconfigured, &t(1, "")).unwrap();
        assert_eq!(c.asked.goal_state.label, "configuring");
        assert_eq!(c.success.1, Primary::Inactive);
        assert_eq!(c.success.0.transition.id, 10);
        assert_eq!(c.failure.1, Primary::Unconfigured);
        let by_label = change(Primary::Active, &t(0, "shutdown")).unwrap();
        assert_eq!(by_label.asked.transition.id, 7);
        assert_eq!(by_label.success.1, Primary::Finalized);
        let e = change(Primary::Active, &t(1, "")).unwrap_err();
        assert_eq!((e.asked.as_str(), e.from.as_str()), ("1", "active"));
        assert!(e.available.iter().any(|a| a == "4 deactivate"), "{e}");
        let line = e.to_string();
        assert!(line.starts_with("no transition 1 from active: "), "{line}");
    }
}
