//! The experience replay buffer: flat f32 arrays, uniform sampling.

use super::error::TrainError;
use rand::Rng;

/// One transition (S_t normalised, A_t, the return, the state it bootstraps
/// from, and the factor on that bootstrap). A one-step transition has
/// discount γ, or 0 where the episode terminated; a truncated last step is
/// not terminal: it bootstraps. [`n_step`] makes n-step ones.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// Normalised state.
    pub state: Vec<f32>,
    /// Actor-space action in [−1, 1]^{2N}.
    pub action: Vec<f32>,
    /// Reward (an n-step transition: the discounted sum of its rewards).
    pub reward: f32,
    /// Normalised state it bootstraps from.
    pub next_state: Vec<f32>,
    /// Factor on Q'(next_state): γ^n, or 0 past a termination.
    pub discount: f32,
}

/// The n-step transitions of an episode's one-step `steps`, in order: row t
/// sums r_t + d_t r_{t+1} + … over up to `n` steps (d the one-step discounts)
/// and bootstraps from the state after the last one with the product of
/// their discounts. Near the episode's end fewer steps are left.
pub fn n_step(steps: &[Transition], n: usize) -> Vec<Transition> {
    if n <= 1 {
        return steps.to_vec();
    }
    (0..steps.len())
        .map(|t| {
            let mut reward = 0.0f32;
            let mut factor = 1.0f32;
            let end = (t + n).min(steps.len());
            let mut last = t;
            for (j, s) in steps.iter().enumerate().take(end).skip(t) {
                reward += factor * s.reward;
                factor *= s.discount;
                last = j;
                if s.discount == 0.0 {
                    break;
                }
            }
            Transition {
                state: steps[t].state.clone(),
                action: steps[t].action.clone(),
                reward,
                next_state: steps[last].next_state.clone(),
                discount: factor,
            }
        })
        .collect()
}

/// A ring buffer of transitions (the paper keeps them all: give it room).
#[derive(Debug, Clone)]
pub struct Replay {
    capacity: usize,
    sdim: usize,
    adim: usize,
    s: Vec<f32>,
    a: Vec<f32>,
    r: Vec<f32>,
    s2: Vec<f32>,
    discount: Vec<f32>,
    len: usize,
    next: usize,
}

/// A sampled mini-batch, row-major.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// [B, sdim].
    pub s: Vec<f32>,
    /// [B, adim].
    pub a: Vec<f32>,
    /// \[B\].
    pub r: Vec<f32>,
    /// [B, sdim].
    pub s2: Vec<f32>,
    /// \[B\], the factor on each bootstrap.
    pub discount: Vec<f32>,
}

impl Replay {
    /// An empty buffer for `capacity` transitions.
    pub fn new(capacity: usize, sdim: usize, adim: usize) -> Self {
        Self {
            capacity,
            sdim,
            adim,
            s: Vec::new(),
            a: Vec::new(),
            r: Vec::new(),
            s2: Vec::new(),
            discount: Vec::new(),
            len: 0,
            next: 0,
        }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds one transition, overwriting the oldest when full.
    pub fn push(&mut self, t: &Transition) {
        assert_eq!(t.state.len(), self.sdim);
        assert_eq!(t.action.len(), self.adim);
        if self.len < self.capacity {
            self.s.extend_from_slice(&t.state);
            self.a.extend_from_slice(&t.action);
            self.r.push(t.reward);
            self.s2.extend_from_slice(&t.next_state);
            self.discount.push(t.discount);
            self.len += 1;
        } else {
            let i = self.next;
            self.s[i * self.sdim..(i + 1) * self.sdim].copy_from_slice(&t.state);
            self.a[i * self.adim..(i + 1) * self.adim].copy_from_slice(&t.action);
            self.r[i] = t.reward;
            self.s2[i * self.sdim..(i + 1) * self.sdim].copy_from_slice(&t.next_state);
            self.discount[i] = t.discount;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Capacity, rows held and the next row written (a checkpoint's).
    pub fn meta(&self) -> (usize, usize, usize) {
        (self.capacity, self.len, self.next)
    }

    /// The rows as flat arrays by name (`s`, `a`, `r`, `s2`, `discount`),
    /// for a checkpoint.
    pub fn arrays(&self) -> [(&'static str, &[f32]); 5] {
        [
            ("s", &self.s),
            ("a", &self.a),
            ("r", &self.r),
            ("s2", &self.s2),
            ("discount", &self.discount),
        ]
    }

    /// The buffer [`Replay::arrays`] and its ring position describe; the
    /// error says which array does not hold `len` rows.
    pub fn from_arrays(
        capacity: usize,
        sdim: usize,
        adim: usize,
        [s, a, r, s2, discount]: [Vec<f32>; 5],
        len: usize,
        next: usize,
    ) -> Result<Self, TrainError> {
        let bad = TrainError::Checkpoint;
        let widths = [
            ("s", &s, sdim),
            ("a", &a, adim),
            ("r", &r, 1),
            ("s2", &s2, sdim),
        ];
        for (name, v, w) in widths.into_iter().chain([("discount", &discount, 1)]) {
            if v.len() != len * w {
                return Err(bad(format!(
                    "replay.{name} holds {} values, not {len} rows of {w}",
                    v.len()
                )));
            }
        }
        if len > capacity || next >= capacity.max(1) {
            return Err(bad(format!(
                "replay: {len} rows, next row {next}, capacity {capacity}"
            )));
        }
        Ok(Self {
            capacity,
            sdim,
            adim,
            s,
            a,
            r,
            s2,
            discount,
            len,
            next,
        })
    }

    /// Samples `n` transitions uniformly with replacement into `out`.
    pub fn sample(&self, n: usize, rng: &mut impl Rng, out: &mut Batch) {
        self.sample_first(n, self.len, rng, out, &mut Vec::new());
    }

    /// Samples `n` of the first `m` transitions pushed (while the buffer has
    /// not wrapped), writing the chosen rows into `rows`.
    pub fn sample_first(
        &self,
        n: usize,
        m: usize,
        rng: &mut impl Rng,
        out: &mut Batch,
        rows: &mut Vec<usize>,
    ) {
        let m = m.min(self.len);
        rows.clear();
        out.s.clear();
        out.a.clear();
        out.r.clear();
        out.s2.clear();
        out.discount.clear();
        for _ in 0..n {
            let i = rng.random_range(0..m);
            rows.push(i);
            out.s
                .extend_from_slice(&self.s[i * self.sdim..(i + 1) * self.sdim]);
            out.a
                .extend_from_slice(&self.a[i * self.adim..(i + 1) * self.adim]);
            out.r.push(self.r[i]);
            out.s2
                .extend_from_slice(&self.s2[i * self.sdim..(i + 1) * self.sdim]);
            out.discount.push(self.discount[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn ring_overwrites_oldest_and_samples_rows() {
        let mut r = Replay::new(2, 1, 1);
        for k in 0..3 {
            r.push(&Transition {
                state: vec![k as f32],
                action: vec![0.0],
                reward: k as f32,
                next_state: vec![k as f32 + 1.0],
                discount: if k == 2 { 0.0 } else { 0.9 },
            });
        }
        assert_eq!(r.len(), 2);
        let mut b = Batch::default();
        r.sample(50, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1), &mut b);
        assert!(b.r.iter().all(|&x| x == 1.0 || x == 2.0));
        for i in 0..50 {
            assert_eq!(b.s2[i], b.s[i] + 1.0);
            assert_eq!(b.discount[i], if b.r[i] == 2.0 { 0.0 } else { 0.9 });
        }
    }

    fn step(k: usize, discount: f32) -> Transition {
        Transition {
            state: vec![k as f32],
            action: vec![0.0],
            reward: 1.0 + k as f32,
            next_state: vec![k as f32 + 1.0],
            discount,
        }
    }

    #[test]
    fn n_step_returns_by_hand() {
        // Rewards 1, 2, 3, 4; γ = 0.5; the episode terminates after step 3.
        let steps = vec![step(0, 0.5), step(1, 0.5), step(2, 0.5), step(3, 0.0)];
        let t = n_step(&steps, 3);
        assert_eq!(t.len(), 4);
        // Row 0: 1 + 0.5·2 + 0.25·3 = 2.75, bootstraps from s_3 with 0.125.
        assert_eq!(
            (t[0].reward, t[0].discount, t[0].next_state[0]),
            (2.75, 0.125, 3.0)
        );
        // Row 1: 2 + 0.5·3 + 0.25·4 = 4.5, then terminal: no bootstrap.
        assert_eq!(
            (t[1].reward, t[1].discount, t[1].next_state[0]),
            (4.5, 0.0, 4.0)
        );
        // Row 3: the terminal step alone.
        assert_eq!((t[3].reward, t[3].discount), (4.0, 0.0));
        assert_eq!(n_step(&steps, 1), steps);
    }
}
