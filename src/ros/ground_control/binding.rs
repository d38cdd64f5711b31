//! Whom ground_control takes the fleet's word from: it binds to the first
//! `/fleet/status` of a writer its `fleet` node announces, holds a status
//! whose participant has named no node yet, ignores every other writer's,
//! and unbinds when the bound fleet's last `/diagnostics` says its run has
//! ended (docs/ros.md, "Who binds to whom").

use super::*;

/// Statuses held while their writer's participant has not yet named its
/// nodes on the graph (at most this many, for at most [`UNNAMED_WAIT`]).
pub(super) const UNNAMED_HELD: usize = 16;

/// How long a status waits for its participant's node names:
/// `ros_discovery_info` comes on its own topic, and can come a little after
/// a fleet's first status.
pub(super) const UNNAMED_WAIT: Duration = Duration::from_secs(5);

impl Control<'_> {
    /// Whether a message of the fleet's comes from the bound fleet's
    /// participant (or no fleet is bound yet: a run's first states come
    /// before its first status). Another participant's is ignored, with a
    /// warning: a stranger's pose cannot move a UAV's state.
    pub(super) fn of_the_fleet(&mut self, writer: ros2_client::gid::Gid, input: &Input) -> bool {
        let Some(bound) = self.fleet_writer else {
            return true;
        };
        if bound.as_bytes()[..12] == writer.as_bytes()[..12] {
            return true;
        }
        if let Input::Reading(k, Ok((stamp, reading))) = input {
            if self.foreign.len() >= FOREIGN_HELD {
                self.foreign.remove(0);
            }
            self.foreign.push((writer, *k, *stamp, *reading));
        }
        let what = match input {
            Input::Reading(k, _) => format!("a reading of {}", self.names[*k]),
            Input::Users(_) => "/users".to_string(),
            _ => "/fleet/constants".to_string(),
        };
        self.refuse(&format!(
            "ignored {what} from writer {writer:?}: not the participant of the bound fleet's writer {bound:?}"
        ));
        false
    }

    /// Whether a `/fleet/status` is the bound fleet's word. The first
    /// writer that the fleet node announces on the graph binds the node; a
    /// writer the graph does not give to it (a stranger, or a fleet under
    /// another name) is ignored, with a warning. Another writer's status is
    /// ignored while the bound one is still matched (a stranger's status
    /// neither resets the fleet check nor moves the epochs); once the bound
    /// writer has gone, the new one binds, and a status of it stamped back
    /// in time is a new fleet (a restarted simulation): a new run at once.
    pub(super) fn on_fleet(
        &mut self,
        st: &FleetStatus,
        writer: ros2_client::gid::Gid,
        may_hold: bool,
    ) -> bool {
        if self.fleet_writer != Some(writer)
            && !graph::writers_of(&self.ros.node, &self.fleet_node).contains(&writer.to_bytes16())
        {
            let participant = graph::participant_of(&writer.to_bytes16());
            if may_hold
                && !graph::is_a_ros_participant(&self.ros.node, &participant)
                && self.unnamed.len() < UNNAMED_HELD
            {
                // Its node names may still be on their way: held, and
                // tried again each tick.
                self.unnamed.push((st.clone(), writer, Instant::now()));
                return false;
            }
            self.refuse(&format!(
                "ignored /fleet/status (epoch {}) from writer {writer:?}: not a writer of the node {} on the graph (a stranger on the domain, or a fleet under another name: set `fleet`)",
                st.epoch, self.fleet_node
            ));
            return false;
        }
        match self.fleet_writer {
            Some(w) if w == writer => return true,
            Some(bound) if self.status_sub.get_publisher_count(&self.ros.node) > 1 => {
                self.refuse(&format!(
                    "ignored /fleet/status (epoch {}) from writer {writer:?}: bound to the fleet's writer {bound:?}, which is still there",
                    st.epoch
                ));
                return false;
            }
            _ => {}
        }
        self.fleet_writer = Some(writer);
        // Time from one clock: the bound fleet's (until another binds).
        self.ros
            .node
            .set_clock_source(Some(graph::participant_of(&writer.to_bytes16())));
        if self.decider.is_time_jump_back(st.epoch) {
            self.new_run(&format!(
                "a new fleet publishes /fleet/status at epoch {} (epoch {} decided)",
                st.epoch,
                self.decider.decided().unwrap_or(0)
            ));
        }
        // The new fleet's readings that came before its status.
        let same = |g: &ros2_client::gid::Gid| g.as_bytes()[..12] == writer.as_bytes()[..12];
        for (g, k, stamp, reading) in std::mem::take(&mut self.foreign) {
            if same(&g) {
                self.on_reading(k, stamp, reading);
            }
        }
        true
    }

    /// Takes again the statuses held for their participant's node names:
    /// those whose names are in now, or that waited [`UNNAMED_WAIT`] (then
    /// refused as a stranger's, unless they are the fleet's after all).
    pub(super) fn retry_unnamed(&mut self) -> Result<(), RosError> {
        if self.unnamed.is_empty() {
            return Ok(());
        }
        let node = &self.ros.node;
        let named = |w: &ros2_client::gid::Gid| {
            graph::is_a_ros_participant(node, &graph::participant_of(&w.to_bytes16()))
        };
        let (due, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.unnamed)
            .into_iter()
            .partition(|(_, w, at)| named(w) || at.elapsed() >= UNNAMED_WAIT);
        self.unnamed = kept;
        for (st, w, _) in due {
            self.on_status(&st, w, false)?;
        }
        Ok(())
    }

    /// A `/fleet/status` from `writer`: taken when it is the bound fleet's
    /// word (`may_hold`: held while its participant has named no node
    /// yet), its lineup set and the fleet checked.
    pub(super) fn on_status(
        &mut self,
        st: &FleetStatus,
        writer: ros2_client::gid::Gid,
        may_hold: bool,
    ) -> Result<(), RosError> {
        if !self.on_fleet(st, writer, may_hold) {
            return Ok(());
        }
        self.fleet_epoch = Some(self.fleet_epoch.unwrap_or(0).max(st.epoch));
        self.check_fleet(st)?;
        self.decider.set_lineup(st.epoch, &st.uav_status);
        if self.pending.contains_key(&st.epoch) {
            self.try_decide(st.epoch);
        }
        Ok(())
    }

    /// The bound fleet's `/diagnostics` names the controller it takes
    /// commands from (`controller`, a participant): when that is another
    /// participant than this node's, this node is told, once per change,
    /// on stderr and `/rosout`, that its commands are ignored.
    pub(super) fn on_fleet_diagnostics(
        &mut self,
        d: &DiagnosticArray,
        writer: ros2_client::gid::Gid,
    ) {
        let Some(bound) = self.fleet_writer else {
            return;
        };
        if bound.as_bytes()[..12] != writer.as_bytes()[..12] {
            return; // another node's diagnostics
        }
        let fleet = format!("{}: fleet", self.fleet_node.trim_start_matches('/'));
        let value = |key: &str| {
            d.status
                .iter()
                .filter(|st| st.name == fleet)
                .flat_map(|st| &st.values)
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.clone())
        };
        if value("run").as_deref() == Some("ended") {
            // Its last word: the next fleet binds at once, without waiting
            // for DDS to see this one leave (under load, its lease: 50 s).
            self.fleet_writer = None;
            self.fleet_controller = None;
            self.ros
                .info("the fleet says its run has ended: the next fleet binds");
            return;
        }
        let Some(controller) = value("controller") else {
            return;
        };
        if controller == "none" || self.fleet_controller.as_deref() == Some(controller.as_str()) {
            return;
        }
        let ours = graph::hex(&self.ros.participant_prefix());
        if controller != ours {
            self.ros.warn(&format!(
                "the fleet {} is bound to another controller (participant {controller}; this node is {ours}): its commands move the fleet and this node's are ignored; run one controller per fleet",
                self.fleet_node
            ));
        } else if self.fleet_controller.is_some() {
            self.ros.info(&format!(
                "the fleet {} takes this node's commands now",
                self.fleet_node
            ));
        }
        self.fleet_controller = Some(controller);
    }

    /// The first `/fleet/status` of a run must list the policy's UAVs.
    pub(super) fn check_fleet(&mut self, st: &FleetStatus) -> Result<(), RosError> {
        if self.checked_fleet {
            return Ok(());
        }
        self.checked_fleet = true;
        if st.uav_names == self.names {
            return Ok(());
        }
        let msg = format!(
            "{}: the fleet reports UAVs [{}] but the policy drives [{}]",
            self.policy_name,
            st.uav_names.join(", "),
            self.names.join(", ")
        );
        self.ros.error(&msg);
        self.report.stopped_by = msg.clone();
        Err(RosError::Stopped(msg))
    }
}
