//! What passive reaction and the planner share: the optimum for a set of
//! UAVs matched to them as targets, and the straight flight toward a target.

use super::matching::assign;
use super::optimum::{SearchConfig, static_optimum};
use crate::env::Move;
use crate::model::{AccessModel, Point};

/// The static optimum for UAVs now at `now` over `users`, warm-started at
/// `now`, with slot k of the result the target of UAV k (least total
/// distance).
pub fn matched_optimum(
    access: &AccessModel,
    users: &[Point],
    now: &[Point],
    side: f64,
    search: &SearchConfig,
) -> Vec<Point> {
    let opt = static_optimum(access, users, now.len(), side, search, Some(now));
    let slot = assign(now, &opt.positions);
    slot.iter().map(|&k| opt.positions[k]).collect()
}

/// Straight toward `target`, at most `d_max`; hover when there.
pub fn fly_toward(from: Point, target: Point, d_max: f64) -> Move {
    let d = from.dist(target);
    if d < 1e-12 {
        Move::HOVER
    } else {
        Move {
            direction: (target.y - from.y)
                .atan2(target.x - from.x)
                .rem_euclid(std::f64::consts::TAU),
            distance: d.min(d_max),
        }
    }
}
