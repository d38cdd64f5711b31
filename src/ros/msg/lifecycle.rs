//! `lifecycle_msgs`: the managed-node states and transitions (the messages
//! and the request and response of the four lifecycle services), with the
//! ids of rcl_lifecycle's default state machine.

use serde::{Deserialize, Serialize};

use super::{RosMessage, concat};

/// `lifecycle_msgs/msg/State`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// `PRIMARY_STATE_*` or `TRANSITION_STATE_*`.
    pub id: u8,
    /// Its label, e.g. `active`.
    pub label: String,
}

/// `lifecycle_msgs/msg/Transition`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// `TRANSITION_*`.
    pub id: u8,
    /// Its label, e.g. `configure`.
    pub label: String,
}

/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// The state it leaves.
    pub start_state: State,
    /// The state it enters.
    pub goal_state: State,
}

/// `lifecycle_msgs/msg/TransitionEvent`, on `~/transition_event`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// When, ns.
    pub timestamp: u64,
    /// The transition.
    pub transition: Transition,
    /// The state it left.
    pub start_state: State,
    /// The state it entered.
    pub goal_state: State,
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition asked for: by id, or by label when the id is 0.
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the transition was made and succeeded.
    pub success: bool,
}

/// The request of the three query services, which carry nothing (rosidl
/// gives an empty structure one byte).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// rosidl's `structure_needs_at_least_one_member`.
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The node's state now.
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// Every state of the machine.
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions out of the state now.
    pub available_transitions: Vec<TransitionDescription>,
}

const STATE_MSG: &str = "uint8 id\nstring label\n";
const TRANSITION_MSG: &str = "uint8 id\nstring label\n";
const TRANSITION_EVENT_MSG: &str =
    "uint64 timestamp\nTransition transition\nState start_state\nState goal_state\n";

impl RosMessage for TransitionEvent {
    const PACKAGE: &'static str = "lifecycle_msgs";
    const NAME: &'static str = "TransitionEvent";
    fn definition() -> String {
        concat(
            TRANSITION_EVENT_MSG,
            &[
                ("lifecycle_msgs/Transition", TRANSITION_MSG),
                ("lifecycle_msgs/State", STATE_MSG),
            ],
        )
    }
}

impl ros2_client::Message for ChangeStateRequest {}
impl ros2_client::Message for ChangeStateResponse {}
impl ros2_client::Message for EmptyRequest {}
impl ros2_client::Message for GetStateResponse {}
impl ros2_client::Message for GetAvailableStatesResponse {}
impl ros2_client::Message for GetAvailableTransitionsResponse {}
