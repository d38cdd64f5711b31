//! A trained policy as a controller: S_t → actor → moves.

use super::{Controller, View};
use crate::env::{ActionSpace, EdgeRule, Move};
use crate::model::Point;
use crate::policy::Policy;

/// Runs a trained actor (nalgebra forward pass, no libtorch).
#[derive(Debug, Clone)]
pub struct PolicyController {
    policy: Policy,
    label: String,
}

impl PolicyController {
    /// Wraps a loaded policy.
    pub fn new(policy: Policy) -> Self {
        let label = format!("policy:{}", policy.meta.name);
        Self { policy, label }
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
}

impl Controller for PolicyController {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        let positions: Vec<_> = view.uavs.iter().map(|u| u.pos).collect();
        self.moves_for(
            &view.observation(),
            &positions,
            view.config.params.area_side,
        )
    }
}
