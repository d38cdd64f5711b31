//! The run's constants: the fleet's checked against the policy's, and the
//! ones set through the parameter services applied between runs.

use super::*;

impl Control<'_> {
    /// The fleet's constants must be the ones the policy and this node work
    /// with: the same epoch, area, altitudes and battery, and a d_max at
    /// least the policy's. Otherwise ground_control stops with one line.
    pub(super) fn check_constants(&mut self, c: &FleetConstants) -> Result<(), RosError> {
        let Some(msg) = self.misfit(c) else {
            return Ok(());
        };
        self.ros.error(&msg);
        self.report.stopped_by = msg.clone();
        Err(RosError::Stopped(msg))
    }

    /// Why the fleet's constants `c` do not fit the policy and this node, if
    /// they do not.
    pub(super) fn misfit(&self, c: &FleetConstants) -> Option<String> {
        let d = self.decider.config();
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
        let mut wrong = Vec::new();
        for (name, fleet, ours) in [
            ("epoch period T (s)", c.epoch_period, d.epoch_period),
            ("metres per unit", c.unit_m, d.unit_m),
            ("area side L", c.area_side, d.area_side),
            ("serving altitude H", c.altitude, d.altitude),
            ("ground altitude h_min", c.h_min, d.h_min),
            ("battery capacity E_cap", c.e_cap, d.battery_capacity),
            ("quit threshold E_Thre", c.e_thre, d.e_thre),
        ] {
            if !fleet.is_finite() || !same(fleet, ours) {
                wrong.push(format!("{name} {fleet} (ours {ours})"));
            }
        }
        let policy_d = self.decider.policy_d_max();
        if !(c.d_max.is_finite() && policy_d <= c.d_max + 1e-12) {
            wrong.push(format!(
                "d_max {} (the policy moves up to {policy_d})",
                c.d_max
            ));
        }
        (!wrong.is_empty()).then(|| {
            format!(
                "{}: the fleet's constants do not fit: {}",
                self.policy_name,
                wrong.join("; ")
            )
        })
    }

    /// Applies `epoch_period` and `battery_capacity` as set through the
    /// parameter services, between runs only: changed in the middle of a
    /// run, the epoch numbers of its stamps or the E of its states would
    /// jump, and the run would be lost (a stranger's one `set_parameters`
    /// ended a run). A value set during a run takes effect when the next run
    /// starts, and says so once.
    pub(super) fn apply_run_constants(&mut self) {
        let node = &self.ros.node;
        let period = gc::EPOCH_PERIOD
            .read(node)
            .filter(|&t| t != self.decider.config().epoch_period);
        let capacity = gc::BATTERY_CAPACITY
            .read(node)
            .filter(|&e| e != self.decider.config().battery_capacity);
        if period.is_none() && capacity.is_none() {
            self.deferred_said = false;
            return;
        }
        if let Some(e) = self.decider.decided() {
            if !self.deferred_said {
                self.deferred_said = true;
                self.ros.warn(&format!(
                    "epoch_period / battery_capacity changed during a run (epoch {e} decided): they take effect when the next run starts"
                ));
            }
            return;
        }
        if let Some(t) = period
            && self.decider.set_epoch_period(t).is_ok()
        {
            self.ros.info(&format!("epoch_period = {t} s"));
        }
        if let Some(e) = capacity
            && self.decider.set_battery_capacity(e).is_ok()
        {
            self.ros.info(&format!("battery_capacity = {e} unit·s"));
        }
        self.deferred_said = false;
    }
}
