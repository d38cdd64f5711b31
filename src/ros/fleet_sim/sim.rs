//! One episode over DDS: the fleet, its recording and its clock; what
//! an epoch publishes, and what follows its gathering of commands.

use super::*;

/// A DDS participant: the 12-byte prefix of its writers' GIDs (one
/// ground_control writes every `/uavK/cmd` from one participant).
pub(super) type Participant = [u8; 12];

/// One command as it arrived on UAV k's topic, with its writer, or why it
/// could not be read.
pub(super) type Command = (usize, Result<(MoveCommand, WriterGid), ReadError>);

/// Why the run ended, or the error that ended it.
pub(super) type Outcome = Result<String, RosError>;

/// One episode over DDS: the fleet, its recording and its clock.
pub(super) struct Sim<'a> {
    pub(super) ros: &'a RosNode,
    pub(super) io: &'a Endpoints,
    pub(super) fleet: Fleet,
    pub(super) bag: Option<BagWriter>,
    pub(super) opts: &'a FleetSimOptions,
    /// Epochs added to the fleet's on wall time (stamps start at the next
    /// whole epoch); 0 on simulated time.
    pub(super) offset_epochs: u32,
    pub(super) period: f64,
    /// The controller node's fully qualified name (`controller`).
    pub(super) controller_node: String,
    /// Writers the graph has shown to be the controller node's.
    pub(super) controller_writers: HashSet<WriterGid>,
    /// The controller this episode is bound to: the participant of the
    /// controller node whose command was the first one taken.
    pub(super) controller: Option<Participant>,
    /// Commands from other participants ignored so far.
    pub(super) strangers: u64,
    /// The participants whose commands were ignored (the first 64).
    pub(super) ignored: HashSet<Participant>,
    /// Lockstep epochs in a row without a single command since the
    /// controller was bound.
    pub(super) silent: u32,
    /// Holding the fleet for a lost controller (`on_controller_lost` hover).
    pub(super) holding: bool,
    /// The run has ended (the last `/diagnostics` says so).
    pub(super) ended: bool,
    /// Commands for this epoch from participants other than the controller.
    pub(super) others: Vec<(WriterGid, usize, MoveCommand)>,
    /// When the node (its DDS participant) came up.
    pub(super) started: Instant,
    /// The same, in ns since 1970, as its status writer announces it.
    pub(super) started_ns: u128,
    /// When `/diagnostics` was last published.
    pub(super) diagnosed: Option<Instant>,
}

impl Sim<'_> {
    /// The epoch as the wire shows it.
    pub(super) fn ros_epoch(&self) -> u32 {
        self.fleet.epoch() + self.offset_epochs
    }

    pub(super) fn stamp_ns(&self) -> u64 {
        u64::from(self.ros_epoch()) * (self.period * 1e9) as u64
    }

    /// Publishes `/clock`, every UAV's state and the status, and records
    /// them unless `again` (the epoch published once already: held for a
    /// lost controller, or resent while commands are missing). A resend
    /// leaves the altitudes out: `std_msgs/Float64` has no stamp, and one
    /// that came after ground_control's decision would count as the next
    /// epoch's.
    pub(super) fn publish_epoch(&mut self, again: bool, resend: bool) -> Result<(), RosError> {
        let stamp_ns = self.stamp_ns();
        let stamp = Time::from_nanos(stamp_ns as i64);
        let mut m = self.fleet.messages();
        for h in m
            .poses
            .iter_mut()
            .map(|p| &mut p.header)
            .chain(m.batteries.iter_mut().map(|b| &mut b.header))
            .chain([&mut m.status.header, &mut m.users.header])
        {
            h.stamp = stamp;
        }
        m.clock.clock = stamp;
        m.status.epoch = self.ros_epoch();
        let (io, ros) = (self.io, self.ros);
        if let Some(c) = &io.clock {
            let _ = c.publish(m.clock);
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write_qos(&io.clock_name, &m.clock, stamp_ns, true)?;
            }
        }
        for (k, names) in io.topics.iter().enumerate() {
            let uav = &self.fleet.names()[k];
            let warn =
                |what: &str, e: String| ros.warn(&format!("cannot publish {uav}/{what}: {e}"));
            if let Err(e) = io.poses[k].publish(m.poses[k].clone()) {
                warn("pose", format!("{e:?}"));
            }
            if let Err(e) = io.batteries[k].publish(m.batteries[k].clone()) {
                warn("battery", format!("{e:?}"));
            }
            if !resend && let Err(e) = io.altitudes[k].publish(m.altitudes[k]) {
                warn("altitude", format!("{e:?}"));
            }
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write(&names.pose.to_string(), &m.poses[k], stamp_ns)?;
                b.write(&names.battery.to_string(), &m.batteries[k], stamp_ns)?;
                b.write(&names.altitude.to_string(), &m.altitudes[k], stamp_ns)?;
            }
        }
        // The users before the status: a controller that decides on the
        // status has them.
        if let Err(e) = io.users.publish(m.users.clone()) {
            ros.warn(&format!("cannot publish {}: {e:?}", io.users_name));
        }
        if let Some(b) = self.bag.as_mut().filter(|_| !again) {
            b.write(&io.users_name, &m.users, stamp_ns)?;
        }
        if let Err(e) = io.status.publish(m.status.clone()) {
            ros.warn(&format!("cannot publish {}: {e:?}", io.status_name));
        }
        self.diagnose();
        if let Some(b) = self.bag.as_mut().filter(|_| !again) {
            b.write(&io.status_name, &m.status, stamp_ns)?;
        }
        // Drawn once per epoch, after what a controller needs.
        if !resend {
            let markers = self.fleet.markers(m.status.header.clone());
            if let Err(e) = io.markers.publish(markers.clone()) {
                ros.warn(&format!("cannot publish {}: {e:?}", io.markers_name));
            }
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write(&io.markers_name, &markers, stamp_ns)?;
            }
        }
        Ok(())
    }

    /// How long to gather this epoch's commands: lockstep's command timeout
    /// (the parameter, as set now), or up to the next epoch of wall time.
    pub(super) fn gather_time(&self, start: Instant) -> Duration {
        if self.opts.lockstep {
            let ct = fs::COMMAND_TIMEOUT
                .read(&self.ros.node)
                .filter(|&d| d >= 0.0)
                .unwrap_or(self.opts.command_timeout);
            Duration::from_secs_f64(ct)
        } else {
            let next = Duration::from_secs_f64(f64::from(self.fleet.epoch() + 1) * self.period);
            next.saturating_sub(start.elapsed())
        }
    }
}

/// What follows an epoch's gathering.
pub(super) enum Next {
    /// Step the fleet to the next epoch.
    Step,
    /// Hold it at this one (a lost controller, `hover`).
    Wait,
}

impl Sim<'_> {
    /// After an epoch's commands: whether the run steps or holds, given
    /// why the controller is lost (if it is) — a controller that sent
    /// nothing for two whole command timeouts is gone too (killed: DDS
    /// still lists its writers until their lease ends), so the run stops
    /// or holds rather than hovering on timeout after timeout.
    pub(super) fn settle(&mut self, mut lost: Option<String>) -> Result<Next, RosError> {
        let now = self.ros_epoch();
        // Commands held from a writer the graph did not name yet: taken if
        // the controller's after all.
        if self.controller.is_none() && !self.others.is_empty() && self.take_over()? {
            self.ros.info(&format!(
                "epoch {now}: the controller {} is named on the graph now; its commands are taken",
                self.controller_node
            ));
        }
        if self.holding {
            if !self.fleet.any_commanded() {
                return Ok(Next::Wait);
            }
            self.holding = false;
            self.ros.info(&format!(
                "epoch {now}: a controller commands the fleet again; the run goes on"
            ));
        }
        if self.opts.lockstep && self.controller.is_some() && lost.is_none() {
            self.silent = if self.fleet.any_commanded() {
                0
            } else {
                self.silent + 1
            };
            if self.silent >= 2 {
                lost = Some(format!(
                    "epochs {}..{now}: not one command from the controller: it is gone",
                    now - 1
                ));
            }
        }
        match lost {
            Some(why) => self.on_lost(&why),
            None => Ok(Next::Step),
        }
    }

    /// The controller is lost (`why`): stop, or (`hover`) forget its DDS
    /// participant and let a new controller that already commanded this
    /// epoch take over, else hold the fleet.
    pub(super) fn on_lost(&mut self, why: &str) -> Result<Next, RosError> {
        let now = self.ros_epoch();
        if self.opts.on_controller_lost == OnLost::Stop {
            if let Some(b) = self.bag.as_mut() {
                b.checkpoint()?;
            }
            return Err(RosError::Stopped(format!("{why}; stopping")));
        }
        // Gone: forget it now rather than keep it matched until its lease
        // ends (it would cost memory per restart, and traffic to it).
        if let Some(old) = self.controller.take() {
            self.ros.forget_participant(old);
        }
        self.silent = 0;
        if self.take_over()? {
            self.ros.warn(&format!(
                "{why}; the controller {} takes over at epoch {now}",
                self.controller.as_ref().map(|p| hex(p)).unwrap_or_default()
            ));
            return Ok(Next::Step);
        }
        self.ros.warn(&format!(
            "{why}; holding the fleet at epoch {now} (hover) until a controller commands it"
        ));
        if let Some(b) = self.bag.as_mut() {
            b.checkpoint()?;
        }
        self.holding = true;
        Ok(Next::Wait)
    }

    /// Closes the epoch in the recording (whole from here, whatever crash
    /// follows) and steps the fleet.
    pub(super) fn step(&mut self) -> Result<(), RosError> {
        if let Some(b) = self.bag.as_mut() {
            b.checkpoint()?;
        }
        self.others.clear();
        for c in self.fleet.step() {
            self.ros.info(&format!(
                "epoch {}: {} is now {}",
                c.epoch + self.offset_epochs,
                c.uav,
                c.status
            ));
        }
        Ok(())
    }
}
