//! fleet_sim's `/diagnostics` (REP-107): once a second of wall time while
//! the run goes, and at once at epoch 0, when a controller binds and when a
//! new participant's commands are first ignored; one status for the fleet
//! and one per UAV, from the model itself.
//!
//! | status | OK | WARN |
//! |---|---|---|
//! | `fleet_sim: fleet` | bound to its controller, every UAV commanded in the last epoch | no controller bound yet, commands missing, or the fleet held for a lost controller |
//! | `fleet_sim: uavK` | waiting, ascending or serving | quit (battery at E_Thre) |

use crate::env::Status;
use crate::ros::msg::{DiagnosticArray, DiagnosticStatus, Header, Level, Time};

use super::Sim;
use crate::ros::rcl::graph::hex;

impl Sim<'_> {
    /// The fleet's statuses now.
    pub(super) fn diagnostics(&self) -> DiagnosticArray {
        let fqn = self.ros.node.fully_qualified_name();
        let node = fqn.trim_start_matches('/');
        let env = self.fleet.env();
        let p = env.params();
        let summary = self.fleet.summary();
        let short = summary
            .commands
            .iter()
            .filter(|&&n| n < self.fleet.names().len())
            .count();
        let last_short = summary
            .commands
            .last()
            .is_some_and(|&n| n < self.fleet.names().len());
        let (level, message) = match (self.controller, self.holding) {
            (_, true) => (
                Level::Warn,
                "holding the fleet: its controller is lost".to_string(),
            ),
            (None, _) => (Level::Warn, "no controller bound yet".to_string()),
            (Some(_), _) if last_short => (
                Level::Warn,
                "commands missing in the last epoch: those UAVs hovered".to_string(),
            ),
            (Some(c), _) => (Level::Ok, format!("bound to controller {}", hex(&c))),
        };
        let mut status = vec![
            DiagnosticStatus::new(level, &format!("{node}: fleet"), "", &message)
                .value("epoch", self.ros_epoch())
                .value(
                    "controller",
                    self.controller.map_or("none".into(), |c| hex(&c)),
                )
                .value("run", if self.ended { "ended" } else { "going" })
                .value("epochs with commands missing", short)
                .value("strangers' commands ignored", self.strangers)
                .value("served users", env.served())
                .value("users", env.users().len()),
        ];
        for (uav, name) in env.uavs().iter().zip(self.fleet.names()) {
            let (level, message) = match uav.status {
                Status::Quit => (Level::Warn, "quit: battery at E_Thre"),
                Status::Waiting => (Level::Ok, "waiting to launch"),
                Status::Ascending => (Level::Ok, "climbing to H"),
                Status::Serving => (Level::Ok, "serving"),
            };
            status.push(
                DiagnosticStatus::new(level, &format!("{node}: {name}"), name, message)
                    .value("status", format!("{:?}", uav.status).to_lowercase())
                    .value("battery E (unit·s)", format!("{:.1}", uav.energy))
                    .value("E_Thre (unit·s)", p.e_thre)
                    .value("x (m)", format!("{:.1}", uav.pos.x * p.unit_m))
                    .value("y (m)", format!("{:.1}", uav.pos.y * p.unit_m))
                    .value("altitude (m)", format!("{:.1}", uav.altitude * p.unit_m)),
            );
        }
        DiagnosticArray {
            header: Header {
                stamp: Time::from_nanos(self.stamp_ns() as i64),
                frame_id: String::new(),
            },
            status,
        }
    }

    /// Publishes the statuses at once, whenever they were last: the
    /// controller bound, or a new participant's commands ignored (a second
    /// controller learns from them that it lost).
    pub(super) fn diagnose_now(&mut self) {
        self.diagnosed = None;
        self.diagnose();
    }

    /// Publishes [`Sim::diagnostics`] when a second has passed since the
    /// last time, or it never was.
    pub(super) fn diagnose(&mut self) {
        if self
            .diagnosed
            .is_some_and(|t| t.elapsed() < std::time::Duration::from_secs(1))
        {
            return;
        }
        self.diagnosed = Some(std::time::Instant::now());
        if let Err(e) = self.io.diagnostics.publish(self.diagnostics()) {
            self.ros.warn(&format!(
                "cannot publish {}: {e:?}",
                crate::ros::rcl::topics::DIAGNOSTICS
            ));
        }
    }
}
