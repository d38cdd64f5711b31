//! A policy schedule at run time: which fleet UAV fills each slot of the
//! stage's policy, when to move on to the next stage, and the moves.
//!
//! The slots are filled when a stage starts (docs/model.md, policy
//! schedule): the joiner slot by the UAV that climbs now or waits to launch,
//! the quitter slot by the serving UAV with the least battery, and the
//! others by least total distance from where the UAVs are to where the
//! policy's slots started in training. A stage ends once the change it was
//! trained for has happened (a UAV of its slots quits, its joiner serves);
//! the next one decides from that epoch on. A UAV in no slot hovers.
//!
//! [`Runner`] works on [`Member`]s, what both eval (the environment's UAVs)
//! and ground_control (its readings) can give; [`ScheduleController`] is the
//! eval side.

use super::matching::assign;
use super::trained::PolicyController;
use super::{Controller, View};
use crate::env::{EnvConfig, Move, Status, Uav, UavInit, shorten_to_area};
use crate::model::users::Crowd;
use crate::model::{Params, Point};
use crate::policy::{Policy, Schedule, Stage, Until};

mod seen;
mod slots;

pub use seen::Seen;

/// One fleet UAV as the schedule sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// Horizontal position, units.
    pub pos: Point,
    /// Battery residual, unit·s.
    pub energy: f64,
    /// Altitude, units.
    pub altitude: f64,
    /// Life-cycle status.
    pub status: Status,
}

impl From<&Uav> for Member {
    fn from(u: &Uav) -> Self {
        Self {
            pos: u.pos,
            energy: u.energy,
            altitude: u.altitude,
            status: u.status,
        }
    }
}

/// A stage switch: from this epoch on, stage `stage` (0-based) decides,
/// with fleet UAV `slots[i]` in its slot i.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Switch {
    /// The first epoch the stage decides.
    pub epoch: u32,
    /// The stage, 0-based.
    pub stage: usize,
    /// The fleet index of each slot's UAV.
    pub slots: Vec<usize>,
}

/// Who fills a stage's slots: the mapping rule, or the fleet in order.
#[derive(Debug, Clone)]
enum Rule {
    /// docs/model.md's rule (or the names the schedule gives).
    Schedule,
    /// Slot i is fleet UAV i (a single policy).
    Identity,
}

/// Why a stage's slots cannot be filled from the fleet as it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SlotError(pub String);

/// A schedule being run.
#[derive(Debug, Clone)]
pub struct Runner {
    stages: Vec<Stage>,
    names: Vec<String>,
    rule: Rule,
    /// The stage deciding now, its slots, and which of them had quit when
    /// it started; `None` before the first decision.
    current: Option<(usize, Vec<usize>, Vec<bool>)>,
    switches: Vec<Switch>,
    warnings: Vec<String>,
    /// The last refusal warned about (each is warned once).
    refused: Option<String>,
    state: Vec<f64>,
    /// Per stage, a residual policy's controller (its base planner holds
    /// what it planned); `None` for a plain actor.
    residual: Vec<Option<PolicyController>>,
    /// The users seen now, for a residual stage ([`Runner::see`]).
    users: Vec<Point>,
    /// The model constants a residual stage's base plans with.
    params: Params,
}

impl Runner {
    /// Runs `schedule` on the fleet UAVs `names` (fleet order).
    pub fn new(schedule: &Schedule, names: Vec<String>) -> Self {
        Self::with(schedule.stages.clone(), names, Rule::Schedule)
    }

    /// One policy for the whole run, slot i = fleet UAV i.
    pub fn single(policy: Policy, names: Vec<String>) -> Self {
        let n = policy.meta.scenario.uavs;
        let stage = Stage {
            policy,
            trained_on: Default::default(),
            until: Until::End,
            starts: vec![Point::new(0.0, 0.0); n],
            quitter: None,
            joiner: None,
            slots: None,
        };
        Self::with(vec![stage], names, Rule::Identity)
    }

    fn with(stages: Vec<Stage>, names: Vec<String>, rule: Rule) -> Self {
        let residual = stages
            .iter()
            .map(|s| {
                s.policy
                    .meta
                    .residual
                    .as_ref()
                    .map(|_| PolicyController::new(s.policy.clone()))
            })
            .collect();
        Self {
            residual,
            users: Vec::new(),
            params: Params::default(),
            stages,
            names,
            rule,
            current: None,
            switches: Vec::new(),
            warnings: Vec::new(),
            refused: None,
            state: Vec::new(),
        }
    }

    /// Whether a stage's policy needs the users (a residual policy).
    pub fn needs_users(&self) -> bool {
        self.residual.iter().any(Option::is_some)
    }

    /// What a residual stage sees besides the UAVs: the users now, and the
    /// model constants its base plans with.
    pub fn see(&mut self, users: &[Point], params: &Params) {
        self.users.clear();
        self.users.extend_from_slice(users);
        if &self.params != params {
            self.params = params.clone();
        }
    }

    /// Back to before the first stage (a new run).
    pub fn reset(&mut self) {
        for r in self.residual.iter_mut().flatten() {
            r.reset();
        }
        self.current = None;
        self.switches.clear();
        self.warnings.clear();
        self.refused = None;
    }

    /// The stages.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// The policy deciding now (the first stage's before any decision).
    pub fn policy(&self) -> &Policy {
        let k = self.current.as_ref().map_or(0, |c| c.0);
        &self.stages[k].policy
    }

    /// Every switch so far, the first stage's start first.
    pub fn switches(&self) -> &[Switch] {
        &self.switches
    }

    /// Warnings since the last call (a stage whose slots could not be
    /// filled), to log.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Starts stage `k` at `epoch`, if its slots can be filled.
    fn start(&mut self, k: usize, epoch: u32, members: &[Member]) -> bool {
        match self.fill(&self.stages[k], members) {
            Ok(slots) => {
                let quit = slots
                    .iter()
                    .map(|&i| members[i].status == Status::Quit)
                    .collect();
                self.switches.push(Switch {
                    epoch,
                    stage: k,
                    slots: slots.clone(),
                });
                self.current = Some((k, slots, quit));
                true
            }
            Err(why) => {
                let w = format!("stage {} cannot start: {why}", k + 1);
                if self.refused.as_ref() != Some(&w) {
                    self.warnings.push(format!("epoch {epoch}: {w}"));
                    self.refused = Some(w);
                }
                false
            }
        }
    }

    /// Whether the current stage's change has happened in `members`.
    fn ended(&self, members: &[Member]) -> bool {
        let Some((k, slots, quit_at_start)) = &self.current else {
            return false;
        };
        let stage = &self.stages[*k];
        match stage.until {
            Until::Quit => slots
                .iter()
                .zip(quit_at_start)
                .any(|(&i, &was)| !was && members[i].status == Status::Quit),
            Until::Join => stage
                .joiner
                .is_some_and(|j| members[slots[j]].status == Status::Serving),
            Until::End => false,
        }
    }

    /// The moves for epoch `epoch`, one per fleet UAV: decoded from the
    /// deciding stage's policy, not yet shortened at the area's edge. The
    /// first call starts the first stage; a stage whose change is seen hands
    /// over to the next one that can start at this epoch, and so on while
    /// the stage that starts has seen its change already (a quit and a join
    /// in the same epoch, or a join before the quit it follows).
    pub fn moves(&mut self, epoch: u32, members: &[Member]) -> Vec<Move> {
        if self.current.is_none() {
            self.start(0, epoch, members);
        }
        while self.ended(members) {
            // The first later stage that can start takes over (a join stage
            // cannot once its joiner serves: two changes in one epoch skip
            // it); when none can, the one that runs stays in charge.
            let next = self.current.as_ref().map_or(0, |c| c.0) + 1;
            if !(next..self.stages.len()).any(|k| self.start(k, epoch, members)) {
                break;
            }
        }
        let mut out = vec![Move::HOVER; members.len()];
        let Some((k, slots, _)) = &self.current else {
            return out;
        };
        let (k, slots) = (*k, slots.clone());
        if self.residual[k].is_some() {
            let moves = self.residual_moves(k, epoch, &slots, members);
            for (slot, m) in slots.iter().zip(moves) {
                out[*slot] = m;
            }
            return out;
        }
        let policy = &self.stages[k].policy;
        let layout = policy.meta.scenario.layout;
        layout.encode_with(
            slots.len(),
            |i| {
                let m = &members[slots[i]];
                (m.pos, m.energy, m.altitude)
            },
            epoch,
            &mut self.state,
        );
        let a = policy.actor.act(&self.state);
        let moves = policy
            .meta
            .action
            .decoding
            .decode(&a, policy.meta.action.d_max);
        for (slot, m) in slots.iter().zip(moves) {
            out[*slot] = m;
        }
        out
    }
}

/// A schedule as an eval controller: [`Runner`] on the environment's UAVs,
/// every move shortened at the area's edge.
#[derive(Debug, Clone)]
pub struct ScheduleController {
    runner: Runner,
    label: String,
}

impl ScheduleController {
    /// Runs `schedule` on a fleet of `names`.
    pub fn new(schedule: &Schedule, names: Vec<String>) -> Self {
        Self {
            runner: Runner::new(schedule, names),
            label: format!("schedule:{}", schedule.name),
        }
    }

    /// The runner (its switches, after an episode).
    pub fn runner(&self) -> &Runner {
        &self.runner
    }
}

impl Controller for ScheduleController {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn reset(&mut self) {
        self.runner.reset();
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let members: Vec<Member> = view.uavs.iter().map(Member::from).collect();
        let p = &view.config.params;
        self.runner.see(view.users, p);
        self.runner
            .moves(view.epoch, &members)
            .into_iter()
            .zip(&members)
            .map(|(m, u)| shorten_to_area(u.pos, m.sanitized(p.d_max), p.area_side))
            .collect()
    }
}
