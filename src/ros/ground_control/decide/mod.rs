//! ground_control's epoch logic, free of DDS: it holds each UAV's newest good
//! state, says when an epoch can be decided (docs/ros.md),
//! and turns the policy's moves into one command per UAV. The node
//! (`ground_control/mod.rs`) only feeds it messages and publishes what it
//! returns.
//!
//! - `config.rs`: its settings, in model units, and the epoch of a stamp.
//! - `readings.rs`: a UAV's readings, taken or refused.
//! - `commands.rs`: an epoch's decision.

mod commands;
mod config;
mod readings;

pub use commands::Decision;
pub use config::{DeciderConfig, epoch_of};
use config::{check_battery_capacity, check_epoch_period};
use readings::Held;
pub use readings::{Back, BadReading, Ingest, Reading, UavHealth};

use crate::control::guard::GuardCore;
use crate::control::schedule::Runner;
use crate::control::trained::PolicyController;
use crate::env::Status;
use crate::model::Point;
use crate::policy::{PolicyError, Schedule};

use crate::ros::error::{ArgsError, RosError};

/// ground_control's state between messages.
#[derive(Debug, Clone)]
pub struct Decider {
    config: DeciderConfig,
    runner: Runner,
    held: Vec<Held>,
    /// Each UAV's status from `/fleet/status`, and its epoch.
    lineup: Option<(u32, Vec<Status>)>,
    /// The UAVs whose battery was seen at or below E_Thre (a quit is final).
    quit: Vec<bool>,
    /// The epoch of the first good reading from anyone (staleness counts
    /// from it for a UAV never heard).
    start: Option<u32>,
    /// The newest epoch decided.
    decided: Option<u32>,
    /// The epochs (first, last) of the readings in a row stamped back in
    /// time (see [`Decider::back_in_time`]).
    back: Option<(u32, u32)>,
    /// The newest users heard on `/users` (epoch, units).
    users: Option<(u32, Vec<Point>)>,
    /// Whether "no users heard" was said this run.
    said_no_users: bool,
    /// The runtime guard, when configured.
    guard: Option<GuardCore>,
}

impl Decider {
    /// A decider for a fleet running `controller`; the policy must already
    /// fit the fleet (`uavs.len()` = its UAV count).
    pub fn new(config: DeciderConfig, controller: PolicyController) -> Result<Self, RosError> {
        let policy = controller.policy();
        let n = policy.meta.scenario.uavs;
        if config.uavs.len() != n {
            return Err(PolicyError::new(
                policy.path.display(),
                format!(
                    "the policy drives {n} UAVs but the fleet has {} ({})",
                    config.uavs.len(),
                    config.uavs.join(", ")
                ),
            )
            .into());
        }
        let runner = Runner::single(policy.clone(), config.uavs.clone());
        Self::with_runner(config, runner)
    }

    /// A decider for a fleet running `schedule`; the schedule must already
    /// fit the fleet (checked against its scenario).
    pub fn scheduled(config: DeciderConfig, schedule: &Schedule) -> Result<Self, RosError> {
        let runner = Runner::new(schedule, config.uavs.clone());
        Self::with_runner(config, runner)
    }

    fn with_runner(config: DeciderConfig, runner: Runner) -> Result<Self, RosError> {
        check_epoch_period(config.epoch_period)?;
        check_battery_capacity(config.battery_capacity)?;
        let n = config.uavs.len();
        let guard = config.guard.map(GuardCore::new);
        Ok(Self {
            guard,
            held: vec![Held::default(); n],
            quit: vec![false; n],
            lineup: None,
            config,
            runner,
            start: None,
            decided: None,
            back: None,
            users: None,
            said_no_users: false,
        })
    }

    /// Takes `/fleet/status`'s lineup for `epoch` (`uav_status`, fleet
    /// order); it drives a schedule's stage switches when it is there. A
    /// lineup of another length or with an unknown status is ignored.
    pub fn set_lineup(&mut self, epoch: u32, status: &[u8]) {
        let parsed: Option<Vec<Status>> = status.iter().map(|&s| Status::from_code(s)).collect();
        if let Some(st) = parsed.filter(|st| st.len() == self.config.uavs.len()) {
            self.lineup = Some((epoch, st));
        }
    }

    /// UAV `i`'s status at `epoch`: the lineup's for that epoch when it came,
    /// else read from its state (a battery at or below E_Thre has quit, a
    /// UAV at H serves, one above the ground climbs, else it waits).
    fn status(&self, i: usize, epoch: u32) -> Status {
        if let Some((e, st)) = &self.lineup
            && *e == epoch
        {
            return st[i];
        }
        let c = &self.config;
        let alt = self.held[i].altitude.map_or(c.altitude, |a| a.1);
        if self.quit[i] {
            Status::Quit
        } else if alt >= c.altitude - 1e-9 {
            Status::Serving
        } else if alt > c.h_min + 1e-9 {
            Status::Ascending
        } else {
            Status::Waiting
        }
    }

    /// What ground_control knows of UAV `uav` at `epoch` (for
    /// `/diagnostics`): stale or not, its newest good reading's epoch, its
    /// battery and its status.
    pub fn health(&self, uav: usize, epoch: u32) -> UavHealth {
        let held = &self.held[uav];
        UavHealth {
            stale: self.is_stale(uav, epoch),
            last_epoch: held.newest_epoch(),
            energy: held.energy.map(|e| e.1),
            status: self.status(uav, epoch),
        }
    }

    /// Whether the runtime guard has handed the fleet to passive reaction
    /// (`None`: no guard).
    pub fn guard_in_charge(&self) -> Option<bool> {
        self.guard.as_ref().map(GuardCore::passive_in_charge)
    }

    /// The settings.
    pub fn config(&self) -> &DeciderConfig {
        &self.config
    }

    /// Changes the epoch period, E_cap or stale_after at run time (the
    /// parameter services); invalid values are refused with the reason.
    pub fn set_epoch_period(&mut self, t: f64) -> Result<(), ArgsError> {
        check_epoch_period(t)?;
        self.config.epoch_period = t;
        Ok(())
    }

    /// See [`Decider::set_epoch_period`].
    pub fn set_stale_after(&mut self, n: u32) {
        self.config.stale_after = n;
    }

    /// See [`Decider::set_epoch_period`].
    pub fn set_battery_capacity(&mut self, e: f64) -> Result<(), ArgsError> {
        check_battery_capacity(e)?;
        self.config.battery_capacity = e;
        Ok(())
    }

    /// Forgets every state and decision (time went backwards: a new run).
    pub fn restart(&mut self) {
        self.held.iter_mut().for_each(|h| *h = Held::default());
        self.quit.iter_mut().for_each(|q| *q = false);
        self.lineup = None;
        self.runner.reset();
        self.start = None;
        self.decided = None;
        self.back = None;
        self.users = None;
        self.said_no_users = false;
        if let Some(g) = self.guard.as_mut() {
            g.reset();
        }
    }

    /// The longest move the policy (any stage's) commands, units.
    pub fn policy_d_max(&self) -> f64 {
        self.runner
            .stages()
            .iter()
            .map(|s| s.policy.meta.action.d_max)
            .fold(0.0, f64::max)
    }

    /// Whether the policy reads the users (a residual policy): its epochs
    /// wait for `/users` too.
    pub fn needs_users(&self) -> bool {
        self.runner.needs_users() || self.guard.is_some()
    }

    /// Whether UAV `uav` is stale at `epoch`: no good state for
    /// `stale_after` epochs (counted from the first reading of the run for
    /// a UAV never heard).
    pub fn is_stale(&self, uav: usize, epoch: u32) -> bool {
        let last = self.held[uav].newest_epoch().or(self.start);
        match last {
            Some(l) => epoch.saturating_sub(l) >= self.config.stale_after.max(1),
            None => true,
        }
    }

    /// Whether `epoch` can be decided now: not decided yet, and every UAV
    /// that is not stale holds pose, battery and altitude stamped in it.
    pub fn ready(&self, epoch: u32) -> bool {
        if self.decided.is_some_and(|d| d >= epoch) {
            return false;
        }
        // A policy that reads the users reads the statuses too (a UAV that
        // launched this epoch is still at the ground altitude, and only
        // /fleet/status says it climbs): it waits for both of the epoch.
        if self.needs_users()
            && (self.users.as_ref().is_none_or(|(e, _)| *e != epoch)
                || self.lineup.as_ref().is_none_or(|(e, _)| *e != epoch))
        {
            return false;
        }
        let mut any = false;
        for (i, h) in self.held.iter().enumerate() {
            if self.is_stale(i, epoch) {
                continue;
            }
            if !h.complete_in(epoch) {
                return false;
            }
            any = true;
        }
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_of_stamps() {
        assert_eq!(epoch_of(0.0, 10.0), 0);
        assert_eq!(epoch_of(9.999_999_99, 10.0), 1); // within 1e-6 of the boundary
        assert_eq!(epoch_of(9.9, 10.0), 0);
        assert_eq!(epoch_of(20.0, 10.0), 2);
        assert_eq!(epoch_of(f64::NAN, 10.0), 0);
    }
}
