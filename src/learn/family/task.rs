//! A residual policy's episodes over a family's training days, as the
//! trainer steps them: the RL stage's environment.

use std::sync::Arc;

#[cfg(doc)]
use super::BaseRun;
use super::Day;
use crate::control::planner::Planner;
#[cfg(doc)]
use crate::control::trained::PolicyController;
use crate::control::trained::residual_base;
use crate::control::{Controller, View};
use crate::env::{Env, Move, Residual, Step, shorten_to_area};
use crate::model::Point;
use crate::model::channel::coverage_radius;

/// A residual policy's episodes over a family's training days, as the
/// trainer's workers step them (`learn::rollout`): each episode is one of
/// the days, its base a fresh planner ([`BaseRun::Fresh`]); the state is
/// the scenario's state and the user view, as [`PolicyController`] builds
/// it, and the action the actor's correction of the base's moves. An episode
/// here with actor output `a` moves the UAVs exactly as the policy file
/// with that actor does on that day. The reward is the step's reward less
/// the base's at the same epoch of the same day: the critic then learns
/// what a correction is worth, not what the day is (days differ far more
/// than corrections do), and the best correction is the same.
#[derive(Debug, Clone)]
pub struct FamilyTask {
    days: Arc<[Day]>,
    day: usize,
    residual: Residual,
    env: Env,
    /// The base as it starts each episode.
    fresh: Planner,
    base: Planner,
    base_moves: Vec<Move>,
    radius: f64,
}

impl FamilyTask {
    /// Episodes of `residual` over `days` (at least one), on the first day
    /// until [`FamilyTask::reset`] picks another; `None` when the residual
    /// has no base.
    pub fn new(days: Arc<[Day]>, residual: Residual) -> Option<Self> {
        let fresh = residual_base(&residual)?;
        let day = days.first()?;
        let p = &day.config.params;
        let radius = coverage_radius(p.altitude, p.aperture_deg);
        let env = Env::new(Arc::clone(&day.config));
        let mut task = Self {
            days,
            day: 0,
            residual,
            env,
            base: fresh.clone(),
            fresh,
            base_moves: Vec::new(),
            radius,
        };
        task.reset(0);
        Some(task)
    }

    /// The number of days.
    pub fn days(&self) -> usize {
        self.days.len()
    }

    /// The environment of the current day.
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// Starts an episode of day `day` (modulo the days); returns its first
    /// state.
    pub fn reset(&mut self, day: usize) -> Vec<f64> {
        self.day = day % self.days.len();
        let d = &self.days[self.day];
        self.env = Env::new(Arc::clone(&d.config));
        self.base = self.fresh.clone();
        self.observe()
    }

    /// The base's moves now, and the state: the layout's, then the view.
    fn observe(&mut self) -> Vec<f64> {
        self.base_moves = self.base.act(&View::of(&self.env));
        let mut state = Vec::new();
        let c = self.env.config();
        c.layout
            .encode(self.env.uavs(), self.env.epoch(), &mut state);
        let positions: Vec<Point> = self.env.uavs().iter().map(|u| u.pos).collect();
        Residual::encode_view(
            &self.base_moves,
            &positions,
            self.env.users(),
            self.radius,
            &mut state,
        );
        state
    }

    /// One epoch with the actor's output `a`: the base's moves corrected,
    /// shortened at the edge. The step's observation is the next state, its
    /// reward the step's less the base's.
    pub fn step(&mut self, a: &[f64]) -> Step {
        let p = self.env.params();
        let (d_max, side, beta) = (p.d_max, p.area_side, p.beta);
        let next = self.env.epoch() as usize + 1;
        let moves: Vec<Move> = self
            .residual
            .correct(&self.base_moves, a, d_max)
            .into_iter()
            .zip(self.env.uavs())
            .map(|(m, u)| shorten_to_area(u.pos, m, side))
            .collect();
        let mut step = self.env.step(&moves);
        let n_users = self.env.users().len().max(1) as f64;
        let base = self.days[self.day].base_served.get(next).copied();
        step.reward -= (base.unwrap_or(0) as f64 / n_users).powf(beta);
        step.observation = self.observe();
        step
    }
}
