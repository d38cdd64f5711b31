//! The experience replay buffer: flat f32 arrays, uniform sampling.

use rand::Rng;

/// One transition (S_t normalised, A_t, r_{t+1}, S_{t+1} normalised,
/// terminal). A truncated last step is not terminal: it bootstraps.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// Normalised state.
    pub state: Vec<f32>,
    /// Actor-space action in [−1, 1]^{2N}.
    pub action: Vec<f32>,
    /// Reward.
    pub reward: f32,
    /// Normalised next state.
    pub next_state: Vec<f32>,
    /// Whether the episode terminated here (no bootstrap).
    pub terminal: bool,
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
    done: Vec<f32>,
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
    /// [B].
    pub r: Vec<f32>,
    /// [B, sdim].
    pub s2: Vec<f32>,
    /// [B], 1 where terminal.
    pub done: Vec<f32>,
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
            done: Vec::new(),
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
        let done = if t.terminal { 1.0 } else { 0.0 };
        if self.len < self.capacity {
            self.s.extend_from_slice(&t.state);
            self.a.extend_from_slice(&t.action);
            self.r.push(t.reward);
            self.s2.extend_from_slice(&t.next_state);
            self.done.push(done);
            self.len += 1;
        } else {
            let i = self.next;
            self.s[i * self.sdim..(i + 1) * self.sdim].copy_from_slice(&t.state);
            self.a[i * self.adim..(i + 1) * self.adim].copy_from_slice(&t.action);
            self.r[i] = t.reward;
            self.s2[i * self.sdim..(i + 1) * self.sdim].copy_from_slice(&t.next_state);
            self.done[i] = done;
        }
        self.next = (self.next + 1) % self.capacity;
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
        out.done.clear();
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
            out.done.push(self.done[i]);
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
                terminal: k == 2,
            });
        }
        assert_eq!(r.len(), 2);
        let mut b = Batch::default();
        r.sample(50, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1), &mut b);
        assert!(b.r.iter().all(|&x| x == 1.0 || x == 2.0));
        for i in 0..50 {
            assert_eq!(b.s2[i], b.s[i] + 1.0);
            assert_eq!(b.done[i], if b.r[i] == 2.0 { 1.0 } else { 0.0 });
        }
    }
}
