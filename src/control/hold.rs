//! The hold controller: every UAV hovers in place.

use super::{Controller, View};
use crate::env::Move;

/// Hovers every UAV where it is, whatever happens.
#[derive(Debug, Default, Clone)]
pub struct Hold;

impl Controller for Hold {
    fn name(&self) -> String {
        "hold".into()
    }

    fn act(&mut self, view: &View<'_>) -> Vec<Move> {
        vec![Move::HOVER; view.uavs.len()]
    }
}
