//! The served count under moves of one UAV at a time, kept up to date
//! instead of recomputed: the hot loop of the static-optimum search, which
//! proposes one UAV's move, scores it, and keeps or undoes it.
//!
//! A move changes only the rows of the users that the moved UAV covers
//! before or after it, so only those are recomputed, from the links' gains
//! kept per user and UAV. The count is always the one
//! [`Evaluator::served`](super::Evaluator::served) gives for the same
//! positions, bit for bit: the same rows, built by the same function, and
//! the same greedy pass in the same order.

use super::access::{AccessModel, Candidate, candidate_row, greedy_order, greedy_pass};
use super::geometry::Point;

/// The served count of a placement, and of one UAV's move from it.
///
/// ```
/// use uavreg::model::{AccessModel, Evaluator, MoveEvaluator, Params, Point};
///
/// let model = AccessModel::new(&Params::default());
/// let users = [Point::new(2.0, 2.0), Point::new(2.3, 1.8), Point::new(8.0, 8.0)];
/// let uavs = [Point::new(2.1, 2.0), Point::new(5.0, 5.0)];
/// let mut moves = MoveEvaluator::new(&model, &uavs, &users);
/// assert_eq!(moves.served(), 2);
/// // UAV 2 over the third user: 3 served, as a fresh count says.
/// assert_eq!(moves.propose(&model, &users, 1, Point::new(8.0, 8.1)), 3);
/// let fresh = Evaluator::new().served(&model, moves.positions(), &users);
/// assert_eq!(fresh, 3);
/// // Undone: back to the placement before it.
/// moves.reject();
/// assert_eq!((moves.served(), moves.positions()), (2, &uavs[..]));
/// ```
#[derive(Debug, Clone)]
pub struct MoveEvaluator {
    /// Row width: the number of UAVs (at least 1).
    width: usize,
    uavs: Vec<Point>,
    /// Per user and UAV, the link gain where the UAV covers the user.
    gains: Vec<f64>,
    /// Per user, bit j set when UAV j covers it.
    covered: Vec<u16>,
    /// Per user, its candidates in decreasing SINR (`n_cands` of `width`).
    cands: Vec<Candidate>,
    n_cands: Vec<u8>,
    /// Per UAV, the RBs its first-choice users need.
    demand: Vec<u32>,
    /// Covered users whose first choice can serve them.
    servable: usize,
    /// Covered users in the greedy pass's order.
    order: Vec<(f64, u32)>,
    /// The order before the last move (swapped back on undo).
    spare: Vec<(f64, u32)>,
    /// The touched users' new keys (scratch of [`Self::reorder`]).
    fresh: Vec<(f64, u32)>,
    remaining: Vec<u32>,
    served: usize,
    /// Per user, the move that last touched its row.
    stamp: Vec<u32>,
    generation: u32,
    undo: Undo,
}

/// What the last [`MoveEvaluator::propose`] changed.
#[derive(Debug, Clone, Default)]
struct Undo {
    pending: bool,
    uav: usize,
    from: Point,
    /// Each touched user with its gain from the moved UAV, its covering
    /// bits and its row's length before the move.
    users: Vec<(u32, f64, u16, u8)>,
    /// Their rows before the move, `width` each.
    rows: Vec<Candidate>,
    demand: Vec<u32>,
    servable: usize,
    served: usize,
    swapped: bool,
}

impl MoveEvaluator {
    /// The placement `uavs` (at most 16) over `users`, counted afresh.
    pub fn new(model: &AccessModel, uavs: &[Point], users: &[Point]) -> Self {
        assert!(uavs.len() <= super::access::MAX_UAVS, "at most 16 UAVs");
        let width = uavs.len().max(1);
        let mut me = Self {
            width,
            uavs: uavs.to_vec(),
            gains: vec![0.0; users.len() * width],
            covered: vec![0; users.len()],
            cands: vec![Candidate::default(); users.len() * width],
            n_cands: vec![0; users.len()],
            demand: vec![0; uavs.len()],
            servable: 0,
            order: Vec::with_capacity(users.len()),
            spare: Vec::with_capacity(users.len()),
            fresh: Vec::with_capacity(users.len()),
            remaining: vec![0; uavs.len()],
            served: 0,
            stamp: vec![0; users.len()],
            generation: 0,
            undo: Undo::default(),
        };
        let radio = &model.radio;
        for (u, user) in users.iter().enumerate() {
            for (j, uav) in uavs.iter().enumerate() {
                let d2 = user.dist2(*uav);
                if d2 <= radio.radius2 {
                    me.gains[u * width + j] = radio.gain(d2);
                    me.covered[u] |= 1 << j;
                }
            }
            me.rebuild_row(model, u);
            me.count_first(u, true);
            if me.n_cands[u] > 0 {
                me.order.push((me.cands[u * width].sinr, u as u32));
            }
        }
        me.order.sort_unstable_by(greedy_order);
        me.served = me.count(model);
        me
    }

    /// The served count of the current placement.
    pub fn served(&self) -> usize {
        self.served
    }

    /// The current placement.
    pub fn positions(&self) -> &[Point] {
        &self.uavs
    }

    /// Moves UAV `i` to `to` and returns the new served count. The move
    /// stands unless [`reject`](Self::reject) undoes it before the next
    /// proposal. `users` must be the users it was made with.
    pub fn propose(&mut self, model: &AccessModel, users: &[Point], i: usize, to: Point) -> usize {
        let width = self.width;
        let radio = &model.radio;
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let undo = &mut self.undo;
        undo.pending = true;
        undo.uav = i;
        undo.from = self.uavs[i];
        undo.users.clear();
        undo.rows.clear();
        undo.demand.clone_from(&self.demand);
        undo.servable = self.servable;
        undo.served = self.served;
        undo.swapped = false;
        self.uavs[i] = to;
        let bit = 1u16 << i;
        let mut touched = 0usize;
        for (u, user) in users.iter().enumerate() {
            let d2 = user.dist2(to);
            let now = d2 <= radio.radius2;
            let before = self.covered[u] & bit != 0;
            if !now && !before {
                continue;
            }
            touched += 1;
            let g = &mut self.gains[u * width + i];
            self.undo
                .users
                .push((u as u32, *g, self.covered[u], self.n_cands[u]));
            self.undo
                .rows
                .extend_from_slice(&self.cands[u * width..(u + 1) * width]);
            if now {
                *g = radio.gain(d2);
                self.covered[u] |= bit;
            } else {
                *g = 0.0;
                self.covered[u] &= !bit;
            }
            self.count_first(u, false);
            self.rebuild_row(model, u);
            self.count_first(u, true);
            self.stamp[u] = self.generation;
        }
        if touched > 0 {
            self.reorder();
        }
        self.served = self.count(model);
        self.served
    }

    /// Undoes the last [`propose`](Self::propose) (nothing when it was
    /// already undone).
    pub fn reject(&mut self) {
        if !std::mem::take(&mut self.undo.pending) {
            return;
        }
        let width = self.width;
        let undo = &mut self.undo;
        self.uavs[undo.uav] = undo.from;
        for (k, &(u, gain, covered, n)) in undo.users.iter().enumerate() {
            let u = u as usize;
            self.gains[u * width + undo.uav] = gain;
            self.covered[u] = covered;
            self.n_cands[u] = n;
            self.cands[u * width..(u + 1) * width]
                .copy_from_slice(&undo.rows[k * width..(k + 1) * width]);
        }
        std::mem::swap(&mut self.demand, &mut undo.demand);
        self.servable = undo.servable;
        self.served = undo.served;
        if undo.swapped {
            std::mem::swap(&mut self.order, &mut self.spare);
        }
    }

    /// Rebuilds user `u`'s row from its gains.
    fn rebuild_row(&mut self, model: &AccessModel, u: usize) {
        let width = self.width;
        let mut gains = [0.0; super::access::MAX_UAVS];
        let mut covering = [0u16; super::access::MAX_UAVS];
        let mut n = 0;
        let mut bits = self.covered[u];
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            gains[n] = self.gains[u * width + j];
            covering[n] = j as u16;
            n += 1;
            bits &= bits - 1;
        }
        candidate_row(
            model,
            &gains[..n],
            &covering[..n],
            &mut self.cands[u * width..u * width + n],
        );
        self.n_cands[u] = n as u8;
    }

    /// Adds (or removes) user `u`'s first choice to the demand and the
    /// servable count.
    fn count_first(&mut self, u: usize, add: bool) {
        if self.n_cands[u] == 0 {
            return;
        }
        let first = self.cands[u * self.width];
        if first.need == 0 {
            return;
        }
        let d = &mut self.demand[first.uav as usize];
        if add {
            *d += u32::from(first.need);
            self.servable += 1;
        } else {
            *d -= u32::from(first.need);
            self.servable -= 1;
        }
    }

    /// The greedy order after a move: the untouched users in their order,
    /// merged with the touched ones that are still covered.
    fn reorder(&mut self) {
        let width = self.width;
        self.fresh.clear();
        for &(u, ..) in &self.undo.users {
            let u = u as usize;
            if self.n_cands[u] > 0 {
                self.fresh.push((self.cands[u * width].sinr, u as u32));
            }
        }
        self.fresh.sort_unstable_by(greedy_order);
        self.spare.clear();
        let mut next = 0;
        for &kept in &self.order {
            if self.stamp[kept.1 as usize] == self.generation {
                continue;
            }
            while next < self.fresh.len() && greedy_order(&self.fresh[next], &kept).is_lt() {
                self.spare.push(self.fresh[next]);
                next += 1;
            }
            self.spare.push(kept);
        }
        self.spare.extend_from_slice(&self.fresh[next..]);
        std::mem::swap(&mut self.order, &mut self.spare);
        self.undo.swapped = true;
    }

    /// The served count of the current rows.
    fn count(&mut self, model: &AccessModel) -> usize {
        if self.demand.iter().all(|&d| d <= model.capacity) {
            // Every first choice has room: the greedy pass would take each
            // servable user at its first choice.
            return self.servable;
        }
        greedy_pass(
            &self.order,
            &self.cands,
            &self.n_cands,
            self.width,
            &mut self.remaining,
            model.capacity,
            None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Evaluator, Params};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random moves, kept or undone at random, on crowds from sparse to
    /// overloaded: after each, the count equals a fresh evaluation.
    #[test]
    fn every_move_counts_as_a_fresh_evaluation() {
        let model = AccessModel::new(&Params::default());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (n_uavs, n_users) in [(1, 30), (3, 100), (5, 100), (8, 400), (16, 1000)] {
            // Users packed in two hot spots, so that some UAVs overload.
            let users: Vec<Point> = (0..n_users)
                .map(|k| {
                    let (cx, cy) = if k % 3 == 0 { (3.0, 3.0) } else { (6.5, 6.0) };
                    Point::new(
                        (cx + rng.random_range(-1.5..1.5f64)).clamp(0.0, 10.0),
                        (cy + rng.random_range(-1.5..1.5f64)).clamp(0.0, 10.0),
                    )
                })
                .collect();
            let uavs: Vec<Point> = (0..n_uavs)
                .map(|_| Point::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0)))
                .collect();
            let mut moves = MoveEvaluator::new(&model, &uavs, &users);
            let mut fresh = Evaluator::new();
            assert_eq!(moves.served(), fresh.served(&model, &uavs, &users));
            let mut overloaded = 0;
            for _ in 0..400 {
                let i = rng.random_range(0..n_uavs);
                let to = if rng.random_bool(0.3) {
                    users[rng.random_range(0..n_users)]
                } else {
                    Point::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0))
                };
                let s = moves.propose(&model, &users, i, to);
                assert_eq!(s, fresh.served(&model, moves.positions(), &users));
                if moves.demand.iter().any(|&d| d > model.capacity) {
                    overloaded += 1;
                }
                if rng.random_bool(0.5) {
                    moves.reject();
                    let again = fresh.served(&model, moves.positions(), &users);
                    assert_eq!(moves.served(), again);
                }
            }
            if n_users >= 400 {
                assert!(overloaded > 0, "{n_uavs}/{n_users}: never overloaded");
            }
        }
    }
}
