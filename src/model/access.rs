//! Resource-block need and the greedy user association that give the served
//! count n_t (paper Eq. access; docs/model.md).

use super::channel::{Radio, sinr};
use super::geometry::Point;
use super::params::Params;

/// RBs user u needs from UAV i: k_iu = ceil(R_u / (B_RB·log2(1 + SINR_iu)))
/// (paper Eq. access, solved for the bandwidth W_iu = k·B_RB).
pub fn rb_need(sinr: f64, rate_bps: f64, rb_bandwidth_hz: f64) -> f64 {
    (rate_bps / (rb_bandwidth_hz * (1.0 + sinr).log2())).ceil()
}

/// Most UAVs one user can be covered by that the evaluator tracks (the
/// scenario limit on UAVs).
pub const MAX_UAVS: usize = 16;

/// The access constants of a parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct AccessModel {
    /// Channel constants.
    pub radio: Radio,
    /// RBs per UAV and slot.
    pub capacity: u32,
    /// `thresholds[m - 1]` is the least SINR at which a user needs at most m
    /// RBs: k ≤ m ⇔ log2(1 + SINR) ≥ R/(m·B) ⇔ SINR ≥ 2^(R/(m·B)) − 1. This
    /// replaces a logarithm per link by comparisons (same k as [`rb_need`]).
    pub thresholds: Vec<f64>,
}

impl AccessModel {
    /// Precomputes the access constants of `p`.
    pub fn new(p: &Params) -> Self {
        let ratio = p.rate_bps / p.rb_bandwidth_hz;
        let thresholds = (1..=p.rb_per_uav)
            .map(|m| (ratio / f64::from(m)).exp2() - 1.0)
            .collect();
        Self {
            radio: Radio::new(p),
            capacity: p.rb_per_uav,
            thresholds,
        }
    }

    /// RBs needed at `sinr`, or 0 when more than a whole UAV's RBs.
    #[inline]
    pub fn need(&self, sinr: f64) -> u32 {
        for (m, &t) in self.thresholds.iter().enumerate() {
            if sinr >= t {
                return m as u32 + 1;
            }
        }
        0
    }
}

/// One covering UAV of a user: the link's SINR and RB need (0: more than a
/// whole UAV's RBs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Candidate {
    pub(super) sinr: f64,
    pub(super) uav: u16,
    pub(super) need: u16,
}

/// Fills `row[..n]` with the candidates of a user covered by the UAVs
/// `covering[..n]` (in UAV order) with link gains `gains[..n]`, sorted by
/// decreasing SINR (ties: lower UAV index).
#[inline]
pub(super) fn candidate_row(
    model: &AccessModel,
    gains: &[f64],
    covering: &[u16],
    row: &mut [Candidate],
) {
    let radio = &model.radio;
    let n = gains.len();
    for (c, slot) in row[..n].iter_mut().enumerate() {
        let interference = if n == 1 {
            0.0
        } else {
            // Σ over the others, added in UAV order (not total − own,
            // which would round differently).
            let mut s = 0.0;
            for (k, g) in gains.iter().enumerate() {
                if k != c {
                    s += g;
                }
            }
            s
        };
        let q = sinr(radio.tx_psd, gains[c], radio.noise_psd, interference);
        *slot = Candidate {
            sinr: q,
            uav: covering[c],
            need: model.need(q) as u16,
        };
    }
    // Insertion sort: n is small. Stable, so ties keep UAV order.
    for a in 1..n {
        let mut b = a;
        while b > 0 && row[b - 1].sinr < row[b].sinr {
            row.swap(b - 1, b);
            b -= 1;
        }
    }
}

/// The greedy pass over `order` (covered users in decreasing best SINR,
/// ties: lower index): each user to its best candidate in `cands` (rows of
/// `width`, `n_cands` long) with RBs left in `remaining` (reset to
/// `capacity`). Returns the served count; `assoc` gets each user's UAV.
pub(super) fn greedy_pass(
    order: &[(f64, u32)],
    cands: &[Candidate],
    n_cands: &[u8],
    width: usize,
    remaining: &mut [u32],
    capacity: u32,
    mut assoc: Option<&mut Vec<Option<usize>>>,
) -> usize {
    for r in remaining.iter_mut() {
        *r = capacity;
    }
    let mut served = 0usize;
    for &(_, u) in order {
        let u = u as usize;
        let n = n_cands[u] as usize;
        for c in &cands[u * width..u * width + n] {
            let need = u32::from(c.need);
            if need == 0 {
                break; // lower SINR needs even more
            }
            let r = &mut remaining[c.uav as usize];
            if *r >= need {
                *r -= need;
                served += 1;
                if let Some(assoc) = assoc.as_deref_mut() {
                    assoc[u] = Some(c.uav as usize);
                }
                break;
            }
        }
    }
    served
}

/// The order of the greedy pass: decreasing best SINR, ties by user index.
#[inline]
pub(super) fn greedy_order(a: &(f64, u32), b: &(f64, u32)) -> std::cmp::Ordering {
    b.0.total_cmp(&a.0).then(a.1.cmp(&b.1))
}

/// Computes served counts and associations; keeps its scratch buffers between
/// calls so that the hot loop does not allocate.
#[derive(Debug, Default, Clone)]
pub struct Evaluator {
    cands: Vec<Candidate>,
    n_cands: Vec<u8>,
    order: Vec<(f64, u32)>,
    remaining: Vec<u32>,
    gains: [f64; MAX_UAVS],
    covering: [u16; MAX_UAVS],
}

impl Evaluator {
    /// A new evaluator with empty scratch buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Served count n for serving UAVs at `uavs` and users at `users`.
    ///
    /// ```
    /// use uavreg::model::{AccessModel, Evaluator, Params, Point};
    ///
    /// let p = Params::default();
    /// let model = AccessModel::new(&p);
    /// let users = [Point::new(2.0, 2.0), Point::new(2.3, 1.8), Point::new(8.0, 8.0)];
    /// let mut eval = Evaluator::new();
    /// // One UAV over the first two users; the third is out of its disk.
    /// assert_eq!(eval.served(&model, &[Point::new(2.1, 2.0)], &users), 2);
    /// assert_eq!(eval.served(&model, &[], &users), 0);
    /// ```
    pub fn served(&mut self, model: &AccessModel, uavs: &[Point], users: &[Point]) -> usize {
        self.run(model, uavs, users, None)
    }

    /// Served count, and in `assoc` the index into `uavs` each user is
    /// associated with (`None` when unserved).
    pub fn associate(
        &mut self,
        model: &AccessModel,
        uavs: &[Point],
        users: &[Point],
        assoc: &mut Vec<Option<usize>>,
    ) -> usize {
        assoc.clear();
        assoc.resize(users.len(), None);
        self.run(model, uavs, users, Some(assoc))
    }

    fn run(
        &mut self,
        model: &AccessModel,
        uavs: &[Point],
        users: &[Point],
        mut assoc: Option<&mut Vec<Option<usize>>>,
    ) -> usize {
        assert!(uavs.len() <= MAX_UAVS, "at most {MAX_UAVS} UAVs");
        let width = uavs.len().max(1);
        let (overloaded, covered_servable) = self.candidates(model, uavs, users, width);
        if !overloaded {
            // Every user's first choice has room for all of its first-choice
            // users: the greedy pass would take each at its first choice.
            if let Some(assoc) = assoc.as_deref_mut() {
                self.first_choices(width, assoc);
            }
            return covered_servable;
        }
        self.greedy(model.capacity, users.len(), width, assoc)
    }

    /// Per user: the covering set S_u, each link's SINR and RB need, in
    /// decreasing SINR (ties: lower UAV index). Returns whether some UAV's
    /// first-choice demand exceeds its capacity, and how many covered users
    /// could be served at their first choice.
    fn candidates(
        &mut self,
        model: &AccessModel,
        uavs: &[Point],
        users: &[Point],
        width: usize,
    ) -> (bool, usize) {
        self.cands.clear();
        self.cands.resize(users.len() * width, Candidate::default());
        self.n_cands.clear();
        self.n_cands.resize(users.len(), 0);
        self.remaining.clear();
        self.remaining.resize(uavs.len(), 0);
        let mut overloaded = false;
        let mut covered_servable = 0usize;
        for (u, user) in users.iter().enumerate() {
            let n = self.user_candidates(model, uavs, *user, u * width);
            if n == 0 {
                continue;
            }
            self.n_cands[u] = n as u8;
            let first = self.cands[u * width];
            if first.need > 0 {
                covered_servable += 1;
                let r = &mut self.remaining[first.uav as usize];
                *r += u32::from(first.need);
                if *r > model.capacity {
                    overloaded = true;
                }
            }
        }
        (overloaded, covered_servable)
    }

    /// Fills `cands[at..at + n]` with the candidates of the user at `user`,
    /// sorted; returns n.
    #[inline]
    fn user_candidates(
        &mut self,
        model: &AccessModel,
        uavs: &[Point],
        user: Point,
        at: usize,
    ) -> usize {
        let radio = &model.radio;
        let mut n = 0usize;
        for (j, uav) in uavs.iter().enumerate() {
            let d2 = user.dist2(*uav);
            if d2 <= radio.radius2 {
                self.gains[n] = radio.gain(d2);
                self.covering[n] = j as u16;
                n += 1;
            }
        }
        candidate_row(
            model,
            &self.gains[..n],
            &self.covering[..n],
            &mut self.cands[at..at + n],
        );
        n
    }

    /// Every servable user associated with its first choice.
    fn first_choices(&self, width: usize, assoc: &mut [Option<usize>]) {
        for (u, a) in assoc.iter_mut().enumerate() {
            if self.n_cands[u] > 0 {
                let first = self.cands[u * width];
                if first.need > 0 {
                    *a = Some(first.uav as usize);
                }
            }
        }
    }

    /// The greedy pass: users in decreasing best SINR (ties: lower index),
    /// each to its best candidate with RBs left.
    fn greedy(
        &mut self,
        capacity: u32,
        n_users: usize,
        width: usize,
        assoc: Option<&mut Vec<Option<usize>>>,
    ) -> usize {
        self.order.clear();
        for u in 0..n_users {
            if self.n_cands[u] > 0 {
                self.order.push((self.cands[u * width].sinr, u as u32));
            }
        }
        self.order.sort_unstable_by(greedy_order);
        greedy_pass(
            &self.order,
            &self.cands,
            &self.n_cands,
            width,
            &mut self.remaining,
            capacity,
            assoc,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> AccessModel {
        AccessModel::new(&Params::default())
    }

    #[test]
    fn thresholds_give_the_literal_rb_need() {
        let m = model();
        let mut s = 1e-4;
        while s < 1e9 {
            let literal = rb_need(s, 250e3, 180e3);
            let fast = m.need(s);
            if literal <= 25.0 {
                assert_eq!(fast as f64, literal, "sinr {s}");
            } else {
                assert_eq!(fast, 0, "sinr {s}");
            }
            s *= 1.013;
        }
    }

    #[test]
    fn overlapping_users_take_two_rbs_each() {
        // Two UAVs 2 units apart, 20 users at the midpoint: each needs 2 RBs;
        // each UAV takes 12 (24 RBs), so 24 served.
        let m = model();
        let users = vec![Point::new(5.0, 5.0); 20];
        let uavs = [Point::new(4.0, 5.0), Point::new(6.0, 5.0)];
        let mut e = Evaluator::new();
        assert_eq!(e.served(&m, &uavs, &users), 20);
        let users = vec![Point::new(5.0, 5.0); 30];
        assert_eq!(e.served(&m, &uavs, &users), 24);
    }

    #[test]
    fn users_outside_every_disk_are_unserved() {
        let m = model();
        let mut e = Evaluator::new();
        let users = [Point::new(0.0, 0.0), Point::new(5.0 + 1.75, 5.0)];
        assert_eq!(e.served(&m, &[Point::new(5.0, 5.0)], &users), 0);
        assert_eq!(e.served(&m, &[], &users), 0);
    }
}
