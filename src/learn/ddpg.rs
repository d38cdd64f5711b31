//! The DDPG learner (Lillicrap et al.; paper, section "Preliminaries"): actor
//! μ, critic Q, their targets μ', Q', Adam, soft target updates.

use tch::{Device, Kind, Tensor, nn, nn::OptimizerConfig};

use super::config::TrainConfig;
use super::nets::{ActorNet, CriticNet};
use super::replay::Batch;
use crate::policy::ActorWeights;

/// Makes this thread's SSE arithmetic flush denormal floats to zero (FTZ and
/// DAZ): after the warm start, tiny weights made every update several times
/// slower. tch does not expose torch's own switch, so the host trains on one
/// torch thread (this one) with the flags set.
fn flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    #[allow(deprecated)]
    // SAFETY: only sets the FTZ (bit 15) and DAZ (bit 6) flags of this
    // thread's MXCSR; no memory is touched.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
    tch::set_num_threads(1);
}

/// Losses of one update.
#[derive(Debug, Clone, Copy, Default)]
pub struct Losses {
    /// Critic's mean squared TD error.
    pub critic: f64,
    /// Actor's −Q(s, μ(s)) mean.
    pub actor: f64,
}

/// The host's networks and optimisers.
pub struct Learner {
    actor_vs: nn::VarStore,
    critic_vs: nn::VarStore,
    actor_t_vs: nn::VarStore,
    critic_t_vs: nn::VarStore,
    actor: ActorNet,
    critic: CriticNet,
    actor_t: ActorNet,
    critic_t: CriticNet,
    actor_opt: nn::Optimizer,
    critic_opt: nn::Optimizer,
    gamma: f64,
    tau: f64,
    sdim: i64,
    adim: i64,
    updates: u64,
}

impl std::fmt::Debug for Learner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Learner")
            .field("updates", &self.updates)
            .finish()
    }
}

fn soft_update(target: &mut nn::VarStore, source: &nn::VarStore, tau: f64) {
    let src = source.variables();
    tch::no_grad(|| {
        for (name, mut t) in target.variables() {
            let s = &src[&name];
            t.copy_(&(&t * (1.0 - tau) + s * tau));
        }
    });
}

impl Learner {
    /// Fresh networks for `sdim` → `adim`, seeded by `cfg.seed`.
    pub fn new(cfg: &TrainConfig, sdim: usize, adim: usize) -> Result<Self, String> {
        tch::manual_seed(cfg.seed as i64);
        flush_denormals();
        let dev = Device::Cpu;
        let actor_vs = nn::VarStore::new(dev);
        let critic_vs = nn::VarStore::new(dev);
        let mut actor_t_vs = nn::VarStore::new(dev);
        let mut critic_t_vs = nn::VarStore::new(dev);
        let actor = ActorNet::new(&actor_vs.root(), sdim, &cfg.hidden, adim);
        let critic = CriticNet::new(&critic_vs.root(), sdim, &cfg.hidden, adim);
        let actor_t = ActorNet::new(&actor_t_vs.root(), sdim, &cfg.hidden, adim);
        let critic_t = CriticNet::new(&critic_t_vs.root(), sdim, &cfg.hidden, adim);
        actor_t_vs.copy(&actor_vs).map_err(|e| e.to_string())?;
        critic_t_vs.copy(&critic_vs).map_err(|e| e.to_string())?;
        let adam = |lr: f64, vs: &nn::VarStore| {
            nn::Adam {
                wd: cfg.l2,
                ..Default::default()
            }
            .build(vs, lr)
            .map_err(|e| e.to_string())
        };
        let actor_opt = adam(cfg.actor_lr, &actor_vs)?;
        let critic_opt = adam(cfg.critic_lr, &critic_vs)?;
        Ok(Self {
            actor_vs,
            critic_vs,
            actor_t_vs,
            critic_t_vs,
            actor,
            critic,
            actor_t,
            critic_t,
            actor_opt,
            critic_opt,
            gamma: cfg.gamma,
            tau: cfg.tau,
            sdim: sdim as i64,
            adim: adim as i64,
            updates: 0,
        })
    }

    /// Sets the actor's learning rate.
    pub fn set_actor_lr(&mut self, lr: f64) {
        self.actor_opt.set_lr(lr);
    }

    /// Sets the actor's L2 factor (Adam weight decay).
    pub fn set_actor_l2(&mut self, l2: f64) {
        self.actor_opt.set_weight_decay(l2);
    }

    /// Gradient updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The critic's TD step on `b`: Q(s, a) toward
    /// y = r + γ·(1 − done)·Q'(s', μ'(s')). Returns the loss.
    fn critic_step(&mut self, b: &Batch) -> f64 {
        let n = b.r.len() as i64;
        let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
        let a = Tensor::from_slice(&b.a).view([n, self.adim]);
        let r = Tensor::from_slice(&b.r).view([n, 1]);
        let s2 = Tensor::from_slice(&b.s2).view([n, self.sdim]);
        let done = Tensor::from_slice(&b.done).view([n, 1]);
        let y = tch::no_grad(|| {
            let q2 = self.critic_t.forward(&s2, &self.actor_t.forward(&s2));
            &r + (1.0 - &done) * q2 * self.gamma
        });
        let loss = (self.critic.forward(&s, &a) - &y)
            .square()
            .mean(Kind::Float);
        self.critic_opt.backward_step(&loss);
        loss.double_value(&[])
    }

    /// The imitation loss of the actor on demonstrated states `s` ([B, sdim])
    /// with labels `label` (row-major [B, 3N]: cos α*, sin α* and the distance
    /// output a_d* = 2d*/d_max − 1 per UAV): (a_d − a_d*)², plus
    /// d*·|u(α) − u(α*)|² with u the unit vector (no seam at α = 0 ≡ 2π),
    /// plus, for hover labels only, relu(z_d − Z_HOVER)² on the distance
    /// output before its tanh. The last term matters: on the tanh output the
    /// gradient toward −1 vanishes, the actor settled at d ≈ 0.05 per slot and
    /// crept off the optimum (quit-n5: 81 → 72 served within 3 epochs).
    fn imitation_loss(&self, s: &Tensor, label: &[f32]) -> Tensor {
        /// tanh(−4) = −0.99933: d ≤ 3.4e-4 units per slot.
        const Z_HOVER: f64 = -4.0;
        let n = s.size()[0];
        let k = self.adim / 2;
        let z = self.actor.0.forward_linear(s);
        let out = z.tanh();
        let alpha = (out.narrow(1, 0, k) + 1.0) * std::f64::consts::PI;
        let lab = Tensor::from_slice(label).view([n, 3 * k]);
        let (cos_t, sin_t, ad_t) = (
            lab.narrow(1, 0, k),
            lab.narrow(1, k, k),
            lab.narrow(1, 2 * k, k),
        );
        let d_t = (&ad_t + 1.0) * 0.5;
        let dir = (alpha.cos() - cos_t).square() + (alpha.sin() - sin_t).square();
        let hover = ad_t.le(-0.999).to_kind(Kind::Float);
        let saturate = hover * (z.narrow(1, k, k) - Z_HOVER).relu().square();
        (out.narrow(1, k, k) - &ad_t).square().mean(Kind::Float)
            + (d_t * dir).mean(Kind::Float)
            + saturate.mean(Kind::Float)
    }

    /// One DDPG update on `b`: the critic's TD step, the actor along
    /// ∇_a Q(s, μ(s)) — plus `weight` × the imitation loss on a demonstrated
    /// batch when `demos` is given (DDPG from demonstrations) — then
    /// θ' ← τθ + (1 − τ)θ'.
    pub fn update(&mut self, b: &Batch, demos: Option<(&Batch, &[f32], f64)>) -> Losses {
        let critic = self.critic_step(b);
        let n = b.r.len() as i64;
        let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
        let mut actor_loss = -self
            .critic
            .forward(&s, &self.actor.forward(&s))
            .mean(Kind::Float);
        if let Some((d, label, weight)) = demos {
            let ds = Tensor::from_slice(&d.s).view([d.r.len() as i64, self.sdim]);
            actor_loss += self.imitation_loss(&ds, label) * weight;
        }
        // Only the actor's parameters step; the critic's gradients from this
        // pass are cleared by its next backward_step.
        self.actor_opt.backward_step(&actor_loss);
        soft_update(&mut self.actor_t_vs, &self.actor_vs, self.tau);
        soft_update(&mut self.critic_t_vs, &self.critic_vs, self.tau);
        self.updates += 1;
        Losses {
            critic,
            actor: actor_loss.double_value(&[]),
        }
    }

    /// A warm-start update: the critic's TD step and the actor regressed onto
    /// the demonstrations only (the actor's target follows it exactly).
    pub fn bc_update(&mut self, b: &Batch, label: &[f32]) -> Losses {
        let critic = self.critic_step(b);
        let n = b.r.len() as i64;
        let s = Tensor::from_slice(&b.s).view([n, self.sdim]);
        let actor_loss = self.imitation_loss(&s, label);
        self.actor_opt.backward_step(&actor_loss);
        soft_update(&mut self.actor_t_vs, &self.actor_vs, 1.0);
        soft_update(&mut self.critic_t_vs, &self.critic_vs, self.tau);
        Losses {
            critic,
            actor: actor_loss.double_value(&[]),
        }
    }

    /// The actor's current weights.
    pub fn actor_weights(&self) -> ActorWeights {
        self.actor.0.export()
    }

    /// μ(s) computed by tch for normalised states `s` (row-major [B, sdim]).
    pub fn actor_forward(&self, s: &[f32]) -> Vec<f32> {
        let n = (s.len() as i64) / self.sdim;
        let t = tch::no_grad(|| {
            self.actor
                .forward(&Tensor::from_slice(s).view([n, self.sdim]))
        });
        Vec::<f32>::try_from(t.flatten(0, -1)).expect("f32 output")
    }

    /// The critic's variable store (for checks).
    pub fn critic_vs(&self) -> &nn::VarStore {
        &self.critic_vs
    }
}
