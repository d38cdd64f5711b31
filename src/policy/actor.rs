//! The actor's forward pass with nalgebra: normalise the state, two ReLU
//! layers (400, 300), a tanh output. No libtorch; the deployed ground
//! station and the trainer's workers both run it.

use nalgebra::{DMatrix, DVector};

use super::error::WeightsError;

/// One dense layer as stored: `weight` row-major `out × inp`, as PyTorch's
/// `nn.Linear` keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerWeights {
    /// Output width.
    pub out: usize,
    /// Input width.
    pub inp: usize,
    /// Row-major weights, `out * inp` values.
    pub weight: Vec<f32>,
    /// Biases, `out` values.
    pub bias: Vec<f32>,
}

/// The actor's layers, input first.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorWeights {
    /// Dense layers; all but the last are followed by ReLU, the last by tanh.
    pub layers: Vec<LayerWeights>,
}

impl ActorWeights {
    /// Input width (the state dimension).
    pub fn input_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inp)
    }

    /// Output width (the action dimension).
    pub fn output_dim(&self) -> usize {
        self.layers.last().map_or(0, |l| l.out)
    }

    /// Hidden widths, e.g. `[400, 300]`.
    pub fn hidden(&self) -> Vec<usize> {
        self.layers[..self.layers.len().saturating_sub(1)]
            .iter()
            .map(|l| l.out)
            .collect()
    }

    /// Checks that consecutive layers fit and every value is finite.
    pub fn validate(&self) -> Result<(), WeightsError> {
        if self.layers.is_empty() {
            return Err(WeightsError::whole("the actor has no layers"));
        }
        for (i, l) in self.layers.iter().enumerate() {
            if l.weight.len() != l.out * l.inp || l.bias.len() != l.out {
                return Err(WeightsError::layer(i, "weight or bias has the wrong size"));
            }
            if i > 0 && self.layers[i - 1].out != l.inp {
                return Err(WeightsError::layer(
                    i,
                    format!(
                        "input {} does not follow output {}",
                        l.inp,
                        self.layers[i - 1].out
                    ),
                ));
            }
            if l.weight.iter().chain(&l.bias).any(|v| !v.is_finite()) {
                return Err(WeightsError::layer(i, "non-finite weight"));
            }
        }
        Ok(())
    }
}

/// Per-input normalisation x' = (x − mean) / scale (a policy file's
/// `[normalization]` table).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalization {
    /// Subtracted from each input.
    pub mean: Vec<f64>,
    /// Divides each input (> 0).
    pub scale: Vec<f64>,
}

impl Normalization {
    /// The normalisation policies use for `config`'s states: each component
    /// mapped from its physical range to [−1, 1] — x, y over [0, L], E over
    /// [E_Thre, E_cap], H over [H_min, H], t over [0, N_T].
    pub fn for_scenario(config: &crate::env::EnvConfig) -> Self {
        use crate::env::Block;
        let p = &config.params;
        let n = config.uavs.len();
        let mut mean = Vec::new();
        let mut scale = Vec::new();
        let mut push = |lo: f64, hi: f64, k: usize| {
            for _ in 0..k {
                mean.push((lo + hi) / 2.0);
                scale.push(((hi - lo) / 2.0).max(1e-9));
            }
        };
        push(0.0, p.area_side, 2 * n);
        match config.layout.block {
            Block::Energy => push(p.e_thre, p.e_cap, n),
            Block::Altitude => push(p.h_min, p.altitude, n),
        }
        if config.layout.time {
            push(0.0, f64::from(p.horizon), 1);
        }
        Self { mean, scale }
    }

    /// x' = (x − mean) / scale.
    pub fn apply(&self, state: &[f64]) -> Vec<f64> {
        state
            .iter()
            .zip(self.mean.iter().zip(&self.scale))
            .map(|(x, (m, s))| (x - m) / s)
            .collect()
    }
}

/// The actor, ready to run: S_t (raw) → a ∈ [−1, 1]^{2N}.
#[derive(Debug, Clone)]
pub struct Actor {
    mean: DVector<f32>,
    inv_scale: DVector<f32>,
    weights: Vec<DMatrix<f32>>,
    biases: Vec<DVector<f32>>,
}

impl Actor {
    /// Builds the actor; fails on inconsistent shapes or values.
    pub fn new(w: &ActorWeights, norm: &Normalization) -> Result<Self, WeightsError> {
        w.validate()?;
        let n = w.input_dim();
        if norm.mean.len() != n || norm.scale.len() != n {
            return Err(WeightsError::whole(format!(
                "normalisation has {} means and {} scales for {n} inputs",
                norm.mean.len(),
                norm.scale.len()
            )));
        }
        if norm.scale.iter().any(|s| !(s.is_finite() && *s > 0.0))
            || norm.mean.iter().any(|m| !m.is_finite())
        {
            return Err(WeightsError::whole(
                "normalisation scales must be finite and > 0",
            ));
        }
        Ok(Self {
            mean: DVector::from_iterator(n, norm.mean.iter().map(|&m| m as f32)),
            inv_scale: DVector::from_iterator(n, norm.scale.iter().map(|&s| (1.0 / s) as f32)),
            weights: w
                .layers
                .iter()
                .map(|l| DMatrix::from_row_slice(l.out, l.inp, &zero_negligible(&l.weight)))
                .collect(),
            biases: w
                .layers
                .iter()
                .map(|l| DVector::from_column_slice(&zero_negligible(&l.bias)))
                .collect(),
        })
    }

    /// State dimension.
    pub fn input_dim(&self) -> usize {
        self.mean.len()
    }

    /// Action dimension.
    pub fn output_dim(&self) -> usize {
        self.biases.last().map_or(0, |b| b.len())
    }

    /// The action a = tanh(W3·relu(W2·relu(W1·x' + b1) + b2) + b3) for the raw
    /// state `state` (its length must be [`Actor::input_dim`]).
    pub fn act(&self, state: &[f64]) -> Vec<f64> {
        assert_eq!(state.len(), self.input_dim(), "state dimension");
        let mut x: Vec<f32> = state
            .iter()
            .zip(self.mean.iter().zip(self.inv_scale.iter()))
            .map(|(&v, (m, s))| (v as f32 - m) * s)
            .collect();
        let last = self.weights.len() - 1;
        let mut y = Vec::new();
        for (i, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            affine(w, b.as_slice(), &x, &mut y);
            if i < last {
                // ReLU, negligible values to zero (see `NEGLIGIBLE`)
                y.iter_mut()
                    .for_each(|v| *v = if *v >= NEGLIGIBLE { *v } else { 0.0 });
            } else {
                y.iter_mut().for_each(|v| *v = v.tanh());
            }
            std::mem::swap(&mut x, &mut y);
        }
        x.iter().map(|&v| f64::from(v)).collect()
    }
}

/// Below this magnitude a weight or hidden activation is taken as zero.
///
/// L2 decay leaves ~40% of a trained actor's weights dead at 1e-30 and
/// below; their products with small activations are subnormal floats, which
/// cost the CPU ~100 cycles each and made the forward pass 2× slower,
/// depending on the state. With weights and activations ≥ 1e-15 every
/// product stays normal; what is dropped adds at most ~1e-9 to an output
/// (400 inputs × 1e-15 × |x| ≤ 1e3), far below f32's resolution there.
pub const NEGLIGIBLE: f32 = 1e-15;

/// `v` with every |x| < [`NEGLIGIBLE`] set to zero.
fn zero_negligible(v: &[f32]) -> Vec<f32> {
    v.iter()
        .map(|&x| if x.abs() < NEGLIGIBLE { 0.0 } else { x })
        .collect()
}

/// y = W·x + b for W stored column-major (nalgebra's layout): b plus one
/// axpy per input, columns taken 4 at a time so that the inner loop is a
/// long, branch-free, vectorisable sweep over the outputs.
fn affine(w: &DMatrix<f32>, b: &[f32], x: &[f32], y: &mut Vec<f32>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        unsafe { affine_avx2(w, b, x, y) };
        return;
    }
    affine_body(w, b, x, y);
}

/// [`affine`] compiled for AVX2 + FMA (8 floats per instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn affine_avx2(w: &DMatrix<f32>, b: &[f32], x: &[f32], y: &mut Vec<f32>) {
    affine_body(w, b, x, y);
}

#[inline(always)]
fn affine_body(w: &DMatrix<f32>, b: &[f32], x: &[f32], y: &mut Vec<f32>) {
    let rows = w.nrows();
    y.clear();
    y.extend_from_slice(b);
    let data = w.as_slice();
    let mut j = 0;
    while j + 4 <= x.len() {
        let (x0, x1, x2, x3) = (x[j], x[j + 1], x[j + 2], x[j + 3]);
        let c0 = &data[j * rows..(j + 1) * rows];
        let c1 = &data[(j + 1) * rows..(j + 2) * rows];
        let c2 = &data[(j + 2) * rows..(j + 3) * rows];
        let c3 = &data[(j + 3) * rows..(j + 4) * rows];
        for ((((o, a), b), c), d) in y.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *o += x0 * a + x1 * b + x2 * c + x3 * d;
        }
        j += 4;
    }
    while j < x.len() {
        let xj = x[j];
        for (o, a) in y.iter_mut().zip(&data[j * rows..(j + 1) * rows]) {
            *o += xj * a;
        }
        j += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_by_hand() {
        // 2 → 2 (ReLU) → 1 (tanh).
        let w = ActorWeights {
            layers: vec![
                LayerWeights {
                    out: 2,
                    inp: 2,
                    weight: vec![1.0, -1.0, 0.5, 0.5],
                    bias: vec![0.0, -1.0],
                },
                LayerWeights {
                    out: 1,
                    inp: 2,
                    weight: vec![1.0, 2.0],
                    bias: vec![0.1],
                },
            ],
        };
        let norm = Normalization {
            mean: vec![1.0, 0.0],
            scale: vec![2.0, 1.0],
        };
        let a = Actor::new(&w, &norm).unwrap();
        // x' = ((3 − 1)/2, 1) = (1, 1); h = relu(0, 0) = (0, 0); out = tanh(0.1).
        let out = a.act(&[3.0, 1.0]);
        assert!((out[0] - 0.1f64.tanh()).abs() < 1e-7);
        // x' = (2, −1): h = relu(3, −0.75) = (3, 0); out = tanh(3.1).
        let out = a.act(&[5.0, -1.0]);
        assert!((out[0] - 3.1f64.tanh()).abs() < 1e-6);
    }

    #[test]
    fn bad_shapes_are_refused() {
        let w = ActorWeights {
            layers: vec![LayerWeights {
                out: 2,
                inp: 2,
                weight: vec![1.0; 3],
                bias: vec![0.0; 2],
            }],
        };
        let norm = Normalization {
            mean: vec![0.0; 2],
            scale: vec![1.0; 2],
        };
        assert!(Actor::new(&w, &norm).is_err());
    }
}
