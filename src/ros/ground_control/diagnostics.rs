//! ground_control's `/diagnostics` (REP-107): once a second of wall time,
//! one status per UAV and one for the controller.
//!
//! | status | OK | WARN | STALE |
//! |---|---|---|---|
//! | `ground_control: uavK` | states fresh | quit, or battery at E_Thre | no good state for `stale_after` epochs, or none yet |
//! | `ground_control: controller` | the policy decides | the guard has handed the fleet to passive reaction, or an epoch in the last second was decided on the timeout or took an epoch period | no epoch decided yet |

use crate::env::Status;
use crate::ros::msg::{DiagnosticArray, DiagnosticStatus, Header, Level, Time};

use super::Control;
use super::lifecycle::Primary;

/// What the controller's status compares with: the report's counts at the
/// last publication.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Since {
    timeouts: u64,
    decisions: u64,
}

/// The status names: `NODE: component`, NODE the node's fully qualified
/// name without its leading `/` (`team_a/ground_control: uav1`).
fn name(node: &str, component: &str) -> String {
    format!("{node}: {component}")
}

impl Control<'_> {
    /// This second's statuses; `since` is moved to now.
    pub(super) fn diagnostics(&self, since: &mut Since) -> DiagnosticArray {
        let fqn = self.ros.node.fully_qualified_name();
        let node = fqn.trim_start_matches('/');
        let mut status = self.uav_statuses(node);
        status.push(self.controller_status(node, since));
        let r = &self.report;
        *since = Since {
            timeouts: r.timeouts,
            decisions: r.decisions,
        };
        DiagnosticArray {
            header: Header {
                stamp: Time::from_nanos(self.ros.node.time_now().to_nanos()),
                frame_id: String::new(),
            },
            status,
        }
    }

    /// One status per UAV: its readings' freshness and its battery.
    fn uav_statuses(&self, node: &str) -> Vec<DiagnosticStatus> {
        let c = self.decider.config();
        let now = self
            .decider
            .decided()
            .map_or(0, |d| d.saturating_add(1))
            .max(self.pending.keys().next_back().copied().unwrap_or(0));
        let mut status = Vec::with_capacity(self.names.len() + 1);
        for (k, uav) in self.names.iter().enumerate() {
            let h = self.decider.health(k, now);
            let (level, message) = match (h.last_epoch, h.status, h.energy) {
                (None, _, _) => (Level::Stale, "no good state yet".to_string()),
                (_, _, _) if h.stale => (
                    Level::Stale,
                    format!(
                        "no good state for {} epochs: commanded to hover",
                        c.stale_after
                    ),
                ),
                (_, Status::Quit, _) => (Level::Warn, "quit: battery at E_Thre".to_string()),
                (_, _, Some(e)) if e <= c.e_thre => {
                    (Level::Warn, "battery at E_Thre: quitting".to_string())
                }
                _ => (Level::Ok, "states fresh".to_string()),
            };
            let mut s = DiagnosticStatus::new(level, &name(node, uav), uav, &message)
                .value("status", format!("{:?}", h.status).to_lowercase())
                .value(
                    "last good epoch",
                    h.last_epoch.map_or("none".into(), |e| e.to_string()),
                );
            if let Some(e) = h.energy {
                s = s
                    .value("battery E (unit·s)", format!("{e:.1}"))
                    .value("E_Thre (unit·s)", c.e_thre);
            }
            status.push(s);
        }
        status
    }

    /// The controller's status: its lifecycle state, who is in charge, and
    /// how its decisions went since the last report (`since`).
    fn controller_status(&self, node: &str, since: &Since) -> DiagnosticStatus {
        let c = self.decider.config();
        let r = &self.report;
        let guard = self.decider.guard_in_charge();
        let in_charge = match guard {
            Some(true) => "passive reaction (the guard took over)".to_string(),
            _ => self.policy_name.clone(),
        };
        let last_ms = r.latency_us.last().map(|us| us / 1e3);
        let slow =
            last_ms.is_some_and(|ms| ms >= c.epoch_period * 1e3) && r.decisions > since.decisions;
        let (level, message) = if self.life == Primary::Unconfigured {
            (
                Level::Stale,
                "unconfigured: no epoch is answered".to_string(),
            )
        } else if self.life == Primary::Inactive {
            (
                Level::Warn,
                "inactive: every UAV is told to hover".to_string(),
            )
        } else if r.decisions == 0 {
            (Level::Stale, "no epoch decided yet".to_string())
        } else if guard == Some(true) {
            (
                Level::Warn,
                "the guard has handed the fleet to passive reaction".to_string(),
            )
        } else if r.timeouts > since.timeouts {
            (
                Level::Warn,
                format!(
                    "{} epochs decided on the timeout in the last second",
                    r.timeouts - since.timeouts
                ),
            )
        } else if slow {
            (
                Level::Warn,
                "the last decision took an epoch period or longer".to_string(),
            )
        } else {
            (Level::Ok, "the policy decides".to_string())
        };
        DiagnosticStatus::new(level, &name(node, "controller"), "", &message)
            .value("lifecycle state", self.life.state().label)
            .value("in charge", in_charge)
            .value("guard", guard.map_or("off", |_| "on"))
            .value("epochs decided", r.decisions)
            .value(
                "last decided epoch",
                self.decider
                    .decided()
                    .map_or("none".into(), |e| e.to_string()),
            )
            .value(
                "last decision time (ms)",
                last_ms.map_or("none".into(), |ms| format!("{ms:.2}")),
            )
            .value("decided on the timeout", r.timeouts)
            .value("readings dropped", r.dropped)
    }
}
