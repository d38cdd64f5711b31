//! The environment: the UAV status machine stepped on the model, with
//! Gymnasium's reset/step contract (docs/model.md).

pub mod spaces;
pub mod uav;

use std::sync::Arc;

use crate::model::access::AccessModel;
use crate::model::energy::EnergyModel;
use crate::model::users::Crowd;
use crate::model::{Evaluator, Params, Point};

pub use spaces::{
    ActionDecoding, ActionSpace, Block, EdgeRule, Move, Residual, StateLayout, shorten_to_area,
};
pub use uav::{Status, Uav, UavInit, default_names};

/// How far past the area's edge (units) a move may end and still count as
/// inside, clamped onto the edge: absorbs the rounding of cos/sin for a move
/// aimed exactly at the edge (filled choice).
pub const EDGE_TOLERANCE: f64 = 1e-9;

/// Everything an episode starts from: parameters, users, UAVs, state layout.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// Scenario name.
    pub name: String,
    /// Model constants.
    pub params: Params,
    /// The users over the episode.
    pub crowd: Crowd,
    /// The UAVs at epoch 0, UAV 1 first.
    pub uavs: Vec<UavInit>,
    /// The state layout the observation uses.
    pub layout: StateLayout,
}

/// What one step returns (Gymnasium: observation, reward, terminated,
/// truncated, info).
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// S_{t+1}, raw (not normalised).
    pub observation: Vec<f64>,
    /// r_{t+1} = (n_{t+1} / N_u)^β.
    pub reward: f64,
    /// A move left the area: it was cancelled and the episode ends here.
    pub terminated: bool,
    /// The horizon was reached (t + 1 = N_T).
    pub truncated: bool,
    /// n_{t+1}.
    pub served: usize,
    /// Whether the serving set changed in this step (a quit or a joiner's
    /// first serving epoch).
    pub lineup_changed: bool,
}

/// The environment: one episode of a scenario at a time.
#[derive(Debug, Clone)]
pub struct Env {
    config: Arc<EnvConfig>,
    access: AccessModel,
    energy: EnergyModel,
    epoch: u32,
    uavs: Vec<Uav>,
    users: Vec<Point>,
    served: usize,
    done: bool,
    evaluator: Evaluator,
    serving: Vec<Point>,
}

impl Env {
    /// An environment for `config`, already reset to epoch 0.
    pub fn new(config: Arc<EnvConfig>) -> Self {
        let access = AccessModel::new(&config.params);
        let energy = EnergyModel::new(&config.params);
        let mut env = Self {
            config,
            access,
            energy,
            epoch: 0,
            uavs: Vec::new(),
            users: Vec::new(),
            served: 0,
            done: false,
            evaluator: Evaluator::new(),
            serving: Vec::new(),
        };
        env.reset();
        env
    }

    /// Starts a new episode; returns S_0.
    ///
    /// Gymnasium's contract: `reset` gives the first observation, each
    /// `step` the next one, the reward and whether the episode ended.
    ///
    /// ```
    /// use uavreg::env::{Env, Move};
    /// use uavreg::scenario::Scenario;
    ///
    /// let s = Scenario::load("bringup/scenarios/static-n3.toml".as_ref())?;
    /// let mut env = Env::new(s.config.clone());
    /// let s0 = env.reset();
    /// let mut served = Vec::new();
    /// loop {
    ///     let step = env.step(&[Move::HOVER; 3]);
    ///     assert_eq!(step.observation.len(), s0.len());
    ///     served.push(step.served);
    ///     if step.terminated || step.truncated {
    ///         break;
    ///     }
    /// }
    /// assert_eq!(served.len(), 100); // N_T epochs of T = 10 s
    /// # Ok::<(), uavreg::scenario::ScenarioError>(())
    /// ```
    pub fn reset(&mut self) -> Vec<f64> {
        let p = &self.config.params;
        self.epoch = 0;
        self.done = false;
        self.uavs = self
            .config
            .uavs
            .iter()
            .map(|u| Uav::start(u, p.altitude, p.h_min))
            .collect();
        self.config.crowd.positions_at(0, &mut self.users);
        self.served = self.count_served();
        self.observation()
    }

    /// The configuration this environment runs.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The model constants.
    pub fn params(&self) -> &Params {
        &self.config.params
    }

    /// The current epoch t.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// The UAVs at the current epoch.
    pub fn uavs(&self) -> &[Uav] {
        &self.uavs
    }

    /// The users at the current epoch.
    pub fn users(&self) -> &[Point] {
        &self.users
    }

    /// n_t, the served count at the current epoch.
    pub fn served(&self) -> usize {
        self.served
    }

    /// Whether the episode has ended (terminated or truncated).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The access constants (for callers that evaluate placements).
    pub fn access(&self) -> &AccessModel {
        &self.access
    }

    /// S_t, raw.
    pub fn observation(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.config.layout.dim(self.uavs.len()));
        self.config.layout.encode(&self.uavs, self.epoch, &mut v);
        v
    }

    /// The user → UAV association at the current epoch (UAV indices of the
    /// scenario, `None` when unserved).
    pub fn association(&mut self) -> Vec<Option<usize>> {
        let idx: Vec<usize> = (0..self.uavs.len())
            .filter(|&i| self.uavs[i].status == Status::Serving)
            .collect();
        let pos: Vec<Point> = idx.iter().map(|&i| self.uavs[i].pos).collect();
        let mut assoc = Vec::new();
        self.evaluator
            .associate(&self.access, &pos, &self.users, &mut assoc);
        assoc.into_iter().map(|a| a.map(|k| idx[k])).collect()
    }

    fn count_served(&mut self) -> usize {
        self.serving.clear();
        self.serving.extend(
            self.uavs
                .iter()
                .filter(|u| u.status == Status::Serving)
                .map(|u| u.pos),
        );
        self.evaluator
            .served(&self.access, &self.serving, &self.users)
    }

    /// Applies one move per UAV (missing ones hover) and advances one slot, in
    /// docs/model.md's order. Stepping an ended episode changes nothing and returns
    /// its last state with reward 0.
    pub fn step(&mut self, moves: &[Move]) -> Step {
        if self.done {
            return Step {
                observation: self.observation(),
                reward: 0.0,
                terminated: false,
                truncated: true,
                served: self.served,
                lineup_changed: false,
            };
        }
        let p = &self.config.params;
        let mut terminated = false;
        let mut lineup_changed = false;
        for (i, uav) in self.uavs.iter_mut().enumerate() {
            if !uav.status.is_flying() {
                continue; // waiting and quit UAVs ignore their action
            }
            let m = moves.get(i).copied().unwrap_or(Move::HOVER);
            let slot = fly_slot(uav, m, p, &self.energy);
            terminated |= slot.left_area;
            lineup_changed |= slot.lineup_changed;
        }
        // 4. Launch.
        let next = self.epoch + 1;
        for uav in self.uavs.iter_mut() {
            if uav.status == Status::Waiting && uav.launch == Some(next) {
                uav.status = Status::Ascending;
            }
        }
        // 5. Users move.
        self.epoch = next;
        if self.config.crowd.is_dynamic() {
            let config = Arc::clone(&self.config);
            config.crowd.positions_at(next, &mut self.users);
        }
        // 6. Reward from the serving UAVs of epoch t + 1.
        self.served = self.count_served();
        let p = &self.config.params;
        let n_users = self.users.len().max(1) as f64;
        let reward = (self.served as f64 / n_users).powf(p.beta);
        // 7. Truncation.
        let truncated = next >= p.horizon;
        self.done = terminated || truncated;
        Step {
            observation: self.observation(),
            reward,
            terminated,
            truncated,
            served: self.served,
            lineup_changed,
        }
    }
}

/// What one slot did to a flying UAV.
#[derive(Debug, Clone, Copy, Default)]
struct SlotOutcome {
    /// Its move would have left the area (the move is cancelled and the
    /// episode terminates).
    left_area: bool,
    /// It quit or began serving.
    lineup_changed: bool,
}

/// Steps 1–3 of docs/model.md's slot for one flying UAV: it moves (or its
/// move is cancelled at the edge), spends the slot's energy and quits at
/// the threshold, and climbs, serving at H.
fn fly_slot(uav: &mut Uav, m: Move, p: &Params, energy: &EnergyModel) -> SlotOutcome {
    let mut out = SlotOutcome::default();
    // 1. Move, or cancel a move that would leave the area.
    let m = m.sanitized(p.d_max);
    let side = p.area_side;
    let mut flown = 0.0;
    if m.distance > 0.0 {
        let to = uav.pos.moved(m.direction, m.distance);
        let lo = -EDGE_TOLERANCE;
        let hi = side + EDGE_TOLERANCE;
        if to.x < lo || to.x > hi || to.y < lo || to.y > hi {
            out.left_area = true;
        } else {
            uav.pos = Point::new(to.x.clamp(0.0, side), to.y.clamp(0.0, side));
            flown = m.distance;
        }
    }
    // 2. Energy; a serving UAV at or below the threshold quits.
    uav.energy -= energy.slot(flown);
    if uav.status == Status::Serving && uav.energy <= p.e_thre {
        uav.status = Status::Quit;
        out.lineup_changed = true;
    }
    // 3. Climb; reaching H, serve.
    if uav.status == Status::Ascending {
        uav.climbed += 1;
        let alt = p.h_min + f64::from(uav.climbed) * p.climb_per_slot;
        if alt >= p.altitude - 1e-9 {
            uav.altitude = p.altitude;
            uav.status = Status::Serving;
            out.lineup_changed = true;
        } else {
            uav.altitude = alt;
        }
    }
    out
}
