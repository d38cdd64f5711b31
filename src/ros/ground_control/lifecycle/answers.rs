//! What ground_control does on each lifecycle call: the answers, and each
//! transition's work (docs/ros.md, "Lifecycle").

use super::*;

impl Control<'_> {
    /// Answers a lifecycle call; a change runs its transition.
    pub(in crate::ros::ground_control) fn on_call(&mut self, call: Call) {
        let life = self.life;
        let s = self.lifecycle;
        let sent = match call {
            Call::Unreadable(w) => {
                self.ros.warn(&w);
                Ok(())
            }
            Call::GetState(id) => s.get_state.send_response(
                id,
                GetStateResponse {
                    current_state: life.state(),
                },
            ),
            Call::States(id) => s.states.send_response(
                id,
                GetAvailableStatesResponse {
                    available_states: STATES.iter().map(|&(i, _)| state(i)).collect(),
                },
            ),
            Call::Transitions(id) => s.transitions.send_response(
                id,
                GetAvailableTransitionsResponse {
                    available_transitions: life.available(),
                },
            ),
            Call::Graph(id) => s.graph.send_response(
                id,
                GetAvailableTransitionsResponse {
                    available_transitions: graph(),
                },
            ),
            Call::Change(id, t) => {
                let success = self.transition(&t);
                s.change.send_response(id, ChangeStateResponse { success })
            }
        };
        if let Err(e) = sent {
            self.ros
                .warn(&format!("cannot answer a lifecycle service call: {e:?}"));
        }
    }

    /// Runs transition `t`: whether it was made and its work succeeded.
    fn transition(&mut self, t: &Transition) -> bool {
        let c = match change(self.life, t) {
            Ok(c) => c,
            Err(why) => {
                self.ros.warn(&format!("lifecycle: {why}"));
                return false;
            }
        };
        self.event(&c.asked);
        let label = c.asked.transition.label.as_str();
        let work = match label {
            "configure" => self.configure(),
            _ => Ok(()),
        };
        let ((edge, to), ok) = match work {
            Ok(()) => (c.success, true),
            Err(why) => {
                self.ros.error(&format!("lifecycle: {label} failed: {why}"));
                (c.failure, false)
            }
        };
        self.life = to;
        self.event(&edge);
        self.ros.info(&match to {
            Primary::Inactive if label == "deactivate" => {
                "lifecycle: inactive; every UAV hovers from the next epoch".to_string()
            }
            Primary::Inactive => "lifecycle: inactive; every UAV is told to hover".to_string(),
            Primary::Active => "lifecycle: active; the policy commands the fleet".to_string(),
            Primary::Unconfigured => "lifecycle: unconfigured; no epoch is answered".to_string(),
            Primary::Finalized => {
                self.report.stopped_by = "lifecycle shutdown".into();
                "lifecycle: finalized; the node ends".to_string()
            }
        });
        ok
    }

    /// `configure`: loads and checks the policy again (it must drive the
    /// UAVs the node was started for), and checks the fleet's constants
    /// when they have come.
    fn configure(&mut self) -> Result<(), RosError> {
        let decider = load_decider(self.opts)?;
        if decider.config().uavs != self.names {
            return Err(RosError::Setup(format!(
                "{} now drives [{}], not the UAVs [{}] the node was started for",
                self.policy_name,
                decider.config().uavs.join(", "),
                self.names.join(", ")
            )));
        }
        self.decider = decider;
        self.pending.clear();
        self.checked_fleet = false;
        match self.constants.clone() {
            Some(c) => self.misfit(&c).map_or(Ok(()), |m| Err(RosError::Setup(m))),
            None => Ok(()),
        }
    }

    /// Publishes `~/transition_event` for an edge taken now.
    fn event(&self, edge: &TransitionDescription) {
        let ns = self.ros.node.time_now().to_nanos().max(0) as u64;
        let ev = TransitionEvent {
            timestamp: ns,
            transition: edge.transition.clone(),
            start_state: edge.start_state.clone(),
            goal_state: edge.goal_state.clone(),
        };
        if let Err(e) = self.lifecycle.events.publish(ev) {
            self.ros
                .warn(&format!("cannot publish ~/transition_event: {e:?}"));
        }
    }
}
