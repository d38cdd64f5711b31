//! Actor and critic networks in tch: dense layers with ReLU, the actor ending
//! in tanh (the scaling to α, d is `env::decode_action`).

use tch::{Tensor, nn, nn::Module};

use crate::policy::{ActorWeights, LayerWeights};

/// A multilayer perceptron `layers.0 … layers.k`, ReLU between layers.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<nn::Linear>,
}

impl Mlp {
    /// Dense layers of widths `dims[0] → dims[1] → … → dims[k]` under `path`.
    /// The last layer starts uniform in ±`last_init` (Lillicrap et al.), so
    /// that the first outputs are near zero.
    pub fn new(path: &nn::Path, dims: &[usize], last_init: f64) -> Self {
        let k = dims.len() - 1;
        let layers = (0..k)
            .map(|i| {
                let cfg = if i + 1 == k {
                    nn::LinearConfig {
                        ws_init: nn::Init::Uniform {
                            lo: -last_init,
                            up: last_init,
                        },
                        bs_init: Some(nn::Init::Uniform {
                            lo: -last_init,
                            up: last_init,
                        }),
                        bias: true,
                    }
                } else {
                    Default::default()
                };
                nn::linear(path / "layers" / i, dims[i] as i64, dims[i + 1] as i64, cfg)
            })
            .collect();
        Self { layers }
    }

    /// The layers' output before the final activation.
    pub fn forward_linear(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        let last = self.layers.len() - 1;
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h);
            if i < last {
                h = h.relu();
            }
        }
        h
    }

    /// Sets the last layer's weights and bias to zero (in place, without
    /// gradient).
    pub fn zero_last(&self) {
        if let Some(l) = self.layers.last() {
            tch::no_grad(|| {
                let _ = l.ws.shallow_clone().zero_();
                if let Some(b) = &l.bs {
                    let _ = b.shallow_clone().zero_();
                }
            });
        }
    }

    /// The weights as plain vectors (for the nalgebra actor and the policy
    /// file).
    pub fn export(&self) -> ActorWeights {
        let layers = self
            .layers
            .iter()
            .map(|l| {
                let w = l.ws.detach().to_kind(tch::Kind::Float).contiguous();
                let size = w.size();
                let weight = Vec::<f32>::try_from(w.flatten(0, -1)).expect("f32 weights");
                let bias =
                    l.bs.as_ref()
                        .map(|b| {
                            Vec::<f32>::try_from(b.detach().to_kind(tch::Kind::Float))
                                .expect("f32 bias")
                        })
                        .unwrap_or_else(|| vec![0.0; size[0] as usize]);
                LayerWeights {
                    out: size[0] as usize,
                    inp: size[1] as usize,
                    weight,
                    bias,
                }
            })
            .collect();
        ActorWeights { layers }
    }
}

/// μ(s): normalised state → a ∈ [−1, 1]^{2N}.
#[derive(Debug)]
pub struct ActorNet(pub Mlp);

impl ActorNet {
    /// An actor for `state_dim` → `action_dim` with `hidden` layers.
    pub fn new(path: &nn::Path, state_dim: usize, hidden: &[usize], action_dim: usize) -> Self {
        let dims: Vec<usize> = std::iter::once(state_dim)
            .chain(hidden.iter().copied())
            .chain(std::iter::once(action_dim))
            .collect();
        Self(Mlp::new(path, &dims, 3e-3))
    }

    /// a = tanh(MLP(s)).
    pub fn forward(&self, s: &Tensor) -> Tensor {
        self.0.forward_linear(s).tanh()
    }
}

/// Q(s, a): normalised state and action, concatenated → value.
#[derive(Debug)]
pub struct CriticNet(pub Mlp);

impl CriticNet {
    /// A critic for `state_dim` + `action_dim` inputs with `hidden` layers.
    pub fn new(path: &nn::Path, state_dim: usize, hidden: &[usize], action_dim: usize) -> Self {
        let dims: Vec<usize> = std::iter::once(state_dim + action_dim)
            .chain(hidden.iter().copied())
            .chain(std::iter::once(1))
            .collect();
        Self(Mlp::new(path, &dims, 3e-3))
    }

    /// Q(s, a), shape [B, 1].
    pub fn forward(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.0.forward_linear(&Tensor::cat(&[s, a], 1))
    }
}
