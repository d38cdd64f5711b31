//! The node's state between messages, and what it does with each input
//! and each tick: readings in, decisions out, the timeout.

use super::*;

/// `stale_after` as set now (at least 1; 3 when unreadable).
pub(super) fn stale_after(node: &ros2_client::Node) -> u32 {
    gc::STALE_AFTER.read(node).filter(|&n| n >= 1).unwrap_or(3)
}

/// The node's state between messages: the decider, the epochs waiting for
/// states, and the running report.
pub(super) struct Control<'a> {
    pub(super) ros: &'a RosNode,
    /// The node's options (`configure` loads the policy from them again).
    pub(super) opts: &'a GroundControlOptions,
    /// The lifecycle state: only an active node runs the policy.
    pub(super) life: lifecycle::Primary,
    /// The lifecycle services.
    pub(super) lifecycle: &'a lifecycle::Services,
    /// The fleet's constants, once they came (`configure` checks them).
    pub(super) constants: Option<FleetConstants>,
    pub(super) cmds: &'a [ros2_client::Publisher<MoveCommand>],
    pub(super) names: Vec<String>,
    pub(super) policy_name: String,
    pub(super) decision_timeout: f64,
    pub(super) decider: Decider,
    /// Epochs with some state in, and when the first one came.
    pub(super) pending: BTreeMap<u32, Instant>,
    pub(super) checked_fleet: bool,
    /// Whether the deferral of a changed run constant was said this run.
    pub(super) deferred_said: bool,
    /// The fleet node's fully qualified name (`fleet`).
    pub(super) fleet_node: String,
    /// The `/fleet/status` writer the node is bound to: the fleet node's
    /// first, or a new one of it once the bound one has gone.
    pub(super) fleet_writer: Option<ros2_client::gid::Gid>,
    /// The newest epoch the bound fleet's status gave.
    pub(super) fleet_epoch: Option<u32>,
    /// The controller the bound fleet last said it takes commands from
    /// (a participant, as its `/diagnostics` writes it).
    pub(super) fleet_controller: Option<String>,
    /// Statuses from writers whose participant had named no node yet,
    /// oldest first, with when each came; tried again every tick.
    pub(super) unnamed: Vec<(FleetStatus, ros2_client::gid::Gid, Instant)>,
    /// Readings from another participant than the bound fleet's, newest
    /// last (at most [`FOREIGN_HELD`]): a restarted fleet's first states
    /// come before its first status, and are the new run's once it binds.
    pub(super) foreign: Vec<(ros2_client::gid::Gid, usize, Option<Time>, Reading)>,
    /// The `/fleet/status` subscription (how many writers it has matched).
    pub(super) status_sub: &'a ros2_client::Subscription<FleetStatus>,
    /// The readings dropped as back in time since the last one that was
    /// not (replayed if they turn out to start a new run).
    pub(super) held_back: Vec<(usize, Option<Time>, Reading)>,
    pub(super) report: GroundControlReport,
    /// Messages stamped ahead of the clock: when each came, its epoch, the
    /// message.
    pub(super) ahead: Vec<(Instant, u32, Ahead)>,
    /// `/diagnostics`.
    pub(super) diagnostics: &'a ros2_client::Publisher<DiagnosticArray>,
    /// When `/diagnostics` was last published, and the counts then.
    pub(super) diagnosed: (Instant, diagnostics::Since),
}

impl<'a> Control<'a> {
    /// The state of a node just started: active if `autostart`, else
    /// unconfigured; nothing heard yet.
    pub(super) fn new(
        ros: &'a RosNode,
        opts: &'a GroundControlOptions,
        endpoints: &'a Endpoints,
        names: Vec<String>,
        policy_name: String,
        decider: Decider,
        fleet_node: String,
    ) -> Self {
        Control {
            ros,
            opts,
            life: if opts.autostart {
                lifecycle::Primary::Active
            } else {
                lifecycle::Primary::Unconfigured
            },
            lifecycle: &endpoints.lifecycle,
            constants: None,
            cmds: &endpoints.cmds,
            names,
            policy_name,
            decision_timeout: opts.decision_timeout,
            decider,
            pending: BTreeMap::new(),
            checked_fleet: false,
            deferred_said: false,
            fleet_node,
            fleet_writer: None,
            fleet_epoch: None,
            unnamed: Vec::new(),
            fleet_controller: None,
            foreign: Vec::new(),
            status_sub: &endpoints.status,
            held_back: Vec::new(),
            report: GroundControlReport::default(),
            ahead: Vec::new(),
            diagnostics: &endpoints.diagnostics,
            diagnosed: (Instant::now(), diagnostics::Since::default()),
        }
    }

    /// Publishes a decision's commands and logs its stale and shortened UAVs.
    pub(super) fn publish(&mut self, d: Decision) {
        for (k, c) in d.commands.into_iter().enumerate() {
            match self.cmds[k].publish(c) {
                Ok(()) => self.report.commands += 1,
                Err(e) => self
                    .ros
                    .warn(&format!("cannot publish {}/cmd: {e:?}", self.names[k])),
            }
        }
        self.report.decisions += 1;
        if let Some((stage, policy, slots)) = &d.switched {
            self.ros.info(&format!(
                "epoch {}: schedule stage {stage} ({policy}) decides, slots [{}]",
                d.epoch,
                slots.join(", ")
            ));
        }
        for w in &d.warnings {
            self.ros.warn(w);
        }
        for &k in &d.stale {
            self.ros.warn(&format!(
                "{} is stale at epoch {} (no good state for {} epochs): hover",
                self.names[k],
                d.epoch,
                stale_after(&self.ros.node)
            ));
        }
        for &k in &d.shortened {
            self.ros.info(&format!(
                "{}'s command for epoch {} shortened at the area's edge",
                self.names[k], d.epoch
            ));
        }
    }

    /// Takes one input; an error stops the node (the fleet does not match).
    pub(super) fn on_input(&mut self, input: Input) -> Result<(), RosError> {
        match input {
            Input::Status(Err(e))
            | Input::Reading(_, Err(e))
            | Input::Users(Err(e))
            | Input::Constants(Err(e)) => {
                self.report.dropped += 1;
                self.ros.warn(&format!("unreadable message dropped: {e}"));
                Ok(())
            }
            Input::Refused(w) => {
                self.report.dropped += 1;
                self.ros.warn(&w);
                Ok(())
            }
            Input::Status(Ok((st, writer))) => self.on_status(&st, writer, true),
            Input::Reading(k, Ok((stamp, reading))) => {
                self.on_reading(k, stamp, reading);
                Ok(())
            }
            Input::Users(Ok((stamp, users))) => {
                self.on_users(stamp, &users);
                Ok(())
            }
            Input::Constants(Ok(c)) => {
                self.constants = Some(c.clone());
                if self.life == lifecycle::Primary::Unconfigured {
                    return Ok(()); // `configure` checks them
                }
                self.check_constants(&c)
            }
            Input::Lifecycle(call) => {
                self.on_call(call);
                Ok(())
            }
            Input::Diagnostics(d, writer) => {
                self.on_fleet_diagnostics(&d, writer);
                Ok(())
            }
            Input::Fleet(writer, input) => {
                if self.of_the_fleet(writer, &input) {
                    self.on_input(*input)
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Decides epoch `e` as the lifecycle state says: the policy when
    /// active, a hover of every UAV when inactive, nothing otherwise.
    pub(super) fn decide(&mut self, e: u32) -> Option<Decision> {
        match self.life {
            lifecycle::Primary::Active => self.decider.decide(e),
            lifecycle::Primary::Inactive => self.decider.hover(e),
            lifecycle::Primary::Unconfigured | lifecycle::Primary::Finalized => None,
        }
    }

    /// Stores an epoch's users and decides the epoch if it was waiting for
    /// them. Refused like a reading: ahead of the clock, or a non-finite
    /// position.
    pub(super) fn on_users(&mut self, stamp: Time, users: &[(f64, f64)]) {
        let Some(e) = self.decider.epoch_of(stamp) else {
            self.refuse("dropped /users: its stamp is not a time");
            return;
        };
        if e > self.latest_epoch() {
            self.hold_ahead(e, Ahead::Users(stamp, users.to_vec()));
            return;
        }
        if !self.decider.set_users(e, users) {
            self.refuse(&format!(
                "dropped /users of epoch {e}: a position is not finite"
            ));
            return;
        }
        if self.pending.contains_key(&e) {
            self.try_decide(e);
        }
    }

    /// Decides epoch `e` if every state it needs is in.
    pub(super) fn try_decide(&mut self, e: u32) {
        if self.decider.ready(e) {
            let t0 = Instant::now();
            if let Some(d) = self.decide(e) {
                self.publish(d);
                let took = t0.elapsed().as_secs_f64();
                self.report.latency_us.push(took * 1e6);
                let period = self.decider.config().epoch_period;
                if took >= period {
                    self.ros.warn(&format!(
                        "deciding epoch {e} took {took:.2} s, not under the epoch period ({period} s): on wall time its commands come after the epoch has ended"
                    ));
                }
            }
            self.pending.retain(|&p, _| p > e);
        }
    }

    /// A reading refused: counted and warned about.
    pub(super) fn refuse(&mut self, why: &str) {
        self.report.dropped += 1;
        self.ros.warn(why);
    }

    /// Forgets the run (time went back: a restarted simulation) and says why.
    pub(super) fn new_run(&mut self, why: &str) {
        self.ros.warn(&format!("{why}: a new run, starting over"));
        self.decider.restart();
        self.apply_run_constants();
        self.pending.clear();
        self.checked_fleet = false;
        self.fleet_epoch = None;
        // The readings held back were the new run's first ones.
        for (k, stamp, reading) in std::mem::take(&mut self.held_back) {
            self.on_reading(k, stamp, reading);
        }
    }

    /// Applies parameters set through the services, takes again the
    /// statuses held for their node names, then decides the newest epoch
    /// that waited past the decision timeout.
    pub(super) fn on_tick(&mut self) -> Result<(), RosError> {
        self.apply_run_constants();
        self.retry_unnamed()?;
        self.release_ahead();
        // The bound fleet gone (its status writer unmatched): the next
        // fleet's first states, which come before its first status, are
        // taken.
        if self.fleet_writer.is_some() && self.status_sub.get_publisher_count(&self.ros.node) == 0 {
            self.fleet_writer = None;
            self.ros
                .info("the fleet's /fleet/status writer has gone: the next fleet binds");
        }
        if self.diagnosed.0.elapsed() >= Duration::from_secs(1) {
            let mut since = self.diagnosed.1;
            let d = self.diagnostics(&mut since);
            self.diagnosed = (Instant::now(), since);
            if let Err(e) = self.diagnostics.publish(d) {
                self.ros
                    .warn(&format!("cannot publish {DIAGNOSTICS}: {e:?}"));
            }
        }
        let node = &self.ros.node;
        self.decider.set_stale_after(stale_after(node));
        let timeout = gc::DECISION_TIMEOUT
            .read(node)
            .unwrap_or(self.decision_timeout);
        let timeout = Duration::from_secs_f64(timeout.max(0.0));
        let due = self
            .pending
            .iter()
            .rev()
            .find(|(_, t)| t.elapsed() >= timeout)
            .map(|(&e, _)| e);
        if let Some(e) = due {
            if let Some(d) = self.decide(e) {
                self.report.timeouts += 1;
                self.ros.warn(&format!(
                    "epoch {e} decided on the timeout, without every UAV's state"
                ));
                self.publish(d);
            }
            self.pending.retain(|&p, _| p > e);
        }
        Ok(())
    }
}
