//! Adam (Kingma & Ba 2015) over one variable store, with its moments in
//! tensors a checkpoint can save and restore. tch's own optimiser keeps its
//! state inside libtorch with no way to read it out, so a resumed run would
//! restart Adam's moments from zero and diverge from the uninterrupted one.
//!
//! The update is torch's `torch.optim.Adam` with `weight_decay` (L2 added to
//! the gradient, not decoupled as in AdamW): for each parameter p with
//! gradient g, at step t,
//!
//! ```text
//! g ← g + wd·p
//! m ← β₁m + (1 − β₁)g          v ← β₂v + (1 − β₂)g²
//! p ← p − lr · (m / (1 − β₁ᵗ)) / (√(v / (1 − β₂ᵗ)) + ε)
//! ```

use super::error::TrainError;
use tch::{Kind, Tensor, nn};

/// Torch's defaults: β₁ = 0.9, β₂ = 0.999, ε = 1e-8.
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

/// Adam over the trainable variables of one store.
#[derive(Debug)]
pub struct Adam {
    /// (name, parameter, m, v), in name order.
    slots: Vec<(String, Tensor, Tensor, Tensor)>,
    lr: f64,
    wd: f64,
    step: i64,
}

impl Adam {
    /// Adam on every trainable variable of `vs`, learning rate `lr`, L2
    /// factor `wd`.
    pub fn new(vs: &nn::VarStore, lr: f64, wd: f64) -> Self {
        let mut vars: Vec<(String, Tensor)> = vs
            .variables()
            .into_iter()
            .filter(|(_, t)| t.requires_grad())
            .collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        let slots = vars
            .into_iter()
            .map(|(name, p)| {
                let m = p.zeros_like();
                let v = p.zeros_like();
                (name, p, m, v)
            })
            .collect();
        Self {
            slots,
            lr,
            wd,
            step: 0,
        }
    }

    /// Sets the learning rate.
    pub fn set_lr(&mut self, lr: f64) {
        self.lr = lr;
    }

    /// Sets the L2 factor.
    pub fn set_weight_decay(&mut self, wd: f64) {
        self.wd = wd;
    }

    /// Clears the gradients, back-propagates `loss`, and steps.
    pub fn backward_step(&mut self, loss: &Tensor) {
        for (_, p, _, _) in &mut self.slots {
            p.zero_grad();
        }
        loss.backward();
        self.step += 1;
        let t = self.step as f64;
        let (bc1, bc2) = (1.0 - BETA1.powf(t), 1.0 - BETA2.powf(t));
        // torch.optim.Adam's single-tensor step, op for op, in place where
        // torch is: m.lerp_(g, 1 − β₁); v.mul_(β₂).addcmul_(g, g, 1 − β₂);
        // denom = √v / √(1 − β₂ᵗ) + ε; p.addcdiv_(m, denom, −lr / (1 − β₁ᵗ)).
        let step_size = self.lr / bc1;
        let bc2_sqrt = bc2.sqrt();
        tch::no_grad(|| {
            for (_, p, m, v) in &mut self.slots {
                let g = p.grad();
                if !g.defined() {
                    continue;
                }
                let g = if self.wd != 0.0 {
                    &g + &*p * self.wd
                } else {
                    g
                };
                let _ = m.lerp_(&g, 1.0 - BETA1);
                *v *= BETA2;
                let _ = v.addcmul_(&g, &(&g * (1.0 - BETA2)));
                if step_size == 0.0 {
                    continue; // lr 0: the moments move, the parameter not
                }
                let mut denom = v.sqrt();
                denom *= -1.0 / (bc2_sqrt * step_size);
                denom += -EPS / step_size;
                let _ = p.addcdiv_(m, &denom);
            }
        });
    }

    /// The state to save: the step count and each parameter's moments,
    /// named `PREFIX.m.NAME` and `PREFIX.v.NAME`.
    pub fn state(&self, prefix: &str) -> (i64, Vec<(String, Tensor)>) {
        let mut out = Vec::new();
        for (name, _, m, v) in &self.slots {
            out.push((format!("{prefix}.m.{name}"), m.shallow_clone()));
            out.push((format!("{prefix}.v.{name}"), v.shallow_clone()));
        }
        (self.step, out)
    }

    /// Restores what [`Adam::state`] saved under `prefix`; the error names
    /// the first moment missing or of the wrong shape.
    pub fn restore(
        &mut self,
        prefix: &str,
        step: i64,
        saved: &std::collections::HashMap<String, Tensor>,
    ) -> Result<(), TrainError> {
        let bad = TrainError::Checkpoint;
        for (name, _, m, v) in &mut self.slots {
            for (kind, dst) in [("m", &mut *m), ("v", &mut *v)] {
                let key = format!("{prefix}.{kind}.{name}");
                let src = saved.get(&key).ok_or_else(|| bad(format!("no {key}")))?;
                if src.size() != dst.size() {
                    return Err(bad(format!(
                        "{key}: shape {:?}, not {:?}",
                        src.size(),
                        dst.size()
                    )));
                }
                tch::no_grad(|| dst.copy_(&src.to_kind(Kind::Float)));
            }
        }
        self.step = step;
        Ok(())
    }
}
