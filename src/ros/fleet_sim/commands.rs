//! Whom fleet_sim takes commands from: its `controller` node's writers
//! only; every other command is counted, warned about and never applied
//! (docs/ros.md, "Who binds to whom").

use super::*;

impl Sim<'_> {
    /// With the controller gone: binds the run to the participant that
    /// sent the newest other commands for this epoch and applies them;
    /// false when there are none.
    pub(super) fn take_over(&mut self) -> Result<bool, RosError> {
        let others = std::mem::take(&mut self.others);
        let Some(next) = others
            .iter()
            .rev()
            .map(|(from, _, _)| *from)
            .find(|from| self.is_controller(from))
            .map(|from| participant_of(&from))
        else {
            return Ok(false);
        };
        for (from, k, cmd) in others {
            if participant_of(&from) == next {
                self.on_command(k, cmd, from)?;
            }
        }
        Ok(self.controller == Some(next))
    }

    /// Whether the graph names writer `w` as one of the controller node's
    /// (asked again for each writer not yet known to be one).
    pub(super) fn is_controller(&mut self, w: &WriterGid) -> bool {
        if !self.controller_writers.contains(w) {
            self.controller_writers
                .extend(graph::writers_of(&self.ros.node, &self.controller_node));
        }
        self.controller_writers.contains(w)
    }

    /// Counts and warns about a command that is not the controller's; the
    /// first from each participant also publishes `/diagnostics` at once.
    pub(super) fn stranger(&mut self, uav: &str, from: &WriterGid, why: String) {
        self.strangers += 1;
        if self.ignored.len() < 64 && self.ignored.insert(participant_of(from)) {
            self.diagnose_now();
        }
        self.ros.warn(&format!(
            "{uav}/cmd from participant {} ignored: {why} ({} ignored so far)",
            hex(&participant_of(from)),
            self.strangers
        ));
    }

    /// Takes one command for UAV `k`: applied and recorded, or warned about.
    pub(super) fn on_command(
        &mut self,
        k: usize,
        received: MoveCommand,
        from: WriterGid,
    ) -> Result<(), RosError> {
        let (now, stamp_ns) = (self.ros_epoch(), self.stamp_ns());
        let uav = self.fleet.names()[k].clone();
        if let Some(bound) = self.controller
            && bound != participant_of(&from)
        {
            // Kept for this epoch: if the bound controller turns out to be
            // gone, a new one (a restarted ground_control) takes over with
            // the commands it already sent.
            if received.epoch == now && self.others.len() < 64 * self.fleet.names().len() {
                self.others.push((from, k, received.clone()));
            }
            let why = format!(
                "this run is bound to the controller {} (a second {} or a stranger on the domain)",
                hex(&bound),
                self.controller_node
            );
            self.stranger(&uav, &from, why);
            return Ok(());
        }
        if self.controller.is_none() && !self.is_controller(&from) {
            // Kept for this epoch too: a restarted controller's node names
            // can come just after its first commands (`settle` tries again).
            if received.epoch == now && self.others.len() < 64 * self.fleet.names().len() {
                self.others.push((from, k, received.clone()));
            }
            let why = format!(
                "it is not a writer of the node {} on the graph (a stranger on the domain, or a controller under another name: set `controller`)",
                self.controller_node
            );
            self.stranger(&uav, &from, why);
            return Ok(());
        }
        let mut cmd = received.clone();
        cmd.epoch = cmd.epoch.wrapping_sub(self.offset_epochs);
        let warn = match self.fleet.command(k, &cmd) {
            CommandOutcome::Accepted => {
                if self.controller.is_none() {
                    self.controller = Some(participant_of(&from));
                    self.diagnose_now();
                    self.ros.info(&format!(
                        "bound to the controller {} (participant {})",
                        self.controller_node,
                        hex(&participant_of(&from))
                    ));
                }
                if let Some(b) = self.bag.as_mut() {
                    b.write(&self.io.topics[k].cmd.to_string(), &received, stamp_ns)?;
                }
                return Ok(());
            }
            CommandOutcome::Duplicate => format!("second {uav}/cmd for epoch {now} ignored"),
            CommandOutcome::OtherEpoch(e) => format!(
                "{uav}/cmd for epoch {} ignored (now {now})",
                e.wrapping_add(self.offset_epochs)
            ),
            CommandOutcome::Invalid(w) => w,
        };
        self.ros.warn(&warn);
        Ok(())
    }
}
