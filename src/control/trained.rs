//! A trained policy as a controller: S_t → actor → moves. A residual
//! policy (docs/model.md, "Residual policies") runs its base, the observed
//! planner, and the actor corrects the base's moves from the state and a
//! view of the users.

use super::optimum::SearchConfig;
use super::planner::Planner;
use super::{Controller, View};
use crate::env::{ActionSpace, EdgeRule, Move, Residual, shorten_to_area};
use crate::model::Point;
use crate::model::channel::coverage_radius;
use crate::policy::Policy;

/// The base planner of `residual`, fresh: observed, and forecasting by the
/// residual's motion when its base is a forecast; `None` when the base is
/// not one.
pub fn residual_base(residual: &Residual) -> Option<Planner> {
    let planner = Planner::new(residual.lead()?, SearchConfig::default());
    Some(if residual.forecasts() {
        planner.forecasting(residual.motion.clone())
    } else {
        planner.observed()
    })
}

/// Runs a trained actor (nalgebra forward pass, no libtorch).
#[derive(Debug, Clone)]
pub struct PolicyController {
    policy: Policy,
    label: String,
    /// A residual policy's base planner.
    base: Option<Planner>,
    /// Whether `reset` keeps the base's targets (a trainer replaying one
    /// day many times; see [`PolicyController::with_warm_base`]).
    keep_base: bool,
    state: Vec<f64>,
}

impl PolicyController {
    /// Wraps a loaded policy.
    pub fn new(policy: Policy) -> Self {
        let label = format!("policy:{}", policy.meta.name);
        let base = policy.meta.residual.as_ref().and_then(residual_base);
        Self {
            policy,
            label,
            base,
            keep_base: false,
            state: Vec::new(),
        }
    }

    /// The same controller with `base` as its residual base, kept across
    /// resets: a planner that has already run this day holds the day's
    /// targets, so replaying the day skips their search. Only a trainer
    /// that replays one day uses it.
    pub fn with_warm_base(mut self, base: Planner) -> Self {
        if self.base.is_some() {
            self.base = Some(base);
            self.keep_base = true;
        }
        self
    }

    /// The policy it runs.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    /// The moves for a raw state `state` of UAVs at `positions` in a square
    /// of side `side` (what `act` does, for callers without a [`View`]):
    /// the actor's output through the policy's decoding, every move
    /// shortened at the edge (docs/model.md: evaluation shortens for every
    /// controller; the policy file's edge rule is the one it trained with).
    pub fn moves_for(&self, state: &[f64], positions: &[Point], side: f64) -> Vec<Move> {
        let a = self.policy.actor.act(state);
        let space = ActionSpace {
            edge: EdgeRule::Shorten,
            ..self.policy.meta.action.space()
        };
        space.moves(&a, positions, side)
    }

    /// A residual policy's moves at `view`: the base's, corrected by the
    /// actor, shortened at the edge.
    fn residual_moves(&mut self, view: &View<'_>, residual: &Residual) -> Vec<Move> {
        let Some(base) = self.base.as_mut() else {
            return vec![Move::HOVER; view.uavs.len()];
        };
        let base_moves = base.act(view);
        let p = &view.config.params;
        let positions: Vec<Point> = view.uavs.iter().map(|u| u.pos).collect();
        self.state.clear();
        view.config
            .layout
            .encode(view.uavs, view.epoch, &mut self.state);
        Residual::encode_view(
            &base_moves,
            &positions,
            view.users,
            coverage_radius(p.altitude, p.aperture_deg),
            &mut self.state,
        );
        let a = self.policy.actor.act(&self.state);
        let d_max = self.policy.meta.action.d_max;
        residual
            .correct(&base_moves, &a, d_max)
            .into_iter()
            .zip(&positions)
            .map(|(m, q)| shorten_to_area(*q, m, p.area_side))
            .collect()
    }
}

impl Controller for PolicyController {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn reset(&mut self) {
        if !self.keep_base
            && let Some(b) = self.base.as_mut()
        {
            b.reset();
        }
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        if let Some(r) = self.policy.meta.residual.clone() {
            return self.residual_moves(view, &r);
        }
        let positions: Vec<_> = view.uavs.iter().map(|u| u.pos).collect();
        self.moves_for(
            &view.observation(),
            &positions,
            view.config.params.area_side,
        )
    }
}
