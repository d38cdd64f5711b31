//! fleet_sim's epoch logic, free of DDS: the scenario's fleet and users
//! stepped by the model, the messages each epoch publishes, and the commands
//! collected for the next step (docs/ros.md).

use std::sync::Arc;

use serde::Serialize;

use crate::env::{Env, EnvConfig, Move, Status};
use crate::measure::episode_score;
use crate::model::Point as ModelPoint;
use crate::model::channel::coverage_radius;

use super::markers::{Scene, UavView};

use crate::ros::msg::{
    BatteryState, Clock, FleetStatus, Float64, Header, MarkerArray, MoveCommand, Point, Pose,
    PoseArray, PoseStamped, Quaternion, Time,
};
use crate::ros::rcl::topics::default_names;

/// Everything fleet_sim publishes for one epoch, in publishing order.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochMessages {
    /// The epoch.
    pub epoch: u32,
    /// `/clock` (published when on simulated time).
    pub clock: Clock,
    /// Per UAV: `/uavK/pose`.
    pub poses: Vec<PoseStamped>,
    /// Per UAV: `/uavK/battery`.
    pub batteries: Vec<BatteryState>,
    /// Per UAV: `/uavK/altitude`.
    pub altitudes: Vec<Float64>,
    /// `/fleet/status`.
    pub status: FleetStatus,
    /// `/users`: the users of the epoch, metres.
    pub users: PoseArray,
}

/// What became of a received command.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandOutcome {
    /// Kept for the coming step.
    Accepted,
    /// A second command for the same UAV and epoch; the first one stands.
    Duplicate,
    /// For another epoch; ignored (docs/ros.md).
    OtherEpoch(u32),
    /// Not a usable move (NaN, negative, beyond d_max): the warning to log;
    /// the UAV hovers unless a good command follows.
    Invalid(String),
}

/// One lineup change of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LineupChange {
    /// The epoch the new status holds from.
    pub epoch: u32,
    /// The UAV's name.
    pub uav: String,
    /// Its new status ("quit" or "serving").
    pub status: String,
}

/// The record of a fleet_sim run: what headless.sh prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Served users per epoch, epoch 0 first.
    pub served: Vec<usize>,
    /// SC = Σ_{t=1}^{N_T} n_t^β.
    pub score: f64,
    /// Lineup changes, in order.
    pub changes: Vec<LineupChange>,
    /// Per epoch stepped: how many UAVs had a command for it.
    pub commands: Vec<usize>,
    /// UAV positions (units) per epoch, epoch 0 first.
    pub positions: Vec<Vec<[f64; 2]>>,
}

/// The fleet and users of one scenario, one epoch at a time.
#[derive(Debug, Clone)]
pub struct Fleet {
    env: Env,
    names: Vec<String>,
    pending: Vec<Option<Move>>,
    summary: RunSummary,
}

impl Fleet {
    /// The fleet of `config` at epoch 0; UAVs are named `uav1..uavN`.
    pub fn new(config: Arc<EnvConfig>) -> Self {
        let env = Env::new(config);
        let names = default_names(env.uavs().len());
        let summary = RunSummary {
            scenario: env.config().name.clone(),
            served: vec![env.served()],
            score: 0.0,
            changes: Vec::new(),
            commands: Vec::new(),
            positions: vec![env.uavs().iter().map(|u| [u.pos.x, u.pos.y]).collect()],
        };
        Self {
            pending: vec![None; names.len()],
            env,
            names,
            summary,
        }
    }

    /// The UAV names, UAV 1 first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The environment (read only).
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// The current epoch.
    pub fn epoch(&self) -> u32 {
        self.env.epoch()
    }

    /// Whether the episode is over (N_T reached or a move left the area).
    pub fn is_done(&self) -> bool {
        self.env.is_done()
    }

    /// The current epoch's messages.
    pub fn messages(&self) -> EpochMessages {
        let p = self.env.params();
        let t = self.env.epoch();
        let stamp = Time::from_secs(f64::from(t) * p.slot_s);
        let header = || Header::map(stamp);
        let uavs = self.env.uavs();
        let poses = uavs
            .iter()
            .map(|u| PoseStamped {
                header: header(),
                pose: Pose {
                    position: Point {
                        x: u.pos.x * p.unit_m,
                        y: u.pos.y * p.unit_m,
                        z: u.altitude * p.unit_m,
                    },
                    orientation: Quaternion::IDENTITY,
                },
            })
            .collect();
        let batteries = uavs
            .iter()
            .map(|u| {
                let status = if u.status.is_flying() {
                    BatteryState::STATUS_DISCHARGING
                } else {
                    BatteryState::STATUS_NOT_CHARGING
                };
                let pct = (u.energy / p.e_cap).clamp(0.0, 1.0) as f32;
                BatteryState::with_percentage(header(), pct, status)
            })
            .collect();
        let altitudes = uavs
            .iter()
            .map(|u| Float64 {
                data: u.altitude * p.unit_m,
            })
            .collect();
        let total = self.env.users().len();
        let served = self.env.served();
        let users = PoseArray {
            header: header(),
            poses: self
                .env
                .users()
                .iter()
                .map(|u| Pose {
                    position: Point {
                        x: u.x * p.unit_m,
                        y: u.y * p.unit_m,
                        z: 0.0,
                    },
                    orientation: Quaternion::IDENTITY,
                })
                .collect(),
        };
        EpochMessages {
            users,
            epoch: t,
            clock: Clock { clock: stamp },
            poses,
            batteries,
            altitudes,
            status: FleetStatus {
                header: header(),
                epoch: t,
                served_users: served as u32,
                total_users: total as u32,
                score: if total > 0 {
                    (served as f64 / total as f64).powf(p.beta)
                } else {
                    0.0
                },
                uav_names: self.names.clone(),
                uav_status: uavs.iter().map(|u| u.status as u8).collect(),
            },
        }
    }

    /// Takes UAV `uav`'s command (metres, radians).
    pub fn command(&mut self, uav: usize, cmd: &MoveCommand) -> CommandOutcome {
        let t = self.env.epoch();
        if cmd.epoch != t {
            return CommandOutcome::OtherEpoch(cmd.epoch);
        }
        let Some(slot) = self.pending.get_mut(uav) else {
            return CommandOutcome::Invalid(format!("no UAV #{uav}"));
        };
        if slot.is_some() {
            return CommandOutcome::Duplicate;
        }
        let p = self.env.params();
        let name = &self.names[uav];
        let d_max_m = p.d_max * p.unit_m;
        if !cmd.direction.is_finite() || !cmd.distance.is_finite() {
            return CommandOutcome::Invalid(format!(
                "{name}/cmd for epoch {t}: direction {} / distance {} is not finite; hovering",
                cmd.direction, cmd.distance
            ));
        }
        if cmd.distance < 0.0 || cmd.distance > d_max_m * (1.0 + 1e-9) {
            return CommandOutcome::Invalid(format!(
                "{name}/cmd for epoch {t}: distance {} m is not in [0, {d_max_m}]; hovering",
                cmd.distance
            ));
        }
        *slot = Some(Move {
            direction: cmd.direction,
            distance: (cmd.distance / p.unit_m).min(p.d_max),
        });
        CommandOutcome::Accepted
    }

    /// Whether some UAV has its command for the current epoch.
    pub fn any_commanded(&self) -> bool {
        self.pending.iter().any(Option::is_some)
    }

    /// Whether every UAV has its command for the current epoch.
    pub fn all_commanded(&self) -> bool {
        self.pending.iter().all(Option::is_some)
    }

    /// Applies the commands held (a UAV without one hovers) and advances one
    /// epoch; returns the lineup changes it brought.
    pub fn step(&mut self) -> Vec<LineupChange> {
        let before: Vec<Status> = self.env.uavs().iter().map(|u| u.status).collect();
        let moves: Vec<Move> = self
            .pending
            .iter()
            .map(|m| m.unwrap_or(Move::HOVER))
            .collect();
        self.summary
            .commands
            .push(self.pending.iter().filter(|m| m.is_some()).count());
        self.pending.iter_mut().for_each(|m| *m = None);
        let step = self.env.step(&moves);
        self.summary.served.push(step.served);
        let t = self.env.epoch();
        let mut changes = Vec::new();
        for (i, (u, b)) in self.env.uavs().iter().zip(before).enumerate() {
            let changed = matches!(
                (b, u.status),
                (Status::Serving, Status::Quit) | (Status::Ascending, Status::Serving)
            );
            if changed {
                changes.push(LineupChange {
                    epoch: t,
                    uav: self.names[i].clone(),
                    status: u.status.name().to_string(),
                });
            }
        }
        self.summary.changes.extend(changes.iter().cloned());
        self.summary
            .positions
            .push(self.env.uavs().iter().map(|u| [u.pos.x, u.pos.y]).collect());
        let p = self.env.params();
        self.summary.score = episode_score(&self.summary.served, p.beta, p.horizon);
        changes
    }

    /// The run so far.
    pub fn summary(&self) -> &RunSummary {
        &self.summary
    }

    /// The epoch's `/fleet/markers` (docs/ros.md), every marker stamped
    /// `header`.
    pub fn markers(&mut self, header: Header) -> MarkerArray {
        let association = self.env.association();
        let p = self.env.params();
        let tracks: Vec<Vec<ModelPoint>> = (0..self.names.len())
            .map(|k| {
                self.summary
                    .positions
                    .iter()
                    .map(|e| ModelPoint::new(e[k][0], e[k][1]))
                    .collect()
            })
            .collect();
        let uavs = self
            .env
            .uavs()
            .iter()
            .zip(&self.names)
            .zip(&tracks)
            .map(|((u, name), track)| UavView {
                name,
                pos: u.pos,
                altitude: u.altitude,
                status: u.status,
                track,
            })
            .collect();
        Scene {
            header,
            unit_m: p.unit_m,
            coverage: coverage_radius(p.altitude, p.aperture_deg),
            uavs,
            users: self.env.users(),
            association: &association,
        }
        .markers()
    }
}
