//! A trained policy as a controller: S_t → actor → moves.

use super::{Controller, View};
use crate::env::{Move, decode_action, shorten_to_area};
use crate::policy::{EdgeRule, Policy};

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
    /// of side `side` (what `act` does, for callers without a [`View`]).
    pub fn moves_for(
        &self,
        state: &[f64],
        positions: &[crate::model::Point],
        side: f64,
    ) -> Vec<Move> {
        let a = self.policy.actor.act(state);
        let moves = decode_action(&a, self.policy.meta.action.d_max);
        match self.policy.meta.action.edge {
            EdgeRule::Terminate => moves,
            EdgeRule::Shorten => moves
                .iter()
                .zip(positions)
                .map(|(m, p)| shorten_to_area(*p, *m, side))
                .collect(),
        }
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
