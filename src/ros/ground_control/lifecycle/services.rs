//! The five lifecycle services and `~/transition_event`, opened on the
//! node, their requests as one stream of [`Call`]s.

use futures::StreamExt;
use futures::stream::BoxStream;
use ros2_client::service::{RmwRequestId, Server};

use crate::ros::error::RosError;
use crate::ros::msg::lifecycle::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, Transition, TransitionEvent,
};
use crate::ros::rcl::node::RosNode;

/// A call to one of the lifecycle services.
pub enum Call {
    /// `~/change_state`.
    Change(RmwRequestId, Transition),
    /// `~/get_state`.
    GetState(RmwRequestId),
    /// `~/get_available_states`.
    States(RmwRequestId),
    /// `~/get_available_transitions`.
    Transitions(RmwRequestId),
    /// `~/get_transition_graph`.
    Graph(RmwRequestId),
    /// A request that could not be read.
    Unreadable(String),
}

/// The lifecycle services and `~/transition_event`.
pub struct Services {
    pub(super) change: Server<ChangeStateRequest, ChangeStateResponse>,
    pub(super) get_state: Server<EmptyRequest, GetStateResponse>,
    pub(super) states: Server<EmptyRequest, GetAvailableStatesResponse>,
    pub(super) transitions: Server<EmptyRequest, GetAvailableTransitionsResponse>,
    pub(super) graph: Server<EmptyRequest, GetAvailableTransitionsResponse>,
    pub(super) events: ros2_client::Publisher<TransitionEvent>,
}

impl Services {
    /// Serves them under the node's name.
    pub fn open(ros: &mut RosNode) -> Result<Self, RosError> {
        Ok(Self {
            change: ros.server("change_state", "lifecycle_msgs", "ChangeState")?,
            get_state: ros.server("get_state", "lifecycle_msgs", "GetState")?,
            states: ros.server(
                "get_available_states",
                "lifecycle_msgs",
                "GetAvailableStates",
            )?,
            transitions: ros.server(
                "get_available_transitions",
                "lifecycle_msgs",
                "GetAvailableTransitions",
            )?,
            graph: ros.server(
                "get_transition_graph",
                "lifecycle_msgs",
                "GetAvailableTransitions",
            )?,
            events: ros.private_publisher("transition_event")?,
        })
    }

    /// Every service's requests, as streams of [`Call`]s.
    pub fn calls(&self) -> Vec<BoxStream<'_, Call>> {
        fn unreadable(service: &str, e: impl std::fmt::Debug) -> Call {
            Call::Unreadable(format!("unreadable ~/{service} request dropped: {e:?}"))
        }
        vec![
            self.change
                .receive_request_stream()
                .map(|r| match r {
                    Ok((id, req)) => Call::Change(id, req.transition),
                    Err(e) => unreadable("change_state", e),
                })
                .boxed(),
            self.get_state
                .receive_request_stream()
                .map(|r| {
                    r.map_or_else(|e| unreadable("get_state", e), |(id, _)| Call::GetState(id))
                })
                .boxed(),
            self.states
                .receive_request_stream()
                .map(|r| {
                    r.map_or_else(
                        |e| unreadable("get_available_states", e),
                        |(id, _)| Call::States(id),
                    )
                })
                .boxed(),
            self.transitions
                .receive_request_stream()
                .map(|r| {
                    r.map_or_else(
                        |e| unreadable("get_available_transitions", e),
                        |(id, _)| Call::Transitions(id),
                    )
                })
                .boxed(),
            self.graph
                .receive_request_stream()
                .map(|r| {
                    r.map_or_else(
                        |e| unreadable("get_transition_graph", e),
                        |(id, _)| Call::Graph(id),
                    )
                })
                .boxed(),
        ]
    }
}
